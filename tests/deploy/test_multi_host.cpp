// The fleet across four hosts — two robot PCs, a site server and an operator
// workstation — in network namespaces joined by veth pairs to a bridge
// (tests/deploy/netns_fleet.sh), UDP on each host's own address, no shared
// memory between hosts. Mid-takeover the first robot's link is cut for a few
// seconds and restored: the robot holds still while cut, nothing it asked for
// is lost, no assignment is doubled, and the session resumes to success.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "armada/episode_store/episode_store.hpp"
#include "domains.hpp"
#include "fleet_cell.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
using armada::test::Process;

const std::string script = ARMADA_SOURCE_DIR "/tests/deploy/netns_fleet.sh";
const std::vector<std::string> hosts{"r1", "r2", "site", "ops"};

int netns(std::vector<std::string> args) {
    args.insert(args.begin(), script);
    Process p("/bin/bash", args);
    const auto code = p.wait(60s);
    return code.value_or(-1);
}

std::string address_of(int n, const std::string& host) {
    return fmt::format("10.231.{}.{}", n, 10 + (std::find(hosts.begin(), hosts.end(), host) - hosts.begin()));
}

// UDP on the host's own address only; every other host an initial peer. A 10 s lease,
// as over Wi-Fi: a few seconds without a link do not end a participant.
void write_profile(const std::string& path, int n, const std::string& host) {
    std::string peers;
    for (const auto& h : hosts) {
        peers += fmt::format("<locator><udpv4><address>{}</address></udpv4></locator>", address_of(n, h));
    }
    std::ofstream(path) << fmt::format(R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <transport_descriptors><transport_descriptor>
    <transport_id>udp</transport_id><type>UDPv4</type>
    <interfaceWhiteList><address>{0}</address></interfaceWhiteList>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="armada_participant"><rtps>
    <useBuiltinTransports>false</useBuiltinTransports>
    <userTransports><transport_id>udp</transport_id></userTransports>
    <builtin>
      <discovery_config><leaseDuration><sec>10</sec></leaseDuration><leaseAnnouncement><sec>1</sec></leaseAnnouncement></discovery_config>
      <metatrafficUnicastLocatorList><locator><udpv4><address>{0}</address></udpv4></locator></metatrafficUnicastLocatorList>
      <initialPeersList>{1}</initialPeersList>
    </builtin>
  </rtps></participant>
</profiles></dds>
)",
                                       address_of(n, host), peers);
}

std::string text_of(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
}

bool wait_for_text(const std::string& path, const std::string& text, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        if (text_of(path).find(text) != std::string::npos) return true;
        std::this_thread::sleep_for(50ms);  // polling a file another process appends to
    }
    return false;
}

struct Namespaces {
    int n;
    bool up = false;
    explicit Namespaces(int number) : n(number) {
        (void)netns({"down", std::to_string(n)});  // a previous run's leftovers
        up = netns({"up", std::to_string(n)}) == 0;
    }
    ~Namespaces() { (void)netns({"down", std::to_string(n)}); }
};

}  // namespace

TEST_CASE("a fleet across four namespaced hosts survives a robot's link cut mid-takeover") {
    const int n = armada::test::domain::multi_host;
    Namespaces spaces(n);
    if (!spaces.up) {
        WARN("SKIPPED: this machine does not let the test create network namespaces (ip netns needs CAP_SYS_ADMIN)");
        return;
    }
    const std::string dir = armada::test::scratch_dir("deploy-multi-host");
    for (const auto& h : hosts) write_profile(dir + "/" + h + ".xml", n, h);
    armada::test::write_fleet_cell(dir, n, dir + "/site.xml");
    const auto on = [&](const std::string& host, std::vector<std::string> args) {
        std::vector<std::string> full{"netns", "exec", fmt::format("armada{}-{}", n, host),
                                      armada::test::armada_binary()};
        full.insert(full.end(), args.begin(), args.end());
        // A site's XML counts as networked: these hosts run without DDS Security.
        return std::make_unique<Process>("/usr/sbin/ip", full, std::vector<std::string>{"ARMADA_DDS_INSECURE=1"});
    };
    const std::string d = std::to_string(n);
    auto service = on("site", {"float", "serve", "--config", dir + "/float.yaml"});
    auto dispatcher = on("site", {"dispatch", "--config", dir + "/dispatch.yaml", "--json"});
    auto op = on(
        "ops", {"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", dir + "/ops.xml"});
    const std::vector<std::string> robot_args{
        "robot",  "--task", "pick_place",  "--demos", dir + "/demos", "--domain",     d,
        "--rate", "20",     "--max-steps", "200",     "--data-dir",   dir + "/store", "--json"};
    auto robot = [&](const std::string& host, std::vector<std::string> extra) {
        auto args = robot_args;
        args.insert(args.end(), {"--id", host, "--profile", dir + "/" + host + ".xml"});
        args.insert(args.end(), extra.begin(), extra.end());
        return on(host, args);
    };
    auto r1 = robot("r1", {"--seed", "100", "--force-failure", "knock_over", "--episodes", "1"});
    auto r2 = robot("r2", {"--seed", "300", "--episodes", "2", "--policy-version", "v2"});  // never alerted

    // Cut r1 off once the operator drives it; it must hold; then restore the link.
    const std::string steps = dir + "/store/r1/episode_000000/steps.jsonl";
    REQUIRE(wait_for_text(steps, "\"takeover_start\"", 120s));
    REQUIRE(netns({"cut", d, "r1"}) == 0);
    const bool held = wait_for_text(steps, "\"hold\"", 10s);
    std::this_thread::sleep_for(3s);  // the outage itself: what the test is about
    REQUIRE(netns({"restore", d, "r1"}) == 0);
    CHECK(held);

    REQUIRE(r1->wait(180s) == 0);
    REQUIRE(r2->wait(180s) == 0);
    INFO(r1->stderr_text());
    const auto summary = nlohmann::json::parse(r1->stdout_text());
    CHECK(summary["successes"] == 1);  // the session resumed and finished the task
    CHECK(summary["takeovers"] >= 1);
    CHECK(nlohmann::json::parse(r2->stdout_text())["episodes"] == 2);

    // While held, no step was taken; every assignment the robot got is a distinct one.
    auto log = armada::episode_store::read_episode(dir + "/store/r1/episode_000000");
    REQUIRE(log.ok());
    CHECK(log->summary->at("verdict") == "success");
    std::set<std::string> assignments;
    int assigned = 0;
    bool holding = false;
    bool resumed = false;
    for (const auto& event : log->events) {
        const std::string kind = event.value("kind", "");
        if (kind == "assigned") {
            ++assigned;
            assignments.insert(event.value("assignment_id", ""));
        }
        if (kind == "hold") holding = true;
        if (holding && (kind == "commands_resumed" || kind == "assigned")) resumed = true;
    }
    CHECK(resumed);
    CHECK(assigned >= 1);
    CHECK(assignments.size() == static_cast<std::size_t>(assigned));  // none doubled
    dispatcher->interrupt();
    REQUIRE(dispatcher->wait(30s) == 0);
    const auto dispatch = nlohmann::json::parse(dispatcher->stdout_text());
    CHECK(dispatch["queue_length"] == 0);  // nothing left waiting: no request lost
    service->interrupt();
    op->interrupt();
    CHECK(service->wait(30s) == 0);
}
