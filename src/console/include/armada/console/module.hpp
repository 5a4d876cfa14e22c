#pragma once

// The window apps, the operator console and `armada sim view`, live in a
// module (armada-console.so, armada/common/companion.hpp) that the armada
// executable loads when one is asked for, so that the executable, and a
// robot PC, need none of the GUI libraries (OpenCV highgui, Qt, X11,
// spacenavd's client). The module and the executable are built and packaged
// together (armada-operator needs the same armada), so the interface is C++.

#include "armada/common/companion.hpp"
#include "armada/common/result.hpp"
#include "armada/config/operator_config.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::console {

struct SimViewOptions {
    int size = 256;  // pixels a side of each camera's image
    double rate_hz = 10.0;
    bool paused = false;
};

// Polled by the window loops: the executable's shutdown flag (SIGINT, SIGTERM).
using StopFunction = bool (*)();

struct ModuleEntry {
    const char* abi;  // module_abi()
    // Shows the console until the operator quits or stop(); an Error when it cannot start.
    Result<void> (*run_operator_console)(const config::OperatorConfig& config, StopFunction stop);
    // Replays an episode until the viewer quits or stop(); an Error when no window opens.
    Result<void> (*run_sim_view)(const sim::EpisodeRecord& record, const SimViewOptions& options, StopFunction stop);
};

inline constexpr Companion companion{"armada-console.so", "armada_console_module", "the window apps", "armada-operator",
                                     "operator"};

}  // namespace armada::console

extern "C" const armada::console::ModuleEntry* armada_console_module();
