// armada robot: the robot node (a systemd service on the robot PC; today the
// simulation stands in for the arm).

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <iostream>
#include <optional>

#include "armada/common/logging.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/common/systemd.hpp"
#include "armada/config/robot_config.hpp"
#include "armada/robot/robot_node.hpp"
#include "commands.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct RobotArgs {
    std::string config_file;
    DdsOverrides dds;
    std::optional<std::string> robot_id;
    std::optional<std::string> task;
    std::optional<std::string> policy_version;
    std::optional<std::string> demos;
    std::optional<std::string> policy_file;
    std::optional<std::uint32_t> seed;
    std::optional<sim::FailureMode> force;
    std::optional<sim::Engine> engine;
    std::optional<int> episodes;
    std::optional<int> max_steps;
    std::optional<double> rate;
    std::optional<std::string> data_dir;
    std::optional<int> wait_for_observers;
    bool json = false;
};

nlohmann::json summary_json(const config::RobotConfig& config, const robot::RobotNodeSummary& s) {
    const auto& c = s.counters;
    return {{"robot_id", config.robot_id},
            {"backend", s.backend},
            {"policy", s.policy},
            {"episodes", c.episodes},
            {"successes", c.successes},
            {"alerts", c.alerts},
            {"ignored_alerts", c.ignored_alerts},
            {"takeovers", c.takeovers},
            {"reviews", c.reviews},
            {"policy_steps", c.policy_steps},
            {"intervention_steps", c.intervention_steps},
            {"store_errors", c.store_errors},
            {"failed_moves", c.failed_moves},
            {"interrupted_episodes", c.interrupted_episodes},
            {"stored_embeddings", c.stored_embeddings},
            {"refused_embeddings", c.refused_embeddings},
            {"overruns", s.overruns},
            {"cycle_p50_ms", s.cycle_p50_ms},
            {"cycle_p99_ms", s.cycle_p99_ms},
            {"teleop",
             {{"accepted", c.teleop.accepted},
              {"stale", c.teleop.stale},
              {"out_of_order", c.teleop.out_of_order},
              {"wrong_sender", c.teleop.wrong_sender},
              {"no_takeover", c.teleop.no_takeover},
              {"invalid", c.teleop.invalid},
              {"clamped", c.teleop.clamped}}}};
}

int run_robot(const RobotArgs& args) {
    auto loaded = load_service_config<config::RobotConfig>(args.config_file, config::load_robot_config, args.dds);
    if (!loaded) {
        spdlog::error("{}", loaded.error().message);
        return exit_usage_error;
    }
    config::RobotConfig config = std::move(loaded).value();
    if (args.config_file.empty()) {
        config.data_dir.clear();  // no store unless asked for (--data-dir)
    }
    config.robot_id = args.robot_id.value_or(config.robot_id);
    config.task = args.task.value_or(config.task);
    config.policy_version = args.policy_version.value_or(config.policy_version);
    config.sim.demos = args.demos.value_or(config.sim.demos);
    if (args.policy_file) {
        config.policy.kind = config::PolicyKind::torchscript;
        config.policy.file = *args.policy_file;
    }
    config.sim.seed = args.seed.value_or(config.sim.seed);
    config.sim.failures.force = args.force.value_or(config.sim.failures.force);
    config.sim.engine = args.engine.value_or(config.sim.engine);
    config.episodes = args.episodes.value_or(config.episodes);
    config.max_steps = args.max_steps.value_or(config.max_steps);
    config.control_rate_hz = args.rate.value_or(config.control_rate_hz);
    config.data_dir = args.data_dir.value_or(config.data_dir);
    config.start_wait_for_observers = args.wait_for_observers.value_or(config.start_wait_for_observers);
    if (config.robot_id.empty() || config.task.empty()) {
        spdlog::error("--id and --task: a robot id and a task are required (or robot_id and task in --config)");
        return exit_usage_error;
    }
    logging::init({"robot", config.robot_id, config.common.log_level});
    Shutdown::install();
    auto node = robot::RobotNode::create(config);
    if (!node) {
        spdlog::error("{}", node.error().message);
        // Configuration values that name their key are usage errors; the rest failed at runtime.
        const auto& message = node.error().message;
        const bool config_problem = node.error().kind != ErrorKind::runtime || message.starts_with("sim.") ||
                                    message.starts_with("task:") || message.starts_with("policy.") ||
                                    message.starts_with("plugin.");
        return config_problem ? exit_usage_error : exit_runtime_failure;
    }
    spdlog::info("robot '{}' on domain {} ({}): {} at {} Hz, L = {}, episodes {}", config.robot_id,
                 config.common.dds.domain_id, config.common.dds.profile, config.task, config.control_rate_hz,
                 config.max_steps,
                 config.episodes == 0 ? std::string("until stopped") : std::to_string(config.episodes));
    systemd::notify_ready(fmt::format("robot {} running", config.robot_id));
    // The watchdog is fed from the control loop: a stuck loop stops the pings.
    const auto watchdog = systemd::watchdog_interval();
    auto last_ping = std::chrono::steady_clock::now();
    const auto summary = node.value()->run([] { return Shutdown::requested(); },
                                           [&] {
                                               if (!watchdog) {
                                                   return;
                                               }
                                               const auto now = std::chrono::steady_clock::now();
                                               if (now - last_ping >= *watchdog / 2) {
                                                   systemd::notify_watchdog();
                                                   last_ping = now;
                                               }
                                           });
    systemd::notify_stopping();
    node.value().reset();
    if (!summary.duplicate_of.empty()) {
        spdlog::error(
            "robot '{}' already runs in '{}', which started first: this process stopped (two processes "
            "with one robot id would both answer for it)",
            config.robot_id, summary.duplicate_of);
        return exit_usage_error;
    }
    if (args.json) {
        std::cout << summary_json(config, summary).dump(2) << '\n';
    } else {
        const auto& c = summary.counters;
        spdlog::info(
            "{} episode(s), {} success(es), {} alert(s), {} takeover(s); control cycle p50 "
            "{:.2f} ms p99 {:.2f} ms, {} overrun(s)",
            c.episodes, c.successes, c.alerts, c.takeovers, summary.cycle_p50_ms, summary.cycle_p99_ms,
            summary.overruns);
    }
    const auto& c = summary.counters;
    if (c.interrupted_episodes > 0 && c.interrupted_episodes == c.episodes) {
        spdlog::error("every episode ({}) ended because the arm could not move", c.episodes);
        return exit_runtime_failure;
    }
    return exit_success;
}

}  // namespace

void add_robot_command(CLI::App& app, Run& run) {
    auto* command =
        app.add_subcommand("robot", "Run the robot node: policy rollouts, FLOAT alerts, rewind, operator takeover");
    auto args = std::make_shared<RobotArgs>();
    command->add_option("--config", args->config_file, "Robot configuration (config/robot.yaml)")
        ->check(CLI::ExistingFile);
    command->add_option("--id", args->robot_id, "Robot id (overrides robot_id)");
    command->add_option("--task", args->task, "Task (overrides task)");
    command->add_option("--policy-version", args->policy_version, "Policy version (overrides policy_version)");
    command->add_option("--demos", args->demos, "Simulation: the policy's demonstrations (overrides sim.demos)");
    command->add_option("--policy-file", args->policy_file,
                        "Drive with this learned policy (`armada policy train`; sets policy.kind: torchscript "
                        "and policy.file)");
    command->add_option("--seed", args->seed, "Simulation: episode n runs seed + n (overrides sim.seed)");
    add_choice(*command, "--engine", args->engine, sim::engines, "Simulation: planar or mujoco (overrides sim.engine)");
    add_choice(*command, "--force-failure", args->force, sim::forceable_failure_modes,
               "Simulation: this failure happens in every episode (overrides sim.failures.force)");
    command->add_option("--episodes", args->episodes, "Episodes to run, then exit; 0: until stopped")
        ->check(CLI::Range(0, 100000000));
    command->add_option("--max-steps", args->max_steps, "Episode length cap L (overrides max_steps)")
        ->check(CLI::Range(1, 1000));
    command->add_option("--rate", args->rate, "Control rate in Hz (overrides control_rate_hz)")
        ->check(CLI::Range(0.1, 1000.0));
    command->add_option("--data-dir", args->data_dir, "Episode store folder (overrides data_dir)");
    command
        ->add_option("--wait-for-observers", args->wait_for_observers,
                     "Before the first episode, wait for this many observation subscribers, e.g. a recorder "
                     "(overrides start.wait_for_observers)")
        ->check(CLI::Range(0, 64));
    args->dds.add_to(*command);
    command->add_flag("--json", args->json, "Print the summary at exit as JSON");
    command->callback([&run, args] { run = [args] { return run_robot(*args); }; });
}

}  // namespace armada::cli
