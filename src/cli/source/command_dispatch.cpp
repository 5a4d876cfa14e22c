// armada dispatch: the dispatcher service. armada operator: an operator on the
// queue (headless and simulated for now; the workstation GUI comes later).

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>

#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/config/service_config.hpp"
#include "armada/dispatch/dispatch_service.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "commands.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct DispatchArgs {
    std::string config_file;
    DdsOverrides dds;
    std::optional<std::string> dispatcher_id;
    std::optional<std::string> standby_for;
    std::optional<std::string> policy;
    std::optional<int> strength;
    bool json = false;
};

int run_dispatch(const DispatchArgs& args) {
    auto loaded = load_service_config<config::DispatchConfig>(args.config_file,
                                                              config::load_dispatch_config, args.dds);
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
        return exit_runtime_failure;
    }
    while (!Shutdown::wait_for(std::chrono::hours(24))) {
    }
    service.value()->stop();
    const auto s = service.value()->status();
    if (args.json) {
        std::cout << nlohmann::json{{"dispatcher_id", config.dispatcher_id},
                                    {"served", s.served()},
                                    {"reassignments", s.reassignments()},
                                    {"rejected_requests", s.rejected_requests()},
                                    {"queue_length", s.queue_length()},
                                    {"wait_p50_ms", s.wait_p50_ms()},
                                    {"wait_p99_ms", s.wait_p99_ms()}}
                         .dump(2)
                  << '\n';
    } else {
        spdlog::info("served {}, reassigned {}, rejected {}, {} still queued; wait p50 {:.1f} ms p99 {:.1f} ms",
                     s.served(), s.reassignments(), s.rejected_requests(), s.queue_length(),
                     s.wait_p50_ms(), s.wait_p99_ms());
    }
    return exit_success;
}

struct OperatorArgs {
    std::string config_file;
    bool headless = false;
    bool simulated = false;
    std::optional<std::string> operator_id;
    std::optional<std::vector<std::string>> tasks;
    std::optional<double> hold_s;
    std::optional<std::string> verdict;
    DdsOverrides dds;
    bool json = false;
};

msg::Verdict verdict_from(const std::string& name) {
    if (name == "failure") return msg::VERDICT_FAILURE;
    if (name == "false_alarm") return msg::VERDICT_FALSE_ALARM;
    if (name == "discarded") return msg::VERDICT_DISCARDED;
    return msg::VERDICT_SUCCESS;
}

int run_operator(const OperatorArgs& args) {
    if (!args.headless || !args.simulated) {
        spdlog::error("only --headless --simulated is available so far (the workstation GUI and "
                      "teleoperation devices come with the operator app)");
        return exit_usage_error;
    }
    auto loaded = load_service_config<config::OperatorConfig>(args.config_file,
                                                              config::load_operator_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::OperatorConfig config = std::move(loaded).value();
    config.operator_id = args.operator_id.value_or(config.operator_id);
    config.tasks = args.tasks.value_or(config.tasks);
    config.hold_time_s = args.hold_s.value_or(config.hold_time_s);
    config.verdict = args.verdict.value_or(config.verdict);
    if (config.operator_id.empty()) {
        spdlog::error("--id: an operator id is required (or operator_id in --config)");
        return exit_usage_error;
    }
    logging::init({"operator", config.operator_id, config.common.log_level});
    Shutdown::install();

    std::mutex mutex;
    std::condition_variable changed;
    bool in_session = false;
    fleet::OperatorAgentOptions options;
    options.operator_id = config.operator_id;
    options.tasks = config.tasks;
    options.domain_id = config.common.dds.domain_id;
    options.profile = config.common.dds.profile;
    options.on_session_start = [&](const msg::Assignment&) {
        {
            std::lock_guard lock(mutex);
            in_session = true;
        }
        changed.notify_all();
    };
    options.on_session_end = [&](const msg::Assignment&, msg::AssignmentState) {
        {
            std::lock_guard lock(mutex);
            in_session = false;
        }
        changed.notify_all();
    };
    auto agent = fleet::OperatorAgent::start(options);
    if (!agent) {
        spdlog::error("{}", agent.error().message);
        return exit_runtime_failure;
    }
    spdlog::info("simulated operator '{}' on domain {}: holds each robot {} s, verdict {}",
                 config.operator_id, config.common.dds.domain_id, config.hold_time_s, config.verdict);
    const auto hold = std::chrono::milliseconds(static_cast<long>(config.hold_time_s * 1000));
    while (!Shutdown::requested()) {
        {
            std::unique_lock lock(mutex);
            changed.wait_for(lock, std::chrono::milliseconds(200), [&] { return in_session; });
            if (!in_session) {
                continue;
            }
        }
        // The simulated operator's work on the robot takes hold_time_s.
        if (Shutdown::wait_for(hold)) {
            break;
        }
        if (auto released = agent.value()->release(verdict_from(config.verdict)); !released) {
            spdlog::warn("{}", released.error().message);  // the session ended meanwhile
        }
        std::unique_lock lock(mutex);
        changed.wait_for(lock, std::chrono::seconds(5), [&] { return !in_session; });
    }
    const auto served = agent.value()->sessions_served();
    agent.value().reset();
    if (args.json) {
        std::cout << nlohmann::json{{"operator_id", config.operator_id}, {"sessions", served}}.dump()
                  << '\n';
    } else {
        spdlog::info("{} session(s) served", served);
    }
    return exit_success;
}

}  // namespace

void add_dispatch_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "dispatch", "Run the dispatcher: assign queued intervention requests to idle operators");
    auto args = std::make_shared<DispatchArgs>();
    command->add_option("--config", args->config_file, "Dispatcher configuration (config/dispatch.yaml)")
        ->check(CLI::ExistingFile);
    args->dds.add_to(*command);
    command->add_option("--id", args->dispatcher_id, "Dispatcher id (overrides dispatcher_id)");
    command->add_option("--standby-for", args->standby_for,
                        "Run as hot standby for this dispatcher id (overrides standby_for)");
    command->add_option("--policy", args->policy, "fifo, margin, ageing or fleet_dagger")
        ->check(CLI::IsMember({"fifo", "margin", "ageing", "fleet_dagger"}));
    command->add_option("--strength", args->strength, "Ownership strength of the assignments")
        ->check(CLI::Range(0, 1000000));
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    command->callback([&run, args] { run = [args] { return run_dispatch(*args); }; });
}

void add_operator_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "operator", "An operator on the intervention queue (headless simulated operator so far)");
    auto args = std::make_shared<OperatorArgs>();
    command->add_option("--config", args->config_file, "Operator configuration (config/operator.yaml)")
        ->check(CLI::ExistingFile);
    command->add_flag("--headless", args->headless, "No window");
    command->add_flag("--simulated", args->simulated,
                      "A simulated operator: accepts, holds the robot --hold seconds, releases");
    command->add_option("--id", args->operator_id, "Operator id (overrides operator_id)");
    command->add_option("--tasks", args->tasks, "Tasks served (overrides tasks; none: every task)");
    command->add_option("--hold", args->hold_s, "Seconds spent per intervention")
        ->check(CLI::Range(0.0, 3600.0));
    command->add_option("--verdict", args->verdict, "Verdict given at release")
        ->check(CLI::IsMember({"success", "failure", "false_alarm", "discarded"}));
    args->dds.add_to(*command);
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    command->callback([&run, args] { run = [args] { return run_operator(*args); }; });
}

}  // namespace armada::cli
