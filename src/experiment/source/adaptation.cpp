#include "armada/experiment/adaptation.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "armada/common/process.hpp"
#include "armada/demo/demo.hpp"
#include "armada/experiment/post_training.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/policy/policy_cache.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::experiment {

namespace fs = std::filesystem;

namespace {

struct Arm {
    demo::Supervision supervision = demo::Supervision::detector;
    Reweighting reweighting = Reweighting::none;
    RobotSteps robot_steps = RobotSteps::autonomous;
    bool single = false;
};

Result<Arm> arm_of(const std::string& name, RobotSteps armada_steps) {
    // Sirius trains on every sample, reweighted, as published.
    if (name == "armada") return Arm{demo::Supervision::detector, Reweighting::none, armada_steps, false};
    if (name == "sirius") return Arm{demo::Supervision::full_time, Reweighting::sirius, RobotSteps::all, false};
    if (name == "single") return Arm{demo::Supervision::detector, Reweighting::none, armada_steps, true};
    return Error{fmt::format("arms: unknown arm '{}' (armada, sirius or single)", name)};
}

// A round's policy: nearest-neighbour cloning over a `sim demos` folder, or a
// TorchScript file with the ReplayBuffers it was trained on.
struct RoundPolicy {
    std::string folder;             // nearest neighbour: its data
    std::string file;               // learned
    std::vector<std::string> data;  // learned: its training data
};

// The round's policy as the offline evaluation runs it, and how many samples it learned from.
Result<std::pair<std::unique_ptr<sim::ImitationPolicy>, int>> instantiate(const RoundPolicy& p) {
    if (p.file.empty()) {
        auto loaded = sim::read_demonstrations(p.folder);
        if (!loaded) return loaded.error();
        const int samples = loaded->samples;
        return std::pair{std::unique_ptr<sim::ImitationPolicy>(
                             std::make_unique<sim::NearestNeighbourPolicy>(std::move(loaded->demonstrations), 1)),
                         samples};
    }
    auto model = policy::VisuomotorPolicy::load(p.file);
    if (!model) return model.error();
    const int samples = model->metadata().contains("training") ? model->metadata()["training"].value("rows", 0) : 0;
    return std::pair{
        std::unique_ptr<sim::ImitationPolicy>(std::make_unique<policy::LearnedSimPolicy>(std::move(model).value(), 1)),
        samples};
}

// `armada sim rollouts` flags for a failure mix.
// The policy alone on fixed scenes (the same for every arm and round).
Estimate evaluate_policy(sim::ImitationPolicy& policy, sim::Task task, sim::Engine engine, int episodes,
                         int max_steps) {
    const sim::Encoder encoder(64);
    int successes = 0;
    for (int n = 0; n < episodes; ++n) {
        const std::uint32_t seed = 90000 + static_cast<std::uint32_t>(n);
        policy.reseed(seed);
        successes +=
            sim::run_policy_episode(task, seed, policy, sim::standard_failure_mix(), encoder, max_steps, {}, engine)
                    .success
                ? 1
                : 0;
    }
    return wilson(successes, episodes);
}

}  // namespace

Result<AdaptationStudy> run_adaptation(const AdaptationOptions& o) {
    if (o.rounds < 1) return Error{"rounds: at least 1"};
    std::vector<std::pair<std::string, Arm>> arms;
    for (const auto& name : o.arms) {
        auto arm = arm_of(name, o.armada_robot_steps == "all" ? RobotSteps::all : RobotSteps::autonomous);
        if (!arm) return arm.error();
        arms.emplace_back(name, arm.value());
    }
    // The single-robot arm runs as long as the armada arm did: armada first.
    std::stable_sort(arms.begin(), arms.end(),
                     [](const auto& a, const auto& b) { return a.first == "armada" && b.first != "armada"; });
    const bool has_armada = std::any_of(arms.begin(), arms.end(), [](const auto& a) { return a.first == "armada"; });
    const fs::path out = o.output;
    std::error_code ec;
    fs::create_directories(out / "logs", ec);
    if (ec) return Error{fmt::format("--output {}: cannot create: {}", o.output, ec.message())};
    const std::string log = (out / "logs" / "setup.log").string();
    const auto say = [&](const std::string& line) {
        if (o.progress) o.progress(line);
    };
    const auto stopped = [&] { return o.stop && o.stop(); };

    AdaptationStudy study;
    study.options = o;
    std::map<std::pair<std::string, int>, double> armada_seconds;  // (task, round) -> the armada arm's run
    const bool learned = o.policy == "learned";
    if (!learned && o.policy != "nearest_neighbour") {
        return Error{fmt::format("policy: unknown policy '{}' (learned or nearest_neighbour)", o.policy)};
    }
    for (const auto& task_name : o.tasks) {
        auto task = sim::parse_task(task_name);
        if (!task) return Error{fmt::format("tasks: {}", task.error().message)};
        const fs::path base = out / task_name / "demos";
        say(fmt::format("{}: {} demonstrations", task_name, o.demonstrations));
        const std::string engine(sim::engine_name(o.engine));
        if (auto made = run_self({"sim", "demos", "--task", task_name, "--engine", engine, "--count",
                                  std::to_string(o.demonstrations), "--seed", "1", "--output", base.string()},
                                 log);
            !made) {
            return made.error();
        }
        auto base_demos = sim::read_demonstrations(base.string());
        if (!base_demos) return base_demos.error();
        const int longest = base_demos->longest;
        RoundPolicy initial{base.string(), "", {}};
        if (learned) {
            policy::ScriptedPolicyRequest request;
            request.task = task_name;
            request.engine = o.engine;
            request.demonstrations = o.policy_demonstrations;
            request.training.epochs = o.policy_epochs;
            request.training.progress = [&](int done, int total, double loss) {
                say(fmt::format("{}: training the initial policy, epoch {}/{} (loss {:.3f})", task_name, done, total,
                                loss));
            };
            request.cache_dir = o.cache_dir;
            say(fmt::format("{}: the initial policy ({} demonstrations; trained once, then cached)", task_name,
                            o.policy_demonstrations));
            auto cached = policy::scripted_task_policy(request);
            if (!cached) return Error{fmt::format("{}: the learned policy: {}", task_name, cached.error().message)};
            initial.file = cached->path;
            initial.data = {cached->policy.metadata().value("trained_on", "")};
        }

        for (const auto& [arm_name, arm] : arms) {
            const fs::path arm_dir = out / arm_name / task_name;
            const std::string calibration = (arm_dir / "calibration.yaml").string();
            RoundPolicy current = initial;
            for (int round = 1; round <= o.rounds && !stopped(); ++round) {
                const std::string version = fmt::format("v{}", round);
                const fs::path round_dir = arm_dir / fmt::format("round_{}", round);
                RoundResult result;
                result.arm = arm_name;
                result.task = task_name;
                result.round = round;
                result.policy_version = version;
                auto evaluated = instantiate(current);
                if (!evaluated) return evaluated.error();
                result.training_samples = evaluated->second;
                say(fmt::format("{} {} round {}: evaluating the policy on {} fixed scenes", arm_name, task_name, round,
                                o.evaluation_episodes));
                result.evaluation_success_rate =
                    evaluate_policy(*evaluated->first, *task, o.engine, o.evaluation_episodes, longest);

                // FLOAT's library: the nearest-neighbour arms share the random-feature one; a
                // learned version re-embeds the demonstrations with its own encoder.
                std::string library = base.string();
                if (learned) {
                    library = (round_dir / "library").string();
                    if (auto made = run_self({"sim", "demos", "--task", task_name, "--engine", engine, "--count",
                                              std::to_string(o.demonstrations), "--seed", "1", "--policy", current.file,
                                              "--output", library},
                                             log);
                        !made) {
                        return made.error();
                    }
                }
                const demo::PreparedTask prepared{current.folder, library + "/experts", current.file};
                demo::DemoOptions d;
                d.tasks = {task_name};
                d.engine = o.engine;
                d.prepared = {{task_name, prepared}};
                d.policy_version = version;
                d.output = round_dir.string();
                d.domain = o.domain;
                d.profile = o.profile;
                d.rate_hz = o.rate_hz;
                d.live_view = false;
                d.export_dataset = false;
                d.seed =
                    1000 + 10000 * static_cast<std::uint32_t>(round);  // new scenes each round, the same for every arm
                d.supervision = arm.supervision;
                d.robots = arm.single ? 1 : o.robots;
                d.operators = arm.supervision == demo::Supervision::full_time ? d.robots : 1;
                d.episodes_per_robot = (o.episodes + d.robots - 1) / d.robots;
                if (arm.single && has_armada) {
                    // Same time as the three-robot round; more episodes than it can finish.
                    d.duration_s = armada_seconds[{task_name, round}];
                    d.episodes_per_robot = 10000;
                }
                if (arm.supervision == demo::Supervision::detector) {
                    // A lab calibrates each new policy version before deploying it; a
                    // fine-tuned one keeps the δ its parent's operators set (flagged).
                    const std::string rollouts = (round_dir / "calibration").string();
                    say(fmt::format("{} {} round {}: calibrating FLOAT for {}", arm_name, task_name, round, version));
                    // The library's demonstrations cap a learned policy's rollouts at its length.
                    std::vector<std::string> rollout{"sim",     "rollouts", "--task", task_name, "--engine", engine,
                                                     "--count", "40",       "--seed", "5000",    "--output", rollouts};
                    if (learned) {
                        rollout.insert(rollout.end(), {"--policy", current.file, "--demos", library});
                    } else {
                        rollout.insert(rollout.end(), {"--demos", current.folder});
                    }
                    const auto flags = sim::failure_flags(sim::standard_failure_mix());
                    rollout.insert(rollout.end(), flags.begin(), flags.end());
                    std::vector<std::string> calibrate{"sim",          "calibrate", "--demos",          library,
                                                       "--rollouts",   rollouts,    "--policy-version", version,
                                                       "--state-file", calibration};
                    const std::string parent = fmt::format("v{}", round - 1);
                    const auto state = float_core::CalibrationStore::load(calibration);
                    if (learned && round > 1 && state && state->find({task_name, parent, "float"}) != nullptr) {
                        calibrate.insert(calibrate.end(), {"--inherit-from", parent});
                    }
                    if (auto done = run_self(rollout, log); !done) return done.error();
                    auto calibrated = demo::seed_calibration(calibrate, rollouts, log);
                    if (!calibrated) return calibrated.error();
                    if (!*calibrated)
                        say(fmt::format("{} {} round {}: no calibration rollout succeeded", arm_name, task_name,
                                        round));
                    d.calibration_file = calibration;
                }
                say(fmt::format("{} {} round {}: deploying {} robot(s), {} operator(s){}", arm_name, task_name, round,
                                d.robots, d.operators,
                                d.duration_s > 0 ? fmt::format(" for {:.0f} s", d.duration_s) : ""));
                std::ostringstream view;
                const auto began = std::chrono::steady_clock::now();
                auto deployed = demo::run(d, stopped, view);
                if (!deployed)
                    return Error{
                        fmt::format("{} {} round {}: {}", arm_name, task_name, round, deployed.error().message)};
                if (arm_name == "armada") {
                    armada_seconds[{task_name, round}] =
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
                }
                result.deployment = deployed.value();

                if (round < o.rounds) {
                    const fs::path next = arm_dir / fmt::format("policy_v{}", round + 1);
                    PostTrainingOptions p;
                    p.task = task_name;
                    p.reweighting = arm.reweighting;
                    p.robot_steps = arm.robot_steps;
                    p.label = fmt::format("r{}", round);
                    const std::string store = (round_dir / "store").string();
                    PostTrainingResult added;
                    if (learned) {
                        FineTuneOptions f;
                        f.parent_data = current.data;
                        f.version = fmt::format("v{}", round + 1);
                        f.epochs = o.fine_tune_epochs;
                        say(fmt::format("{} {} round {}: fine-tuning v{} ({} epochs)", arm_name, task_name, round,
                                        round + 1, f.epochs));
                        auto tuned = fine_tune(current.file, store, next.string(), p, f);
                        if (!tuned) return tuned.error();
                        added = tuned->added;
                        current = {"", tuned->policy_file, tuned->data};
                    } else {
                        auto trained = post_train(current.folder, store, next.string(), p);
                        if (!trained) return trained.error();
                        added = trained.value();
                        current.folder = next.string();
                    }
                    result.human_samples_added = added.human_samples;
                    say(fmt::format("{} {} round {}: post-trained v{} on {} more episodes ({} samples, {} by a human)",
                                    arm_name, task_name, round, round + 1, added.episodes_added, added.samples_added,
                                    added.human_samples));
                }
                study.rounds.push_back(std::move(result));
            }
        }
    }
    return study;
}

nlohmann::json to_json(const AdaptationStudy& study) {
    const auto& o = study.options;
    nlohmann::json out{
        {"engine", sim::engine_name(o.engine)},
        {"policy", o.policy},
        {"policy_demonstrations",
         o.policy == "learned" ? nlohmann::json(o.policy_demonstrations) : nlohmann::json(nullptr)},
        {"fine_tune_epochs", o.policy == "learned" ? nlohmann::json(o.fine_tune_epochs) : nlohmann::json(nullptr)},
        {"tasks", o.tasks},
        {"arms", o.arms},
        {"rounds", o.rounds},
        {"episodes", o.episodes},
        {"robots", o.robots},
        {"demonstrations", o.demonstrations},
        {"evaluation_episodes", o.evaluation_episodes},
        {"rate_hz", o.rate_hz},
        {"armada_robot_steps", o.armada_robot_steps},
        {"results", nlohmann::json::array()}};
    for (const auto& r : study.rounds) {
        out["results"].push_back({{"arm", r.arm},
                                  {"task", r.task},
                                  {"round", r.round},
                                  {"policy_version", r.policy_version},
                                  {"evaluation_success_rate", to_json(r.evaluation_success_rate)},
                                  {"training_samples", r.training_samples},
                                  {"human_samples_added", r.human_samples_added},
                                  {"deployment", r.deployment}});
    }
    return out;
}

}  // namespace armada::experiment
