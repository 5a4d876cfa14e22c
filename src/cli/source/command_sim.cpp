// armada sim: the simulated world without DDS: demonstrations and an expert
// library for FLOAT, offline policy rollouts with ground truth, contact sheets.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "armada/experiment/saved_rollouts.hpp"
#include "armada/policy/policy_cache.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/sim/episodes.hpp"
#include "command_sim.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

namespace fs = std::filesystem;

struct SimArgs {
    std::string engine;  // empty: rollouts take their demonstrations' (or policy's) engine, else mujoco
    std::string task;
    int count = 10;
    std::uint32_t seed = 1;
    std::string output;
    std::string demos;
    int max_steps = 0;
    int dimension = 64;
    sim::FailureOptions failures;  // rollouts: the injected failure mix
    bool json = false;
    std::string episode;
    std::string encoder;  // an ONNX model instead of the random-feature encoder
    std::string zarr;     // demos: also write them as a ReplayBuffer here
    std::string policy;   // rollouts: a TorchScript policy instead of nearest-neighbour cloning
};

// The engine of --engine (else `otherwise`), refusing a task it cannot run.
Result<sim::Engine> engine_for(const SimArgs& args, sim::Task task, sim::Engine otherwise = sim::Engine::mujoco) {
    const sim::Engine engine =
        args.engine.empty() ? otherwise : sim::parse_engine(args.engine).value();  // CLI11 checked the name
    if (task == sim::Task::drawer && engine != sim::Engine::mujoco) {
        return Error{"--task drawer runs on the mujoco engine only: add --engine mujoco"};
    }
    return engine;
}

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
    const auto engine_choice = engine_for(args, *task);
    if (!engine_choice) {
        spdlog::error("{}", engine_choice.error().message);
        return exit_usage_error;
    }
    const sim::Engine engine = engine_choice.value();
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
        auto record =
            sim::run_expert_episode(*task, args.seed + static_cast<std::uint32_t>(n), *encoder, max_steps, engine);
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
        std::cout << nlohmann::json{{"engine", sim::engine_name(engine)},
                                    {"task", args.task},
                                    {"count", args.count},
                                    {"successes", successes},
                                    {"experts", args.output + "/experts"},
                                    {"zarr", args.zarr.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.zarr)}}
                         .dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format("{} demonstrations of {} ({} succeeded) in {}/episodes; expert library {}/experts\n",
                                 args.count, args.task, successes, args.output, args.output);
    }
    return exit_success;
}

struct RolloutPolicy {
    std::unique_ptr<sim::ImitationPolicy> policy;
    int max_steps = 0;
    std::optional<sim::Engine> demos_engine;   // the world --demos were recorded in
    std::optional<sim::Engine> policy_engine;  // the world --policy was trained in
};

// The policy of --policy (TorchScript) or nearest-neighbour cloning over --demos,
// and the episode cap: --max-steps, else L (the longest demonstration), else the task's.
Result<RolloutPolicy> rollout_policy(const SimArgs& args, sim::Task task) {
    RolloutPolicy chosen;
    int longest = 0;
    std::vector<sim::Demonstration> demonstrations;
    if (!args.demos.empty()) {
        auto demos = sim::read_demonstrations(args.demos, task);
        if (!demos) return Error{fmt::format("--demos: {}", demos.error().message)};
        longest = demos->longest;
        chosen.demos_engine = demos->engine;
        demonstrations = std::move(demos->demonstrations);
    }
    chosen.max_steps = args.max_steps > 0 ? args.max_steps : (longest > 0 ? longest : sim::default_max_steps(task));
    if (!args.policy.empty()) {
        auto model = policy::VisuomotorPolicy::load(args.policy);
        if (!model) return Error{fmt::format("--policy: {}", model.error().message)};
        policy::set_threads(1);
        chosen.policy_engine = policy::trained_engine(*model);
        chosen.policy = std::make_unique<policy::LearnedSimPolicy>(std::move(model).value(), args.seed);
        return chosen;
    }
    if (demonstrations.empty()) {
        return Error{"--demos: a `armada sim demos` folder to imitate is needed (or give --policy)"};
    }
    chosen.policy = std::make_unique<sim::NearestNeighbourPolicy>(std::move(demonstrations), args.seed);
    return chosen;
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
    const auto engine_choice =
        engine_for(args, *task, chosen->demos_engine.value_or(chosen->policy_engine.value_or(sim::Engine::mujoco)));
    if (!engine_choice) {
        spdlog::error("{}", engine_choice.error().message);
        return exit_usage_error;
    }
    const sim::Engine engine = engine_choice.value();
    for (const auto& [what, other] : {std::pair{"--demos were recorded", chosen->demos_engine},
                                      std::pair{"--policy was trained", chosen->policy_engine}}) {
        if (other && *other != engine) {
            spdlog::warn("{} on the {} engine; these rollouts run on {}", what, sim::engine_name(*other),
                         sim::engine_name(engine));
        }
    }
    auto& policy = chosen->policy;
    const int max_steps = chosen->max_steps;
    if (auto made = prepare_output(args.output); !made) {
        spdlog::error("{}", made.error().message);
        return exit_usage_error;
    }
    auto encoder = make_encoder(args);
    if (!encoder) {
        spdlog::error("--encoder: {}", encoder.error().message);
        return exit_usage_error;
    }
    int successes = 0;
    std::map<std::string, int> modes;
    Progress progress("rollouts", args.count);
    for (int n = 0; n < args.count; ++n) {
        const auto record = sim::run_policy_episode(*task, args.seed + static_cast<std::uint32_t>(n), *policy,
                                                    args.failures, *encoder, max_steps, {}, engine);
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
        std::cout << nlohmann::json{{"engine", sim::engine_name(engine)},
                                    {"task", args.task},
                                    {"count", args.count},
                                    {"success_rate", rate},
                                    {"failures", modes}}
                         .dump(2)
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

}  // namespace

void add_sim_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("sim", "The simulated tabletop world: demonstrations, rollouts, renders");
    command->require_subcommand(1);
    auto args = std::make_shared<SimArgs>();
    const auto task_option = [&](CLI::App* sub) {
        sub->add_option("--task", args->task, "pick_place, push or drawer (drawer: --engine mujoco)")
            ->required()
            ->check(CLI::IsMember(sim::task_names()));
        sub->add_option("--engine", args->engine,
                        "mujoco (a 6-joint arm in MuJoCo, rendered offscreen; the default) or planar (the "
                        "rule-based world, ~100x cheaper); rollouts default to their --demos' (or --policy's) engine")
            ->check(CLI::IsMember(armada::choice_names(sim::engines)));
        sub->add_option("--count", args->count, "Episodes")->check(CLI::Range(1, 100000))->capture_default_str();
        sub->add_option("--seed", args->seed, "First episode's seed; episode n uses seed + n")->capture_default_str();
        sub->add_option("--output", args->output, "Output folder")->required();
        sub->add_option("--max-steps", args->max_steps,
                        "Episode cap (default: demos the task's 160 steps; rollouts L, the longest demonstration)")
            ->check(CLI::Range(1, 10000));
        sub->add_option("--embedding-dim", args->dimension, "Random-feature encoder output dimension")
            ->check(CLI::Range(1, 4096))
            ->capture_default_str();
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

    auto* demos = command->add_subcommand(
        "demos", "Scripted demonstrations: DIR/episodes/*.json and the expert library DIR/experts/*.npy");
    task_option(demos);
    demos->add_option("--policy", args->policy,
                      "Embed the expert library with this learned policy's latent (for "
                      "rollouts with `--policy`) instead of the random-feature encoder");
    demos->add_option("--zarr", args->zarr,
                      "Also write the successful ones as a zarr ReplayBuffer here (what "
                      "`armada policy train` reads)");
    demos->callback([&run, args] { run = [args] { return run_demos(*args); }; });

    auto* rollouts = command->add_subcommand(
        "rollouts", "Policy rollouts without DDS: episode_XXXX.npy (embeddings) and .json (ground truth)");
    task_option(rollouts);
    rollouts->add_option("--demos", args->demos,
                         "Folder written by `armada sim demos`: nearest-neighbour cloning over "
                         "its demonstrations (and L, the episode cap)");
    rollouts->add_option("--policy", args->policy,
                         "A TorchScript policy (`armada policy train`) instead; it embeds "
                         "with its own latent");
    for (const auto& r : sim::failure_rates) {
        rollouts->add_option(std::string(r.flag), args->failures.*r.rate, std::string(r.help))
            ->check(CLI::Range(0.0, 1.0));
    }
    rollouts->add_option("--distractors", args->failures.distractors, "Distractor objects on the table")
        ->check(CLI::Range(0, sim::max_distractors));
    rollouts->callback([&run, args] { run = [args] { return run_rollouts(*args); }; });

    add_sim_float_commands(*command, run);
    add_sim_people_commands(*command, run);
    add_sim_view_command(*command, run);

    auto* render = command->add_subcommand("render", "A contact sheet (side and wrist frames) of an episode");
    render->add_option("episode", args->episode, "An episode_XXXX.json")->required();
    render->add_option("--output", args->output, "PNG file to write")->required();
    render->callback([&run, args] { run = [args] { return run_render(*args); }; });
}

}  // namespace armada::cli
