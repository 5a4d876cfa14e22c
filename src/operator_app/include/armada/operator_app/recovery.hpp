#pragma once

// The simulated operator's hands: the simulation's recovery controller (the
// scripted expert) run on the scene the robot publishes on sim_state, turned
// into a teleop target relative to the takeover pose.

#include <Eigen/Core>

#include <armada/msg/sim.h>

#include "armada/sim/controllers.hpp"

namespace armada::operator_app {

struct RecoveryTarget {
    Eigen::Vector3d displacement;  // from the takeover pose
    double gripper = 0.0;
};

RecoveryTarget recovery_target(sim::ScriptedExpert& controller, const msg::SimState& scene,
                               const Eigen::Vector3d& takeover_pose);

}  // namespace armada::operator_app
