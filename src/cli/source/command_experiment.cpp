// armada experiment: the paper's studies in simulation. `detection` compares
// FLOAT with STAC, FLOAT + action and a nearest-neighbour baseline on policy
// rollouts; `adaptation` runs rounds of fleet deployment and post-training per
// arm; `run` does both and writes one report. Results carry 95 % intervals.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "armada/common/shutdown.hpp"
#include "armada/experiment/adaptation.hpp"
#include "armada/experiment/detection.hpp"
#include "commands.hpp"
#include "output_folder.hpp"
#include "policy_options.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

namespace fs = std::filesystem;

struct DetectionArgs {
    experiment::DetectionOptions options;
    std::string output;
    bool json = false;
};

Result<void> make_output(const std::string& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Error{fmt::format("--output {}: cannot create: {}", dir, ec.message())};
    return success();
}

int run_detection(DetectionArgs args) {
    if (!args.output.empty()) {
        if (auto made = make_output(args.output); !made) {
            spdlog::error("{}", made.error().message);
            return exit_usage_error;
        }
    }
    std::unique_ptr<Progress> progress;
    std::string stage;
    args.options.progress = [&](const std::string& s, int done, int total) {
        if (s != stage) {
            progress = std::make_unique<Progress>(s, total);
            stage = s;
        }
        progress->update(done);
    };
    auto study = experiment::run_detection(args.options);
    progress.reset();
    if (!study) {
        spdlog::error("{}", study.error().message);
        return exit_runtime_failure;
    }
    const auto json = experiment::to_json(study.value());
    const std::string table = experiment::markdown_table(study.value());
    if (!args.output.empty()) {
        for (const auto& [name, text] :
             {std::pair{"detection.json", json.dump(2) + "\n"}, std::pair{"detection.md", table}}) {
            if (auto written = write_text(fs::path(args.output) / name, text); !written) {
                spdlog::error("{}", written.error().message);
                return exit_runtime_failure;
            }
        }
    }
    if (args.json) {
        std::cout << json.dump(2) << '\n';
    } else {
        for (const auto& t : study->tasks) {
            std::cout << fmt::format(
                "{}: {} test rollouts, policy success rate {:.3f}; {} calibration rollouts ({} successes); {:.0f} s\n",
                t.task, t.test_episodes, t.success_rate.value.value_or(0.0), t.calibration_episodes,
                t.calibration_successes, t.seconds);
        }
        std::cout << '\n' << table;
    }
    return exit_success;
}

void add_detection(CLI::App& parent, Run& run) {
    auto* command = parent.add_subcommand(
        "detection",
        "FLOAT vs STAC, FLOAT + action (OR) and nearest-neighbour embedding distance on simulated rollouts: "
        "TPR, TNR, accuracy, weighted accuracy, sample-level TNR per task with 95 % intervals");
    auto args = std::make_shared<DetectionArgs>();
    auto& o = args->options;
    command->add_option("--tasks", o.tasks, "Tasks")
        ->check(CLI::IsMember({"pick_place", "push"}))
        ->capture_default_str();
    command->add_option("--demos", o.demonstrations, "Demonstrations per task (the policy's data and FLOAT's library)")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    command->add_option("--calibration", o.calibration_episodes, "Calibration rollouts per task")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    command->add_option("--episodes", o.test_episodes, "Test rollouts per task")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    command->add_option("--action-samples", o.action_samples, "STAC: chunks sampled per batch")
        ->check(CLI::Range(2, 256))
        ->capture_default_str();
    command->add_option("--horizon", o.horizon, "STAC: actions per sampled chunk")
        ->check(CLI::Range(3, 64))
        ->capture_default_str();
    command->add_option("--float-delta", o.float_delta, "FLOAT's delta (threshold at the (100 - delta)-th percentile)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    command->add_option("--stac-delta", o.stac_delta, "STAC's delta")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    command->add_option("--nn-delta", o.nn_delta, "The nearest-neighbour baseline's delta")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    command->add_option("--clock-delta", o.clock_delta, "The clock baseline's delta (on calibration success lengths)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    add_policy_options(*command, {o.engine, o.policy, o.policy_demonstrations, o.policy_epochs, o.cache_dir},
                       "the visuomotor policy, trained on first use and cached; FLOAT watches its latent",
                       "cloning over object positions, random-feature embeddings");
    command->add_option("--seed", o.seed, "Added to every scene seed (demonstrations, calibration, test)")
        ->capture_default_str();
    command->add_option("--onset-window", o.onset_window, "K: TPR within K steps of the failure's onset")
        ->check(CLI::Range(0, 10000))
        ->capture_default_str();
    command->add_option("--output", args->output, "Folder for detection.json and detection.md");
    command->add_flag("--json", args->json, "Print the results as JSON");
    command->callback([&run, args] { run = [args] { return run_detection(*args); }; });
}

struct AdaptationArgs {
    experiment::AdaptationOptions options;
    bool json = false;
};

// The adaptation study, and with `detection` the detection study first; one
// JSON file and one HTML report for whatever ran.
int run_studies(AdaptationArgs args, std::optional<experiment::DetectionOptions> detection) {
    auto& o = args.options;
    if (o.output.empty()) o.output = timestamped_folder("armada-experiment");
    if (auto made = make_output(o.output); !made) {
        spdlog::error("{}", made.error().message);
        return exit_usage_error;
    }
    Shutdown::install();
    o.stop = [] { return Shutdown::requested(); };
    o.progress = [](const std::string& line) { std::cerr << line << '\n' << std::flush; };
    nlohmann::json results;
    if (detection) {
        std::cerr << "detection study: " << detection->test_episodes << " test rollouts per task\n";
        auto study = experiment::run_detection(*detection);
        if (!study) {
            spdlog::error("{}", study.error().message);
            return exit_runtime_failure;
        }
        results["detection"] = experiment::to_json(study.value());
        if (auto written = write_text(fs::path(o.output) / "detection.md", experiment::markdown_table(study.value()));
            !written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
    }
    auto study = experiment::run_adaptation(o);
    if (!study) {
        spdlog::error("{}", study.error().message);
        return exit_runtime_failure;
    }
    results["adaptation"] = experiment::to_json(study.value());
    results["report"] = (fs::path(o.output) / "report.html").string();
    for (const auto& [name, text] :
         {std::pair{"results.json", results.dump(2) + "\n"},
          std::pair{"report.html",
                    experiment::render_html(study.value(), results.value("detection", nlohmann::json()))}}) {
        if (auto written = write_text(fs::path(o.output) / name, text); !written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
    }
    if (Shutdown::requested()) spdlog::warn("stopped early: the results hold the rounds that finished");
    if (args.json) {
        std::cout << results.dump(2) << '\n';
        return exit_success;
    }
    std::cout << fmt::format("{:<8} {:<11} {:>5} {:>10} {:>10} {:>12} {:>10}\n", "arm", "task", "round", "policy SR",
                             "final SR", "human rate", "human s");
    for (const auto& r : study->rounds) {
        const auto value = [&](const char* key) {
            const auto& v = r.deployment[key];
            return v.is_number() ? fmt::format("{:.3f}", v.get<double>()) : std::string("-");
        };
        std::cout << fmt::format("{:<8} {:<11} {:>5} {:>10.3f} {:>10} {:>12} {:>10}\n", r.arm, r.task, r.round,
                                 r.evaluation_success_rate.value.value_or(0.0), value("success_rate"),
                                 value("intervention_rate"), value("operator_busy_s"));
    }
    std::cout << fmt::format("results: {}/results.json\nreport:  {}/report.html\n", o.output, o.output);
    return exit_success;
}

void add_adaptation_options(CLI::App& command, AdaptationArgs& args) {
    auto& o = args.options;
    command.add_option("--tasks", o.tasks, "Tasks")
        ->check(CLI::IsMember({"pick_place", "push"}))
        ->capture_default_str();
    command.add_option("--arms", o.arms, "Arms: armada, sirius, single")
        ->check(CLI::IsMember({"armada", "sirius", "single"}))
        ->capture_default_str();
    command.add_option("--rounds", o.rounds, "Deployment rounds (post-training between them)")
        ->check(CLI::Range(1, 20))
        ->capture_default_str();
    command.add_option("--episodes", o.episodes, "Deployment episodes per task, round and arm")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    command.add_option("--robots", o.robots, "Robots per task in the armada and sirius arms")
        ->check(CLI::Range(1, 16))
        ->capture_default_str();
    command.add_option("--demos", o.demonstrations, "Initial demonstrations per task")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    command
        .add_option("--evaluation-episodes", o.evaluation_episodes, "Offline evaluation rollouts per task and round")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    command
        .add_option(
            "--armada-robot-steps", o.armada_robot_steps,
            "ARMADA's post-training: the policy's own steps of helped episodes left out (autonomous) or kept (all)")
        ->check(CLI::IsMember({"autonomous", "all"}))
        ->capture_default_str();
    add_policy_options(command, {o.engine, o.policy, o.policy_demonstrations, o.policy_epochs, o.cache_dir},
                       "the visuomotor policy, trained on first use and cached, fine-tuned every round",
                       "cloning over object positions; post-training holds the new samples");
    command.add_option("--fine-tune-epochs", o.fine_tune_epochs, "learned: epochs of each round's fine-tuning")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    command.add_option("--output", o.output, "Folder for everything (default: armada-experiment-<time>)");
    command.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
    command.add_option("--profile", o.profile, "DDS profile")->capture_default_str();
    command.add_option("--rate", o.rate_hz, "Control rate of the robots (Hz)")
        ->check(CLI::Range(1.0, 100.0))
        ->capture_default_str();
    command.add_flag("--json", args.json, "Print the results as JSON");
}

}  // namespace

void add_experiment_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand(
        "experiment",
        "The paper's studies in simulation: failure detection against baselines, and rounds of fleet deployment "
        "and post-training comparing ARMADA with Sirius-style supervision and a single robot");
    command->require_subcommand(1);
    add_detection(*command, run);

    auto* adaptation = command->add_subcommand(
        "adaptation",
        "Rounds of deployment (robots, FLOAT, dispatcher, operators as processes over DDS) and post-training "
        "per arm; success rate, human intervention rate and time per round; results.json and report.html");
    auto args = std::make_shared<AdaptationArgs>();
    add_adaptation_options(*adaptation, *args);
    adaptation->callback([&run, args] { run = [args] { return run_studies(*args, std::nullopt); }; });

    auto* all = command->add_subcommand(
        "run", "The detection study, then the adaptation study; one results.json and report.html");
    auto all_args = std::make_shared<AdaptationArgs>();
    add_adaptation_options(*all, *all_args);
    auto detection = std::make_shared<experiment::DetectionOptions>();
    all->add_option("--detection-episodes", detection->test_episodes, "Detection study: test rollouts per task")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    all->callback([&run, all_args, detection] {
        const auto& o = all_args->options;
        detection->tasks = o.tasks;
        detection->engine = o.engine;
        detection->policy = o.policy;
        detection->policy_demonstrations = o.policy_demonstrations;
        detection->policy_epochs = o.policy_epochs;
        detection->cache_dir = o.cache_dir;
        run = [all_args, detection] { return run_studies(*all_args, *detection); };
    });
}

}  // namespace armada::cli
