// armada dispatch: the dispatcher service. armada operator: an operator on the
// queue (headless and simulated for now; the workstation GUI comes later).

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <optional>

#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/common/systemd.hpp"
#include "armada/config/dispatch_config.hpp"
#include "armada/config/operator_config.hpp"
#include "armada/dispatch/dispatch_service.hpp"
#include "armada/operator_app/simulated_operator.hpp"
#include "commands.hpp"
#include "console_module.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct DispatchArgs {
    std::string config_file;
    DdsOverrides dds;
    std::optional<std::string> dispatcher_id;
    std::optional<std::string> standby_for;
    std::optional<config::DispatchPolicy> policy;
    std::optional<int> strength;
    bool json = false;
};

int run_dispatch(const DispatchArgs& args) {
    auto loaded = load_service_config<config::DispatchConfig>(args.config_file, config::load_dispatch_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::DispatchConfig config = std::move(loaded).value();
    config.dispatcher_id = args.dispatcher_id.value_or(config.dispatcher_id);
    config.standby_for = args.standby_for.value_or(config.standby_for);
    config.policy = args.policy.value_or(config.policy);
    config.ownership_strength = args.strength.value_or(config.ownership_strength);
    if (config.standby_for == config.dispatcher_id) {
        spdlog::error("--standby-for: a dispatcher cannot stand in for itself");
        return exit_usage_error;
    }
    logging::init({"dispatch", config.dispatcher_id, config.common.log_level});
    Shutdown::install();
    auto service = dispatch::DispatchService::start(config);
    if (!service) {
        spdlog::error("{}", service.error().message);
        return exit_code(service.error());
    }
    systemd::serve_until_shutdown(config.standby_for.empty() ? "dispatching" : "standing by",
                                  &service.value()->loops());
    service.value()->stop();
    const auto s = service.value()->status();
    if (args.json) {
        std::cout << nlohmann::json{{"dispatcher_id", config.dispatcher_id},
                                    {"served", s.served()},
                                    {"reassignments", s.reassignments()},
                                    {"rejected_requests", s.rejected_requests()},
                                    {"forged_samples", service.value()->forged_samples()},
                                    {"queue_length", s.queue_length()},
                                    {"wait_p50_ms", s.wait_p50_ms()},
                                    {"wait_p99_ms", s.wait_p99_ms()}}
                         .dump(2)
                  << '\n';
    } else {
        spdlog::info("served {}, reassigned {}, rejected {}, {} still queued; wait p50 {:.1f} ms p99 {:.1f} ms",
                     s.served(), s.reassignments(), s.rejected_requests(), s.queue_length(), s.wait_p50_ms(),
                     s.wait_p99_ms());
    }
    return exit_success;
}

struct OperatorArgs {
    std::string config_file;
    bool headless = false;
    bool simulated = false;
    std::optional<std::string> operator_id;
    std::optional<std::vector<std::string>> tasks;
    std::optional<config::SimulatedBehaviour> behaviour;
    std::optional<double> hold_s;
    std::optional<config::ReleaseVerdict> verdict;
    std::optional<int> hand_back_after;
    std::optional<double> judgement_error;
    std::optional<std::uint32_t> judgement_seed;
    std::optional<config::Device> device;
    DdsOverrides dds;
    bool json = false;
};

// The workstation console, from the window apps' module; Qt aborts without a display, so that is checked before.
int run_console(const config::OperatorConfig& config) {
    auto module =
        window_module("run the console in a desktop session, or --headless --simulated for the simulated operator");
    if (!module) {
        spdlog::error("{}", module.error().message);
        return exit_runtime_failure;
    }
    if (auto shown = module.value()->run_operator_console(config, [] { return Shutdown::requested(); }); !shown) {
        spdlog::error("{}", shown.error().message);
        return shown.error().kind == ErrorKind::config ? exit_usage_error : exit_runtime_failure;
    }
    return exit_success;
}

constexpr const char* duplicate_operator_message =
    "operator '{}' already runs in '{}', which started first: this process stopped (two consoles with one id would "
    "both accept one offer)";

int run_operator(const OperatorArgs& args) {
    if (args.headless && !args.simulated) {
        spdlog::error("--headless needs --simulated: without a window only the simulated operator can work");
        return exit_usage_error;
    }
    auto loaded = load_service_config<config::OperatorConfig>(args.config_file, config::load_operator_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::OperatorConfig config = std::move(loaded).value();
    config.operator_id = args.operator_id.value_or(config.operator_id);
    config.tasks = args.tasks.value_or(config.tasks);
    config.simulated_behaviour = args.behaviour.value_or(config.simulated_behaviour);
    config.hold_time_s = args.hold_s.value_or(config.hold_time_s);
    config.verdict = args.verdict.value_or(config.verdict);
    config.hand_back_after_steps = args.hand_back_after.value_or(config.hand_back_after_steps);
    config.judgement_error = args.judgement_error.value_or(config.judgement_error);
    config.judgement_seed = args.judgement_seed.value_or(config.judgement_seed);
    config.device = args.device.value_or(config.device);
    if (config.operator_id.empty()) {
        spdlog::error("--id: an operator id is required (or operator_id in --config)");
        return exit_usage_error;
    }
    logging::init({"operator", config.operator_id, config.common.log_level});
    Shutdown::install();
    if (!args.headless) {
        return run_console(config);
    }
    auto simulated = operator_app::SimulatedOperator::start(config);
    if (!simulated) {
        spdlog::error("{}", simulated.error().message);
        return exit_code(simulated.error());
    }
    if (config.simulated_behaviour == config::SimulatedBehaviour::hold) {
        spdlog::info("simulated operator '{}' on domain {}: holds each robot {} s, verdict {}", config.operator_id,
                     config.common.dds.domain_id, config.hold_time_s,
                     config::name_of(config::release_verdicts, config.verdict));
    } else {
        spdlog::info("simulated operator '{}' on domain {}: teleoperates each robot it is assigned{}",
                     config.operator_id, config.common.dds.domain_id,
                     config.hand_back_after_steps > 0
                         ? fmt::format(", hands back after {} steps", config.hand_back_after_steps)
                         : std::string(" until the task is done"));
    }
    simulated.value()->run([] { return Shutdown::requested(); });
    const auto c = simulated.value()->counters();
    const std::string duplicate_of = simulated.value()->duplicate_of();
    simulated.value().reset();
    if (!duplicate_of.empty()) {
        spdlog::error(duplicate_operator_message, config.operator_id, duplicate_of);
        return exit_usage_error;
    }
    if (args.json) {
        std::cout << nlohmann::json{{"operator_id", config.operator_id},
                                    {"sessions", c.sessions},
                                    {"takeovers", c.takeovers},
                                    {"commands", c.commands},
                                    {"accepted", c.accepted},
                                    {"handed_back", c.handed_back},
                                    {"false_alarms", c.false_alarms},
                                    {"gave_up", c.gave_up}}
                         .dump()
                  << '\n';
    } else {
        spdlog::info("{} session(s), {} takeover(s), {} false alarm(s), {} command(s)", c.sessions, c.takeovers,
                     c.false_alarms, c.commands);
    }
    return exit_success;
}

}  // namespace

void add_dispatch_command(CLI::App& app, Run& run) {
    auto* command =
        app.add_subcommand("dispatch", "Run the dispatcher: assign queued intervention requests to idle operators");
    auto args = std::make_shared<DispatchArgs>();
    command->add_option("--config", args->config_file, "Dispatcher configuration (config/dispatch.yaml)")
        ->check(CLI::ExistingFile);
    args->dds.add_to(*command);
    command->add_option("--id", args->dispatcher_id, "Dispatcher id (overrides dispatcher_id)");
    command->add_option("--standby-for", args->standby_for,
                        "Run as hot standby for this dispatcher id (overrides standby_for)");
    add_choice(*command, "--policy", args->policy, config::dispatch_policies, "How waiting requests are ranked");
    command->add_option("--strength", args->strength, "Ownership strength of the assignments")
        ->check(CLI::Range(0, 1000000));
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    command->callback([&run, args] { run = [args] { return run_dispatch(*args); }; });
}

void add_operator_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "operator", "The operator console (a window), or with --headless --simulated a simulated operator");
    auto args = std::make_shared<OperatorArgs>();
    command->add_option("--config", args->config_file, "Operator configuration (config/operator.yaml)")
        ->check(CLI::ExistingFile);
    command->add_flag("--headless", args->headless, "No window (with --simulated)");
    add_choice(*command, "--device", args->device, config::devices, "Teleoperation device (overrides device)");
    command->add_flag("--simulated", args->simulated,
                      "A simulated operator: accepts assignments and teleoperates (or holds) the robot");
    command->add_option("--id", args->operator_id, "Operator id (overrides operator_id)");
    command->add_option("--tasks", args->tasks, "Tasks served (overrides tasks; none: every task)");
    add_choice(*command, "--behaviour", args->behaviour, config::simulated_behaviours,
               "teleop steers the arm until the task is done; hold holds the robot --hold seconds, then "
               "releases it with --verdict");
    command->add_option("--hold", args->hold_s, "hold: seconds spent per intervention")->check(CLI::Range(0.0, 3600.0));
    add_choice(*command, "--verdict", args->verdict, config::release_verdicts, "hold: verdict given at release");
    command
        ->add_option("--hand-back-after", args->hand_back_after,
                     "teleop: hand the robot back to its policy after this many steps")
        ->check(CLI::Range(0, 100000));
    command
        ->add_option("--judgement-error", args->judgement_error,
                     "teleop: chance of misjudging whether an alerted robot was really failing (overrides "
                     "judgement_error)")
        ->check(CLI::Range(0.0, 1.0));
    command->add_option("--judgement-seed", args->judgement_seed, "teleop: seed of the misjudgements")
        ->check(CLI::Range(0, 1000000000));
    args->dds.add_to(*command);
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    command->callback([&run, args] { run = [args] { return run_operator(*args); }; });
}

}  // namespace armada::cli
