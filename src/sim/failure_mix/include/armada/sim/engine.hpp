#pragma once

// The simulator's engines by name: in the robot's configuration
// (sim.engine), on `armada sim --engine` and in episode files.

#include <array>

#include "armada/common/choice.hpp"

namespace armada::sim {

enum class Engine { planar, mujoco };

inline constexpr std::array<Choice<Engine>, 2> engines{{{"planar", Engine::planar}, {"mujoco", Engine::mujoco}}};

}  // namespace armada::sim
