// Simulated robots on the queue topics for the dispatcher tests: each asks
// for help, is served, and asks again after a pause, until it has been served
// --requests times. Writes what happened as JSON.
//
//   fleet_robots --domain D --robots r1,r2,... | --count N  [--requests M]
//                [--start-ms a,b,...] [--gap-ms G] [--seed S] [--timeout S] [--profile P] --output FILE

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "armada/common/clock.hpp"
#include "armada/common/logging.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/robot_queue_agent.hpp"

namespace {

namespace msg = armada::msg;

std::vector<std::string> split(const std::string& text) {
    std::vector<std::string> parts;
    std::stringstream in(text);
    std::string part;
    while (std::getline(in, part, ',')) {
        if (!part.empty()) {
            parts.push_back(part);
        }
    }
    return parts;
}

}  // namespace

int main(int argc, char** argv) {
    armada::logging::init({"fleet_robots", "", spdlog::level::info});  // logs to stderr, JSON to stdout
    std::map<std::string, std::string> args{
        {"--requests", "1"}, {"--gap-ms", "100"}, {"--seed", "1"}, {"--timeout", "120"}, {"--profile", "loopback"}};
    for (int i = 1; i + 1 < argc; i += 2) {
        args[argv[i]] = argv[i + 1];
    }
    std::vector<std::string> robots = split(args["--robots"]);
    if (robots.empty()) {
        for (int n = 0; n < std::stoi(args.count("--count") ? args["--count"] : "0"); ++n) {
            robots.push_back(fmt::format("robot_{:02}", n));
        }
    }
    if (robots.empty() || !args.count("--domain") || !args.count("--output")) {
        std::fprintf(stderr, "usage: fleet_robots --domain D --robots a,b | --count N --output FILE\n");
        return 2;
    }
    const int requests = std::stoi(args["--requests"]);
    const int gap_ms = std::stoi(args["--gap-ms"]);
    std::vector<int> start_ms(robots.size(), 0);
    const auto starts = split(args["--start-ms"]);
    std::mt19937 rng(static_cast<unsigned>(std::stoi(args["--seed"])));
    for (std::size_t i = 0; i < robots.size(); ++i) {
        start_ms[i] = i < starts.size() ? std::stoi(starts[i]) : std::uniform_int_distribution<int>(0, gap_ms)(rng);
    }

    auto participant =
        armada::dds::Participant::create({std::stoi(args["--domain"]), args["--profile"], "fleet_robots"});
    if (!participant) {
        std::fprintf(stderr, "%s\n", participant.error().message.c_str());
        return 1;
    }
    std::mutex mutex;
    std::condition_variable changed;
    nlohmann::json log{{"requests", nlohmann::json::array()},
                       {"active", nlohmann::json::array()},
                       {"released", nlohmann::json::array()},
                       {"lost", nlohmann::json::array()},
                       {"requeued", nlohmann::json::array()}};
    std::map<std::string, int> released;
    std::map<std::string, std::int64_t> next_request_ns;
    const auto record = [&](const char* what, const msg::Assignment& a) {
        log[what].push_back({{"robot", a.robot_id().to_string()},
                             {"assignment_id", a.assignment_id().to_string()},
                             {"request_id", a.request_id().to_string()},
                             {"operator", a.operator_id().to_string()},
                             {"dispatcher", a.dispatcher_id().to_string()},
                             {"t_ns", armada::now_ns()}});
    };
    std::vector<std::unique_ptr<armada::fleet::RobotQueueAgent>> agents;
    for (std::size_t i = 0; i < robots.size(); ++i) {
        armada::fleet::RobotQueueAgentOptions options;
        options.robot_id = robots[i];
        options.on_active = [&](const msg::Assignment& a) {
            spdlog::info("robot '{}': session {} active with operator '{}'", a.robot_id().to_string(),
                         a.assignment_id().to_string(), a.operator_id().to_string());
            std::lock_guard lock(mutex);
            record("active", a);
        };
        options.on_released = [&, i](const msg::Assignment& a) {
            {
                std::lock_guard lock(mutex);
                record("released", a);
                ++released[a.robot_id().to_string()];
                next_request_ns[robots[i]] =
                    armada::now_ns() + std::uniform_int_distribution<int>(0, gap_ms)(rng) * 1'000'000LL;
            }
            changed.notify_all();
        };
        options.on_operator_lost = [&](const msg::Assignment& a, const std::string& request_id) {
            std::lock_guard lock(mutex);
            record("lost", a);
            log["lost"].back()["new_request_id"] = request_id;
        };
        options.on_requeued = [&, robot = robots[i]](const std::string& from, const std::string& to) {
            std::lock_guard lock(mutex);
            log["requeued"].push_back({{"robot", robot}, {"from", from}, {"to", to}, {"t_ns", armada::now_ns()}});
        };
        auto agent = armada::fleet::RobotQueueAgent::start(participant.value(), options);
        if (!agent) {
            std::fprintf(stderr, "%s\n", agent.error().message.c_str());
            return 1;
        }
        agents.push_back(std::move(agent).value());
    }
    // The start offsets count from when every robot is up: creating the agents
    // can take seconds on a loaded machine, which would run them together.
    const std::int64_t t0 = armada::now_ns();
    {
        std::lock_guard lock(mutex);
        for (std::size_t i = 0; i < robots.size(); ++i) {
            next_request_ns[robots[i]] = t0 + start_ms[i] * 1'000'000LL;
        }
    }

    const std::int64_t deadline = t0 + std::stoll(args["--timeout"]) * 1'000'000'000LL;
    std::map<std::string, int> asked;
    bool done = false;
    std::unique_lock lock(mutex);
    while (!done && armada::now_ns() < deadline) {
        done = true;
        std::int64_t wake = deadline;
        for (std::size_t i = 0; i < robots.size(); ++i) {
            const std::string& robot = robots[i];
            if (released[robot] < requests) {
                done = false;
            }
            if (asked[robot] > released[robot] || asked[robot] >= requests) {
                continue;  // waiting for its current request, or finished
            }
            if (armada::now_ns() >= next_request_ns[robot]) {
                armada::fleet::RequestSpec spec;
                spec.episode.task(args.count("--task") ? args["--task"] : "pick_place");
                spec.episode.policy_version("v1");
                spec.episode.episode(static_cast<std::uint32_t>(asked[robot] + 1));
                spec.step = 10;
                spec.index = 1.0 + 0.01 * static_cast<double>(i);
                spec.threshold = 1.0;
                lock.unlock();
                auto id = agents[i]->request(spec);
                lock.lock();
                if (!id) {
                    std::fprintf(stderr, "%s\n", id.error().message.c_str());
                    return 1;
                }
                ++asked[robot];
                log["requests"].push_back({{"robot", robot}, {"request_id", id.value()}, {"t_ns", armada::now_ns()}});
            } else {
                wake = std::min(wake, next_request_ns[robot]);
            }
        }
        if (!done) {
            changed.wait_for(lock,
                             std::chrono::nanoseconds(std::max<std::int64_t>(wake - armada::now_ns(), 1'000'000)));
        }
    }
    log["complete"] = done;
    if (!done) {
        for (std::size_t i = 0; i < robots.size(); ++i) {
            if (released[robots[i]] < requests) {
                std::fprintf(stderr, "timed out: %s asked %d, released %d, phase %s\n", robots[i].c_str(),
                             asked[robots[i]], released[robots[i]],
                             armada::fleet::RobotSession::phase_name(agents[i]->phase()));
            }
        }
    }
    std::ofstream(args["--output"]) << log.dump(1);
    lock.unlock();
    agents.clear();
    return done ? 0 : 1;
}
