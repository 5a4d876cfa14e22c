// DDS Security with credentials from deploy/security/make-credentials.sh: a
// secured fleet detects, queues, takes over and finishes; a participant
// without credentials reads nothing and its teleop commands never reach the
// robot; an operator certified by another CA is never assigned; an expired
// certificate is refused with a line that says so.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "fleet_cell.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Process;
using armada::test::run_armada;

void make_credentials(const std::string& dir, int domain, std::vector<std::string> extra) {
    std::vector<std::string> args{ARMADA_SOURCE_DIR "/deploy/security/make-credentials.sh", dir, "--domain",
                                  std::to_string(domain)};
    args.insert(args.end(), extra.begin(), extra.end());
    Process make("/bin/bash", args);
    const auto code = make.wait(120s);
    INFO(make.stderr_text());
    REQUIRE(code == 0);
}

}  // namespace

TEST_CASE("a secured fleet works, and participants without valid credentials can neither read nor steer it") {
    const int domain = armada::test::domain::secured_fleet;
    const std::string dir = armada::test::scratch_dir("deploy-security");
    make_credentials(dir + "/sec", domain, {"float:float", "dispatch:dispatch", "operator:op1", "robot:r1"});
    make_credentials(dir + "/sec", domain, {"--expired", "op_old", "operator:op_old"});
    make_credentials(dir + "/other", domain, {"--ca-name", "someone else", "operator:op2"});
    armada::test::write_fleet_cell(dir, domain, "loopback");
    const auto identity = [&](const std::string& who) {
        return std::vector<std::string>{"ARMADA_DDS_IDENTITY=" + who};
    };
    const auto binary = armada::test::armada_binary();
    const std::string d = std::to_string(domain);

    // Expired: refused before Fast DDS sees it, saying why.
    const auto expired =
        run_armada({"operator", "--headless", "--simulated", "--id", "op_old", "--domain", d, "--profile", "loopback"},
                   30s, identity(dir + "/sec/op_old"));
    CHECK(expired.exit_code == 1);
    CHECK_THAT(expired.err, Catch::Contains("op_old.pem: the identity certificate expired on 2020-01-02 00:00:00 UTC"));

    // The intruder without credentials: reads robot states and streams teleop commands at the robot.
    auto participant = armada::dds::Participant::create({domain, "loopback", "intruder"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::RobotState> states(*participant.value());
    auto teleop = participant.value()->create_writer<msg::TeleopCommand>();
    REQUIRE(teleop.ok());

    Process service(binary, {"float", "serve", "--config", dir + "/float.yaml"}, identity(dir + "/sec/float"));
    Process dispatcher(binary, {"dispatch", "--config", dir + "/dispatch.yaml"}, identity(dir + "/sec/dispatch"));
    Process op(binary, {"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", "loopback"},
               identity(dir + "/sec/op1"));
    // Another CA's operator: valid to itself, a stranger to the fleet.
    Process stranger(
        binary,
        {"operator", "--headless", "--simulated", "--id", "op2", "--domain", d, "--profile", "loopback", "--json"},
        identity(dir + "/other/op2"));
    Process robot(
        binary,
        {"robot", "--id",      "r1",       "--task",      "pick_place", "--demos",         dir + "/demos", "--domain",
         d,       "--profile", "loopback", "--seed",      "100",        "--force-failure", "knock_over",   "--episodes",
         "1",     "--rate",    "20",       "--max-steps", "160",        "--data-dir",      dir + "/store", "--json"},
        identity(dir + "/sec/r1"));
    std::uint64_t seq = 0;
    while (robot.running()) {
        msg::TeleopCommand c;
        c.robot_id("r1");
        c.operator_id("op1");
        c.seq(++seq);
        c.target().position({0.3, 0.3, -0.3});
        c.clutch(true);
        (void)teleop->write(c);
        std::this_thread::sleep_for(20ms);  // the intruder's command rate
        REQUIRE(seq < 20000);               // bounded: the robot finishes within minutes
    }
    REQUIRE(robot.wait(10s) == 0);
    INFO(robot.stderr_text());
    const auto summary = nlohmann::json::parse(robot.stdout_text());
    CHECK(summary["alerts"] == 1);
    CHECK(summary["takeovers"] == 1);
    CHECK(summary["successes"] == 1);
    // Not one intruder command reached the robot (outside a takeover it would count as no_takeover).
    CHECK(summary["teleop"]["no_takeover"] == 0);
    CHECK(summary["teleop"]["wrong_sender"] == 0);
    CHECK(summary["teleop"]["clamped"] == 0);  // its target is outside the workspace
    CHECK_FALSE(teleop->wait_for_matched(1, 100ms));
    CHECK(states.samples().empty());

    // The episode was served by op1 alone; the stranger never got an assignment.
    const auto episodes = armada::episode_store::list_episodes(dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    const auto log = armada::episode_store::read_episode(episodes[0]);
    REQUIRE(log.ok());
    for (const auto& event : log->events) {
        if (event.value("kind", "") == "assigned") CHECK(event.value("operator_id", "") == "op1");
    }
    // Authenticated, but not allowed: only operators publish teleop commands, only dispatchers assignments.
    ::setenv("ARMADA_DDS_IDENTITY", (dir + "/sec/float").c_str(), 1);
    auto as_float = armada::dds::Participant::create({domain, "loopback", "float identity"});
    ::setenv("ARMADA_DDS_IDENTITY", (dir + "/sec/op1").c_str(), 1);
    auto as_operator = armada::dds::Participant::create({domain, "loopback", "operator identity"});
    ::unsetenv("ARMADA_DDS_IDENTITY");
    REQUIRE(as_float.ok());
    REQUIRE(as_operator.ok());
    CHECK_FALSE(as_float.value()->create_writer<msg::TeleopCommand>().ok());
    CHECK_FALSE(as_operator.value()->create_writer<msg::Assignment>().ok());
    CHECK(as_operator.value()->create_writer<msg::TeleopCommand>().ok());
    stranger.interrupt();
    REQUIRE(stranger.wait(30s) == 0);
    CHECK(nlohmann::json::parse(stranger.stdout_text())["sessions"] == 0);
    service.interrupt();
    dispatcher.interrupt();
    op.interrupt();
    CHECK(service.wait(30s) == 0);
}
