// armada float: the FLOAT detector. `eval` runs it offline on a recorded
// rollout, with the numbers the FLOAT service publishes.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "armada/config/float_config.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/float_core/detector_run.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

namespace fc = armada::float_core;

struct EvalArgs {
    std::string experts;
    std::string rollout;
    std::string calibration;
    std::string task;
    std::string policy_version;
    std::optional<double> threshold;
    double epsilon = 0.1;
    double tolerance = 1e-9;
    int max_iterations = 1000;
    std::optional<config::ExpertSelection> selection;  // none: min
    int stride = 1;
    double rewind_ratio = 0.2;
    bool reference = false;
    bool json = false;
};

// The threshold from --threshold, or from a calibration file's (task, version).
Result<std::optional<double>> resolve_threshold(const EvalArgs& args) {
    if (args.threshold) {
        return std::optional<double>(*args.threshold);
    }
    if (args.calibration.empty()) {
        return std::optional<double>();
    }
    if (!std::filesystem::exists(args.calibration)) {
        return Error{fmt::format("--calibration: {} does not exist", args.calibration)};
    }
    auto store = fc::CalibrationStore::load(args.calibration);
    if (!store) {
        return store.error();
    }
    const fc::Calibration* calibration = nullptr;
    if (args.task.empty() && store->all().size() == 1) {
        calibration = &store->all().begin()->second;
    } else {
        calibration = store->find({args.task, args.policy_version});
    }
    if (calibration == nullptr) {
        return Error{
            fmt::format("--calibration: {} has no calibration for task '{}' version '{}' "
                        "(give --task and --policy-version)",
                        args.calibration, args.task, args.policy_version)};
    }
    return calibration->threshold();
}

int run_eval(const EvalArgs& args) {
    auto library = fc::ExpertLibrary::load(args.experts);
    if (!library) {
        spdlog::error("--experts: {}", library.error().message);
        return exit_usage_error;
    }
    auto rollout = fc::read_npy(args.rollout);
    if (!rollout) {
        spdlog::error("--rollout: {}", rollout.error().message);
        return exit_usage_error;
    }
    auto threshold = resolve_threshold(args);
    if (!threshold) {
        spdlog::error("{}", threshold.error().message);
        return exit_usage_error;
    }
    const auto shared = std::make_shared<const fc::ExpertLibrary>(std::move(library).value());
    fc::FloatOptions options;
    options.sinkhorn.epsilon = args.epsilon;
    options.sinkhorn.tolerance = args.tolerance;
    options.sinkhorn.max_iterations = args.max_iterations;
    const auto selection = args.selection.value_or(config::ExpertSelection::minimum);
    options.selection = selection == config::ExpertSelection::minimum ? fc::ExpertSelection::minimum
                                                                      : fc::ExpertSelection::balanced_argmin;
    options.precision = args.reference ? fc::Precision::reference : fc::Precision::fast;
    options.stride = args.stride;
    fc::DetectorRun detector({"float", fc::DetectorKind::float_ot, options, args.rewind_ratio}, shared);
    detector.set_threshold(threshold.value());

    const fc::EmbeddingMatrix steps = rollout->cast<float>();
    nlohmann::json evaluations = nlohmann::json::array();
    Progress progress("evaluating step", static_cast<int>(steps.rows()));
    double total_seconds = 0.0;
    if (!args.json) {
        std::cout << fmt::format("{:>6} {:>12} {:>8} {:>10} {:>10} {:>9}\n", "STEP", "LAMBDA", "EXPERT", "ITERS", "MS",
                                 "");
    }
    for (Eigen::Index t = 0; t < steps.rows(); ++t) {
        progress.update(static_cast<int>(t + 1));
        auto decision = detector.step({fc::embedding_row(steps, t), std::nullopt});
        if (!decision) {
            spdlog::error("{}: {}", args.rollout, decision.error().message);
            return exit_runtime_failure;
        }
        if (!decision->has_value()) {
            continue;
        }
        const auto& d = **decision;
        const auto& e = d.reading;
        total_seconds += e.seconds;
        const std::string& expert_name = shared->expert(static_cast<std::size_t>(e.best_expert)).name;
        if (args.json) {
            evaluations.push_back({{"step", e.step},
                                   {"index", e.index},
                                   {"expert", e.best_expert},
                                   {"expert_name", expert_name},
                                   {"iterations", e.iterations},
                                   {"marginal_error", e.marginal_error},
                                   {"converged", e.converged},
                                   {"experts_pruned", e.experts_pruned},
                                   {"seconds", e.seconds},
                                   {"alert", d.alert.has_value()}});
        } else {
            std::cout << fmt::format("{:>6} {:>12.6f} {:>8} {:>10} {:>10.3f} {:>9}\n", e.step, e.index, e.best_expert,
                                     e.iterations, e.seconds * 1e3,
                                     d.alert ? "ALERT" : (e.converged ? "" : "residual"));
        }
    }
    const auto& alert = detector.alert();
    if (args.json) {
        nlohmann::json out{
            {"experts", shared->size()},
            {"max_length", shared->max_length()},
            {"dimension", shared->dimension()},
            {"epsilon", args.epsilon},
            {"selection", config::name_of(config::expert_selections, selection)},
            {"precision", args.reference ? "reference" : "fast"},
            {"threshold", threshold.value() ? nlohmann::json(*threshold.value()) : nlohmann::json(nullptr)},
            {"evaluations", evaluations},
            {"seconds", total_seconds}};
        out["alert"] = alert ? nlohmann::json{{"step", alert->step},
                                              {"index", alert->index},
                                              {"threshold", alert->threshold},
                                              {"rewind_step", alert->rewind_step}}
                             : nlohmann::json(nullptr);
        std::cout << out.dump(2) << '\n';
        return exit_success;
    }
    if (!threshold.value()) {
        std::cout << "no threshold (no --threshold, or no successful episode calibrated yet): no alert possible\n";
    } else if (alert) {
        std::cout << fmt::format("ALERT at step {}: lambda {:.6f} > threshold {:.6f}; rewind to step {}\n", alert->step,
                                 alert->index, alert->threshold, alert->rewind_step);
    } else {
        std::cout << fmt::format("no alert: lambda stayed at or below threshold {:.6f}\n", *threshold.value());
    }
    std::cout << fmt::format("{} evaluations in {:.1f} ms ({} experts, L = {}, d = {})\n",
                             detector.tracker().history().size(), total_seconds * 1e3, shared->size(),
                             shared->max_length(), shared->dimension());
    return exit_success;
}

void add_eval(CLI::App& parent, Run& run) {
    auto* eval =
        parent.add_subcommand("eval",
                              "Evaluate FLOAT offline on a rollout: lambda(t), the matched expert, the alert and "
                              "the rewind step");
    auto args = std::make_shared<EvalArgs>();
    eval->add_option("--experts", args->experts, "Folder of .npy expert demonstrations (steps x d)")->required();
    eval->add_option("--rollout", args->rollout, "The rollout's embeddings, a .npy (steps x d)")->required();
    eval->add_option("--calibration", args->calibration, "Calibration file of the FLOAT service; gives the threshold");
    eval->add_option("--task", args->task, "Task in the calibration file");
    eval->add_option("--policy-version", args->policy_version, "Policy version in the calibration file");
    eval->add_option("--threshold", args->threshold, "Threshold Lambda, instead of --calibration")
        ->excludes("--calibration");
    eval->add_option("--epsilon", args->epsilon, "Entropic regularisation")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    eval->add_option("--tolerance", args->tolerance, "Marginal error at which Sinkhorn stops")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    eval->add_option("--max-iterations", args->max_iterations, "Sinkhorn iteration cap per solve")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    add_choice(*eval, "--selection", args->selection, config::expert_selections,
               "min (lambda = min over experts, paper; the default) or balanced_argmin (authors' release)");
    eval->add_option("--stride", args->stride, "Evaluate every stride-th step")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    eval->add_option("--rewind-ratio", args->rewind_ratio, "epsilon_r of the rewind rule")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    eval->add_flag("--reference", args->reference,
                   "float64, cold-started at every step exactly as POT (slow; for checking)");
    eval->add_flag("--json", args->json, "Print the result as JSON");
    eval->callback([&run, args] { run = [args] { return run_eval(*args); }; });
}

}  // namespace

void add_float_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("float",
                                       "FLOAT failure detection: the service, offline evaluation, a rollout feeder, a "
                                       "fleet benchmark");
    command->require_subcommand(1);
    add_float_serve(*command, run);
    add_eval(*command, run);
    add_float_feed(*command, run);
    add_float_bench(*command, run);
    add_float_build_library(*command, run);
}

}  // namespace armada::cli
