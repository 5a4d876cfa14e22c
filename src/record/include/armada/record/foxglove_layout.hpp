#pragma once

// A Foxglove layout (the JSON its "Import layout" reads) for a recording of
// a fleet: one robot's two cameras (the Foxglove views the recorder writes),
// λ against Λ for every robot, the robots' modes, the queue's length and the
// operators' states, all from armada's own topics through Foxglove message
// paths (`armada/float_index{robot_id=='robot_1'}.index`).
// config/foxglove/armada_demo.json is this for the demo's fleet.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armada/common/result.hpp"

namespace armada::record {

struct LayoutOptions {
    std::vector<std::string> robots;     // λ/Λ and mode per robot, in this order
    std::string camera_robot;            // whose cameras; empty: the first robot
    std::vector<std::string> operators;  // state per operator; empty: the dispatcher's counts only
    std::string detector = "float";      // whose λ and Λ
};

// An Error (configuration) for no robots, a camera robot not among them, or
// an id Foxglove's message paths cannot quote.
Result<nlohmann::json> foxglove_layout(const LayoutOptions& options);

}  // namespace armada::record
