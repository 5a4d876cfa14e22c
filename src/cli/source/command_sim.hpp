#pragma once

// armada sim's subcommands in files of their own (internal to the CLI).

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace armada::cli {

// evaluate, calibrate: FLOAT over saved rollouts.
void add_sim_float_commands(CLI::App& sim, Run& run);
// supervise, review: the simulated people beside a fleet.
void add_sim_people_commands(CLI::App& sim, Run& run);
// view: an episode replayed in a window.
void add_sim_view_command(CLI::App& sim, Run& run);

}  // namespace armada::cli
