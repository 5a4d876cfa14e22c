// FLOAT's transport loop, measured: a "robot" process writes a PolicyEmbedding,
// an "echo" process answers each with a FloatIndex of the same step, and the
// robot times the round trip. Run over the loopback profile (SHM + UDP) and,
// as the baseline in the same run, over UDP-only loopback; with --sources,
// the readers' check of each sample's sender (SourceGuard) against the same
// loopback without it.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <condition_variable>
#include <iostream>
#include <mutex>

#include "armada/common/logging.hpp"
#include "armada/common/process.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/dds/example_samples.hpp"
#include "armada/dds/participant.hpp"

namespace {

namespace msg = armada::msg;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

int run_echo(int domain, const std::string& profile, bool check_sources) {
    armada::Shutdown::install();
    auto participant = armada::dds::Participant::create(
        {.domain_id = domain, .profile = profile, .name = "bench-echo", .check_sources = check_sources});
    if (!participant) {
        spdlog::error("{}", participant.error().message);
        return 1;
    }
    auto writer = participant.value()->create_writer<msg::FloatIndex>();
    if (!writer) {
        spdlog::error("{}", writer.error().message);
        return 1;
    }
    armada::dds::ReaderOptions<msg::PolicyEmbedding> options;
    auto* out = &writer.value();
    options.on_sample = [out](const msg::PolicyEmbedding& embedding, const fdds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        msg::FloatIndex index;
        index.robot_id(embedding.robot_id());
        index.step(embedding.step());
        index.index(static_cast<double>(embedding.embedding().size()));
        (void)out->write(index);
    };
    auto reader = participant.value()->create_reader<msg::PolicyEmbedding>(std::move(options));
    if (!reader) {
        spdlog::error("{}", reader.error().message);
        return 1;
    }
    armada::Shutdown::wait_for(10min);
    return 0;
}

struct Stats {
    double median_us = 0;
    double p99_us = 0;
    double mean_us = 0;
};

Stats summarize(std::vector<double> samples) {
    std::sort(samples.begin(), samples.end());
    Stats stats;
    stats.median_us = samples[samples.size() / 2];
    stats.p99_us = samples[std::min(samples.size() - 1, samples.size() * 99 / 100)];
    double sum = 0;
    for (double value : samples) {
        sum += value;
    }
    stats.mean_us = sum / static_cast<double>(samples.size());
    return stats;
}

// Round trips for each embedding dimension over one profile; empty on failure.
std::vector<Stats> measure(const std::string& self, int domain, const std::string& profile,
                           const std::vector<int>& dims, int samples, bool check_sources = true) {
    std::vector<std::string> echo_args{"--echo", "--domain", std::to_string(domain), "--profile", profile};
    if (!check_sources) echo_args.push_back("--no-source-check");
    auto spawned = armada::spawn_process(self, echo_args);
    if (!spawned) {
        spdlog::error("{}", spawned.error().message);
        return {};
    }
    const pid_t echo = spawned.value();
    std::vector<Stats> results;
    {
        auto participant = armada::dds::Participant::create(
            {.domain_id = domain, .profile = profile, .name = "bench-robot", .check_sources = check_sources});
        if (!participant) {
            spdlog::error("{}", participant.error().message);
            armada::terminate_and_wait(echo);
            return {};
        }
        std::mutex mutex;
        std::condition_variable replied;
        std::uint32_t last_step = 0;
        armada::dds::ReaderOptions<msg::FloatIndex> options;
        options.on_sample = [&](const msg::FloatIndex& index, const fdds::SampleInfo& info) {
            if (!info.valid_data) {
                return;
            }
            {
                std::lock_guard lock(mutex);
                last_step = index.step();
            }
            replied.notify_all();
        };
        auto reader = participant.value()->create_reader<msg::FloatIndex>(std::move(options));
        auto writer = participant.value()->create_writer<msg::PolicyEmbedding>();
        if (!reader || !writer || !writer->wait_for_matched(1, 30s) || !reader->wait_for_matched(1, 30s)) {
            spdlog::error("the echo process did not match within 30 s");
            armada::terminate_and_wait(echo);
            return {};
        }
        std::uint32_t step = 0;
        auto embedding = armada::dds::example_sample<msg::PolicyEmbedding>(1);
        for (int dim : dims) {
            embedding.embedding(std::vector<float>(static_cast<std::size_t>(dim), 0.25F));
            std::vector<double> round_trips;
            const int warmup = samples / 10 + 10;
            for (int i = 0; i < warmup + samples; ++i) {
                embedding.step(++step);
                const auto start = Clock::now();
                if (!writer->write(embedding)) {
                    break;
                }
                std::unique_lock lock(mutex);
                if (!replied.wait_for(lock, 5s, [&] { return last_step == step; })) {
                    spdlog::error("no reply for step {} within 5 s", step);
                    break;
                }
                if (i >= warmup) {
                    round_trips.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
                }
            }
            if (round_trips.size() != static_cast<std::size_t>(samples)) {
                results.clear();
                break;
            }
            results.push_back(summarize(std::move(round_trips)));
            std::cerr << fmt::format("  {} dim {}: median {:.1f} us\n", profile, dim, results.back().median_us);
        }
    }
    armada::terminate_and_wait(echo);
    return results;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Round-trip latency of PolicyEmbedding -> FloatIndex between two processes"};
    bool echo = false;
    bool json = false;
    bool sources = false;
    bool no_source_check = false;
    int domain = 200;
    int samples = 2000;
    std::string profile = "loopback";
    app.add_flag("--echo", echo, "Run as the echo process (internal)");
    app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
    app.add_option("--profile", profile, "Profile for --echo");
    app.add_option("--samples", samples, "Round trips per embedding size")->check(CLI::Range(10, 1000000));
    app.add_flag("--json", json, "Print results as JSON");
    app.add_flag("--sources", sources,
                 "Measure the readers' sender check against loopback without it (instead of UDP against loopback)");
    app.add_flag("--no-source-check", no_source_check, "For --echo: no sender check (internal)");
    CLI11_PARSE(app, argc, argv);
    armada::logging::init({"bench", "", spdlog::level::warn});
    if (echo) {
        return run_echo(domain, profile, !no_source_check);
    }

    ::setenv("ARMADA_DDS_INSECURE", "1", 1);  // its UDP baseline profile is an XML file, which counts as networked
    const std::string self = armada::self_executable();
    const std::string baseline_profile = std::string(ARMADA_BENCH_DIR) + "/udp-loopback.xml";
    const std::vector<int> dims{64, 1024, 4096};
    std::cerr << "measuring " << samples << " round trips per size...\n";
    // The baseline first, then what is measured against it: loopback (SHM)
    // against UDP, or loopback checking senders against loopback that does not.
    const std::string base_name = sources ? "unchecked" : "udp";
    const std::string measured_name = sources ? "checked" : "loopback";
    const auto baseline = sources ? measure(self, domain, "loopback", dims, samples, false)
                                  : measure(self, domain, baseline_profile, dims, samples);
    const auto measured = measure(self, domain + 1, "loopback", dims, samples);
    if (baseline.size() != dims.size() || measured.size() != dims.size()) {
        std::cerr << "benchmark failed\n";
        return 1;
    }
    nlohmann::json out = nlohmann::json::array();
    if (!json) {
        std::cout << fmt::format("{:>6} {:>20} {:>20} {:>20} {:>20} {:>8}\n", "dim", base_name + " median us",
                                 base_name + " p99 us", measured_name + " median us", measured_name + " p99 us",
                                 "ratio");
    }
    for (std::size_t i = 0; i < dims.size(); ++i) {
        const double ratio = baseline[i].median_us / measured[i].median_us;
        if (!json) {
            std::cout << fmt::format("{:>6} {:>20.1f} {:>20.1f} {:>20.1f} {:>20.1f} {:>7.2f}x\n", dims[i],
                                     baseline[i].median_us, baseline[i].p99_us, measured[i].median_us,
                                     measured[i].p99_us, ratio);
        }
        out.push_back({{"dim", dims[i]},
                       {base_name + "_median_us", baseline[i].median_us},
                       {base_name + "_p99_us", baseline[i].p99_us},
                       {measured_name + "_median_us", measured[i].median_us},
                       {measured_name + "_p99_us", measured[i].p99_us},
                       {"speedup_median", ratio}});
    }
    if (json) {
        std::cout << out.dump(2) << '\n';
    }
    return 0;
}
