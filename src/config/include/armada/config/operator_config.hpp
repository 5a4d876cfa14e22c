#pragma once

// `armada operator`'s configuration (docs/configuration.md, "operator").

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

enum class Device { simulated, keyboard, spacemouse, force_dimension };
inline constexpr std::array<Choice<Device>, 4> devices{{{"simulated", Device::simulated},
                                                        {"keyboard", Device::keyboard},
                                                        {"spacemouse", Device::spacemouse},
                                                        {"force_dimension", Device::force_dimension}}};
// The simulated operator: teleop steers the arm with the simulation's
// recovery controller until the task is done; hold only holds the robot
// hold_time_s and releases it with `verdict` (queue tests without robots).
enum class SimulatedBehaviour { teleop, hold };
inline constexpr std::array<Choice<SimulatedBehaviour>, 2> simulated_behaviours{
    {{"teleop", SimulatedBehaviour::teleop}, {"hold", SimulatedBehaviour::hold}}};
// The verdicts an operator gives on release.
enum class ReleaseVerdict { success, failure, false_alarm, discarded };
inline constexpr std::array<Choice<ReleaseVerdict>, 4> release_verdicts{{{"success", ReleaseVerdict::success},
                                                                         {"failure", ReleaseVerdict::failure},
                                                                         {"false_alarm", ReleaseVerdict::false_alarm},
                                                                         {"discarded", ReleaseVerdict::discarded}}};

struct OperatorConfig {
    CommonSettings common;
    std::string operator_id;
    std::vector<std::string> tasks;  // empty: serves every task
    Device device = Device::simulated;
    double command_rate_hz = 50.0;
    double scaling = 1.0;
    SimulatedBehaviour simulated_behaviour = SimulatedBehaviour::teleop;
    double hold_time_s = 2.0;
    ReleaseVerdict verdict = ReleaseVerdict::success;  // hold: the verdict it gives
    int hand_back_after_steps = 0;   // teleop: hand back to the policy after this many steps; 0: finish the task
    double teleop_timeout_s = 60.0;  // teleop: give up (verdict failure) after this long
    // teleop: the chance of misjudging whether an alerted robot was really
    // failing (docs/operator.md, "Judgement"); 0 judges as the ground truth says.
    double judgement_error = 0.0;
    std::uint32_t judgement_seed = 1;
};

Result<OperatorConfig> load_operator_config(const std::string& path);

}  // namespace armada::config
