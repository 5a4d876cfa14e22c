#pragma once

// What the dispatcher's parts agree on.

#include <armada/msg/fleet.h>

#include <cstddef>

namespace armada::dispatch {

inline constexpr std::size_t served_ids_kept = 64;
inline constexpr int robot_party = static_cast<int>(msg::ACK_FROM_ROBOT);
inline constexpr int operator_party = static_cast<int>(msg::ACK_FROM_OPERATOR);

}  // namespace armada::dispatch
