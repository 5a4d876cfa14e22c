#pragma once

// The two training formats:
//  - the Diffusion Policy / ARMADA ReplayBuffer, a zarr v2 directory:
//    data/{side_cam, wrist_cam (N x H x W x 3 uint8, RGB), tcp_pose (N x 9),
//    gripper (N x 1), action (N x 10), action_mode (N, int64), timestamp (N, s),
//    step (N), sample_weight (N, optional)}, meta/episode_ends (int64,
//    cumulative) and, in meta/.zattrs, each episode's robot, operators,
//    policy version, detector and verdict;
//  - robomimic HDF5 with Sirius labels: data/demo_<i>/{obs/{side_cam,
//    wrist_cam, tcp_pose, gripper}, actions, rewards, dones, action_modes
//    (-1 demonstration, 0 robot, 1 intervention), intv_labels (the action
//    modes with -10 on the pre-intervention rows), sample_weight (optional)},
//    num_samples and the tags as attributes of each demo, total on data.
// Both are written beside the target and renamed into place when complete:
// a failed export leaves nothing half-written under the name.

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/exporter/dataset.hpp"
#include "armada/zarr/zarr_array.hpp"

namespace armada::exporter {

using zarr::Compression;

struct ExportOptions {
    Compression compression = Compression::blosc_zstd;  // HDF5: gzip when not none
    bool sample_weights = false;
    std::size_t image_chunk_rows = 1;  // Diffusion Policy reads images a row at a time
    std::size_t lowdim_chunk_rows = 1000;
    bool overwrite = false;
    std::function<void(std::size_t done, std::size_t total)> progress;  // after each episode
};

struct ExportSummary {
    std::size_t episodes = 0;
    std::size_t rows = 0;
    std::map<std::string, std::size_t> rows_per_mode;  // human, robot, pre_intervention, intervention
    int image_height = 0, image_width = 0;
};

const char* action_mode_name(ActionMode mode);

// Sirius-style weights per row, in export order: pre-intervention rows 0; the
// intervention rows together weigh as much as the robot rows; mean 1 over
// the rows that count.
std::vector<float> sirius_weights(const std::vector<DatasetEpisode>& episodes);

Result<ExportSummary> write_replay_buffer(const std::string& path, const std::vector<DatasetEpisode>& episodes,
                                          const ExportOptions& options);
Result<ExportSummary> write_robomimic(const std::string& path, const std::vector<DatasetEpisode>& episodes,
                                      const ExportOptions& options);

}  // namespace armada::exporter
