#pragma once

// Robot policy "external": a policy process (a Python or C++ program of the
// lab's own, examples/python/policy.py) reads each Observation and answers
// with a PolicyAction for its episode, segment and step, and publishes the
// step's PolicyEmbedding (with its sampled action chunks) for FLOAT itself.
// The node executes each action once; when none has come policy.deadline_ms
// after the step was first observed, the arm holds still for the period
// (a failed control period: ten in a row end the episode, interrupted).

#include <memory>
#include <string>

#include "armada/config/robot_config.hpp"
#include "armada/robot/policy.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::robot {

struct ExternalPolicyCounters {
    std::uint64_t actions = 0;           // PolicyActions taken for this robot
    std::uint64_t executed = 0;          // of them, executed
    std::uint64_t rejected = 0;          // refused: a displacement or gripper that is not finite
    std::uint64_t missed_deadlines = 0;  // steps held because no action had come in time
};

class ExternalPolicy final : public Policy {
public:
    static Result<std::unique_ptr<ExternalPolicy>> create(std::shared_ptr<dds::Participant> participant,
                                                          const std::string& robot_id,
                                                          const config::PolicySettings& settings);
    ~ExternalPolicy() override;

    // A policy process must be up: a live policy_action writer that has
    // answered this robot's observations (the node publishes them while idle too).
    Result<void> start_episode(std::uint32_t episode) override;
    Result<MotionCommand> act(const PolicyInput& input) override;
    // The policy process publishes the embeddings; the node has none.
    std::vector<float> embed(const CameraFrames& /*frames*/, const ArmState& /*arm*/) override { return {}; }

    ExternalPolicyCounters counters() const;

    class Impl;

private:
    explicit ExternalPolicy(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::robot
