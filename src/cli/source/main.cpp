// armada: one executable, git-style subcommands (see README "Command line").

#include <spdlog/spdlog.h>

#include <exception>
#include <string>

#include "armada/common/logging.hpp"
#include "commands.hpp"

#ifndef ARMADA_VERSION
#define ARMADA_VERSION "unknown"
#endif

int main(int argc, char** argv) {
    using namespace armada;
    CLI::App app{
        "armada: autonomous failure detection (FLOAT) and multi-robot human shared control "
        "over DDS",
        "armada"};
    app.set_version_flag("--version", std::string(ARMADA_VERSION));
    app.require_subcommand(1);
    app.fallthrough();

    std::string log_level = "info";
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")->capture_default_str();

    cli::Run run;
    cli::add_analyze_command(app, run);
    cli::add_doctor_command(app, run);
    cli::add_config_command(app, run);
    cli::add_demo_command(app, run);
    cli::add_dispatch_command(app, run);
    cli::add_export_command(app, run);
    cli::add_experiment_command(app, run);
    cli::add_float_command(app, run);
    cli::add_operator_command(app, run);
    cli::add_policy_command(app, run);
    cli::add_record_command(app, run);
    cli::add_robot_command(app, run);
    cli::add_sim_command(app, run);
    cli::add_topics_command(app, run);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& error) {
        const int code = app.exit(error);
        return code == 0 ? cli::exit_success : cli::exit_usage_error;
    }

    auto level = logging::parse_level(log_level);
    if (!level) {
        spdlog::error("--log-level: {}", level.error().message);
        return cli::exit_usage_error;
    }
    logging::init({"armada", "", level.value()});

    try {
        return run ? run() : cli::exit_usage_error;
    } catch (const std::exception& error) {
        spdlog::critical("{}", error.what());
        return cli::exit_runtime_failure;
    }
}
