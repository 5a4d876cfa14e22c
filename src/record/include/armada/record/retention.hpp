#pragma once

// Which closed recordings leave a recorder's folder: the oldest first, while
// all recordings together are larger than a limit, the filesystem has less
// free space than a floor, or the oldest is older than an age. Only files the
// recorder names (armada_*.mcap) are candidates, never the one being written.

#include <cstdint>
#include <string>
#include <vector>

namespace armada::record {

struct RetentionLimits {
    std::uint64_t max_total_bytes = 0;  // 0: no limit
    std::uint64_t min_free_bytes = 0;   // 0: no floor
    int max_age_days = 0;               // 0: no age limit
};

struct RemovedRecording {
    std::string path;
    std::uint64_t bytes = 0;
    std::string reason;  // which limit removed it
};

struct RetentionPass {
    std::vector<RemovedRecording> removed;
    std::vector<std::string> errors;  // files that could not be removed, with the cause
};

// open_file: the recording being written (its bytes count towards the total), empty when none.
RetentionPass apply_retention(const std::string& folder, const RetentionLimits& limits, const std::string& open_file);

}  // namespace armada::record
