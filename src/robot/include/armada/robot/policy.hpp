#pragma once

// What commands the arm: the simulation's policies (sim_backend.hpp), the
// learned TorchScript policy on any backend (torchscript_policy.hpp) and a
// policy process (external_policy.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/float_core/detector.hpp"
#include "armada/robot/backend.hpp"

namespace armada::robot {

// Action chunks a policy sampled for the present state without executing
// them: count x horizon x dim values, row-major (STAC's input).
using float_core::ActionSamples;  // sampled action chunks: STAC's input

// What the policy acts on: the step's Observation as the node published it.
struct PolicyInput {
    std::string task;
    std::string policy_version;
    std::uint32_t episode = 0;
    std::uint32_t segment = 0;
    int step = 0;
    std::int64_t observed_ns = 0;          // the Observation's stamp (an external policy's deadline runs from it)
    ArmState arm;                          // the arm now
    const CameraFrames* frames = nullptr;  // the Observation's views; null when the cameras failed
};

class Policy {
public:
    virtual ~Policy() = default;

    // After the backend's start_episode(episode); an error when the policy
    // cannot run an episode now (the node retries a second later).
    virtual Result<void> start_episode(std::uint32_t episode) = 0;
    // The command for the next control step; an error when the policy cannot
    // act now (the node holds and counts it as a failed control period).
    virtual Result<MotionCommand> act(const PolicyInput& input) = 0;
    // Before act(): the chunks a sampling policy predicts now, when it
    // samples at this step and is asked to publish them; none otherwise.
    virtual std::optional<ActionSamples> sample_actions(const PolicyInput& /*input*/) { return std::nullopt; }
    // The policy encoder's latent of what the robot sees now (FLOAT's input).
    virtual std::vector<float> embed(const CameraFrames& frames, const ArmState& arm) = 0;
    // Ground truth for evaluation: whether this policy, left alone from here,
    // would finish within steps_left. Only a simulation knows.
    virtual std::optional<bool> would_succeed(int /*steps_left*/) { return std::nullopt; }
};

}  // namespace armada::robot
