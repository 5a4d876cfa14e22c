#pragma once

// The failures the simulated world injects, and the one table of their
// rates that every reader and writer of a mix iterates: a robot's YAML
// (sim.failures), `armada sim rollouts` flags, episode JSON. Header only and
// free of the world's dependencies, so the configuration library can hold a
// mix without linking the simulator.

#include <array>
#include <string>
#include <string_view>

#include "armada/common/choice.hpp"

namespace armada::sim {

// slip .. lighting_change can be injected (a rate each, or forced); drop,
// collision and stuck_drawer are what the MuJoCo physics is seen to do (a
// stuck drawer's jam is injected, its failure is the physics').
enum class FailureMode { none, slip, knock_over, stall, wrong_target, lighting_change, drop, collision, stuck_drawer };

inline constexpr std::array<Choice<FailureMode>, 9> failure_modes{{{"none", FailureMode::none},
                                                                   {"slip", FailureMode::slip},
                                                                   {"knock_over", FailureMode::knock_over},
                                                                   {"stall", FailureMode::stall},
                                                                   {"wrong_target", FailureMode::wrong_target},
                                                                   {"lighting_change", FailureMode::lighting_change},
                                                                   {"drop", FailureMode::drop},
                                                                   {"collision", FailureMode::collision},
                                                                   {"stuck_drawer", FailureMode::stuck_drawer}}};

// Observed in the physics, never injected.
inline constexpr bool observed_only(FailureMode mode) {
    return mode == FailureMode::drop || mode == FailureMode::collision;
}

// What `force` may name: the modes a world can be made to have.
inline constexpr auto forceable_failure_modes = [] {
    std::array<Choice<FailureMode>, failure_modes.size() - 2> forceable{};
    std::size_t n = 0;
    for (const auto& choice : failure_modes) {
        if (!observed_only(choice.value)) forceable[n++] = choice;
    }
    return forceable;
}();

inline std::string failure_mode_name(FailureMode mode) {
    return std::string(name_of(failure_modes, mode));
}

struct FailureOptions {
    double slip_rate = 0.0;          // per episode, while carrying
    double knock_over_rate = 0.0;    // per episode, when approaching the object
    double stall_rate = 0.0;         // the policy freezes or oscillates
    double wrong_target_rate = 0.0;  // the policy heads for a distractor
    double lighting_change_rate = 0.0;
    double stuck_drawer_rate = 0.0;         // drawer task: the slide jams
    int distractors = 0;                    // extra objects on the table
    FailureMode force = FailureMode::none;  // tests: this mode happens for sure
};

inline constexpr int max_distractors = 3;

// A per-episode probability of the mix: its key (YAML, JSON), its flag, what
// it is, the mode it plans, and whether files written before it existed may
// lack it (read as 0). A world draws its planned failure in this order.
struct FailureRate {
    std::string_view key;
    std::string_view flag;
    std::string_view help;
    double FailureOptions::*rate;
    FailureMode mode;
    bool may_be_absent = false;
};

inline constexpr std::array<FailureRate, 6> failure_rates{{
    {"slip_rate", "--slip-rate", "Probability of a grasp slip per episode", &FailureOptions::slip_rate,
     FailureMode::slip},
    {"knock_over_rate", "--knock-over-rate", "... of knocking the object over", &FailureOptions::knock_over_rate,
     FailureMode::knock_over},
    {"stall_rate", "--stall-rate", "... of the policy stalling", &FailureOptions::stall_rate, FailureMode::stall},
    {"wrong_target_rate", "--wrong-target-rate", "... of heading for a distractor", &FailureOptions::wrong_target_rate,
     FailureMode::wrong_target},
    {"lighting_change_rate", "--lighting-change-rate", "... of a sudden lighting change",
     &FailureOptions::lighting_change_rate, FailureMode::lighting_change},
    {"stuck_drawer_rate", "--stuck-drawer-rate", "... of the drawer jamming (drawer task)",
     &FailureOptions::stuck_drawer_rate, FailureMode::stuck_drawer, true},
}};

}  // namespace armada::sim
