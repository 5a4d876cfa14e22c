#pragma once

// The backend and the policy a robot.yaml asks for (backend, policy.kind):
//
//   backend \ policy.kind   nearest_neighbour   torchscript                 external
//   sim                     SimPolicy           SimPolicy (learned)         ExternalPolicy
//   external, plugin        (refused at load)   TorchscriptPolicy           ExternalPolicy
//
// Every choice that is wrong comes back naming its key.

#include <memory>

#include "armada/config/robot_config.hpp"
#include "armada/robot/policy.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::robot {

class SimBackend;

struct RobotParts {
    std::unique_ptr<RobotBackend> backend;
    std::unique_ptr<Policy> policy;
    SimBackend* sim = nullptr;  // the backend, when it is the simulation (its debug topic)
};

// `participant`: the node's, for the backends and policies that speak DDS.
Result<RobotParts> make_robot_parts(const config::RobotConfig& config,
                                    const std::shared_ptr<dds::Participant>& participant);

}  // namespace armada::robot
