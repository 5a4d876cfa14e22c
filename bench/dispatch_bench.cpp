// Dispatcher latency: request published -> assignment offer received by the
// robot, with R robots and K operators (all simulated, operators release at
// once), the dispatcher a separate process (`armada dispatch`). Beside it, in
// the same run, the bare Fast DDS one-way latency of an InterventionRequest
// between two participants. Every request must be activated exactly once.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/logging.hpp"
#include "armada/common/process.hpp"
#include "armada/common/statistics.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "armada/fleet/robot_queue_agent.hpp"

namespace {

namespace msg = armada::msg;

using armada::percentile;

// One-way latency of the request sample, writer and reader in separate participants.
std::vector<double> bare_latency(int domain, int samples) {
    auto a = armada::dds::Participant::create({domain, "loopback", "bench bare writer"});
    auto b = armada::dds::Participant::create({domain, "loopback", "bench bare reader"});
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<double> ms;
    armada::dds::ReaderOptions<msg::InterventionRequest> options;
    options.on_sample = [&](const msg::InterventionRequest& r, const eprosima::fastdds::dds::SampleInfo& info) {
        if (info.valid_data && r.robot_id() == "bare") {
            std::lock_guard lock(mutex);
            ms.push_back(static_cast<double>(armada::now_ns() - r.enqueued_ns()) / 1e6);
            changed.notify_all();
        }
    };
    auto reader = b.value()->create_reader<msg::InterventionRequest>(std::move(options));
    auto writer = a.value()->create_writer<msg::InterventionRequest>();
    if (!reader || !writer || !writer->wait_for_matched(1, std::chrono::seconds(20))) {
        return {};
    }
    for (int i = 0; i < samples; ++i) {
        msg::InterventionRequest r;
        r.robot_id("bare");
        r.request_id(fmt::format("bare-{}", i));
        r.enqueued_ns(armada::now_ns());
        (void)writer->write(r);
        std::unique_lock lock(mutex);
        changed.wait_for(lock, std::chrono::seconds(1), [&] { return ms.size() > static_cast<std::size_t>(i); });
    }
    return ms;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"dispatch_bench: request published -> assignment offered, against bare Fast DDS"};
    int robots = 100;
    int operators = 10;
    int requests = 10000;
    double rate = 200.0;
    int domain = 43;
    bool json = false;
    app.add_option("--robots", robots)->capture_default_str();
    app.add_option("--operators", operators)->capture_default_str();
    app.add_option("--requests", requests, "Requests in total")->capture_default_str();
    app.add_option("--rate", rate, "Requests per second, all robots together")->capture_default_str();
    app.add_option("--domain", domain)->capture_default_str();
    app.add_flag("--json", json);
    CLI11_PARSE(app, argc, argv);
    armada::logging::init({"dispatch_bench", "", spdlog::level::warn});

    const auto bare = bare_latency(domain, 1000);
    auto dispatcher = armada::spawn_process(
        ARMADA_BINARY, {"dispatch", "--domain", std::to_string(domain), "--profile", "loopback", "--id", "bench"});
    if (!dispatcher) {
        spdlog::error("{}", dispatcher.error().message);
        return 1;
    }
    std::vector<std::unique_ptr<armada::fleet::OperatorAgent>> ops;
    for (int k = 0; k < operators; ++k) {
        armada::fleet::OperatorAgentOptions o;
        o.operator_id = fmt::format("op{:02}", k);
        o.domain_id = domain;
        auto* slot = &ops;
        const std::size_t index = ops.size();
        o.on_session_start = [slot, index](const msg::Assignment&) {
            (void)(*slot)[index]->release(msg::VERDICT_SUCCESS);
        };
        auto agent = armada::fleet::OperatorAgent::start(o);
        if (!agent) {
            spdlog::error("{}", agent.error().message);
            return 1;
        }
        ops.push_back(std::move(agent).value());
    }
    auto fleet = armada::dds::Participant::create({domain, "loopback", "bench robots"});
    std::mutex mutex;
    std::condition_variable changed;
    std::map<std::string, std::int64_t> requested_at;     // request id -> when
    std::map<std::string, std::set<std::string>> active;  // request id -> assignment ids
    std::vector<double> offer_ms;
    std::set<int> idle_robots;
    std::vector<std::unique_ptr<armada::fleet::RobotQueueAgent>> agents;
    armada::dds::ReaderOptions<msg::Assignment> watch;
    watch.on_sample = [&](const msg::Assignment& a, const eprosima::fastdds::dds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        std::lock_guard lock(mutex);
        const auto found = requested_at.find(a.request_id().to_string());
        if (a.state() == msg::ASSIGNMENT_OFFERED && found != requested_at.end() && found->second > 0) {
            offer_ms.push_back(static_cast<double>(armada::now_ns() - found->second) / 1e6);
            found->second = 0;  // the first offer counts
        }
        if (a.state() == msg::ASSIGNMENT_ACTIVE) {
            active[a.request_id().to_string()].insert(a.assignment_id().to_string());
        }
    };
    auto watcher = fleet.value()->create_reader<msg::Assignment>(std::move(watch));
    for (int r = 0; r < robots; ++r) {
        armada::fleet::RobotQueueAgentOptions o;
        o.robot_id = fmt::format("robot_{:03}", r);
        o.on_released = [&, r](const msg::Assignment&) {
            {
                std::lock_guard lock(mutex);
                idle_robots.insert(r);
            }
            changed.notify_all();
        };
        agents.push_back(std::move(armada::fleet::RobotQueueAgent::start(fleet.value(), o)).value());
        idle_robots.insert(r);
    }
    // Discovery and the dispatcher's recovery window.
    std::this_thread::sleep_for(std::chrono::seconds(3));
    const auto period =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
    auto next = std::chrono::steady_clock::now();
    std::mt19937 rng(1);
    int sent = 0;
    while (sent < requests) {
        int robot = -1;
        {
            std::unique_lock lock(mutex);
            changed.wait_for(lock, std::chrono::seconds(5), [&] { return !idle_robots.empty(); });
            if (idle_robots.empty()) {
                break;  // stuck: reported below
            }
            auto it = idle_robots.begin();
            std::advance(it, std::uniform_int_distribution<std::size_t>(0, idle_robots.size() - 1)(rng));
            robot = *it;
            idle_robots.erase(it);
        }
        armada::fleet::RequestSpec spec;
        spec.episode.task("pick_place");
        spec.episode.policy_version("v1");
        spec.episode.episode(static_cast<std::uint32_t>(sent + 1));
        spec.index = 1.1;
        spec.threshold = 1.0;
        const std::int64_t t = armada::now_ns();
        auto id = agents[static_cast<std::size_t>(robot)]->request(spec);
        {
            std::lock_guard lock(mutex);
            requested_at[id.value()] = t;
        }
        ++sent;
        next += period;
        std::this_thread::sleep_until(next);
    }
    {
        std::unique_lock lock(mutex);
        changed.wait_for(lock, std::chrono::seconds(30),
                         [&] { return idle_robots.size() == static_cast<std::size_t>(robots); });
    }
    agents.clear();
    ops.clear();
    armada::terminate_and_wait(dispatcher.value());
    std::lock_guard lock(mutex);
    std::size_t lost = 0;
    std::size_t doubled = 0;
    for (const auto& [id, at] : requested_at) {
        const auto found = active.find(id);
        if (found == active.end()) {
            ++lost;
        } else if (found->second.size() > 1) {
            ++doubled;
        }
    }
    nlohmann::json out{
        {"robots", robots},
        {"operators", operators},
        {"requests", sent},
        {"rate_per_s", rate},
        {"lost", lost},
        {"doubled", doubled},
        {"bare_one_way_ms", {{"p50", percentile(bare, 50)}, {"p99", percentile(bare, 99)}}},
        {"request_to_offer_ms",
         {{"p50", percentile(offer_ms, 50)}, {"p99", percentile(offer_ms, 99)}, {"max", percentile(offer_ms, 100)}}}};
    if (json) {
        std::cout << out.dump(2) << '\n';
    } else {
        std::cout << fmt::format(
            "{} robots, {} operators, {} requests at {}/s\n"
            "bare Fast DDS one way:        p50 {:.3f} ms  p99 {:.3f} ms\n"
            "request -> assignment offer:  p50 {:.3f} ms  p99 {:.3f} ms  max {:.3f} ms\n"
            "lost {}, doubled {}\n",
            robots, operators, sent, rate, percentile(bare, 50), percentile(bare, 99), percentile(offer_ms, 50),
            percentile(offer_ms, 99), percentile(offer_ms, 100), lost, doubled);
    }
    return lost == 0 && doubled == 0 ? 0 : 1;
}
