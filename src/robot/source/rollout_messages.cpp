#include "rollout_messages.hpp"

#include "armada/robot/rollout.hpp"

namespace armada::robot {

msg::EePose to_message(const ArmState& arm) {
    msg::EePose pose;
    for (std::size_t i = 0; i < 3; ++i) {
        pose.position()[i] = arm.position[static_cast<Eigen::Index>(i)];
    }
    for (std::size_t i = 0; i < 6; ++i) {
        pose.rot6d()[i] = arm.rot6d[i];
    }
    return pose;
}

std::array<double, 9> pose_array(const ArmState& arm) {
    return {arm.position.x(), arm.position.y(), arm.position.z(), arm.rot6d[0], arm.rot6d[1],
            arm.rot6d[2],     arm.rot6d[3],     arm.rot6d[4],     arm.rot6d[5]};
}

const char* mode_name(Mode mode) {
    switch (mode) {
        case Mode::idle: return "idle";
        case Mode::policy: return "policy";
        case Mode::rewinding: return "rewinding";
        case Mode::waiting_for_operator: return "waiting_for_operator";
        case Mode::scene_reset: return "scene_reset";
        case Mode::teleop: return "teleop";
        case Mode::holding: return "holding";
        case Mode::finished: return "finished";
    }
    return "idle";
}

const char* hold_reason_name(HoldReason reason) {
    switch (reason) {
        case HoldReason::none: return "none";
        case HoldReason::command_deadline: return "command_deadline";
        case HoldReason::operator_lost: return "operator_lost";
        case HoldReason::step_cap: return "step_cap";
    }
    return "none";
}

msg::RobotMode to_message(Mode mode) {
    switch (mode) {
        case Mode::idle: return msg::MODE_IDLE;
        case Mode::policy: return msg::MODE_POLICY;
        case Mode::rewinding: return msg::MODE_REWINDING;
        case Mode::waiting_for_operator: return msg::MODE_WAITING_FOR_OPERATOR;
        case Mode::scene_reset: return msg::MODE_SCENE_RESET;
        case Mode::teleop: return msg::MODE_TELEOP;
        case Mode::holding: return msg::MODE_HOLDING;
        case Mode::finished: return msg::MODE_EPISODE_DONE;
    }
    return msg::MODE_IDLE;
}

}  // namespace armada::robot
