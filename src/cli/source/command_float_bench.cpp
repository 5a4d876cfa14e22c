// armada float bench: how a FLOAT service keeps up with a fleet. Starts
// `armada float serve` as a child process (optionally pinned to a number of
// CPUs: robots per core), feeds it K simulated robots at a control rate over
// the chosen profile, episodes in step or staggered over the episode length,
// and reports end-to-end latency (embedding stamped by the robot to index
// received back), evaluations skipped and, calibrated so that every episode
// crosses the threshold, alert latency (the crossing step's embedding sent to
// its FailureAlert received), against the baseline measured in the same run:
// the same evaluations offline, compute only.

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <sched.h>

#include <algorithm>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <vector>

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
    bool stagger = false;    // robot r starts at step r L / K; episodes back to back for 2 L steps
    double alert_at = 0.0;   // calibrate so episodes cross at this fraction of L; 0: uncalibrated
    int service_cpus = 0;    // pin the service to CPUs 0..n-1 (and the feeder off them); 0: no pinning
    std::vector<int> sweep;  // run once per fleet size; report the largest that keeps up
    bool json = false;
};

// The service inherits its CPUs at spawn: pin this process to the service's
// set for the spawn, then move it to the others.
cpu_set_t first_cpus(int count, bool complement) {
    cpu_set_t set;
    CPU_ZERO(&set);
    const int total = static_cast<int>(std::thread::hardware_concurrency());
    for (int c = 0; c < total; ++c) {
        if ((c < count) != complement) {
            CPU_SET(c, &set);
        }
    }
    if (CPU_COUNT(&set) == 0) {
        CPU_SET(0, &set);
    }
    return set;
}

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
    nlohmann::json summary() const {
        return {{"p50", percentile(50)}, {"p99", percentile(99)}, {"max", percentile(100)}};
    }
};

// One run at args.robots: fills `out`, returns the exit code.
int measure(const BenchArgs& args, nlohmann::json& out) {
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
    std::vector<double> offline_index;
    for (Eigen::Index t = 0; t < rollout.rows(); ++t) {
        auto decision = offline.step({fc::embedding_row(rollout, t), std::nullopt});
        if (!decision) {
            spdlog::error("{}", decision.error().message);
            return exit_runtime_failure;
        }
        compute.ms.push_back((*decision)->reading.seconds * 1e3);
        offline_index.push_back((*decision)->reading.index);
    }
    // Calibrated: one successful episode whose final index sits between the
    // offline run's indices just before and at the chosen step, delta 0, so
    // the threshold is that value and the offline run crosses there.
    std::optional<double> threshold;
    int expected_alert_step = 0;
    if (args.alert_at > 0.0) {
        const int s = std::clamp(static_cast<int>(args.alert_at * args.length), 2, args.length);
        threshold =
            0.5 * (offline_index[static_cast<std::size_t>(s - 2)] + offline_index[static_cast<std::size_t>(s - 1)]);
        for (std::size_t t = 0; t < offline_index.size() && expected_alert_step == 0; ++t) {
            if (offline_index[t] > *threshold) expected_alert_step = static_cast<int>(t) + 1;
        }
        fc::CalibrationStore store;
        fc::Calibration& calibration = store.get({"bench", "v1", "float"}, 0.0);
        calibration.set_successes({*threshold});
        if (auto saved = store.save((dir / "calibration.yaml").string()); !saved) {
            spdlog::error("{}", saved.error().message);
            return exit_runtime_failure;
        }
    }

    const auto config = dir / "float.yaml";
    std::ofstream(config) << fmt::format(
        "workers: {}\ndds: {{domain_id: {}, profile: {}}}\nlog: {{level: warn}}\n"
        "calibration: {{state_file: {}}}\nlibraries:\n  - {{task: bench, policy_version: v1, path: {}}}\n",
        args.workers, args.domain_id, args.profile, (dir / "calibration.yaml").string(), (dir / "experts").string());
    if (args.service_cpus > 0) {
        const cpu_set_t service = first_cpus(args.service_cpus, false);
        (void)sched_setaffinity(0, sizeof(service), &service);
    }
    auto child = spawn_process(self_executable(), {"float", "serve", "--config", config.string()});
    if (args.service_cpus > 0) {
        const cpu_set_t feeder = first_cpus(args.service_cpus, true);
        (void)sched_setaffinity(0, sizeof(feeder), &feeder);
    }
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
    Latencies alert_latency;
    std::map<std::string, std::int64_t> sent_ns;  // "robot/episode/step" -> when its embedding went out
    std::map<std::string, unsigned> last_step;    // "robot/episode" -> the newest step indexed
    std::map<std::string, unsigned> last_sent;    // "robot/episode" -> the newest step sent
    std::uint64_t skipped = 0;
    std::uint64_t cut_short = 0;
    // One step of another robot first: the library loads on first use, and
    // the samples queued meanwhile would count as skips of a cold start.
    const std::string warmup_robot = "bench_warmup";
    // Step `number` (from 1) of the rollout, as robot `robot` publishes it.
    const auto sample_of = [&](const std::string& robot, std::uint32_t episode, int number, std::int64_t stamp) {
        msg::PolicyEmbedding sample;
        sample.robot_id(robot);
        msg::EpisodeRef ref;
        ref.task("bench");
        ref.policy_version("v1");
        ref.episode(episode);
        sample.episode(ref);
        sample.step(static_cast<std::uint32_t>(number));
        sample.stamp_ns(stamp);
        const auto row = fc::embedding_row(rollout, number - 1);
        sample.embedding(std::vector<float>(row.begin(), row.end()));
        return sample;
    };
    bool warmed_up = false;
    int alerts_on_expected_step = 0;
    const auto episode_key = [](const std::string& robot, std::uint32_t episode) {
        return fmt::format("{}/{}", robot, episode);
    };
    dds::ReaderOptions<msg::FloatIndex> options;
    options.on_sample = [&](const msg::FloatIndex& index, const eprosima::fastdds::dds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        const double ms =
            static_cast<double>(now_ns() - index.stamp_ns()) / 1e6 + static_cast<double>(index.latency_us()) / 1e3;
        std::lock_guard lock(mutex);
        if (index.robot_id() == warmup_robot) {
            warmed_up = true;
            changed.notify_all();
            return;
        }
        end_to_end.ms.push_back(ms);
        auto& last = last_step[episode_key(index.robot_id().to_string(), index.episode().episode())];
        last = std::max(last, index.step());
        skipped = std::max<std::uint64_t>(skipped, index.skipped_evaluations());
        cut_short += index.out_of_time() ? 1 : 0;
        changed.notify_all();
    };
    dds::ReaderOptions<msg::FailureAlert> alert_options;
    alert_options.on_sample = [&](const msg::FailureAlert& alert, const eprosima::fastdds::dds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        const std::int64_t received = now_ns();
        std::lock_guard lock(mutex);
        const auto sent = sent_ns.find(
            fmt::format("{}/{}", episode_key(alert.robot_id().to_string(), alert.episode().episode()), alert.step()));
        if (sent != sent_ns.end()) {
            alert_latency.ms.push_back(static_cast<double>(received - sent->second) / 1e6);
        }
        alerts_on_expected_step += static_cast<int>(alert.step()) == expected_alert_step ? 1 : 0;
    };
    auto indices = participant.value()->create_reader<msg::FloatIndex>(std::move(options));
    auto alerts = participant.value()->create_reader<msg::FailureAlert>(std::move(alert_options));
    auto embeddings = participant.value()->create_writer<msg::PolicyEmbedding>();
    if (!indices || !alerts || !embeddings) {
        spdlog::error("{}", (!indices ? indices.error() : !alerts ? alerts.error() : embeddings.error()).message);
        cleanup();
        return exit_runtime_failure;
    }
    if (!embeddings->wait_for_matched(1, std::chrono::seconds(30)) ||
        !indices->wait_for_matched(1, std::chrono::seconds(30))) {
        spdlog::error("the FLOAT service did not come up within 30 s");
        cleanup();
        return exit_runtime_failure;
    }

    {
        (void)embeddings->write(sample_of(warmup_robot, 1, 1, now_ns()));
        std::unique_lock lock(mutex);
        if (!changed.wait_for(lock, std::chrono::seconds(30), [&] { return warmed_up; })) {
            lock.unlock();
            spdlog::error("the FLOAT service did not evaluate a first step within 30 s");
            cleanup();
            return exit_runtime_failure;
        }
    }
    Shutdown::install();
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / args.rate_hz));
    // Robot r's episodes run back to back from tick start[r]; in step, every
    // robot starts at 0 and runs one episode; staggered, robot r starts at
    // r L / K and the run lasts 2 L ticks, so every t0 is under way at once.
    const int ticks = args.stagger ? 2 * args.length : args.length;
    std::vector<int> start(static_cast<std::size_t>(args.robots), 0);
    if (args.stagger) {
        for (int r = 0; r < args.robots; ++r) start[static_cast<std::size_t>(r)] = r * args.length / args.robots;
    }
    std::size_t offered = 0;
    auto next = std::chrono::steady_clock::now();
    {
        Progress progress("tick", ticks);
        for (int k = 0; k < ticks && !Shutdown::requested(); ++k) {
            for (int r = 0; r < args.robots; ++r) {
                const int since = k - start[static_cast<std::size_t>(r)];
                if (since < 0) continue;
                const auto episode = static_cast<std::uint32_t>(since / args.length + 1);
                const int t = since % args.length;
                const std::string robot = fmt::format("bench_{}", r);
                const std::int64_t stamp = now_ns();
                const msg::PolicyEmbedding sample = sample_of(robot, episode, t + 1, stamp);
                {
                    std::lock_guard lock(mutex);
                    sent_ns[fmt::format("{}/{}", episode_key(robot, episode), t + 1)] = stamp;
                    last_sent[episode_key(robot, episode)] = static_cast<unsigned>(t + 1);
                }
                (void)embeddings->write(sample);
                ++offered;
            }
            progress.update(k + 1);
            next += period;
            std::this_thread::sleep_until(next);
        }
    }
    bool complete = false;
    {
        std::unique_lock lock(mutex);
        complete = changed.wait_for(lock, std::chrono::seconds(60), [&] {
            return std::all_of(last_sent.begin(), last_sent.end(), [&](const auto& entry) {
                const auto got = last_step.find(entry.first);
                return got != last_step.end() && got->second == entry.second;
            });
        });
    }
    cleanup();
    std::lock_guard lock(mutex);
    const double budget_ms = 1e3 / args.rate_hz;
    std::size_t crossing_episodes = 0;  // episodes that reached the crossing step
    for (const auto& [episode, newest] : last_sent) {
        crossing_episodes += threshold && static_cast<int>(newest) >= expected_alert_step ? 1 : 0;
    }
    // The bar: every index within one control period at p99, none skipped.
    const bool keeps_up = complete && skipped == 0 && end_to_end.percentile(99) <= budget_ms;
    out = {{"robots", args.robots},
           {"rate_hz", args.rate_hz},
           {"staggered", args.stagger},
           {"service_cpus", args.service_cpus},
           {"experts", args.experts},
           {"length", args.length},
           {"dimension", args.dimension},
           {"workers", args.workers},
           {"profile", args.profile},
           {"complete", complete},
           {"offline_compute_ms", compute.summary()},
           {"end_to_end_ms", end_to_end.summary()},
           {"indices_received", end_to_end.ms.size()},
           {"steps_offered", offered},
           {"max_skipped_in_an_episode", skipped},
           {"indices_cut_short", cut_short},
           {"keeps_up", keeps_up},
           {"p50_ratio_to_offline",
            compute.percentile(50) > 0 ? end_to_end.percentile(50) / compute.percentile(50) : 0.0}};
    if (threshold) {
        out["alerts"] = {{"threshold", *threshold},
                         {"expected_step", expected_alert_step},
                         {"episodes_reaching_it", crossing_episodes},
                         {"received", alert_latency.ms.size()},
                         {"on_expected_step", alerts_on_expected_step},
                         {"latency_ms", alert_latency.summary()}};
    }
    return complete ? exit_success : exit_runtime_failure;
}

void print_run(const nlohmann::json& r) {
    const auto ms = [&](const char* what, const char* q) { return r[what][q].get<double>(); };
    const int cpus = r["service_cpus"].get<int>();
    std::cout << fmt::format(
        "{} robots at {} Hz (budget {:.1f} ms/step){}, N={} L={} d={}, {} workers{}, profile {}\n"
        "offline compute per step:  p50 {:.2f} ms  p99 {:.2f} ms  max {:.2f} ms\n"
        "service end to end:        p50 {:.2f} ms  p99 {:.2f} ms  max {:.2f} ms  ({:.1f}x offline p50)\n"
        "indices received {} of {} steps offered; at most {} skipped in an episode{}\n"
        "{}; {} indices cut short by the time budget\n",
        r["robots"].get<int>(), r["rate_hz"].get<double>(), 1e3 / r["rate_hz"].get<double>(),
        r["staggered"].get<bool>() ? ", staggered" : "", r["experts"].get<int>(), r["length"].get<int>(),
        r["dimension"].get<int>(), r["workers"].get<int>(), cpus > 0 ? fmt::format(" on {} CPU(s)", cpus) : "",
        r["profile"].get<std::string>(), ms("offline_compute_ms", "p50"), ms("offline_compute_ms", "p99"),
        ms("offline_compute_ms", "max"), ms("end_to_end_ms", "p50"), ms("end_to_end_ms", "p99"),
        ms("end_to_end_ms", "max"), r["p50_ratio_to_offline"].get<double>(), r["indices_received"].get<std::size_t>(),
        r["steps_offered"].get<std::size_t>(), r["max_skipped_in_an_episode"].get<std::uint64_t>(),
        r["complete"].get<bool>() ? "" : " (INCOMPLETE: not every final step came back)",
        r["keeps_up"].get<bool>() ? "keeps up (p99 within one control period, nothing skipped)"
                                  : "does NOT keep up (p99 over one control period, or skips)",
        r["indices_cut_short"].get<std::uint64_t>());
    if (r.contains("alerts")) {
        const auto& a = r["alerts"];
        std::cout << fmt::format(
            "alerts: {} of {} episodes that reached step {} ({} on that step); latency p50 {:.2f} ms  p99 {:.2f} ms  "
            "max {:.2f} ms\n",
            a["received"].get<std::size_t>(), a["episodes_reaching_it"].get<std::size_t>(),
            a["expected_step"].get<int>(), a["on_expected_step"].get<int>(), a["latency_ms"]["p50"].get<double>(),
            a["latency_ms"]["p99"].get<double>(), a["latency_ms"]["max"].get<double>());
    }
}

// One run, or (--sweep) one per fleet size with the largest that keeps up.
int run_bench(const BenchArgs& args) {
    std::vector<int> sizes = args.sweep.empty() ? std::vector<int>{args.robots} : args.sweep;
    nlohmann::json runs = nlohmann::json::array();
    int largest_keeping_up = 0;
    for (int robots : sizes) {
        BenchArgs one = args;
        one.robots = robots;
        nlohmann::json out;
        const int code = measure(one, out);
        if (code != exit_success && out.empty()) {
            return code;
        }
        if (!args.json) {
            print_run(out);
        }
        if (out["keeps_up"].get<bool>()) {
            largest_keeping_up = std::max(largest_keeping_up, robots);
        }
        runs.push_back(std::move(out));
        if (Shutdown::requested()) {
            break;
        }
    }
    if (args.sweep.empty()) {
        if (args.json) std::cout << runs[0].dump(2) << '\n';
        return runs[0]["complete"].get<bool>() ? exit_success : exit_runtime_failure;
    }
    const std::string per = args.service_cpus > 0 ? fmt::format("on {} CPU(s)", args.service_cpus) : "on this host";
    if (args.json) {
        std::cout << nlohmann::json{{"runs", runs}, {"largest_fleet_keeping_up", largest_keeping_up}}.dump(2) << '\n';
    } else {
        std::cout << fmt::format("largest fleet the service kept up with {} at {} Hz: {} robots (of {})\n", per,
                                 args.rate_hz, largest_keeping_up, fmt::join(sizes, ", "));
    }
    return exit_success;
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
    bench->add_flag("--stagger", args->stagger,
                    "Stagger the robots' episodes over L (robot r starts at step r L / K) for 2 L steps");
    bench
        ->add_option("--alert-at", args->alert_at,
                     "Calibrate the service so every episode crosses the threshold at this fraction of L, and "
                     "measure alert latency (0: uncalibrated, no alerts)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    bench
        ->add_option("--service-cpus", args->service_cpus,
                     "Pin the service to this many CPUs (robots per core), the feeder to the others; 0: no pinning")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    bench
        ->add_option("--sweep", args->sweep,
                     "Run once per fleet size (e.g. --sweep 2,4,6,8) and report the largest that keeps up: p99 "
                     "within one control period, nothing skipped")
        ->delimiter(',')
        ->check(CLI::Range(1, 128));
    bench->add_flag("--json", args->json, "Print the result as JSON");
    bench->callback([&run, args] { run = [args] { return run_bench(*args); }; });
}

}  // namespace armada::cli
