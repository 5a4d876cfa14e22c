#pragma once

// The arm following an operator's teleop commands: targets relative to the
// pose at takeover (no jump at the handover or when commands or the clutch
// come back), the command deadline, sequence numbers, the speed limit.

#include <armada/msg/control.h>

#include <cstdint>
#include <optional>

#include "armada/robot/backend.hpp"

namespace armada::robot {

struct TeleopCounters {
    std::uint64_t accepted = 0;
    std::uint64_t stale = 0;         // older than the command deadline on arrival
    std::uint64_t out_of_order = 0;  // sequence number not above the last accepted
    std::uint64_t wrong_sender = 0;  // not the assigned operator or assignment
    std::uint64_t no_takeover = 0;   // arrived while no takeover was running
    std::uint64_t invalid = 0;       // NaN or Inf
    std::uint64_t clamped = 0;       // targets outside the workspace, clamped to it
};

class TeleopFollower {
public:
    TeleopFollower(std::int64_t deadline_ns, double max_speed_mps)
        : deadline_ns_(deadline_ns), max_speed_(max_speed_mps) {}

    // The takeover: commands are displacements from `pose` from now on; one deadline to send the first.
    void start(const Vec3& pose, std::int64_t now);
    // A command from the session's operator, judged by its arrival time; counted in `counters`.
    bool accept(const msg::TeleopCommand& command, std::int64_t now, TeleopCounters& counters);
    // Commands stopped (the robot holds): the next one re-anchors where the arm is.
    void drop();
    bool deadline_missed(std::int64_t now) const { return now - command_at_ns_ > deadline_ns_; }
    bool has_command() const { return command_.has_value(); }

    struct Target {
        Vec3 displacement;
        double gripper;
        bool clamped;  // the goal lay outside the workspace
    };
    // The next step from `arm` towards the commanded goal, inside the
    // workspace and the speed limit over `dt`; nothing while the clutch is open.
    std::optional<Target> target(const ArmState& arm, const Vec3& workspace_min, const Vec3& workspace_max, double dt);

private:
    std::int64_t deadline_ns_;
    double max_speed_;
    std::optional<msg::TeleopCommand> command_;
    std::int64_t command_at_ns_ = 0;
    bool have_seq_ = false;
    std::uint64_t last_seq_ = 0;
    bool anchored_ = false;
    Vec3 anchor_pose_ = Vec3::Zero();
    Vec3 anchor_command_ = Vec3::Zero();
};

}  // namespace armada::robot
