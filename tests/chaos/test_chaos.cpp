// Chaos on the intervention queue: simulated robots (fleet_robots) ask for
// help again and again while the primary dispatcher, its hot standby and the
// operators are SIGKILLed in turn and restarted. Counted from all three
// sides — the robots' log, the assignments the dispatchers published, the
// operators' own statuses and closing events — no request is lost, none doubled, none waits
// longer than the bound.
//
// And FLOAT's side: robots run episode after episode while the FLOAT service
// is SIGKILLed mid-episode and restarted; each failure is alerted once, no
// clean episode ever, as `armada float eval` says of the same rollouts.
//
// The suite runs a short round; `cmake --build build --target chaos_bench`
// runs the long one (ARMADA_CHAOS_REQUESTS=10000, ARMADA_CHAOS_FLOAT_EPISODES),
// docs/benchmarks.md.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "float_service_files.hpp"
#include "process.hpp"

using namespace std::chrono_literals;

namespace {

namespace msg = armada::msg;
using armada::test::Process;

// Every process here is SIGKILLed or beside ones that are: UDP (loopback.xml).
const std::string profile = "loopback-udp";
// Longest a request may wait for its session, kills included: a dispatcher's
// lease (4 s) and takeover (2.5 s), an operator's liveliness (2 s), the
// queue ahead of it on a loaded 2-core host.
constexpr double wait_bound_s = 60.0;

int from_environment(const char* name, int fallback) {
    const char* value = std::getenv(name);
    return value == nullptr ? fallback : std::atoi(value);
}

struct Fleet {
    int domain;
    std::string dir;
    std::unique_ptr<Process> primary, standby;
    std::vector<std::unique_ptr<Process>> operators;

    std::unique_ptr<Process> dispatcher(const std::string& id) const {
        std::vector<std::string> args{"dispatch", "--domain", std::to_string(domain), "--profile", profile, "--id", id};
        if (id == "standby") {
            args.insert(args.end(), {"--standby-for", "primary", "--strength", "5"});
        }
        return std::make_unique<Process>(armada::test::armada_binary(), args);
    }
    // A killed operator's seat is taken by a new one (another id): its
    // session is lost, not resumed by the same identity coming back.
    std::unique_ptr<Process> simulated_operator(const std::string& id) const {
        return std::make_unique<Process>(
            armada::test::armada_binary(),
            std::vector<std::string>{"operator", "--headless", "--simulated", "--behaviour", "hold", "--id", id,
                                     "--hold", "0.3", "--domain", std::to_string(domain), "--profile", profile});
    }
};

struct Counts {
    std::size_t requests = 0, released = 0;
    std::size_t lost = 0;                // asked, never served to the end
    std::size_t doubled_robots = 0;      // a request activated under two assignments, as the robots saw it
    std::size_t doubled_dispatch = 0;    // ... as the dispatchers published it
    std::size_t doubled_operators = 0;   // an assignment ended by two operators
    std::size_t unseen_by_operator = 0;  // a released session its operator never reported ending
    // A request served with no activation or release this test's reader got.
    // Reported, not required: the topic's exclusive ownership makes this
    // reader, like any, drop a successor's samples while it still counts a
    // just-killed dispatcher as the owner, and that moment differs between
    // readers (the robot's may already have moved on).
    std::size_t not_seen_published = 0;
    double longest_wait_s = 0.0;
    std::size_t over_bound = 0;
    std::size_t sessions_lost = 0;  // an operator killed mid-session: asked again (not a loss)
};

Counts count(const nlohmann::json& log, const std::vector<msg::Assignment>& assignments,
             const std::vector<msg::OperatorStatus>& statuses, const std::vector<msg::EpisodeEvent>& events) {
    Counts c;
    std::map<std::string, std::set<std::string>> robots_saw, dispatch_published;  // request -> assignment ids
    std::map<std::string, std::int64_t> first_active_ns;
    for (const auto& a : log["active"]) {
        robots_saw[a["request_id"]].insert(a["assignment_id"].get<std::string>());
        first_active_ns.emplace(a["request_id"], a["t_ns"].get<std::int64_t>());
    }
    for (const auto& a : assignments) {
        if (a.state() == msg::ASSIGNMENT_ACTIVE || a.state() == msg::ASSIGNMENT_RELEASED) {
            dispatch_published[a.request_id().to_string()].insert(a.assignment_id().to_string());
        }
    }
    // assignment -> operators that ended it: their statuses name it, or their
    // closing event does (written first: an operator killed between the two
    // ended the session all the same).
    std::map<std::string, std::set<std::string>> ended_by;
    for (const auto& s : statuses) {
        const std::string ended = s.last_ended().assignment_id().to_string();
        if (!ended.empty()) ended_by[ended].insert(s.operator_id().to_string());
    }
    for (const auto& e : events) {
        if ((e.kind() == msg::EVENT_VERDICT || e.kind() == msg::EVENT_HAND_BACK) && e.assignment_id().size() > 0) {
            ended_by[e.assignment_id().to_string()].insert(e.source_id().to_string());
        }
    }
    std::map<std::string, std::string> requeued;
    for (const auto& q : log["requeued"]) requeued[q["from"]] = q["to"];
    c.sessions_lost = log["lost"].size();
    c.requests = log["requests"].size();
    c.released = log["released"].size();
    // A request (following the ids it was asked again under before any
    // activation) served by exactly one assignment, its wait from `asked_ns`.
    const auto check_served = [&](std::string id, std::int64_t asked_ns) {
        while (requeued.contains(id) && robots_saw[id].empty()) id = requeued[id];
        if (robots_saw[id].empty()) {
            ++c.lost;
            return;
        }
        if (robots_saw[id].size() > 1) ++c.doubled_robots;
        if (dispatch_published[id].empty()) ++c.not_seen_published;
        if (dispatch_published[id].size() > 1) ++c.doubled_dispatch;
        const double wait_s = static_cast<double>(first_active_ns[id] - asked_ns) / 1e9;
        c.longest_wait_s = std::max(c.longest_wait_s, wait_s);
        if (wait_s > wait_bound_s) ++c.over_bound;
    };
    for (const auto& r : log["requests"]) check_served(r["request_id"], r["t_ns"]);
    // A session lost with its operator: the robot's new request, served once too.
    for (const auto& l : log["lost"]) check_served(l["new_request_id"], l["t_ns"]);
    for (const auto& r : log["released"]) {
        const auto found = ended_by.find(r["assignment_id"].get<std::string>());
        if (found == ended_by.end() || !found->second.contains(r["operator"].get<std::string>())) {
            ++c.unseen_by_operator;
        }
    }
    for (const auto& [assignment, operators] : ended_by) {
        if (operators.size() > 1) ++c.doubled_operators;
    }
    return c;
}

nlohmann::json to_json(const Counts& c, int kills) {
    return {{"requests", c.requests},
            {"released", c.released},
            {"lost", c.lost},
            {"doubled",
             {{"robots", c.doubled_robots}, {"dispatch", c.doubled_dispatch}, {"operators", c.doubled_operators}}},
            {"unseen_by_operator", c.unseen_by_operator},
            {"served_without_a_publication_seen", c.not_seen_published},
            {"sessions_lost_to_killed_operators", c.sessions_lost},
            {"longest_wait_s", c.longest_wait_s},
            {"over_wait_bound", c.over_bound},
            {"wait_bound_s", wait_bound_s},
            {"kills", kills}};
}

}  // namespace

TEST_CASE("primary, standby and operators SIGKILLed in turn: no request lost, doubled or waiting past the bound") {
    const int total = from_environment("ARMADA_CHAOS_REQUESTS", 240);
    const int robot_count = 12;
    const int operator_count = 4;
    const int per_robot = std::max(1, (total + robot_count - 1) / robot_count);
    Fleet fleet{armada::test::domain::chaos, armada::test::scratch_dir("chaos"), {}, {}, {}};
    auto observer = armada::dds::Participant::create({fleet.domain, profile, "chaos observer"});
    REQUIRE(observer.ok());
    armada::test::Collector<msg::Assignment> assignments(*observer.value(), armada::test::every_sample);
    armada::test::Collector<msg::OperatorStatus> statuses(*observer.value(), armada::test::every_sample);
    armada::test::Collector<msg::EpisodeEvent> events(*observer.value(), armada::test::every_sample);
    fleet.primary = fleet.dispatcher("primary");
    fleet.standby = fleet.dispatcher("standby");
    std::vector<std::string> seats;
    for (int n = 0; n < operator_count; ++n) {
        seats.push_back(fmt::format("op{}", n));
        fleet.operators.push_back(fleet.simulated_operator(seats.back()));
    }
    const int timeout_s = 120 + per_robot * robot_count / 2;  // at least 2 requests a second
    Process robots(FLEET_ROBOTS,
                   {"--domain", std::to_string(fleet.domain), "--profile", profile, "--count",
                    std::to_string(robot_count), "--requests", std::to_string(per_robot), "--gap-ms", "300", "--seed",
                    "11", "--timeout", std::to_string(timeout_s), "--output", fleet.dir + "/fleet.json"});

    // In turn, whenever the fleet has made progress since the last kill:
    // the primary, an operator, the standby, another operator, ...
    int kills = 0;
    int busy_operator_kills = 0;
    std::size_t seen = 0;
    while (robots.running()) {
        const bool progressed = assignments.wait_until([&](const auto& s) { return s.size() >= seen + 30; }, 20s);
        if (!robots.running()) break;
        REQUIRE(progressed);
        seen = assignments.samples().size();
        switch (kills % 4) {
            case 0:
                fleet.primary->kill();
                fleet.primary = fleet.dispatcher("primary");
                break;
            case 2:
                fleet.standby->kill();
                fleet.standby = fleet.dispatcher("standby");
                break;
            default: {
                // Mid-session where it can: an operator whose latest status is BUSY.
                int n = (kills / 2) % operator_count;
                std::map<std::string, msg::OperatorState> latest;
                for (const auto& s : statuses.samples()) latest[s.operator_id().to_string()] = s.state();
                for (int k = 0; k < operator_count; ++k) {
                    if (latest[seats[static_cast<std::size_t>((n + k) % operator_count)]] == msg::OPERATOR_BUSY) {
                        n = (n + k) % operator_count;
                        ++busy_operator_kills;
                        break;
                    }
                }
                const auto seat = static_cast<std::size_t>(n);
                fleet.operators[seat]->kill();
                seats[seat] = fmt::format("op{}-{}", n, kills);
                fleet.operators[seat] = fleet.simulated_operator(seats[seat]);
            }
        }
        ++kills;
    }
    const auto robots_exit = robots.wait(10s);
    INFO(robots.stderr_text());
    REQUIRE(robots_exit == 0);
    std::ifstream in(fleet.dir + "/fleet.json");
    const auto log = nlohmann::json::parse(in);
    const Counts c = count(log, assignments.samples(), statuses.samples(), events.samples());
    auto summary = to_json(c, kills);
    summary["operators_killed_busy"] = busy_operator_kills;
    std::ofstream(fleet.dir + "/chaos.json") << summary.dump(2) << '\n';
    WARN("chaos: " << summary.dump());
    CHECK(c.requests == static_cast<std::size_t>(per_robot * robot_count));
    CHECK(kills >= 4);
    CHECK(c.lost == 0);
    CHECK(c.doubled_robots == 0);
    CHECK(c.doubled_dispatch == 0);
    CHECK(c.doubled_operators == 0);
    CHECK(c.unseen_by_operator == 0);
    CHECK(c.over_bound == 0);
}

namespace {

// One simulated robot of the FLOAT round: its episodes one after another, each
// an `armada float feed` that stays (keeping its durable history, as a robot
// does) until the service has evaluated the episode's last step.
struct FeedingRobot {
    std::string id;
    int episode = 0;  // the one being fed, 1-based; 0 before the first
    std::unique_ptr<Process> feed;
};

constexpr int float_steps = 60;

bool evaluated_to_end(const std::vector<msg::DetectorStatus>& statuses, const std::string& robot, int episode) {
    return std::any_of(statuses.begin(), statuses.end(), [&](const msg::DetectorStatus& s) {
        return s.robot_id() == robot && s.episode().episode() == static_cast<std::uint32_t>(episode) &&
               s.evaluated_step() == static_cast<std::uint32_t>(float_steps);
    });
}

}  // namespace

TEST_CASE("the FLOAT service SIGKILLed again and again mid-episode: every failure alerted once, no clean episode") {
    const int per_robot = from_environment("ARMADA_CHAOS_FLOAT_EPISODES", 4);
    const int domain = armada::test::domain::chaos_float;
    // The threshold: a failing rollout's offline index some steps after it drifts away.
    armada::test::ServiceFiles probe("chaos-probe", domain, std::nullopt);
    const double threshold = armada::test::offline_eval(probe, probe.rollout("probe", float_steps, 25, 11),
                                                        std::nullopt)["evaluations"][39]["index"];
    armada::test::ServiceFiles files("chaos", domain, threshold);  // on loopback-udp, as everything here
    // Episodes alternate between two failing and two clean rollouts.
    std::vector<std::string> rollouts;
    std::vector<bool> fails;
    for (int k = 0; k < 4; ++k) {
        const bool failing = k % 2 == 0;
        rollouts.push_back(files.rollout(fmt::format("episode-{}", k), float_steps, failing ? 15 + 5 * k : 0,
                                         static_cast<unsigned>(11 + k)));
        const auto offline = armada::test::offline_eval(files, rollouts.back(), threshold);
        REQUIRE(offline["alert"].is_object() == failing);  // the ground truth of these rollouts
        fails.push_back(failing);
    }
    const auto rollout_of = [](int episode) { return static_cast<std::size_t>((episode - 1) % 4); };

    auto observer = armada::dds::Participant::create({domain, profile, "chaos observer"});
    REQUIRE(observer.ok());
    armada::test::Collector<msg::FailureAlert> alerts(*observer.value(), armada::test::every_sample);
    armada::test::Collector<msg::DetectorStatus> statuses(*observer.value(), armada::test::every_sample);
    armada::test::Collector<msg::FloatIndex> indices(*observer.value(), armada::test::every_sample);
    auto service = files.serve();
    std::vector<FeedingRobot> robots;
    for (int n = 0; n < 3; ++n) robots.push_back({fmt::format("r{}", n + 1), 0, nullptr});
    const auto next_episode = [&](FeedingRobot& robot) {
        if (robot.feed) {
            robot.feed->interrupt();
            REQUIRE(robot.feed->wait(30s) == 0);
            robot.feed.reset();
        }
        if (robot.episode < per_robot) {
            ++robot.episode;
            robot.feed = files.feed(
                robot.id, rollouts[rollout_of(robot.episode)], 10,
                {"--episode", std::to_string(robot.episode), "--linger", "--wait", "60", "--profile", profile});
        }
    };
    for (auto& robot : robots) next_episode(robot);

    // Killed whenever it has evaluated some steps since it (re)started, and
    // has lived 2 s: an episode (6 s, its crossing at least 1.5 s before its
    // end) always meets a service that lives past its crossing. One killed
    // from the crossing to the end finds the episode over and, rightly,
    // raises nothing: no robot could act on it.
    int kills = 0;
    std::vector<std::int64_t> killed_at_ns;
    std::size_t seen = 0;
    auto started = std::chrono::steady_clock::now();
    const auto deadline = started + 60s + per_robot * 30s;
    while (std::any_of(robots.begin(), robots.end(), [](const auto& r) { return r.feed != nullptr; })) {
        REQUIRE(std::chrono::steady_clock::now() < deadline);
        const auto kill_due = [&](std::size_t evaluated) {
            return evaluated >= seen + 45 && std::chrono::steady_clock::now() - started > 2s;
        };
        (void)indices.wait_until([&](const auto& s) { return kill_due(s.size()); }, 2s);
        for (auto& robot : robots) {
            if (robot.feed && evaluated_to_end(statuses.samples(), robot.id, robot.episode)) next_episode(robot);
        }
        if (kill_due(indices.samples().size())) {
            seen = indices.samples().size();
            killed_at_ns.push_back(armada::now_ns());
            service->kill();
            service = files.serve();
            started = std::chrono::steady_clock::now();
            ++kills;
        }
    }

    std::map<std::pair<std::string, int>, std::vector<std::int64_t>> alerted;  // (robot, episode) -> alert stamps
    for (const auto& a : alerts.samples()) {
        alerted[{a.robot_id().to_string(), static_cast<int>(a.episode().episode())}].push_back(a.stamp_ns());
    }
    // A kill between an alert going out and its readers' acknowledgement
    // being journalled (the writer's 50 ms heartbeat, then a sync: well under
    // 300 ms) repeats it, by design rather than lose it; counted apart.
    const auto killed_right_after = [&](std::int64_t stamp) {
        return std::any_of(killed_at_ns.begin(), killed_at_ns.end(),
                           [&](std::int64_t k) { return k >= stamp && k - stamp < 300'000'000; });
    };
    int lost = 0, doubled = 0, repeated_by_a_kill = 0, false_alerts = 0;
    for (const auto& robot : robots) {
        for (int e = 1; e <= per_robot; ++e) {
            const auto& stamps = alerted[{robot.id, e}];
            if (!fails[rollout_of(e)]) {
                false_alerts += static_cast<int>(stamps.size());
            } else if (stamps.empty()) {
                ++lost;
            } else if (stamps.size() > 1) {
                ++(killed_right_after(*std::min_element(stamps.begin(), stamps.end())) ? repeated_by_a_kill : doubled);
            }
        }
    }
    const nlohmann::json summary{{"episodes", per_robot * static_cast<int>(robots.size())},
                                 {"kills", kills},
                                 {"alerts", alerts.samples().size()},
                                 {"lost", lost},
                                 {"doubled", doubled},
                                 {"repeated_by_a_kill_within_300_ms", repeated_by_a_kill},
                                 {"false_alerts", false_alerts}};
    std::ofstream(files.dir + "/chaos-float.json") << summary.dump(2) << '\n';
    WARN("FLOAT chaos: " << summary.dump());
    CHECK(kills >= 3);
    CHECK(lost == 0);
    CHECK(doubled == 0);
    CHECK(false_alerts == 0);
}
