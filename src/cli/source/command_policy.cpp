// armada policy: the learned visuomotor policy — trained by behaviour cloning
// from a zarr ReplayBuffer, evaluated in closed loop in the simulation, and
// described (its TorchScript contract and lineage).

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>

#include "armada/common/estimate.hpp"
#include "armada/common/statistics.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/policy/training.hpp"
#include "armada/sim/episodes.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

struct TrainArgs {
    std::vector<std::string> data;  // one buffer, or several trained on together
    std::string output;
    std::string init;  // fine-tune from this policy's weights
    std::string task;
    std::string version = "v1";
    policy::PolicyShape shape;
    policy::TrainingOptions training;
    bool json = false;
};

int run_train(const TrainArgs& args) {
    zarr::ReplayBuffer data;
    for (const auto& path : args.data) {
        auto buffer = zarr::read_replay_buffer(path);
        if (!buffer) {
            spdlog::error("--data: {}", buffer.error().message);
            return exit_usage_error;
        }
        if (auto joined = zarr::append_buffer(data, std::move(buffer).value()); !joined) {
            spdlog::error("--data {}: {}", path, joined.error().message);
            return exit_usage_error;
        }
    }
    std::optional<policy::VisuomotorPolicy> model;
    nlohmann::json lineage = nullptr;
    if (!args.init.empty()) {
        auto parent = policy::VisuomotorPolicy::load(args.init);
        if (!parent) {
            spdlog::error("--init: {}", parent.error().message);
            return exit_usage_error;
        }
        lineage = {{"parent", args.init}, {"parent_version", parent->metadata().value("version", "")}};
        model.emplace(parent->clone());
    } else {
        auto fresh = policy::VisuomotorPolicy::create(args.shape, policy::normalisation_of(data), args.training.seed);
        if (!fresh) {
            spdlog::error("{}", fresh.error().message);
            return exit_usage_error;
        }
        model.emplace(std::move(fresh).value());
    }
    policy::TrainingOptions options = args.training;
    Progress progress("epochs", options.epochs);
    options.progress = [&](int done, int total, double loss) {
        progress.update(done);
        spdlog::debug("epoch {}/{}: loss {:.4f}", done, total, loss);
    };
    auto report = policy::train(*model, data, options);
    if (!report) {
        spdlog::error("{}", report.error().message);
        return exit_runtime_failure;
    }
    const nlohmann::json trained_on =
        args.data.size() == 1 ? nlohmann::json(args.data.front()) : nlohmann::json(args.data);
    model->set_metadata(
        policy::training_metadata(args.task, args.version, trained_on, data, *report, options, lineage));
    if (auto saved = model->save(args.output); !saved) {
        spdlog::error("--output: {}", saved.error().message);
        return exit_runtime_failure;
    }
    if (args.json) {
        std::cout << nlohmann::json{{"output", args.output}, {"training", report->to_json()}}.dump(2) << '\n';
    } else {
        std::cout << fmt::format(
            "{}: trained on {} rows of {} episodes in {:.0f} s ({} epochs); loss {:.3f} -> {:.3f}{}\n", args.output,
            report->rows, report->episodes, report->seconds, report->epochs, report->first_loss, report->final_loss,
            report->validation_loss ? fmt::format(", held-out {:.3f}", *report->validation_loss) : "");
    }
    return exit_success;
}

struct InfoArgs {
    std::string policy;
    bool json = false;
};

nlohmann::json describe(const policy::VisuomotorPolicy& model) {
    const auto& s = model.shape();
    return {{"embedding_dim", s.embedding_dim}, {"horizon", s.horizon}, {"image_size", s.image_size},
            {"channels", s.channels},           {"hidden", s.hidden},   {"modes", s.modes},
            {"metadata", model.metadata()}};
}

int run_info(const InfoArgs& args) {
    auto model = policy::VisuomotorPolicy::load(args.policy);
    if (!model) {
        spdlog::error("{}", model.error().message);
        return exit_usage_error;
    }
    const nlohmann::json info = describe(*model);
    if (args.json) {
        std::cout << info.dump(2) << '\n';
        return exit_success;
    }
    const auto& m = model->metadata();
    std::cout << fmt::format(
        "{}: task {}, version {}\n  latent {} -> {} modes x {} steps x 4; images pooled to {}x{}\n", args.policy,
        m.value("task", "?"), m.value("version", "?"), info["embedding_dim"].get<int>(), info["modes"].get<int>(),
        info["horizon"].get<int>(), info["image_size"].get<int>(), info["image_size"].get<int>());
    if (m.contains("training")) {
        const auto& t = m["training"];
        const auto& on = m.value("trained_on", nlohmann::json("?"));
        std::string data = on.is_string() ? on.get<std::string>() : "";
        for (const auto& path : on.is_array() ? on : nlohmann::json::array()) {
            data += (data.empty() ? "" : " + ") + (path.is_string() ? path.get<std::string>() : path.dump());
        }
        std::cout << fmt::format("  trained on {} ({} rows, {} episodes, {} epochs, {:.0f} s)\n", data,
                                 t.value("rows", 0), t.value("episodes", 0), t.value("epochs", 0),
                                 t.value("seconds", 0.0));
    }
    if (m.contains("lineage") && m["lineage"].is_object()) {
        std::cout << fmt::format("  fine-tuned from {}\n", m["lineage"].value("parent", "?"));
    }
    return exit_success;
}

struct EvalArgs {
    std::string policy;
    std::string task;
    std::string engine;  // empty: the one the policy was trained in (its metadata)
    int episodes = 50;
    std::uint32_t seed = 20000;
    int max_steps = 0;
    bool failures = false;  // the standard failure mix on top of the policy's own mistakes
    bool json = false;
};

int run_eval(const EvalArgs& args) {
    const auto task = sim::parse_task(args.task);
    if (!task) {
        spdlog::error("--task: {}", task.error().message);
        return exit_usage_error;
    }
    auto model = policy::VisuomotorPolicy::load(args.policy);
    if (!model) {
        spdlog::error("--policy: {}", model.error().message);
        return exit_usage_error;
    }
    const auto engine =
        !args.engine.empty() ? std::optional(sim::parse_engine(args.engine).value()) : policy::trained_engine(*model);
    if (!engine) {
        spdlog::error(
            "{} names no simulation engine it was trained in (older files and exported robot data do not): give "
            "--engine mujoco or --engine planar",
            args.policy);
        return exit_usage_error;
    }
    if (*task == sim::Task::drawer && *engine != sim::Engine::mujoco) {
        spdlog::error("--task drawer runs on the mujoco engine only: add --engine mujoco");
        return exit_usage_error;
    }
    policy::set_threads(1);
    policy::LearnedSimPolicy learned(std::move(model).value(), args.seed);
    const sim::Encoder unused(8);  // the learned policy embeds with its own latent
    const sim::FailureOptions failures = args.failures ? sim::standard_failure_mix() : sim::FailureOptions{};
    const int max_steps = args.max_steps > 0 ? args.max_steps : sim::default_max_steps(*task);
    int successes = 0;
    long steps = 0;
    std::map<std::string, int> outcomes;
    Progress progress("episodes", args.episodes);
    const auto began = std::chrono::steady_clock::now();
    for (int n = 0; n < args.episodes; ++n) {
        const std::uint32_t seed = args.seed + static_cast<std::uint32_t>(n);
        learned.reseed(seed);
        const auto record = sim::run_policy_episode(*task, seed, learned, failures, unused, max_steps, {}, *engine);
        successes += record.success ? 1 : 0;
        steps += record.steps();
        ++outcomes[sim::outcome_name(record)];
        progress.update(n + 1);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    // Inference alone: encode and decode of observations along a fresh rollout's scenes.
    std::vector<double> inference_ms;
    sim::World world(*task, args.seed, {}, *engine);
    for (int t = 0; t < 100; ++t) {
        const auto images = sim::render(world.state());
        const auto start = std::chrono::steady_clock::now();
        auto latent = learned.model().encode({images.side, images.wrist, policy::proprio_of(world.state())});
        if (latent) (void)learned.model().decode(*latent);
        inference_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
        world.step(learned.act(world.state()));
    }
    const Estimate rate = wilson(successes, args.episodes);
    const double median = percentile(inference_ms, 50.0), p99 = percentile(inference_ms, 99.0);
    if (args.json) {
        std::cout << nlohmann::json{{"policy", args.policy},
                                    {"task", args.task},
                                    {"engine", sim::engine_name(*engine)},
                                    {"episodes", args.episodes},
                                    {"first_seed", args.seed},
                                    {"failure_mix", args.failures ? "standard" : "none"},
                                    {"success_rate", to_json(rate)},
                                    {"outcomes", outcomes},
                                    {"mean_steps", static_cast<double>(steps) / args.episodes},
                                    {"ms_per_step", 1000.0 * seconds / static_cast<double>(std::max(1L, steps))},
                                    {"inference_ms", {{"median", median}, {"p99", p99}}}}
                         .dump(2)
                  << '\n';
    } else {
        std::cout << fmt::format(
            "{} on {} ({}): success {}/{} = {:.2f} [{:.2f}, {:.2f}] (ground truth: the simulator)\n", args.policy,
            args.task, sim::engine_name(*engine), successes, args.episodes, *rate.value, rate.low, rate.high);
        for (const auto& [outcome, count] : outcomes) std::cout << fmt::format("  {:<16} {}\n", outcome, count);
        std::cout << fmt::format(
            "  inference {:.2f} ms median, {:.2f} ms p99 (one thread); {:.1f} ms per simulated step\n", median, p99,
            1000.0 * seconds / static_cast<double>(std::max(1L, steps)));
    }
    return exit_success;
}

}  // namespace

void add_policy_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("policy", "The learned visuomotor policy: train, evaluate, describe");
    command->require_subcommand(1);

    auto train = std::make_shared<TrainArgs>();
    auto* t = command->add_subcommand("train", "Behaviour cloning from a zarr ReplayBuffer to a TorchScript policy");
    t->add_option("--data", train->data,
                  "ReplayBuffers (`armada export --format zarr`, `armada sim demos --zarr`); several are "
                  "trained on together, in order")
        ->required();
    t->add_option("--output", train->output, "TorchScript file to write (.pt)")->required();
    t->add_option("--init", train->init, "Fine-tune from this policy's weights (its shape and normalisation)");
    t->add_option("--task", train->task, "Task name saved with the policy")->capture_default_str();
    t->add_option("--version", train->version, "Policy version saved with the policy")->capture_default_str();
    t->add_option("--embedding-dim", train->shape.embedding_dim, "Latent size (FLOAT's embedding)")
        ->check(CLI::Range(8, 1024))
        ->capture_default_str();
    t->add_option("--horizon", train->shape.horizon, "Actions per predicted chunk")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    t->add_option("--image-size", train->shape.image_size, "Images are pooled to this size")
        ->check(CLI::Range(16, 256))
        ->capture_default_str();
    t->add_option("--channels", train->shape.channels, "CNN width")->check(CLI::Range(4, 256))->capture_default_str();
    t->add_option("--modes", train->shape.modes, "Mixture components")->check(CLI::Range(1, 32))->capture_default_str();
    t->add_option("--epochs", train->training.epochs, "Passes over the data")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    t->add_option("--batch-size", train->training.batch_size, "Rows per step")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    t->add_option("--learning-rate", train->training.learning_rate, "AdamW's (cosine decay)")
        ->check(CLI::Range(1e-7, 1.0))
        ->capture_default_str();
    t->add_option("--seed", train->training.seed, "Weights, shuffling and augmentation")->capture_default_str();
    t->add_option("--threads", train->training.threads, "LibTorch threads (0: every core)")->check(CLI::Range(0, 256));
    t->add_flag("--json", train->json, "Print the summary as JSON");
    t->callback([&run, train] { run = [train] { return run_train(*train); }; });

    auto info = std::make_shared<InfoArgs>();
    auto* i = command->add_subcommand("info", "A policy file's shape, training and lineage");
    i->add_option("policy", info->policy, "TorchScript policy file")->required();
    i->add_flag("--json", info->json, "Print as JSON");
    i->callback([&run, info] { run = [info] { return run_info(*info); }; });

    auto eval = std::make_shared<EvalArgs>();
    auto* e = command->add_subcommand("eval", "Closed-loop success rate in the simulation, and inference time");
    e->add_option("--policy", eval->policy, "TorchScript policy file")->required();
    e->add_option("--task", eval->task, "pick_place, push or drawer (drawer: the mujoco engine)")
        ->required()
        ->check(CLI::IsMember(sim::task_names()));
    e->add_option("--engine", eval->engine, "mujoco or planar (default: the engine the policy was trained in)")
        ->check(CLI::IsMember(armada::choice_names(sim::engines)));
    e->add_option("--episodes", eval->episodes, "Rollouts")->check(CLI::Range(1, 100000))->capture_default_str();
    e->add_option("--seed", eval->seed, "First rollout's scene seed")->capture_default_str();
    e->add_option("--max-steps", eval->max_steps, "Episode cap (default: the task's 160)")->check(CLI::Range(1, 10000));
    e->add_flag("--failures", eval->failures, "Add the standard injected failure mix (docs/sim.md)");
    e->add_flag("--json", eval->json, "Print the summary as JSON");
    e->callback([&run, eval] { run = [eval] { return run_eval(*eval); }; });
}

}  // namespace armada::cli
