// armada sim evaluate / calibrate: FLOAT over saved rollouts, the detection
// metrics with their intervals, and a calibration seeded from successes.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <optional>

#include "armada/common/detection_counts.hpp"
#include "armada/experiment/saved_rollouts.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/sim/episodes.hpp"
#include "command_sim.hpp"

namespace armada::cli {

namespace {

struct EvaluateArgs {
    std::string demos;
    std::string calibration;
    std::string rollouts;
    double delta = 10.0;
    bool json = false;
};

// The paper's detection metrics (eqs. 6-7) for FLOAT on simulated rollouts,
// with the threshold calibrated on held-apart rollouts' successes.
int run_evaluate(const EvaluateArgs& args) {
    auto library = float_core::ExpertLibrary::load(args.demos + "/experts");
    if (!library) {
        spdlog::error("--demos: {}", library.error().message);
        return exit_usage_error;
    }
    const auto shared = std::make_shared<const float_core::ExpertLibrary>(std::move(library).value());
    auto calibration = experiment::score_rollouts(args.calibration, shared, std::nullopt);
    if (!calibration) {
        spdlog::error("--calibration: {}", calibration.error().message);
        return exit_usage_error;
    }
    const std::vector<double> calibration_set = experiment::success_indices(calibration.value());
    if (calibration_set.empty()) {
        spdlog::error("--calibration: {} has no successful rollout to calibrate on", args.calibration);
        return exit_usage_error;
    }
    const double threshold = float_core::percentile(calibration_set, 100.0 - args.delta);
    auto test = experiment::score_rollouts(args.rollouts, shared, threshold);
    if (!test) {
        spdlog::error("--rollouts: {}", test.error().message);
        return exit_usage_error;
    }
    const auto evaluation = experiment::evaluate_rollouts(test.value(), threshold, args.delta, calibration_set.size());
    if (args.json) {
        std::cout << experiment::to_json(evaluation).dump(2) << '\n';
        return exit_success;
    }
    const auto& counts = evaluation.counts;
    const auto text = [](const std::optional<double>& v) { return v ? fmt::format("{:.2f}", *v) : std::string("n/a"); };
    const auto rate = [&](const Estimate& e, std::uint64_t part, std::uint64_t whole) {
        return e.value ? fmt::format("{:.2f} [{:.2f}, {:.2f}] ({}/{})", *e.value, e.low, e.high, part, whole)
                       : std::string("n/a (none)");
    };
    std::cout << fmt::format("{} episodes, success rate {}; threshold {:.4f} (delta {}, {} calibration successes)\n",
                             evaluation.episodes, text(counts.success_rate()), threshold, args.delta,
                             calibration_set.size());
    std::cout << fmt::format("TPR {}  TNR {}\naccuracy {}  weighted accuracy {}  sample-level TNR {}\n",
                             rate(counts.tpr_interval(), counts.detected, counts.failures),
                             rate(counts.tnr_interval(), counts.quiet, counts.successes), text(counts.accuracy()),
                             text(counts.weighted_accuracy()), text(evaluation.safe.tnr()));
    for (const auto& [mode, count] : evaluation.outcomes) {
        std::cout << fmt::format("  {:<16} {}\n", mode, count);
    }
    return exit_success;
}

struct CalibrateArgs {
    std::string demos;
    std::string rollouts;
    std::string policy_version = "v1";
    std::string detector = "float";
    std::string state_file;
    double delta = 10.0;
    std::string inherit_from;  // a previous version whose delta this one starts from
    bool json = false;
};

// Seeds the FLOAT service's calibration of (task, policy version) with the
// final index of every successful rollout: the calibration set a lab
// collects before deploying, without waiting for live successes.
int run_calibrate(const CalibrateArgs& args) {
    auto library = float_core::ExpertLibrary::load(args.demos + "/experts");
    if (!library) {
        spdlog::error("--demos: {}", library.error().message);
        return exit_usage_error;
    }
    const auto shared = std::make_shared<const float_core::ExpertLibrary>(std::move(library).value());
    auto scored = experiment::score_rollouts(args.rollouts, shared, std::nullopt);
    if (!scored) {
        spdlog::error("--rollouts: {}", scored.error().message);
        return exit_usage_error;
    }
    const std::string task = sim::task_name(scored->front().record.task);
    const std::vector<double> successes = experiment::success_indices(scored.value());
    if (successes.empty()) {
        spdlog::error("--rollouts: {} has no successful rollout to calibrate on", args.rollouts);
        return exit_usage_error;
    }
    auto store = float_core::CalibrationStore::load(args.state_file);
    if (!store) {
        spdlog::error("--state-file: {}", store.error().message);
        return exit_usage_error;
    }
    double delta = args.delta;
    if (!args.inherit_from.empty()) {
        // A fine-tuned version keeps what operators taught its parent's threshold; its
        // successes are its own (its latent is not its parent's).
        const auto* parent = store->find({task, args.inherit_from, args.detector});
        if (parent == nullptr) {
            spdlog::error("--inherit-from: {} has no calibration of {} {} detector '{}'", args.state_file, task,
                          args.inherit_from, args.detector);
            return exit_usage_error;
        }
        delta = parent->delta();
    }
    float_core::Calibration& calibration = store->get({task, args.policy_version, args.detector}, delta);
    calibration.set_successes(successes);
    calibration.set_delta(delta);
    calibration.set_inherited_from(args.inherit_from);
    if (auto saved = store->save(args.state_file); !saved) {
        spdlog::error("--state-file: {}", saved.error().message);
        return exit_runtime_failure;
    }
    const double threshold = *calibration.threshold();
    if (args.json) {
        std::cout << nlohmann::json{{"task", task},
                                    {"policy_version", args.policy_version},
                                    {"detector", args.detector},
                                    {"successes", successes.size()},
                                    {"delta", delta},
                                    {"threshold", threshold},
                                    {"inherited_from", args.inherit_from.empty() ? nlohmann::json(nullptr)
                                                                                 : nlohmann::json(args.inherit_from)}}
                         .dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{}: {} {} detector '{}': {} successes, delta {}{}, threshold {:.4f}\n",
                                 args.state_file, task, args.policy_version, args.detector, successes.size(), delta,
                                 args.inherit_from.empty() ? "" : " (inherited from " + args.inherit_from + ")",
                                 threshold);
    }
    return exit_success;
}

}  // namespace

void add_sim_float_commands(CLI::App& sim, Run& run) {
    auto* evaluate = sim.add_subcommand(
        "evaluate", "FLOAT's TPR, TNR, accuracy, weighted accuracy and sample-level TNR on rollouts");
    auto eval_args = std::make_shared<EvaluateArgs>();
    evaluate->add_option("--demos", eval_args->demos, "Folder written by `armada sim demos`")->required();
    evaluate
        ->add_option("--calibration", eval_args->calibration,
                     "Rollouts whose successes calibrate the threshold (held apart)")
        ->required();
    evaluate->add_option("--rollouts", eval_args->rollouts, "Rollouts to evaluate")->required();
    evaluate->add_option("--delta", eval_args->delta, "delta: threshold = (100 - delta)-th percentile")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    evaluate->add_flag("--json", eval_args->json, "Print the metrics as JSON");
    evaluate->callback([&run, eval_args] { run = [eval_args] { return run_evaluate(*eval_args); }; });

    auto* calibrate =
        sim.add_subcommand("calibrate", "Seed a FLOAT service state file with the successful rollouts' final indices");
    auto cal_args = std::make_shared<CalibrateArgs>();
    calibrate->add_option("--demos", cal_args->demos, "Folder written by `armada sim demos`")->required();
    calibrate->add_option("--rollouts", cal_args->rollouts, "Rollouts whose successes calibrate")->required();
    calibrate->add_option("--policy-version", cal_args->policy_version, "Policy version")->capture_default_str();
    calibrate->add_option("--detector", cal_args->detector, "Detector name in float.yaml")->capture_default_str();
    calibrate
        ->add_option("--state-file", cal_args->state_file,
                     "The FLOAT service's calibration.state_file (created or updated)")
        ->required();
    calibrate->add_option("--delta", cal_args->delta, "delta: threshold = (100 - delta)-th percentile")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    calibrate
        ->add_option("--inherit-from", cal_args->inherit_from,
                     "Start from this earlier version's delta (a fine-tuned policy), flagged as inherited; the "
                     "successes are still the rollouts'")
        ->excludes("--delta");
    calibrate->add_flag("--json", cal_args->json, "Print the result as JSON");
    calibrate->callback([&run, cal_args] { run = [cal_args] { return run_calibrate(*cal_args); }; });
}

}  // namespace armada::cli
