#include "armada/operator_app/teleop_command.hpp"

#include "armada/common/clock.hpp"

namespace armada::operator_app {

msg::TeleopCommand teleop_command(const msg::Assignment& session, const std::string& operator_id, std::uint64_t seq,
                                  const Eigen::Vector3d& displacement, double gripper, bool clutch) {
    msg::TeleopCommand c;
    c.robot_id(session.robot_id());
    c.operator_id(operator_id);
    c.assignment_id(session.assignment_id());
    c.seq(seq);
    c.stamp_ns(now_ns());
    c.target().position({displacement.x(), displacement.y(), displacement.z()});
    c.target().rot6d({1.0, 0.0, 0.0, 0.0, 1.0, 0.0});  // no rotation from the takeover pose
    c.gripper(static_cast<float>(gripper));
    c.clutch(clutch);
    return c;
}

}  // namespace armada::operator_app
