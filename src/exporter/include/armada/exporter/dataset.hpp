#pragma once

// Training episodes, from recordings or from robots' episode stores, as the
// pairs a policy learns from: row i holds the observation after step i and
// the action of step i + 1 taken from it (absolute target: position xyz,
// rot6d, gripper command), with the ARMADA action mode of whoever chose it.
// Rewound steps are gone (a later segment's step t replaces the earlier
// segments' steps from t on); the PRE_INTV mode marks the robot rows just
// before each intervention.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/recording/recording.hpp"

namespace armada::exporter {

// The Diffusion Policy / ARMADA action_mode values.
enum class ActionMode : std::int64_t { human = 0, robot = 1, pre_intervention = 2, intervention = 3 };

struct DatasetRow {
    std::uint32_t step = 0;  // the observation's step
    std::int64_t stamp_ns = 0;
    std::array<double, 9> tcp_pose{};  // after the step: xyz, rot6d
    double gripper = 0.0;
    std::array<double, 10> action{};  // target xyz, rot6d, gripper command
    ActionMode mode = ActionMode::robot;
    std::vector<std::uint8_t> side_jpeg, wrist_jpeg;
};

struct DatasetEpisode {
    std::string robot_id, task, policy_version;
    std::uint32_t episode = 0;
    std::vector<std::string> operators;  // who took over
    std::string detector;                // the detector that alerted (or ran), "" if none
    double detector_threshold = 0.0;     // its threshold at the episode's last evaluation
    std::string verdict;                 // the closing verdict: success, failure, ...
    std::string source;                  // the recording file(s) or store folder it came from
    std::uint32_t rewound_steps = 0;
    std::vector<DatasetRow> rows;
};

struct Selection {
    std::vector<std::string> tasks;            // empty: every task
    std::vector<std::string> policy_versions;  // empty: every version
    bool successful_only = false;              // only episodes closed with a success verdict
    int pre_intervention_steps = 15;           // robot rows before an intervention marked PRE_INTV
};

struct Collected {
    std::vector<DatasetEpisode> episodes;
    std::vector<std::string> skipped;  // why an episode was left out (incomplete, not selected, ...)
};

Collected from_recording(const recording::Recording& recording, const Selection& selection);
// Every robot's episodes under an episode store root (robot.yaml data_dir).
Result<Collected> from_store(const std::string& root, const Selection& selection);

}  // namespace armada::exporter
