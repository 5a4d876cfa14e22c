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

struct Policy {
    std::vector<sim::Demonstration> demos;
    int samples = 0;
};

Result<Policy> load_policy(const std::string& folder) {
    auto records = sim::read_episodes(folder + "/episodes");
    if (!records) return records.error();
    Policy p;
    for (auto& r : records.value()) {
        if (!r.expert || !r.success) continue;
        p.samples += r.steps();
        p.demos.push_back(std::move(r.demonstration));
    }
    if (p.demos.empty()) return Error{fmt::format("{}: no demonstration", folder)};
    return p;
}

// `armada sim rollouts` flags for a failure mix.
std::vector<std::string> failure_flags(const sim::FailureOptions& f) {
    return {"--slip-rate", fmt::format("{}", f.slip_rate), "--knock-over-rate", fmt::format("{}", f.knock_over_rate),
            "--stall-rate", fmt::format("{}", f.stall_rate), "--wrong-target-rate", fmt::format("{}", f.wrong_target_rate),
            "--lighting-change-rate", fmt::format("{}", f.lighting_change_rate), "--distractors", std::to_string(f.distractors)};
}

// The policy alone on fixed scenes (the same for every arm and round).
Estimate evaluate_policy(Policy policy, sim::Task task, int episodes, int max_steps) {
    sim::NearestNeighbourPolicy nn(std::move(policy.demos), 1);
    const sim::Encoder encoder(64);
    int successes = 0;
    for (int n = 0; n < episodes; ++n) {
        const std::uint32_t seed = 90000 + static_cast<std::uint32_t>(n);
        nn.reseed(seed);
        successes += sim::run_policy_episode(task, seed, nn, sim::standard_failure_mix(), encoder, max_steps).success ? 1 : 0;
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
    std::stable_sort(arms.begin(), arms.end(), [](const auto& a, const auto& b) { return a.first == "armada" && b.first != "armada"; });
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
    for (const auto& task_name : o.tasks) {
        auto task = sim::parse_task(task_name);
        if (!task) return Error{fmt::format("tasks: {}", task.error().message)};
        const fs::path base = out / task_name / "demos";
        say(fmt::format("{}: {} demonstrations", task_name, o.demonstrations));
        if (auto made = run_self({"sim", "demos", "--task", task_name, "--count", std::to_string(o.demonstrations), "--seed", "1",
                                  "--output", base.string()},
                                 log);
            !made) {
            return made.error();
        }
        auto base_policy = load_policy(base.string());
        if (!base_policy) return base_policy.error();
        int longest = 0;
        for (const auto& d : base_policy->demos) longest = std::max(longest, static_cast<int>(d.size()));

        for (const auto& [arm_name, arm] : arms) {
            const fs::path arm_dir = out / arm_name / task_name;
            const std::string calibration = (arm_dir / "calibration.yaml").string();
            std::string policy = base.string();
            for (int round = 1; round <= o.rounds && !stopped(); ++round) {
                const std::string version = fmt::format("v{}", round);
                const fs::path round_dir = arm_dir / fmt::format("round_{}", round);
                RoundResult result;
                result.arm = arm_name;
                result.task = task_name;
                result.round = round;
                result.policy_version = version;
                auto loaded = load_policy(policy);
                if (!loaded) return loaded.error();
                result.training_samples = loaded->samples;

                say(fmt::format("{} {} round {}: evaluating the policy on {} fixed scenes", arm_name, task_name, round,
                                o.evaluation_episodes));
                result.evaluation_success_rate = evaluate_policy(std::move(loaded).value(), *task, o.evaluation_episodes, longest);

                demo::DemoOptions d;
                d.tasks = {task_name};
                d.prepared = {{task_name, {policy, (base / "experts").string()}}};
                d.policy_version = version;
                d.output = round_dir.string();
                d.domain = o.domain;
                d.profile = o.profile;
                d.rate_hz = o.rate_hz;
                d.live_view = false;
                d.export_dataset = false;
                d.seed = 1000 + 10000 * static_cast<std::uint32_t>(round);  // new scenes each round, the same for every arm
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
                    // A lab calibrates each new policy version before deploying it.
                    const std::string rollouts = (round_dir / "calibration").string();
                    say(fmt::format("{} {} round {}: calibrating FLOAT for {}", arm_name, task_name, round, version));
                    std::vector<std::string> rollout{"sim",    "rollouts", "--task", task_name, "--count", "40", "--seed",
                                                     "5000",   "--demos",  policy,   "--output", rollouts};
                    const auto flags = failure_flags(sim::standard_failure_mix());
                    rollout.insert(rollout.end(), flags.begin(), flags.end());
                    for (const auto& step : {rollout, std::vector<std::string>{"sim", "calibrate", "--demos", base.string(),
                                                                              "--rollouts", rollouts, "--policy-version",
                                                                              version, "--state-file", calibration}}) {
                        if (auto done = run_self(step, log); !done) return done.error();
                    }
                    d.calibration_file = calibration;
                }
                say(fmt::format("{} {} round {}: deploying {} robot(s), {} operator(s){}", arm_name, task_name, round, d.robots,
                                d.operators, d.duration_s > 0 ? fmt::format(" for {:.0f} s", d.duration_s) : ""));
                std::ostringstream view;
                const auto began = std::chrono::steady_clock::now();
                auto deployed = demo::run(d, stopped, view);
                if (!deployed) return Error{fmt::format("{} {} round {}: {}", arm_name, task_name, round, deployed.error().message)};
                if (arm_name == "armada") {
                    armada_seconds[{task_name, round}] = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
                }
                result.deployment = deployed.value();

                if (round < o.rounds) {
                    const std::string next = (arm_dir / fmt::format("policy_v{}", round + 1)).string();
                    PostTrainingOptions p;
                    p.task = task_name;
                    p.reweighting = arm.reweighting;
                    p.robot_steps = arm.robot_steps;
                    p.label = fmt::format("r{}", round);
                    auto trained = post_train(policy, (round_dir / "store").string(), next, p);
                    if (!trained) return trained.error();
                    result.human_samples_added = trained->human_samples;
                    say(fmt::format("{} {} round {}: post-trained v{} on {} more episodes ({} samples, {} by a human)", arm_name,
                                    task_name, round, round + 1, trained->episodes_added, trained->samples_added,
                                    trained->human_samples));
                    policy = next;
                }
                study.rounds.push_back(std::move(result));
            }
        }
    }
    return study;
}

nlohmann::json to_json(const AdaptationStudy& study) {
    const auto& o = study.options;
    nlohmann::json out{{"tasks", o.tasks},       {"arms", o.arms},       {"rounds", o.rounds},
                       {"episodes", o.episodes}, {"robots", o.robots},   {"demonstrations", o.demonstrations},
                       {"evaluation_episodes", o.evaluation_episodes}, {"rate_hz", o.rate_hz},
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
