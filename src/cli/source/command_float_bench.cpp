// armada float bench: how a FLOAT service keeps up with a fleet. Starts
// `armada float serve` as a child process, feeds it K simulated robots at a
// control rate over the chosen profile, and reports end-to-end latency
// (embedding stamped by the robot to index received back) against the
// baseline measured in the same run: the same evaluations offline, compute only.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/process.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/dds/participant.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/float_core/detector_run.hpp"
#include "armada/float_core/npy.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace armada::cli {

namespace {

namespace fc = float_core;

struct BenchArgs {
    int robots = 4;
    double rate_hz = 10.0;
    int experts = 30;
    int length = 300;
    int dimension = 64;
    int workers = 2;
    int domain_id = 42;
    std::string profile = "loopback";
    bool json = false;
};

// Demonstrations: noisy copies of one smooth random walk; rollouts follow it.
fc::EmbeddingMatrix noisy_walk(const fc::EmbeddingMatrix& base, std::mt19937& rng, float noise) {
    std::normal_distribution<float> jitter(0.0F, noise);
    fc::EmbeddingMatrix out = base;
    for (Eigen::Index i = 0; i < out.size(); ++i) {
        out.data()[i] += jitter(rng);
    }
    return out;
}

struct Latencies {
    std::vector<double> ms;
    double percentile(double q) const { return ms.empty() ? 0.0 : fc::percentile(ms, q); }
};

int run_bench(const BenchArgs& args) {
    const auto dir = std::filesystem::temp_directory_path() / fmt::format("armada-float-bench-{}", getpid());
    std::filesystem::create_directories(dir / "experts");
    std::mt19937 rng(7);
    std::normal_distribution<float> step(0.0F, 0.3F);
    fc::EmbeddingMatrix base(args.length, args.dimension);
    for (int r = 0; r < args.length; ++r) {
        for (int c = 0; c < args.dimension; ++c) {
            base(r, c) = (r == 0 ? 0.0F : base(r - 1, c)) + step(rng);
        }
    }
    for (int n = 0; n < args.experts; ++n) {
        if (auto written = fc::write_npy((dir / "experts" / fmt::format("demo_{:03}.npy", n)).string(),
                                         noisy_walk(base, rng, 0.15F));
            !written) {
            spdlog::error("{}", written.error().message);
            return exit_runtime_failure;
        }
    }
    const fc::EmbeddingMatrix rollout = noisy_walk(base, rng, 0.2F);

    // Baseline: the same per-step evaluations, offline, one thread.
    auto library = fc::ExpertLibrary::load((dir / "experts").string());
    if (!library) {
        spdlog::error("{}", library.error().message);
        return exit_runtime_failure;
    }
    fc::DetectorRun offline({}, std::make_shared<const fc::ExpertLibrary>(std::move(library).value()));
    Latencies compute;
    for (Eigen::Index t = 0; t < rollout.rows(); ++t) {
        auto decision = offline.step({fc::embedding_row(rollout, t), std::nullopt});
        if (!decision) {
            spdlog::error("{}", decision.error().message);
            return exit_runtime_failure;
        }
        compute.ms.push_back((*decision)->reading.seconds * 1e3);
    }

    const auto config = dir / "float.yaml";
    std::ofstream(config) << fmt::format(
        "workers: {}\ndds: {{domain_id: {}, profile: {}}}\nlog: {{level: warn}}\n"
        "calibration: {{state_file: {}}}\nlibraries:\n  - {{task: bench, policy_version: v1, path: {}}}\n",
        args.workers, args.domain_id, args.profile, (dir / "calibration.yaml").string(), (dir / "experts").string());
    auto child = spawn_process(self_executable(), {"float", "serve", "--config", config.string()});
    if (!child) {
        spdlog::error("{}", child.error().message);
        return exit_runtime_failure;
    }
    const auto cleanup = [&] {
        terminate_and_wait(child.value());
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
    };

    auto participant = dds::Participant::create({args.domain_id, args.profile, "armada float bench"});
    if (!participant) {
        spdlog::error("{}", participant.error().message);
        cleanup();
        return exit_runtime_failure;
    }
    std::mutex mutex;
    std::condition_variable changed;
    Latencies end_to_end;
    std::map<std::string, unsigned> last_step;
    std::uint64_t skipped = 0;
    dds::ReaderOptions<msg::FloatIndex> options;
    options.on_sample = [&](const msg::FloatIndex& index, const eprosima::fastdds::dds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        const double ms =
            static_cast<double>(now_ns() - index.stamp_ns()) / 1e6 + static_cast<double>(index.latency_us()) / 1e3;
        std::lock_guard lock(mutex);
        end_to_end.ms.push_back(ms);
        auto& last = last_step[index.robot_id().to_string()];
        last = std::max(last, index.step());
        skipped = std::max<std::uint64_t>(skipped, index.skipped_evaluations());
        changed.notify_all();
    };
    auto indices = participant.value()->create_reader<msg::FloatIndex>(std::move(options));
    auto embeddings = participant.value()->create_writer<msg::PolicyEmbedding>();
    if (!indices || !embeddings) {
        spdlog::error("{}", (indices ? embeddings.error() : indices.error()).message);
        cleanup();
        return exit_runtime_failure;
    }
    if (!embeddings->wait_for_matched(1, std::chrono::seconds(30)) ||
        !indices->wait_for_matched(1, std::chrono::seconds(30))) {
        spdlog::error("the FLOAT service did not come up within 30 s");
        cleanup();
        return exit_runtime_failure;
    }

    Shutdown::install();
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / args.rate_hz));
    auto next = std::chrono::steady_clock::now();
    {
        Progress progress("step", args.length);
        for (int t = 0; t < args.length && !Shutdown::requested(); ++t) {
            for (int r = 0; r < args.robots; ++r) {
                msg::PolicyEmbedding sample;
                sample.robot_id(fmt::format("bench_{}", r));
                msg::EpisodeRef ref;
                ref.task("bench");
                ref.policy_version("v1");
                ref.episode(1);
                sample.episode(ref);
                sample.step(static_cast<std::uint32_t>(t + 1));
                sample.stamp_ns(now_ns());
                const auto row = fc::embedding_row(rollout, t);
                sample.embedding(std::vector<float>(row.begin(), row.end()));
                (void)embeddings->write(sample);
            }
            progress.update(t + 1);
            next += period;
            std::this_thread::sleep_until(next);
        }
    }
    bool complete = false;
    {
        std::unique_lock lock(mutex);
        complete = changed.wait_for(lock, std::chrono::seconds(60), [&] {
            if (last_step.size() < static_cast<std::size_t>(args.robots)) {
                return false;
            }
            return std::all_of(last_step.begin(), last_step.end(),
                               [&](const auto& entry) { return entry.second == static_cast<unsigned>(args.length); });
        });
    }
    cleanup();
    std::lock_guard lock(mutex);
    const double budget_ms = 1e3 / args.rate_hz;
    const std::size_t offered = static_cast<std::size_t>(args.robots) * static_cast<std::size_t>(args.length);
    nlohmann::json out{
        {"robots", args.robots},
        {"rate_hz", args.rate_hz},
        {"experts", args.experts},
        {"length", args.length},
        {"dimension", args.dimension},
        {"workers", args.workers},
        {"profile", args.profile},
        {"complete", complete},
        {"offline_compute_ms",
         {{"p50", compute.percentile(50)}, {"p99", compute.percentile(99)}, {"max", compute.percentile(100)}}},
        {"end_to_end_ms",
         {{"p50", end_to_end.percentile(50)}, {"p99", end_to_end.percentile(99)}, {"max", end_to_end.percentile(100)}}},
        {"indices_received", end_to_end.ms.size()},
        {"steps_offered", offered},
        {"max_skipped_in_an_episode", skipped},
        {"p50_ratio_to_offline",
         compute.percentile(50) > 0 ? end_to_end.percentile(50) / compute.percentile(50) : 0.0}};
    if (args.json) {
        std::cout << out.dump(2) << '\n';
    } else {
        std::cout << fmt::format(
            "{} robots at {} Hz (budget {:.1f} ms/step), N={} L={} d={}, {} workers, profile {}\n"
            "offline compute per step:  p50 {:.2f} ms  p99 {:.2f} ms  max {:.2f} ms\n"
            "service end to end:        p50 {:.2f} ms  p99 {:.2f} ms  max {:.2f} ms  ({:.1f}x offline p50)\n"
            "indices received {} of {} steps offered; at most {} skipped in an episode{}\n",
            args.robots, args.rate_hz, budget_ms, args.experts, args.length, args.dimension, args.workers, args.profile,
            compute.percentile(50), compute.percentile(99), compute.percentile(100), end_to_end.percentile(50),
            end_to_end.percentile(99), end_to_end.percentile(100), out["p50_ratio_to_offline"].get<double>(),
            end_to_end.ms.size(), offered, skipped, complete ? "" : " (INCOMPLETE: not every final step came back)");
    }
    return complete ? exit_success : exit_runtime_failure;
}

}  // namespace

void add_float_bench(CLI::App& parent, Run& run) {
    auto* bench = parent.add_subcommand("bench",
                                        "Measure how a FLOAT service keeps up with a simulated fleet (a child process "
                                        "over DDS), against the same evaluations offline");
    auto args = std::make_shared<BenchArgs>();
    bench->add_option("--robots", args->robots, "Robots feeding the service")
        ->check(CLI::Range(1, 128))
        ->capture_default_str();
    bench->add_option("--rate", args->rate_hz, "Control rate per robot (Hz)")
        ->check(CLI::Range(0.1, 1000.0))
        ->capture_default_str();
    bench->add_option("--experts", args->experts, "Demonstrations in the library (N)")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    bench->add_option("--length", args->length, "Steps per episode and demonstration (L)")
        ->check(CLI::Range(2, 1000))
        ->capture_default_str();
    bench->add_option("--dimension", args->dimension, "Embedding dimension (d)")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    bench->add_option("--workers", args->workers, "The service's evaluation threads")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    bench->add_option("--domain", args->domain_id, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
    bench->add_option("--profile", args->profile, "DDS profile")->capture_default_str();
    bench->add_flag("--json", args->json, "Print the result as JSON");
    bench->callback([&run, args] { run = [args] { return run_bench(*args); }; });
}

}  // namespace armada::cli
