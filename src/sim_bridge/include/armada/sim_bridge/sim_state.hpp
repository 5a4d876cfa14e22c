#pragma once

// The simulated scene as the armada/sim_state debug topic carries it: the
// robot's simulation backend publishes it, the simulated people (operator,
// supervisor) plan and judge on it.

#include <armada/msg/sim.h>

#include "armada/sim/world.hpp"

namespace armada::sim_bridge {

// The scene as the simulator knows it, for the sim_state debug topic.
msg::SimState describe_scene(const sim::SceneState& scene);
// And back: the simulated operator's recovery controller plans on it.
sim::SceneState scene_from(const msg::SimState& state);
// Whether a received scene can be planned on: the manipulated object and its
// target present, every number finite. Anything else is a malformed sample.
bool scene_is_complete(const msg::SimState& state);

}  // namespace armada::sim_bridge
