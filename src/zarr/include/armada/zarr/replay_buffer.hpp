#pragma once

// A Diffusion Policy ReplayBuffer (the zarr layout `armada export --format
// zarr` writes) read back for training: both cameras, the pose and gripper
// after each step, the action taken from there, who chose it, and where each
// episode ends. Checked on reading: every array present, one row per sample,
// episode ends increasing up to the row count.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armada/common/result.hpp"
#include "armada/zarr/zarr_array.hpp"

namespace armada::zarr {

struct ReplayBuffer {
    std::size_t rows = 0;
    int height = 0, width = 0;               // of both cameras
    std::vector<std::uint8_t> side, wrist;   // rows x height x width x 3, RGB
    std::vector<double> tcp_pose;            // rows x 9: xyz, rot6d
    std::vector<double> gripper;             // rows
    std::vector<double> action;              // rows x 10: target xyz, rot6d, gripper command
    std::vector<std::int64_t> action_mode;   // rows (ActionMode); empty when the buffer has none
    std::vector<float> sample_weight;        // rows; empty when the buffer has none
    std::vector<std::int64_t> episode_ends;  // exclusive end row of each episode
    nlohmann::json episodes;                 // meta/.zattrs "episodes" (armada's tags), null if absent

    std::size_t episode_count() const { return episode_ends.size(); }
};

Result<ReplayBuffer> read_replay_buffer(const std::string& path);

// `more`'s episodes after `into`'s (post-training on the aggregated data):
// the cameras must agree in size; a buffer without action modes or sample
// weights counts as robot rows of weight 1 when the other has them.
Result<void> append_buffer(ReplayBuffer& into, ReplayBuffer&& more);

// One row as the writer takes it.
struct ReplayRow {
    const std::uint8_t* side = nullptr;  // height x width x 3, RGB
    const std::uint8_t* wrist = nullptr;
    std::array<double, 9> tcp_pose{};
    double gripper = 0.0;
    std::array<double, 10> action{};
    std::int64_t action_mode = 1;  // ROBOT
    double timestamp = 0.0;        // seconds
    std::int64_t step = 0;
};

struct WriterOptions {
    Compression compression = Compression::blosc_zstd;
    std::size_t image_chunk_rows = 1;  // Diffusion Policy reads images a row at a time
    std::size_t lowdim_chunk_rows = 1000;
};

// Writes the layout into `root` (an empty or new folder), streaming rows:
// data/{side_cam, wrist_cam, tcp_pose, gripper, action, action_mode,
// timestamp, step[, sample_weight]}, meta/episode_ends, and the episodes'
// tags in meta/.zattrs. The image size is fixed by the first row.
class ReplayBufferWriter {
public:
    static Result<ReplayBufferWriter> create(const std::string& root, const nlohmann::json& root_attributes,
                                             const WriterOptions& options);
    Result<void> append(const ReplayRow& row, int height, int width);
    // Closes the episode holding the rows appended since the last one.
    void end_episode(nlohmann::json tags);
    Result<void> finish(const std::vector<float>* sample_weights = nullptr);
    std::size_t rows() const { return rows_; }

private:
    ReplayBufferWriter() = default;
    std::string root_;
    WriterOptions options_;
    std::optional<ZarrArray> side_, wrist_, tcp_, gripper_, action_, mode_, timestamp_, step_;
    int height_ = 0, width_ = 0;
    std::size_t rows_ = 0;
    std::vector<std::int64_t> ends_;
    nlohmann::json tags_ = nlohmann::json::array();
};

}  // namespace armada::zarr
