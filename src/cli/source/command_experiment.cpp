// armada experiment: the paper's studies in simulation. `detection` compares
// FLOAT with STAC, FLOAT + action and a nearest-neighbour baseline on policy
// rollouts; the results carry 95 % intervals.

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "armada/experiment/detection.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

namespace fs = std::filesystem;

struct DetectionArgs {
    experiment::DetectionOptions options;
    std::string output;
    bool json = false;
};

Result<void> write_text(const fs::path& path, const std::string& text) {
    std::ofstream file(path, std::ios::trunc);
    file << text;
    if (!file) return Error{fmt::format("{}: cannot write", path.string())};
    return success();
}

int run_detection(DetectionArgs args) {
    std::error_code ec;
    if (!args.output.empty()) {
        fs::create_directories(args.output, ec);
        if (ec) {
            spdlog::error("--output {}: cannot create: {}", args.output, ec.message());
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
        for (const auto& [name, text] : {std::pair{"detection.json", json.dump(2) + "\n"}, std::pair{"detection.md", table}}) {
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
            std::cout << fmt::format("{}: {} test rollouts, policy success rate {:.3f}; {} calibration rollouts ({} successes); {:.0f} s\n",
                                     t.task, t.test_episodes, t.success_rate.value.value_or(0.0), t.calibration_episodes,
                                     t.calibration_successes, t.seconds);
        }
        std::cout << '\n' << table;
    }
    return exit_success;
}

void add_detection(CLI::App& parent, Run& run) {
    auto* command = parent.add_subcommand(
        "detection", "FLOAT vs STAC, FLOAT + action (OR) and nearest-neighbour embedding distance on simulated rollouts: "
                     "TPR, TNR, accuracy, weighted accuracy, sample-level TNR per task with 95 % intervals");
    auto args = std::make_shared<DetectionArgs>();
    auto& o = args->options;
    command->add_option("--tasks", o.tasks, "Tasks")->check(CLI::IsMember({"pick_place", "push"}))->capture_default_str();
    command->add_option("--demos", o.demonstrations, "Demonstrations per task (the policy's data and FLOAT's library)")
        ->check(CLI::Range(1, 1000))->capture_default_str();
    command->add_option("--calibration", o.calibration_episodes, "Calibration rollouts per task")
        ->check(CLI::Range(1, 100000))->capture_default_str();
    command->add_option("--episodes", o.test_episodes, "Test rollouts per task")->check(CLI::Range(1, 100000))->capture_default_str();
    command->add_option("--action-samples", o.action_samples, "STAC: chunks sampled per batch")
        ->check(CLI::Range(2, 256))->capture_default_str();
    command->add_option("--horizon", o.horizon, "STAC: actions per sampled chunk")->check(CLI::Range(3, 64))->capture_default_str();
    command->add_option("--float-delta", o.float_delta, "FLOAT's delta (threshold at the (100 - delta)-th percentile)")
        ->check(CLI::Range(0.0, 100.0))->capture_default_str();
    command->add_option("--stac-delta", o.stac_delta, "STAC's delta")->check(CLI::Range(0.0, 100.0))->capture_default_str();
    command->add_option("--nn-delta", o.nn_delta, "The nearest-neighbour baseline's delta")
        ->check(CLI::Range(0.0, 100.0))->capture_default_str();
    command->add_option("--output", args->output, "Folder for detection.json and detection.md");
    command->add_flag("--json", args->json, "Print the results as JSON");
    command->callback([&run, args] { run = [args] { return run_detection(*args); }; });
}

}  // namespace

void add_experiment_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("experiment", "The paper's studies in simulation: failure detection against baselines");
    command->require_subcommand(1);
    add_detection(*command, run);
}

}  // namespace armada::cli
