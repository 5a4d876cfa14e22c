#include "armada/robot/teleop_follower.hpp"

#include <algorithm>
#include <cmath>

namespace armada::robot {

namespace {

bool finite(const msg::TeleopCommand& c) {
    for (double v : c.target().position()) {
        if (!std::isfinite(v)) return false;
    }
    for (double v : c.target().rot6d()) {
        if (!std::isfinite(v)) return false;
    }
    return std::isfinite(c.gripper());
}

}  // namespace

void TeleopFollower::start(const Vec3& pose, std::int64_t now) {
    anchor_pose_ = pose;
    anchor_command_ = Vec3::Zero();
    anchored_ = true;
    command_.reset();
    command_at_ns_ = now;
    have_seq_ = false;
}

bool TeleopFollower::accept(const msg::TeleopCommand& command, std::int64_t now, TeleopCounters& c) {
    if (!finite(command)) {
        ++c.invalid;
        return false;
    }
    if (have_seq_ && command.seq() <= last_seq_) {
        ++c.out_of_order;
        return false;
    }
    if (now - command.stamp_ns() > deadline_ns_) {
        ++c.stale;
        return false;
    }
    ++c.accepted;
    have_seq_ = true;
    last_seq_ = command.seq();
    command_ = command;
    command_at_ns_ = now;
    return true;
}

void TeleopFollower::drop() {
    command_.reset();
    anchored_ = false;
}

std::optional<TeleopFollower::Target> TeleopFollower::target(const ArmState& arm, const Vec3& workspace_min,
                                                             const Vec3& workspace_max, double dt) {
    const msg::TeleopCommand& cmd = *command_;
    const Vec3 commanded(cmd.target().position()[0], cmd.target().position()[1], cmd.target().position()[2]);
    if (!cmd.clutch()) {
        anchored_ = false;  // the device moves freely; the arm stays
        return std::nullopt;
    }
    if (!anchored_) {
        anchor_pose_ = arm.position;
        anchor_command_ = commanded;
        anchored_ = true;
    }
    const Vec3 wanted = anchor_pose_ + (commanded - anchor_command_);
    const Vec3 goal = wanted.cwiseMax(workspace_min).cwiseMin(workspace_max);
    Vec3 displacement = goal - arm.position;
    const double max_step = max_speed_ * dt;
    if (displacement.norm() > max_step) {
        displacement *= max_step / displacement.norm();
    }
    return Target{displacement, std::clamp(static_cast<double>(cmd.gripper()), 0.0, 1.0),
                  (goal - wanted).norm() > 1e-12};
}

}  // namespace armada::robot
