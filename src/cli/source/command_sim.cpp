// armada sim: the simulated world without DDS: demonstrations and an expert
// library for FLOAT, offline policy rollouts with ground truth, contact sheets.

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "armada/float/calibration.hpp"
#include "armada/common/detection_counts.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/experiment/saved_rollouts.hpp"
#include "armada/operator/reviewer.hpp"
#include "armada/operator/supervisor.hpp"
#include "armada/policy/policy_cache.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/sim/episodes.hpp"
#include "commands.hpp"
#include "service_options.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

namespace fs = std::filesystem;

struct SimArgs {
    std::string task;
    int count = 10;
    std::uint32_t seed = 1;
    std::string output;
    std::string demos;
    int max_steps = 0;
    int dimension = 64;
    double slip_rate = 0.0;
    double knock_over_rate = 0.0;
    double stall_rate = 0.0;
    double wrong_target_rate = 0.0;
    double lighting_change_rate = 0.0;
    int distractors = 0;
    bool json = false;
    std::string episode;
    std::string encoder;  // an ONNX model instead of the random-feature encoder
    std::string zarr;     // demos: also write them as a ReplayBuffer here
    std::string policy;   // rollouts: a TorchScript policy instead of nearest-neighbour cloning
};

// The encoder of --encoder, or the random-feature one of --embedding-dim.
Result<sim::Encoder> make_encoder(const SimArgs& args) {
    if (args.encoder.empty()) {
        return sim::Encoder(args.dimension);
    }
    return sim::Encoder::from_onnx(args.encoder);
}

Result<void> prepare_output(const std::string& dir) {
    std::error_code error;
    fs::create_directories(dir, error);
    if (error) {
        return Error{fmt::format("--output: cannot create {}: {}", dir, error.message())};
    }
    return success();
}

int run_demos(const SimArgs& args) {
    const auto task = sim::parse_task(args.task);
    if (!task) {
        spdlog::error("--task: {}", task.error().message);
        return exit_usage_error;
    }
    for (const auto& dir : {args.output + "/experts", args.output + "/episodes"}) {
        if (auto made = prepare_output(dir); !made) {
            spdlog::error("{}", made.error().message);
            return exit_usage_error;
        }
    }
    auto encoder = make_encoder(args);
    if (!encoder) {
        spdlog::error("--encoder: {}", encoder.error().message);
        return exit_usage_error;
    }
    const int max_steps = args.max_steps > 0 ? args.max_steps : sim::default_max_steps(*task);
    // With --policy the expert library is in that policy's latent (what FLOAT compares its rollouts with).
    std::optional<policy::VisuomotorPolicy> latent_of;
    if (!args.policy.empty()) {
        auto model = policy::VisuomotorPolicy::load(args.policy);
        if (!model) {
            spdlog::error("--policy: {}", model.error().message);
            return exit_usage_error;
        }
        latent_of.emplace(std::move(model).value());
    }
    int successes = 0;
    std::vector<sim::EpisodeRecord> records;
    Progress progress("demonstrations", args.count);
    for (int n = 0; n < args.count; ++n) {
        auto record = sim::run_expert_episode(*task, args.seed + static_cast<std::uint32_t>(n), *encoder, max_steps);
        if (latent_of) {
            auto latent = policy::embed_steps(*latent_of, record);
            if (!latent) {
                spdlog::error("--policy: {}", latent.error().message);
                return exit_runtime_failure;
            }
            record.embeddings = std::move(latent).value();
        }
        successes += record.success ? 1 : 0;
        const std::string stem = fmt::format("{:04d}", n);
        auto written = sim::write_episode(record, fmt::format("{}/episodes/episode_{}.json", args.output, stem));
        if (written) {
            written = experiment::write_embeddings(record, fmt::format("{}/experts/demo_{}.npy", args.output, stem));
        }
        if (!written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
        if (!args.zarr.empty()) {
            record.embeddings.clear();  // the ReplayBuffer re-renders the scenes
            records.push_back(std::move(record));
        }
        progress.update(n + 1);
    }
    if (!args.zarr.empty()) {
        auto written = sim::write_demonstrations_zarr(records, args.zarr);
        if (!written) {
            spdlog::error("--zarr: {}", written.error().message);
            return exit_runtime_failure;
        }
    }
    if (args.json) {
        std::cout << nlohmann::json{{"task", args.task}, {"count", args.count}, {"successes", successes},
                                    {"experts", args.output + "/experts"},
                                    {"zarr", args.zarr.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.zarr)}}.dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{} demonstrations of {} ({} succeeded) in {}/episodes; expert library {}/experts\n",
                                 args.count, args.task, successes, args.output, args.output);
    }
    return exit_success;
}

// The policy of --policy (TorchScript) or nearest-neighbour cloning over --demos,
// and the episode cap: --max-steps, else L (the longest demonstration), else the task's.
Result<std::pair<std::unique_ptr<sim::ImitationPolicy>, int>> rollout_policy(const SimArgs& args, sim::Task task) {
    int longest = 0;
    std::vector<sim::Demonstration> demonstrations;
    if (!args.demos.empty()) {
        auto demos = sim::read_demonstrations(args.demos, task);
        if (!demos) return Error{fmt::format("--demos: {}", demos.error().message)};
        longest = demos->longest;
        demonstrations = std::move(demos->demonstrations);
    }
    const int max_steps = args.max_steps > 0 ? args.max_steps : (longest > 0 ? longest : sim::default_max_steps(task));
    if (!args.policy.empty()) {
        auto model = policy::VisuomotorPolicy::load(args.policy);
        if (!model) return Error{fmt::format("--policy: {}", model.error().message)};
        policy::set_threads(1);
        return std::pair{std::unique_ptr<sim::ImitationPolicy>(
                             std::make_unique<policy::LearnedSimPolicy>(std::move(model).value(), args.seed)),
                         max_steps};
    }
    if (demonstrations.empty()) {
        return Error{"--demos: a `armada sim demos` folder to imitate is needed (or give --policy)"};
    }
    return std::pair{std::unique_ptr<sim::ImitationPolicy>(
                         std::make_unique<sim::NearestNeighbourPolicy>(std::move(demonstrations), args.seed)),
                     max_steps};
}

int run_rollouts(const SimArgs& args) {
    const auto task = sim::parse_task(args.task);
    if (!task) {
        spdlog::error("--task: {}", task.error().message);
        return exit_usage_error;
    }
    auto chosen = rollout_policy(args, *task);
    if (!chosen) {
        spdlog::error("{}", chosen.error().message);
        return exit_usage_error;
    }
    auto& [policy, max_steps] = chosen.value();
    if (auto made = prepare_output(args.output); !made) {
        spdlog::error("{}", made.error().message);
        return exit_usage_error;
    }
    sim::FailureOptions failures;
    failures.slip_rate = args.slip_rate;
    failures.knock_over_rate = args.knock_over_rate;
    failures.stall_rate = args.stall_rate;
    failures.wrong_target_rate = args.wrong_target_rate;
    failures.lighting_change_rate = args.lighting_change_rate;
    failures.distractors = args.distractors;
    auto encoder = make_encoder(args);
    if (!encoder) {
        spdlog::error("--encoder: {}", encoder.error().message);
        return exit_usage_error;
    }
    int successes = 0;
    std::map<std::string, int> modes;
    Progress progress("rollouts", args.count);
    for (int n = 0; n < args.count; ++n) {
        const auto record = sim::run_policy_episode(*task, args.seed + static_cast<std::uint32_t>(n), *policy, failures,
                                                    *encoder, max_steps);
        successes += record.success ? 1 : 0;
        if (!record.success) {
            ++modes[sim::outcome_name(record)];
        }
        const std::string stem = fmt::format("{}/episode_{:04d}", args.output, n);
        auto written = sim::write_episode(record, stem + ".json");
        if (written) {
            written = experiment::write_embeddings(record, stem + ".npy");
        }
        if (!written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
        progress.update(n + 1);
    }
    const double rate = args.count > 0 ? static_cast<double>(successes) / args.count : 0.0;
    if (args.json) {
        std::cout << nlohmann::json{{"task", args.task}, {"count", args.count}, {"success_rate", rate},
                                    {"failures", modes}}.dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{} rollouts of {}: success rate {:.2f}", args.count, args.task, rate);
        for (const auto& [mode, count] : modes) {
            std::cout << fmt::format(", {} {}", mode, count);
        }
        std::cout << '\n';
    }
    return exit_success;
}

int run_render(const SimArgs& args) {
    auto record = sim::read_episode(args.episode);
    if (!record) {
        spdlog::error("{}", record.error().message);
        return exit_usage_error;
    }
    const cv::Mat sheet = sim::contact_sheet(record.value());
    if (!cv::imwrite(args.output, sheet)) {
        spdlog::error("--output: cannot write {}", args.output);
        return exit_runtime_failure;
    }
    std::cout << fmt::format("{}: {} steps, {}\n", args.output, record->steps(),
                             record->success ? "success" : fmt::format("failure at step {}", record->failure_step));
    return exit_success;
}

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
        std::cout << nlohmann::json{{"task", task}, {"policy_version", args.policy_version},
                                    {"detector", args.detector}, {"successes", successes.size()},
                                    {"delta", delta}, {"threshold", threshold},
                                    {"inherited_from", args.inherit_from.empty() ? nlohmann::json(nullptr)
                                                                                 : nlohmann::json(args.inherit_from)}}.dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{}: {} {} detector '{}': {} successes, delta {}{}, threshold {:.4f}\n",
                                 args.state_file, task, args.policy_version, args.detector, successes.size(), delta,
                                 args.inherit_from.empty() ? "" : " (inherited from " + args.inherit_from + ")", threshold);
    }
    return exit_success;
}

struct SuperviseArgs {
    operator_app::SupervisorOptions options;
    DdsOverrides dds;
    bool json = false;
};

// The DDS settings of a simulated person's process: the environment, then the flags.
bool configure_dds(config::DdsSettings& dds, const DdsOverrides& overrides) {
    auto settings = overrides.settings();
    if (!settings) {
        spdlog::error("{}", settings.error().message);
        return false;
    }
    dds = std::move(settings).value();
    return true;
}

int run_supervise(SuperviseArgs args) {
    if (!configure_dds(args.options.dds, args.dds)) return exit_usage_error;
    Shutdown::install();
    auto supervisor = operator_app::Supervisor::start(args.options);
    if (!supervisor) {
        spdlog::error("{}", supervisor.error().message);
        return exit_runtime_failure;
    }
    spdlog::info("supervisor '{}' on domain {}: watching every simulated robot (reaction {} steps, patience {} steps)",
                 args.options.supervisor_id, args.options.dds.domain_id, args.options.reaction_steps,
                 args.options.patience_steps);
    supervisor.value()->run([] { return Shutdown::requested(); });
    const auto c = supervisor.value()->counters();
    supervisor.value().reset();
    if (args.json) {
        std::cout << nlohmann::json{{"supervisor_id", args.options.supervisor_id}, {"alerts", c.alerts},
                                    {"failures_seen", c.failures_seen}, {"stalls_seen", c.stalls_seen},
                                    {"malformed_scenes", c.malformed_scenes}}.dump()
                  << '\n';
    } else {
        spdlog::info("{} alert(s): {} failures the simulator marked, {} stalls", c.alerts, c.failures_seen, c.stalls_seen);
    }
    return exit_success;
}

struct ReviewArgs {
    operator_app::ReviewerOptions options;
    DdsOverrides dds;
    bool json = false;
};

int run_review(ReviewArgs args) {
    if (!configure_dds(args.options.dds, args.dds)) return exit_usage_error;
    Shutdown::install();
    auto reviewer = operator_app::Reviewer::start(args.options);
    if (!reviewer) {
        spdlog::error("{}", reviewer.error().message);
        return exit_runtime_failure;
    }
    spdlog::info("reviewer '{}' on domain {}: judging every episode that ends without a verdict (judgement error {})",
                 args.options.reviewer_id, args.options.dds.domain_id, args.options.judgement_error);
    reviewer.value()->run([] { return Shutdown::requested(); });
    const auto c = reviewer.value()->counters();
    reviewer.value().reset();
    if (args.json) {
        std::cout << nlohmann::json{{"reviewer_id", args.options.reviewer_id}, {"reviewed", c.reviewed},
                                    {"successes", c.successes}, {"failures", c.failures},
                                    {"missed_failures", c.missed_failures}, {"without_truth", c.without_truth}}.dump()
                  << '\n';
    } else {
        spdlog::info("{} episode(s) reviewed: {} success(es), {} failure(s), {} missed failure(s); {} without ground truth",
                     c.reviewed, c.successes, c.failures, c.missed_failures, c.without_truth);
    }
    return exit_success;
}

}  // namespace

void add_sim_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("sim", "The simulated tabletop world: demonstrations, rollouts, renders");
    command->require_subcommand(1);
    auto args = std::make_shared<SimArgs>();
    const auto task_option = [&](CLI::App* sub) {
        sub->add_option("--task", args->task, "pick_place or push")->required()->check(CLI::IsMember(sim::task_names()));
        sub->add_option("--count", args->count, "Episodes")->check(CLI::Range(1, 100000))->capture_default_str();
        sub->add_option("--seed", args->seed, "First episode's seed; episode n uses seed + n")->capture_default_str();
        sub->add_option("--output", args->output, "Output folder")->required();
        sub->add_option("--max-steps", args->max_steps,
                        "Episode cap (default: demos the task's 160 steps; rollouts L, the longest demonstration)")
            ->check(CLI::Range(1, 10000));
        sub->add_option("--embedding-dim", args->dimension, "Random-feature encoder output dimension")
            ->check(CLI::Range(1, 4096))->capture_default_str();
        sub->add_option("--encoder", args->encoder,
                        "An ONNX policy encoder instead (input [1, 6, 16, 16]; see docs/sim.md); use the same "
                        "for demos and rollouts");
        sub->add_flag("--json", args->json, "Print the summary as JSON");
    };

    auto* tasks = command->add_subcommand("tasks", "Print the task names, one a line");
    tasks->callback([&run] {
        run = [] {
            for (const auto& name : sim::task_names()) {
                std::cout << name << '\n';
            }
            return exit_success;
        };
    });

    auto* demos = command->add_subcommand("demos", "Scripted demonstrations: DIR/episodes/*.json and the expert library DIR/experts/*.npy");
    task_option(demos);
    demos->add_option("--policy", args->policy, "Embed the expert library with this learned policy's latent (for "
                                                "rollouts with `--policy`) instead of the random-feature encoder");
    demos->add_option("--zarr", args->zarr, "Also write the successful ones as a zarr ReplayBuffer here (what "
                                            "`armada policy train` reads)");
    demos->callback([&run, args] { run = [args] { return run_demos(*args); }; });

    auto* rollouts = command->add_subcommand("rollouts", "Policy rollouts without DDS: episode_XXXX.npy (embeddings) and .json (ground truth)");
    task_option(rollouts);
    rollouts->add_option("--demos", args->demos, "Folder written by `armada sim demos`: nearest-neighbour cloning over "
                                                 "its demonstrations (and L, the episode cap)");
    rollouts->add_option("--policy", args->policy, "A TorchScript policy (`armada policy train`) instead; it embeds "
                                                   "with its own latent");
    rollouts->add_option("--slip-rate", args->slip_rate, "Probability of a grasp slip per episode")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--knock-over-rate", args->knock_over_rate, "... of knocking the object over")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--stall-rate", args->stall_rate, "... of the policy stalling")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--wrong-target-rate", args->wrong_target_rate, "... of heading for a distractor")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--lighting-change-rate", args->lighting_change_rate, "... of a sudden lighting change")->check(CLI::Range(0.0, 1.0));
    rollouts->add_option("--distractors", args->distractors, "Distractor objects on the table")->check(CLI::Range(0, 5));
    rollouts->callback([&run, args] { run = [args] { return run_rollouts(*args); }; });

    auto* evaluate = command->add_subcommand(
        "evaluate", "FLOAT's TPR, TNR, accuracy, weighted accuracy and sample-level TNR on rollouts");
    auto eval_args = std::make_shared<EvaluateArgs>();
    evaluate->add_option("--demos", eval_args->demos, "Folder written by `armada sim demos`")->required();
    evaluate->add_option("--calibration", eval_args->calibration,
                         "Rollouts whose successes calibrate the threshold (held apart)")->required();
    evaluate->add_option("--rollouts", eval_args->rollouts, "Rollouts to evaluate")->required();
    evaluate->add_option("--delta", eval_args->delta, "delta: threshold = (100 - delta)-th percentile")
        ->check(CLI::Range(0.0, 100.0))->capture_default_str();
    evaluate->add_flag("--json", eval_args->json, "Print the metrics as JSON");
    evaluate->callback([&run, eval_args] { run = [eval_args] { return run_evaluate(*eval_args); }; });

    auto* calibrate = command->add_subcommand(
        "calibrate", "Seed a FLOAT service state file with the successful rollouts' final indices");
    auto cal_args = std::make_shared<CalibrateArgs>();
    calibrate->add_option("--demos", cal_args->demos, "Folder written by `armada sim demos`")->required();
    calibrate->add_option("--rollouts", cal_args->rollouts, "Rollouts whose successes calibrate")->required();
    calibrate->add_option("--policy-version", cal_args->policy_version, "Policy version")->capture_default_str();
    calibrate->add_option("--detector", cal_args->detector, "Detector name in float.yaml")->capture_default_str();
    calibrate->add_option("--state-file", cal_args->state_file,
                          "The FLOAT service's calibration.state_file (created or updated)")->required();
    calibrate->add_option("--delta", cal_args->delta, "delta: threshold = (100 - delta)-th percentile")
        ->check(CLI::Range(0.0, 100.0))->capture_default_str();
    calibrate->add_option("--inherit-from", cal_args->inherit_from,
                          "Start from this earlier version's delta (a fine-tuned policy), flagged as inherited; the "
                          "successes are still the rollouts'")->excludes("--delta");
    calibrate->add_flag("--json", cal_args->json, "Print the result as JSON");
    calibrate->callback([&run, cal_args] { run = [cal_args] { return run_calibrate(*cal_args); }; });

    auto* supervise = command->add_subcommand(
        "supervise", "A simulated full-time supervisor (Sirius-style): watches every robot's scene and raises a "
                     "FailureAlert (detector \"human\", no rewind) when one fails or stops making progress");
    auto sup_args = std::make_shared<SuperviseArgs>();
    supervise->add_option("--id", sup_args->options.supervisor_id, "Supervisor id")->capture_default_str();
    supervise->add_option("--reaction-steps", sup_args->options.reaction_steps, "Steps from seeing a failure to the alert")
        ->check(CLI::Range(0, 1000))->capture_default_str();
    supervise->add_option("--patience-steps", sup_args->options.patience_steps,
                          "Steps without progress that count as a failure")
        ->check(CLI::Range(1, 10000))->capture_default_str();
    sup_args->dds.add_to(*supervise, environment_defaults);
    supervise->add_flag("--json", sup_args->json, "Print the counters at exit as JSON");
    supervise->callback([&run, sup_args] { run = [sup_args] { return run_supervise(*sup_args); }; });

    auto* review = command->add_subcommand(
        "review", "A simulated reviewer: judges every episode that ends without a verdict (the step cap) from the "
                  "ground truth the robot carries, flagging a failure no alert was raised for as a missed failure");
    auto review_args = std::make_shared<ReviewArgs>();
    review->add_option("--id", review_args->options.reviewer_id, "Reviewer id (the verdicts' source)")->capture_default_str();
    review->add_option("--judgement-error", review_args->options.judgement_error,
                       "Chance of calling a failure a success or the other way round")
        ->check(CLI::Range(0.0, 1.0))->capture_default_str();
    review->add_option("--seed", review_args->options.seed, "Seed of the misjudgements")->capture_default_str();
    review_args->dds.add_to(*review, environment_defaults);
    review->add_flag("--json", review_args->json, "Print the counters at exit as JSON");
    review->callback([&run, review_args] { run = [review_args] { return run_review(*review_args); }; });

    auto* render = command->add_subcommand("render", "A contact sheet (side and wrist frames) of an episode");
    render->add_option("episode", args->episode, "An episode_XXXX.json")->required();
    render->add_option("--output", args->output, "PNG file to write")->required();
    render->callback([&run, args] { run = [args] { return run_render(*args); }; });
}

}  // namespace armada::cli
