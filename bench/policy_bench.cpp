// The learned visuomotor policy's budgets on this machine: scripted
// demonstrations written as a zarr ReplayBuffer, the default policy trained
// on them (wall time), inference per step (encode + decode, one thread)
// against the two things it replaces measured in the same run (the
// random-feature encoder and a nearest-neighbour action over the same
// demonstrations), and closed-loop success of both policies on the same
// scenes against the simulator's ground truth.

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "armada/common/estimate.hpp"
#include "armada/common/statistics.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/policy/training.hpp"
#include "armada/sim/episodes.hpp"

namespace {

using namespace armada;
using Clock = std::chrono::steady_clock;

// The figures in docs/benchmarks.md are the planar world's (the policy's cost, not the simulator's).
constexpr auto engine = sim::Engine::planar;

double since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Latency {
    double median_ms, p99_ms;
};

template <class F>
Latency time_steps(const sim::Task task, std::uint32_t seed, int steps, F&& step) {
    std::vector<double> ms;
    sim::World world(task, seed, {}, engine);
    sim::ScriptedExpert expert({}, seed);
    for (int t = 0; t < steps; ++t) {
        const auto start = Clock::now();
        step(world.state());
        ms.push_back(1000.0 * since(start));
        world.step(expert.act(world.state()));
        if (world.success()) world = sim::World(task, seed + static_cast<std::uint32_t>(t), {}, engine);
    }
    return {percentile(ms, 50.0), percentile(ms, 99.0)};
}

nlohmann::json success_of(sim::ImitationPolicy& policy, sim::Task task, int episodes, const sim::Encoder& encoder) {
    int successes = 0;
    for (int n = 0; n < episodes; ++n) {
        const std::uint32_t seed = 20000 + static_cast<std::uint32_t>(n);
        policy.reseed(seed);
        successes +=
            sim::run_policy_episode(task, seed, policy, {}, encoder, sim::default_max_steps(task), {}, engine).success
                ? 1
                : 0;
    }
    return to_json(wilson(successes, episodes));
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"The learned policy's training time, inference latency and success rate"};
    std::string task_name = "pick_place";
    int demos = 200, epochs = 30, episodes = 50, threads = 0;
    std::string work = "policy-bench";
    app.add_option("--task", task_name, "pick_place or push")->capture_default_str();
    app.add_option("--demos", demos, "Scripted demonstrations to train on")->capture_default_str();
    app.add_option("--epochs", epochs, "Training epochs")->capture_default_str();
    app.add_option("--episodes", episodes, "Closed-loop rollouts per policy")->capture_default_str();
    app.add_option("--threads", threads, "Training threads (0: every core)")->capture_default_str();
    app.add_option("--work", work, "Folder for the ReplayBuffer and the policy")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    const auto task = sim::parse_task(task_name);
    if (!task) {
        std::cerr << task.error().message << '\n';
        return 2;
    }
    std::filesystem::create_directories(work);
    const sim::Encoder encoder(64);

    auto start = Clock::now();
    std::vector<sim::EpisodeRecord> records;
    std::vector<sim::Demonstration> demonstrations;
    for (int n = 0; n < demos; ++n) {
        auto record = sim::run_expert_episode(*task, 1 + static_cast<std::uint32_t>(n), encoder,
                                              sim::default_max_steps(*task), engine);
        if (record.success) demonstrations.push_back(record.demonstration);
        records.push_back(std::move(record));
    }
    const std::string zarr_path = work + "/demos.zarr";
    auto written = sim::write_demonstrations_zarr(records, zarr_path);
    if (!written) {
        std::cerr << written.error().message << '\n';
        return 1;
    }
    const double demos_s = since(start);

    auto data = zarr::read_replay_buffer(zarr_path);
    if (!data) {
        std::cerr << data.error().message << '\n';
        return 1;
    }
    auto model = policy::VisuomotorPolicy::create({}, policy::normalisation_of(*data), 1);
    if (!model) {
        std::cerr << model.error().message << '\n';
        return 1;
    }
    policy::TrainingOptions options;
    options.epochs = epochs;
    options.threads = threads;
    options.progress = [](int done, int total, double loss) {
        std::cerr << fmt::format("\repoch {}/{} loss {:.3f}   ", done, total, loss) << std::flush;
    };
    auto report = policy::train(*model, *data, options);
    std::cerr << '\n';
    if (!report) {
        std::cerr << report.error().message << '\n';
        return 1;
    }
    if (auto saved = model->save(work + "/policy.pt"); !saved) {
        std::cerr << saved.error().message << '\n';
        return 1;
    }

    policy::set_threads(1);
    policy::LearnedSimPolicy learned(model.value(), 1);
    sim::NearestNeighbourPolicy nearest(demonstrations, 1);
    constexpr int steps = 300;
    const Latency learned_ms = time_steps(*task, 7, steps, [&](const sim::SceneState& s) {
        const auto images = sim::render(s);
        auto latent = model->encode({images.side, images.wrist, policy::proprio_of(s)});
        if (latent) (void)model->decode(*latent);
    });
    const Latency encoder_ms =
        time_steps(*task, 7, steps, [&](const sim::SceneState& s) { (void)encoder.encode(sim::render(s), s); });
    std::mt19937 rng(3);
    const Latency nearest_ms =
        time_steps(*task, 7, steps, [&](const sim::SceneState& s) { (void)nearest.sample_chunks(s, 0, 1, 8, rng); });
    const auto learned_success = success_of(learned, *task, episodes, encoder);
    const auto nearest_success = success_of(nearest, *task, episodes, encoder);

    const nlohmann::json out{
        {"task", task_name},
        {"demonstrations", demos},
        {"rows", report->rows},
        {"demos_and_replay_buffer_s", demos_s},
        {"training", report->to_json()},
        {"inference_ms",
         {{"learned_encode_decode", {{"median", learned_ms.median_ms}, {"p99", learned_ms.p99_ms}}},
          {"random_feature_encoder", {{"median", encoder_ms.median_ms}, {"p99", encoder_ms.p99_ms}}},
          {"nearest_neighbour_chunk", {{"median", nearest_ms.median_ms}, {"p99", nearest_ms.p99_ms}}},
          {"learned_over_encoder_plus_nearest", learned_ms.median_ms / (encoder_ms.median_ms + nearest_ms.median_ms)}}},
        {"success_rate",
         {{"episodes", episodes}, {"learned", learned_success}, {"nearest_neighbour", nearest_success}}}};
    std::cout << out.dump(2) << '\n';
    return 0;
}
