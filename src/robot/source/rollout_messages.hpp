#pragma once

// The robot's state as message fields and store arrays, for the Rollout's parts.

#include <armada/msg/common.h>

#include <array>
#include <cstdint>

#include "armada/robot/backend.hpp"

namespace armada::robot {

msg::EePose to_message(const ArmState& arm);
// xyz and rot6d, as the episode store keeps a pose.
std::array<double, 9> pose_array(const ArmState& arm);

inline double seconds(std::int64_t ns) {
    return static_cast<double>(ns) / 1e9;
}

}  // namespace armada::robot
