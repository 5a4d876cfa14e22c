#pragma once

#include <Eigen/Core>

#include <armada/msg/control.h>
#include <armada/msg/fleet.h>

#include <cstdint>
#include <string>

namespace armada::operator_app {

// A command for the session's robot as every operator (the console, the
// simulated one) sends it: a displacement from the takeover pose, no
// rotation, stamped now.
msg::TeleopCommand teleop_command(const msg::Assignment& session, const std::string& operator_id, std::uint64_t seq,
                                  const Eigen::Vector3d& displacement, double gripper, bool clutch);

}  // namespace armada::operator_app
