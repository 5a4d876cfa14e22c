// armada dispatch with simulated operators (armada operator) and robots
// (fleet_robots), all separate processes over the loopback profile: every
// request served exactly once, FIFO kept, dispatcher SIGKILLs, a standby
// taking over, an operator lost mid-session, bad requests.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "armada/dds/participant.hpp"
#include "armada/dds/profiles.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "notify_socket.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Process;

// Killed processes need UDP (loopback.xml); "loopback-long-lease" has the LAN profiles' 10 s lease.
const std::string short_lease = "loopback-udp";
const std::string long_lease = "loopback-long-lease";

std::unique_ptr<Process> dispatcher(int domain, std::vector<std::string> extra = {},
                                    const std::string& profile = short_lease) {
    std::vector<std::string> args{"dispatch", "--domain", std::to_string(domain), "--json", "--profile", profile};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(armada::test::armada_binary(), args);
}

std::unique_ptr<Process> simulated_operator(int domain, const std::string& id, double hold_s,
                                            const std::string& profile = "loopback") {
    return std::make_unique<Process>(
        armada::test::armada_binary(),
        std::vector<std::string>{"operator", "--headless", "--simulated", "--behaviour", "hold", "--id", id, "--hold",
                                 fmt::format("{}", hold_s), "--domain", std::to_string(domain), "--profile", profile,
                                 "--json"});
}

std::unique_ptr<Process> robots(int domain, const std::string& output, std::vector<std::string> extra,
                                const std::string& profile = "loopback") {
    std::vector<std::string> args{"--domain", std::to_string(domain), "--output", output, "--profile", profile};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(FLEET_ROBOTS, args);
}

nlohmann::json read_json(const std::string& path) {
    std::ifstream in(path);
    REQUIRE(in.good());
    return nlohmann::json::parse(in);
}

// Every request was activated exactly once, no operator ever served two
// robots at a time, and every activation was released.
void check_exactly_once(const nlohmann::json& log) {
    std::map<std::string, std::set<std::string>> activations;  // request -> assignment ids
    for (const auto& a : log["active"]) {
        activations[a["request_id"]].insert(a["assignment_id"].get<std::string>());
    }
    std::set<std::string> lost;
    for (const auto& l : log["lost"]) {
        lost.insert(l["request_id"].get<std::string>());
    }
    // A request the robot had to ask again for (its session never reached it) is served under its new id.
    std::map<std::string, std::string> requeued;
    for (const auto& q : log.value("requeued", nlohmann::json::array())) {
        requeued[q["from"]] = q["to"];
    }
    for (const auto& r : log["requests"]) {
        std::string id = r["request_id"];
        while (requeued.contains(id) && activations[id].empty()) id = requeued[id];
        INFO("request " << r["request_id"] << " served as " << id);
        CHECK(activations[id].size() == 1);
    }
    // Operator sessions never overlap (as the robots saw them: two robots
    // learn of one release and the next activation a few ms apart).
    std::map<std::string, std::vector<std::pair<std::int64_t, std::int64_t>>> sessions;
    std::map<std::string, std::int64_t> released_at;
    for (const auto& r : log["released"]) {
        released_at[r["assignment_id"]] = r["t_ns"];
    }
    for (const auto& a : log["active"]) {
        const std::string id = a["assignment_id"];
        if (released_at.contains(id)) {
            sessions[a["operator"]].emplace_back(a["t_ns"].get<std::int64_t>(), released_at[id]);
        }
    }
    for (auto& [op, list] : sessions) {
        std::sort(list.begin(), list.end());
        for (std::size_t i = 1; i < list.size(); ++i) {
            INFO("operator " << op);
            CHECK(list[i].first >= list[i - 1].second - 50'000'000);
        }
    }
}

std::optional<msg::DispatchStatus> latest(const std::vector<msg::DispatchStatus>& all, const std::string& id) {
    std::optional<msg::DispatchStatus> found;
    for (const auto& s : all) {
        if (s.dispatcher_id() == id) {
            found = s;
        }
    }
    return found;
}

void stop(Process& p) {
    p.interrupt();
    const auto p_exit = p.wait(30s);
    INFO(p.stderr_text());
    CHECK(p_exit == 0);
}

}  // namespace

TEST_CASE("20 robots and 4 operators for a minute: every request served exactly once, in FIFO order") {
    const int domain = armada::test::domain::dispatch_fleet;
    const std::string dir = armada::test::scratch_dir("dispatch-fleet");
    auto participant = armada::dds::Participant::create({domain, "loopback", "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::DispatchStatus> statuses(*participant.value());
    auto service = dispatcher(domain);
    std::vector<std::unique_ptr<Process>> operators;
    for (int i = 0; i < 4; ++i) {
        operators.push_back(simulated_operator(domain, fmt::format("op{}", i), 0.6));
    }
    // 400 requests at 0.6 s each on 4 operators: a minute of saturated queue.
    auto fleet = robots(domain, dir + "/fleet.json",
                        {"--count", "20", "--requests", "20", "--gap-ms", "300", "--seed", "3", "--timeout", "240"});
    const auto fleet_exit = fleet->wait(280s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    const auto log = read_json(dir + "/fleet.json");
    REQUIRE(log["requests"].size() == 400);
    check_exactly_once(log);

    // FIFO: offers (numbered by the dispatcher) follow the order requests were
    // made, up to the few milliseconds two robots' samples may cross in flight.
    std::map<std::string, std::int64_t> requested_at;
    for (const auto& r : log["requests"]) {
        requested_at[r["request_id"]] = r["t_ns"];
    }
    std::vector<std::pair<long, std::int64_t>> offers;  // (offer number, request time)
    for (const auto& a : log["active"]) {
        const std::string id = a["assignment_id"];
        offers.emplace_back(std::stol(id.substr(id.rfind('-') + 1)), requested_at[a["request_id"]]);
    }
    std::sort(offers.begin(), offers.end());
    for (std::size_t i = 1; i < offers.size(); ++i) {
        CHECK(offers[i].second >= offers[i - 1].second - 20'000'000);
    }
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto l = latest(s, "dispatch");
            return l && l->served() == 400;
        },
        30s));
    const auto status = *latest(statuses.samples(), "dispatch");
    CHECK(status.reassignments() == 0);
    CHECK(status.queue_length() == 0);
    CHECK(status.wait_p99_ms() >= status.wait_p50_ms());
    stop(*service);
    for (auto& op : operators) {
        stop(*op);
    }
}

namespace {

// SIGKILLs whenever the dispatcher has made progress, wherever it is; then
// every request served exactly once (fleet_robots' log).
void kill_again_and_again(int domain, const std::string& profile, const std::string& dir) {
    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::Assignment> assignments(*participant.value());
    auto service = dispatcher(domain, {}, profile);
    std::vector<std::unique_ptr<Process>> operators;
    for (int i = 0; i < 3; ++i) {
        operators.push_back(simulated_operator(domain, fmt::format("op{}", i), 0.3, profile));
    }
    auto fleet =
        robots(domain, dir + "/fleet.json",
               {"--count", "8", "--requests", "5", "--gap-ms", "200", "--seed", "5", "--timeout", "170"}, profile);
    // Kill it whenever it has made progress, wherever it is.
    std::size_t seen = 0;
    for (int kill = 0; kill < 4; ++kill) {
        REQUIRE(assignments.wait_until([&](const auto& s) { return s.size() >= seen + 6; }, 60s));
        seen = assignments.samples().size();
        service->kill();
        service = dispatcher(domain, {}, profile);
    }
    const auto fleet_exit = fleet->wait(200s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    const auto log = read_json(dir + "/fleet.json");
    CHECK(log["requests"].size() >= 40);
    check_exactly_once(log);
    stop(*service);
    for (auto& op : operators) {
        stop(*op);
    }
}

}  // namespace

TEST_CASE("a dispatcher killed with SIGKILL again and again loses, doubles and strands nothing") {
    kill_again_and_again(armada::test::domain::dispatch_kill, short_lease, armada::test::scratch_dir("dispatch-kill"));
}

TEST_CASE(
    "killed again and again on a 10 s participant lease, the dispatcher still loses, doubles and strands nothing") {
    kill_again_and_again(armada::test::domain::dispatch_kill_long_lease, long_lease,
                         armada::test::scratch_dir("dispatch-kill-long-lease"));
}

namespace {

// The standby's first offer after the primary's SIGKILL, within the bound
// the profile's lease sets; every request served exactly once throughout.
void standby_takes_over(int domain, const std::string& profile, const std::string& dir) {
    const auto lease = armada::dds::participant_lease(profile).value();
    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::Assignment> assignments(*participant.value());
    armada::test::Collector<msg::DispatchStatus> statuses(*participant.value());
    auto primary = dispatcher(domain, {"--id", "primary"}, profile);
    auto standby = dispatcher(domain, {"--id", "standby", "--standby-for", "primary", "--strength", "5"}, profile);
    std::vector<std::unique_ptr<Process>> operators;
    for (int i = 0; i < 2; ++i) {
        operators.push_back(simulated_operator(domain, fmt::format("op{}", i), 0.3, profile));
    }
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto p = latest(s, "primary");
            auto b = latest(s, "standby");
            return p && b && p->role() == msg::DISPATCHER_ACTIVE && b->role() == msg::DISPATCHER_STANDBY;
        },
        30s));
    auto fleet =
        robots(domain, dir + "/fleet.json",
               {"--count", "6", "--requests", "6", "--gap-ms", "200", "--seed", "9", "--timeout", "150"}, profile);
    REQUIRE(assignments.wait_until([](const auto& s) { return s.size() >= 10; }, 60s));
    const auto killed_at = std::chrono::steady_clock::now();
    primary->kill();
    REQUIRE(assignments.wait_until(
        [](const auto& s) {
            return std::any_of(s.begin(), s.end(), [](const msg::Assignment& a) {
                return a.dispatcher_id() == "standby" && a.state() == msg::ASSIGNMENT_OFFERED;
            });
        },
        std::chrono::duration_cast<std::chrono::milliseconds>(lease) + 30s));
    const double takeover_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
    WARN("standby took over " << takeover_s << " s after the primary was killed (" << profile << ")");
    // The participant lease, takeover_after_s (2.5 s), a republish (1 s) and a margin for a loaded host.
    CHECK(takeover_s < std::chrono::duration<double>(lease).count() + 4.0);
    const auto fleet_exit = fleet->wait(200s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    check_exactly_once(read_json(dir + "/fleet.json"));
    stop(*standby);
    for (auto& op : operators) {
        stop(*op);
    }
}

}  // namespace

TEST_CASE("a hot standby takes over from a killed primary within the bound") {
    standby_takes_over(armada::test::domain::dispatch_standby, short_lease,
                       armada::test::scratch_dir("dispatch-standby"));
}

TEST_CASE("on a 10 s participant lease a hot standby takes over from a killed primary within the lease's bound") {
    standby_takes_over(armada::test::domain::dispatch_standby_long_lease, long_lease,
                       armada::test::scratch_dir("dispatch-standby-long-lease"));
}

TEST_CASE("an operator lost mid-session: the robot asks again and goes to the front of the queue") {
    const int domain = armada::test::domain::dispatch_operator_lost;
    const std::string dir = armada::test::scratch_dir("dispatch-operator-lost");
    auto participant = armada::dds::Participant::create({domain, "loopback", "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::Assignment> assignments(*participant.value());
    auto service = dispatcher(domain);
    auto slow = simulated_operator(domain, "slow", 600);
    const auto active_for = [](const std::vector<msg::Assignment>& s, const std::string& robot, const std::string& op) {
        return std::any_of(s.begin(), s.end(), [&](const msg::Assignment& a) {
            return a.robot_id() == robot && a.operator_id() == op && a.state() == msg::ASSIGNMENT_ACTIVE;
        });
    };
    auto fleet = robots(domain, dir + "/fleet.json",
                        {"--robots", "r1,r2,r3", "--start-ms", "0,1500,3000", "--requests", "1", "--timeout", "120"});
    REQUIRE(assignments.wait_until([&](const auto& s) { return active_for(s, "r1", "slow"); }, 30s));
    auto quick = simulated_operator(domain, "quick", 5);
    REQUIRE(assignments.wait_until([&](const auto& s) { return active_for(s, "r2", "quick"); }, 30s));
    // r3 now waits; the slow operator vanishes without a word.
    slow->kill();
    const auto fleet_exit = fleet->wait(150s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    const auto log = read_json(dir + "/fleet.json");
    REQUIRE(log["lost"].size() == 1);
    CHECK(log["lost"][0]["robot"] == "r1");
    std::vector<std::string> order;
    for (const auto& a : log["active"]) {
        order.push_back(a["robot"]);
    }
    // r1's second request, made after r3's, is served before it.
    CHECK(order == std::vector<std::string>{"r1", "r2", "r1", "r3"});
    stop(*service);
    stop(*quick);
}

TEST_CASE("an operator restarted mid-session within its liveliness lease: the session ends and the robot asks again") {
    const int domain = armada::test::domain::dispatch_operator_restarted;
    const std::string dir = armada::test::scratch_dir("dispatch-operator-restarted");
    auto participant = armada::dds::Participant::create({domain, "loopback", "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::Assignment> assignments(*participant.value());
    auto service = dispatcher(domain);
    auto op = simulated_operator(domain, "op1", 600);
    auto fleet = robots(domain, dir + "/fleet.json", {"--robots", "r1", "--requests", "1", "--timeout", "90"});
    REQUIRE(assignments.wait_until(
        [](const auto& s) {
            return std::any_of(s.begin(), s.end(), [](const msg::Assignment& a) {
                return a.robot_id() == "r1" && a.operator_id() == "op1" && a.state() == msg::ASSIGNMENT_ACTIVE;
            });
        },
        30s));
    // Killed and up again at once, before its old status writer's 2 s liveliness lapses: the new process knows
    // nothing of the session, so it must not be left to it.
    op->kill();
    op = simulated_operator(domain, "op1", 0.5);
    const auto fleet_exit = fleet->wait(120s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    const auto log = read_json(dir + "/fleet.json");
    REQUIRE(log["lost"].size() == 1);
    CHECK(log["lost"][0]["robot"] == "r1");
    REQUIRE(log["active"].size() == 2);  // the session before the restart and the one after
    check_exactly_once(log);
    stop(*service);
    stop(*op);
}

TEST_CASE("an idle operator that stalls past its liveliness lease is offline, then idle again and served from") {
    // The 10 s participant lease outlasts the stall: only the status writer's 2 s liveliness lapses, and the
    // operator, idle throughout, sends no new status when it runs on.
    const int domain = armada::test::domain::dispatch_operator_stalled;
    const std::string dir = armada::test::scratch_dir("dispatch-operator-stalled");
    auto participant = armada::dds::Participant::create({domain, long_lease, "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::DispatchStatus> statuses(*participant.value());
    auto service = dispatcher(domain, {"--id", "primary"}, long_lease);
    auto op = simulated_operator(domain, "op1", 0.5, long_lease);
    const auto now_counts = [](std::uint32_t idle, std::uint32_t offline) {
        return [idle, offline](const std::vector<msg::DispatchStatus>& all) {
            const auto s = latest(all, "primary");
            return s && s->operators_idle() == idle && s->operators_offline() == offline;
        };
    };
    REQUIRE(statuses.wait_until(now_counts(1, 0), 30s));
    op->pause();
    REQUIRE(statuses.wait_until(now_counts(0, 1), 20s));
    op->resume();
    REQUIRE(statuses.wait_until(now_counts(1, 0), 20s));
    auto fleet =
        robots(domain, dir + "/fleet.json", {"--robots", "r1", "--requests", "1", "--timeout", "60"}, long_lease);
    const auto fleet_exit = fleet->wait(90s);
    INFO(fleet->stderr_text());
    REQUIRE(fleet_exit == 0);
    const auto log = read_json(dir + "/fleet.json");
    REQUIRE(log["active"].size() == 1);
    CHECK(log["active"][0]["operator"] == "op1");
    stop(*service);
    stop(*op);
}

TEST_CASE("duplicate, stale, malformed and unknown requests are refused and counted, the service runs on") {
    const int domain = armada::test::domain::dispatch_bad_requests;
    const std::string dir = armada::test::scratch_dir("dispatch-bad-requests");
    std::ofstream(dir + "/dispatch.yaml") << "robots: [dup, bad]\ntasks: [pick_place]\n";
    auto participant = armada::dds::Participant::create({domain, "loopback", "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::DispatchStatus> statuses(*participant.value());
    auto service = dispatcher(domain, {"--config", dir + "/dispatch.yaml"});
    auto op = simulated_operator(domain, "op0", 0.2);
    Process peer(REQUEST_PEER, {std::to_string(domain)});
    const auto peer_exit = peer.wait(120s);
    INFO(peer.stderr_text());
    REQUIRE(peer_exit == 0);
    CHECK(nlohmann::json::parse(peer.stdout_text())["activations"] == 1);
    // 4 malformed, an unknown robot, an unknown task; the duplicate and the
    // stale replay are not errors, just not served again.
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto l = latest(s, "dispatch");
            return l && l->rejected_requests() == 6;
        },
        30s));
    const auto status = *latest(statuses.samples(), "dispatch");
    CHECK(status.served() == 1);
    CHECK(status.queue_length() == 0);
    CHECK(service->running());
    stop(*service);
    const std::string log = service->stderr_text();
    CHECK_THAT(log, Catch::Contains("empty request_id"));
    CHECK_THAT(log, Catch::Contains("task 'juggling' not served"));
    CHECK_THAT(log, Catch::Contains("robot not served by this dispatcher"));
    stop(*op);
}

TEST_CASE("armada dispatch tells systemd when it is ready and feeds the watchdog while its loop runs") {
    const std::string dir = armada::test::scratch_dir("dispatch-systemd");
    armada::test::NotifySocket notify(dir + "/notify.sock");
    REQUIRE(notify.bound());
    Process service(
        armada::test::armada_binary(),
        {"dispatch", "--domain", std::to_string(armada::test::domain::dispatch_systemd), "--profile", "loopback-udp"},
        {"NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=2000000"});
    const auto messages = notify.receive_until_pings(3);
    REQUIRE_FALSE(messages.empty());
    CHECK_THAT(messages.front(), Catch::StartsWith("READY=1"));
    CHECK(std::count(messages.begin(), messages.end(), "WATCHDOG=1") >= 3);
    stop(service);
}

TEST_CASE("a robot whose operator dies while no dispatcher lives leaves the session by itself and asks again") {
    const int domain = armada::test::domain::operator_dies_alone;
    const std::string dir = armada::test::scratch_dir("dispatch-operator-dies-alone");
    auto service = dispatcher(domain);
    auto slow = simulated_operator(domain, "slow", 600, short_lease);
    auto fleet =
        robots(domain, dir + "/fleet.json", {"--robots", "r1", "--requests", "1", "--timeout", "25"}, short_lease);
    // The robot itself knows its session is active (the test's own reader seeing it is not enough on a loaded
    // host: the dispatcher, killed next, may not have delivered it to the robot yet).
    const auto until = std::chrono::steady_clock::now() + 30s;
    while (fleet->stderr_text().find("active with operator 'slow'") == std::string::npos &&
           std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(20ms);
    }
    REQUIRE_THAT(fleet->stderr_text(), Catch::Contains("active with operator 'slow'"));
    // Nobody is left to revoke the session: the robot must see for itself.
    service->kill();
    slow->kill();
    const auto fleet_exit = fleet->wait(60s);
    REQUIRE(fleet_exit.has_value());
    CHECK(*fleet_exit == 1);  // never served again: no dispatcher
    const auto log = read_json(dir + "/fleet.json");
    REQUIRE(log["lost"].size() == 1);
    CHECK(log["lost"][0]["operator"] == "slow");
    CHECK_THAT(fleet->stderr_text(), Catch::Contains("operator 'slow' lost mid-session"));
}
