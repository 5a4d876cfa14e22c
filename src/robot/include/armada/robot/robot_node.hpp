#pragma once

// `armada robot`: one robot on the fleet's topics. The control loop runs the
// Rollout at the control rate on the calling thread; DDS callbacks only hand
// samples over to it.
//
//   out: Observation, PolicyEmbedding, RobotState, EpisodeEvent, RewindReference,
//        SimState (simulation only), InterventionRequest and AssignmentAck (queue agent)
//   in:  FailureAlert, TeleopCommand, EpisodeEvent (from its operator), Assignment, OperatorStatus

#include <functional>
#include <memory>

#include <nlohmann/json.hpp>

#include "armada/common/result.hpp"
#include "armada/config/robot_config.hpp"
#include "armada/robot/rollout.hpp"

namespace armada::robot {

struct RobotNodeSummary {
    RolloutCounters counters;
    // What drove the arm and what commanded it: {"kind": ...} and, for the
    // external ones, their counters (samples taken and refused, deadlines missed).
    nlohmann::json backend = nlohmann::json::object();
    nlohmann::json policy = nlohmann::json::object();
    std::uint64_t overruns = 0;  // control periods that took longer than the period
    double cycle_p50_ms = 0.0;
    double cycle_p99_ms = 0.0;
    // Another process with this robot's id started first: this one stopped.
    std::string duplicate_of;
};

class RobotNode {
public:
    // Builds the backend and policy and creates every DDS entity; a bad
    // configuration value (e.g. sim.demos) comes back naming its key.
    static Result<std::unique_ptr<RobotNode>> create(const config::RobotConfig& config);
    ~RobotNode();
    RobotNode(const RobotNode&) = delete;
    RobotNode& operator=(const RobotNode&) = delete;

    // Runs the control loop until stop() returns true or the configured
    // episodes are done; after_cycle runs after every healthy control period
    // (the systemd watchdog).
    RobotNodeSummary run(const std::function<bool()>& stop, const std::function<void()>& after_cycle);

    class Impl;

private:
    explicit RobotNode(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::robot
