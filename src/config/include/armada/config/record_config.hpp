#pragma once

// `armada record`'s configuration (docs/configuration.md, "record").

#include <array>
#include <string>
#include <vector>

#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

enum class Compression { zstd, none };
inline constexpr std::array<Choice<Compression>, 2> compressions{
    {{"zstd", Compression::zstd}, {"none", Compression::none}}};

struct RecordConfig {
    CommonSettings common;
    std::string output_dir = "recordings";
    std::vector<std::string> topics;  // empty: every armada topic
    Compression compression = Compression::zstd;
    int chunk_size_kb = 1024;
    // An open chunk is written after this long even if not full: what a crash can lose at most.
    double chunk_max_age_s = 1.0;
    // Camera frames and end-effector poses written again as Foxglove's
    // well-known types, one channel per robot and view (record/foxglove_views.hpp).
    bool foxglove_views = true;
    int rotate_size_mb = 1024;  // 0: no rotation by size
    int rotate_minutes = 60;    // 0: no rotation by time
    // Closed recordings in output_dir, oldest first, are removed while any
    // limit is passed; 0 turns a limit off.
    int retention_max_total_mb = 102400;  // all recordings together, the open one included
    int retention_min_free_mb = 0;        // free space left on output_dir's filesystem (shared: off by default)
    int retention_max_age_days = 0;
};

Result<RecordConfig> load_record_config(const std::string& path);

}  // namespace armada::config
