#pragma once

// Each subcommand registers itself on the CLI11 app and leaves the function
// to run after parsing. Exit codes follow the command-line contract.

#include <CLI/CLI.hpp>

#include <functional>

#include "armada/common/result.hpp"

namespace armada::cli {

constexpr int exit_success = 0;
constexpr int exit_runtime_failure = 1;
constexpr int exit_usage_error = 2;

// The exit code an error's kind asks for.
inline int exit_code(const Error& error) {
    return error.kind == ErrorKind::runtime ? exit_runtime_failure : exit_usage_error;
}

using Run = std::function<int()>;

void add_topics_command(CLI::App& app, Run& run);
void add_config_command(CLI::App& app, Run& run);
void add_doctor_command(CLI::App& app, Run& run);
void add_float_command(CLI::App& app, Run& run);
void add_sim_command(CLI::App& app, Run& run);
void add_dispatch_command(CLI::App& app, Run& run);
void add_operator_command(CLI::App& app, Run& run);
void add_robot_command(CLI::App& app, Run& run);
void add_record_command(CLI::App& app, Run& run);
void add_analyze_command(CLI::App& app, Run& run);
void add_demo_command(CLI::App& app, Run& run);
void add_export_command(CLI::App& app, Run& run);
void add_experiment_command(CLI::App& app, Run& run);
void add_policy_command(CLI::App& app, Run& run);

// `armada float` subcommands in their own files.
void add_float_serve(CLI::App& parent, Run& run);
void add_float_feed(CLI::App& parent, Run& run);
void add_float_bench(CLI::App& parent, Run& run);
void add_float_build_library(CLI::App& parent, Run& run);

}  // namespace armada::cli
