// DDS Security with credentials from deploy/security/make-credentials.sh: a
// secured fleet detects, queues, takes over and finishes; a participant
// without credentials reads nothing and its teleop commands never reach the
// robot; an operator certified by another CA is never assigned; an expired
// certificate is refused with a line that says so. Authenticated identities
// cannot act for another robot or operator, and a revoked one cannot join.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <limits>

#include "armada/common/clock.hpp"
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
namespace fdds = eprosima::fastdds::dds;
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

// A participant created with `identity` (ARMADA_DDS_IDENTITY for this creation only).
armada::Result<std::shared_ptr<armada::dds::Participant>> create_as(const std::string& identity,
                                                                    const armada::dds::ParticipantOptions& options) {
    ::setenv("ARMADA_DDS_IDENTITY", identity.c_str(), 1);
    auto participant = armada::dds::Participant::create(options);
    ::unsetenv("ARMADA_DDS_IDENTITY");
    return participant;
}

// A robot with a forced failure for one episode, in its store under dir, as `identity`.
std::unique_ptr<Process> failing_robot(const std::string& dir, int domain, const std::string& identity) {
    return std::make_unique<Process>(armada::test::armada_binary(),
                                     std::vector<std::string>{"robot",
                                                              "--id",
                                                              "r1",
                                                              "--task",
                                                              "pick_place",
                                                              "--demos",
                                                              dir + "/demos",
                                                              "--domain",
                                                              std::to_string(domain),
                                                              "--profile",
                                                              "loopback",
                                                              "--seed",
                                                              "100",
                                                              "--force-failure",
                                                              "knock_over",
                                                              "--episodes",
                                                              "1",
                                                              "--rate",
                                                              "20",
                                                              "--max-steps",
                                                              "160",
                                                              "--data-dir",
                                                              dir + "/store",
                                                              "--json"},
                                     std::vector<std::string>{"ARMADA_DDS_IDENTITY=" + identity});
}

// The robot detected its failure, was taken over by op1 alone and succeeded;
// no other teleop command counted in its summary.
void check_served_by_op1_alone(Process& robot, const std::string& dir) {
    REQUIRE(robot.wait(10s) == 0);
    INFO(robot.stderr_text());
    const auto summary = nlohmann::json::parse(robot.stdout_text());
    CHECK(summary["alerts"] == 1);
    CHECK(summary["takeovers"] == 1);
    CHECK(summary["successes"] == 1);
    // Outside a takeover a stray command counts as no_takeover; a forged sequence number near
    // its maximum would make op1's out of order; targets outside the workspace would be clamped.
    CHECK(summary["teleop"]["no_takeover"] == 0);
    CHECK(summary["teleop"]["wrong_sender"] == 0);
    CHECK(summary["teleop"]["out_of_order"] == 0);
    CHECK(summary["teleop"]["clamped"] == 0);
    const auto episodes = armada::episode_store::list_episodes(dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    const auto log = armada::episode_store::read_episode(episodes[0]);
    REQUIRE(log.ok());
    for (const auto& event : log->events) {
        if (event.value("kind", "") == "assigned") CHECK(event.value("operator_id", "") == "op1");
    }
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
    auto robot = failing_robot(dir, domain, dir + "/sec/r1");
    std::uint64_t seq = 0;
    while (robot->running()) {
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
    // Not one intruder command reached the robot; the stranger never got an assignment.
    check_served_by_op1_alone(*robot, dir);
    CHECK_FALSE(teleop->wait_for_matched(1, 100ms));
    CHECK(states.samples().empty());
    // Authenticated, but not allowed: only operators publish teleop commands, only dispatchers
    // assignments, each in its own partition only.
    auto as_float = create_as(dir + "/sec/float", {.domain_id = domain, .profile = "loopback", .writes_in = "float"});
    auto as_operator =
        create_as(dir + "/sec/op1",
                  {.domain_id = domain, .profile = "loopback", .writes_in = armada::dds::operator_partition("op1")});
    auto unpartitioned = create_as(dir + "/sec/op1", {.domain_id = domain, .profile = "loopback"});
    REQUIRE(as_float.ok());
    REQUIRE(as_operator.ok());
    REQUIRE(unpartitioned.ok());
    CHECK_FALSE(as_float.value()->create_writer<msg::TeleopCommand>().ok());
    CHECK_FALSE(as_operator.value()->create_writer<msg::Assignment>().ok());
    CHECK(as_operator.value()->create_writer<msg::TeleopCommand>().ok());
    CHECK_FALSE(unpartitioned.value()->create_writer<msg::TeleopCommand>().ok());
    stranger.interrupt();
    REQUIRE(stranger.wait(30s) == 0);
    CHECK(nlohmann::json::parse(stranger.stdout_text())["sessions"] == 0);
    service.interrupt();
    dispatcher.interrupt();
    op.interrupt();
    CHECK(service.wait(30s) == 0);
}

namespace {

template <class T>
armada::dds::Writer<T> writer_of(const std::shared_ptr<armada::dds::Participant>& participant) {
    auto writer = participant->create_writer<T>();
    REQUIRE(writer.ok());
    return std::move(writer).value();
}

std::shared_ptr<armada::dds::Participant> as_identity(const std::string& identity, int domain,
                                                      const std::string& writes_in) {
    auto participant = create_as(
        identity, {.domain_id = domain, .profile = "loopback", .name = "insider " + writes_in, .writes_in = writes_in});
    INFO((participant.ok() ? std::string() : participant.error().message));
    REQUIRE(participant.ok());
    return participant.value();
}

}  // namespace

TEST_CASE("authenticated identities cannot act for another robot or operator, and a revoked one cannot join") {
    namespace fs = std::filesystem;
    const int domain = armada::test::domain::insiders;
    const std::string dir = armada::test::scratch_dir("deploy-insiders");
    make_credentials(
        dir + "/sec", domain,
        {"float:float", "dispatch:dispatch", "operator:op1", "operator:op2", "operator:op3", "robot:r1", "robot:r2"});
    // op3's host keeps the folder as it was; the fleet's copy has op3 revoked.
    fs::copy(dir + "/sec", dir + "/before-revocation", fs::copy_options::recursive);
    make_credentials(dir + "/sec", domain, {"--revoke", "op3"});
    CHECK_FALSE(fs::exists(dir + "/sec/op3.key"));
    armada::test::write_fleet_cell(dir, domain, "loopback");
    const auto identity = [&](const std::string& who) {
        return std::vector<std::string>{"ARMADA_DDS_IDENTITY=" + dir + "/sec/" + who};
    };
    const auto binary = armada::test::armada_binary();
    const std::string d = std::to_string(domain);

    // A process cannot run under another's id with its identity.
    auto r2_as_r1 = create_as(
        dir + "/sec/r2", {.domain_id = domain, .profile = "loopback", .writes_in = armada::dds::robot_partition("r1")});
    REQUIRE_FALSE(r2_as_r1.ok());
    CHECK_THAT(r2_as_r1.error().message,
               Catch::Contains("the certificate is CN=r2, but this process runs as robot 'r1'"));

    // Nor does DDS Security let it: r2's identity may not open a writer in r1's partition.
    const auto r2 = as_identity(dir + "/sec/r2", domain, armada::dds::robot_partition("r2"));
    auto forged_requests = writer_of<msg::InterventionRequest>(r2);
    {
        fdds::PublisherQos in_r1 = r2->native()->get_default_publisher_qos();
        in_r1.partition().push_back("robot/r1");
        fdds::Publisher* publisher = r2->native()->create_publisher(in_r1);
        REQUIRE(publisher != nullptr);
        auto* topic = dynamic_cast<fdds::Topic*>(r2->native()->lookup_topicdescription("armada/intervention_request"));
        REQUIRE(topic != nullptr);
        CHECK(publisher->create_datawriter(topic, fdds::DATAWRITER_QOS_DEFAULT) == nullptr);
        r2->native()->delete_publisher(publisher);
    }
    armada::test::Collector<msg::Assignment> assignments(*r2);
    const auto op2 = as_identity(dir + "/sec/op2", domain, armada::dds::operator_partition("op2"));
    auto forged_teleop = writer_of<msg::TeleopCommand>(op2);
    auto forged_acks = writer_of<msg::AssignmentAck>(op2);
    auto forged_statuses = writer_of<msg::OperatorStatus>(op2);

    Process service(binary, {"float", "serve", "--config", dir + "/float.yaml"}, identity("float"));
    Process dispatcher(binary, {"dispatch", "--config", dir + "/dispatch.yaml", "--json"}, identity("dispatch"));
    Process op1(binary,
                {"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", "loopback"},
                identity("op1"));
    Process revoked(
        binary,
        {"operator", "--headless", "--simulated", "--id", "op3", "--domain", d, "--profile", "loopback", "--json"},
        {"ARMADA_DDS_IDENTITY=" + dir + "/before-revocation/op3"});
    auto robot = failing_robot(dir, domain, dir + "/sec/r1");
    // r2's identity moves its request writer into r1's partition once the dispatcher has
    // matched it (Fast DDS 2.9 keeps such a match): the dispatcher takes nothing of it.
    REQUIRE(forged_requests.wait_for_matched(1, 60s));
    auto* publisher = const_cast<fdds::Publisher*>(forged_requests.native()->get_publisher());  // as an attacker would
    fdds::PublisherQos into_r1 = publisher->get_qos();
    into_r1.partition().clear();
    into_r1.partition().push_back("robot/r1");
    REQUIRE(publisher->set_qos(into_r1) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    // While r1 runs: r2 asks for help in r1's name; op2 steers r1 as op1 with a sequence
    // number near its maximum, accepts r1's offers and reports op1 offline.
    std::uint64_t rounds = 0;
    while (robot->running()) {
        ++rounds;
        msg::InterventionRequest request;
        request.robot_id("r1");
        request.request_id(fmt::format("forged-{}", rounds));
        request.episode().task("pick_place");
        request.enqueued_ns(armada::now_ns());
        (void)forged_requests.write(request);
        msg::TeleopCommand command;
        command.robot_id("r1");
        command.operator_id("op1");
        command.seq(std::numeric_limits<std::uint64_t>::max() - rounds);
        command.stamp_ns(armada::now_ns());
        command.target().position({0.3, 0.3, -0.3});
        command.clutch(true);
        (void)forged_teleop.write(command);
        msg::AssignmentAck ack;
        ack.robot_id("r1");
        ack.party(msg::ACK_FROM_OPERATOR);
        ack.sender_id("op1");
        ack.accepted(true);
        (void)forged_acks.write(ack);
        msg::OperatorStatus offline;
        offline.operator_id("op1");
        offline.state(msg::OPERATOR_OFFLINE);
        offline.stamp_ns(armada::now_ns());
        (void)forged_statuses.write(offline);
        std::this_thread::sleep_for(20ms);  // the forgers' rate
        if (rounds > 6000) {                // bounded: the robot finishes within two minutes
            INFO(robot->stderr_text());
            INFO(dispatcher.stderr_text());
            FAIL("the robot did not finish");
        }
    }
    check_served_by_op1_alone(*robot, dir);  // op2's commands never reached r1
    // No forged request was ever offered to anyone.
    for (const auto& a : assignments.samples()) {
        CHECK_FALSE(a.request_id().to_string().starts_with("forged-"));
    }
    revoked.interrupt();
    REQUIRE(revoked.wait(30s) == 0);
    CHECK(nlohmann::json::parse(revoked.stdout_text())["sessions"] == 0);
    dispatcher.interrupt();
    REQUIRE(dispatcher.wait(30s) == 0);
    // The dispatcher refused r2's requests and op2's acknowledgements and statuses.
    CHECK(nlohmann::json::parse(dispatcher.stdout_text())["forged_samples"].get<int>() > 0);
    service.interrupt();
    op1.interrupt();
    CHECK(service.wait(30s) == 0);

    // A second participant with op1's certificate and id is a duplicate once authenticated.
    const auto console = [&](const std::string& name) {
        auto participant = create_as(dir + "/sec/op1", {.domain_id = domain,
                                                        .profile = "loopback",
                                                        .name = name,
                                                        .writes_in = armada::dds::operator_partition("op1"),
                                                        .exclusive = true});
        REQUIRE(participant.ok());
        return participant.value();
    };
    const auto first = console("first op1");
    const auto second = console("second op1");
    const auto until = std::chrono::steady_clock::now() + 30s;
    while (!second->identity_conflict() && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(50ms);
    }
    REQUIRE(second->identity_conflict().has_value());
    CHECK(second->identity_conflict()->other_is_older);
}

TEST_CASE("a networked profile refuses to start without a DDS identity unless --insecure is given") {
    const int domain = armada::test::domain::insecure_profile;
    const std::string dir = armada::test::scratch_dir("deploy-insecure");
    const std::string d = std::to_string(domain);
    // lan itself would reach the network: refused before any participant exists.
    const auto on_lan =
        run_armada({"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", "lan"}, 30s);
    CHECK(on_lan.exit_code == 2);
    CHECK_THAT(on_lan.err, Catch::Contains("profile 'lan' reaches the network, and no DDS identity is set") &&
                               Catch::Contains("--insecure"));
    // A site's own XML counts as networked too; this one stays on loopback, so --insecure may run it.
    const std::string site = dir + "/site.xml";
    std::ofstream(site) << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <transport_descriptors><transport_descriptor>
    <transport_id>udp</transport_id><type>UDPv4</type>
    <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="armada_participant"><rtps>
    <useBuiltinTransports>false</useBuiltinTransports>
    <userTransports><transport_id>udp</transport_id></userTransports>
    <builtin>
      <metatrafficUnicastLocatorList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></metatrafficUnicastLocatorList>
      <initialPeersList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></initialPeersList>
    </builtin>
  </rtps></participant>
</profiles></dds>
)";
    const auto refused =
        run_armada({"operator", "--headless", "--simulated", "--id", "op1", "--domain", d, "--profile", site}, 30s);
    CHECK(refused.exit_code == 2);
    CHECK_THAT(refused.err, Catch::Contains("reaches the network"));
    Process insecure(armada::test::armada_binary(), {"operator", "--headless", "--simulated", "--id", "op1", "--domain",
                                                     d, "--profile", site, "--insecure", "--json"});
    auto observer = armada::dds::Participant::create({.domain_id = domain, .profile = "loopback"});
    REQUIRE(observer.ok());
    armada::test::Collector<msg::OperatorStatus> statuses(*observer.value());
    REQUIRE(statuses.wait_until([](const auto& s) { return !s.empty(); }, 30s));  // it runs and speaks
    insecure.interrupt();
    CHECK(insecure.wait(30s) == 0);
}

TEST_CASE("a second operator process with one id stops, and the first goes on") {
    const int domain = armada::test::domain::duplicate_operator;
    const std::string d = std::to_string(domain);
    const auto binary = armada::test::armada_binary();
    const std::vector<std::string> op1{"operator", "--headless", "--simulated", "--id", "op1", "--domain",
                                       d,          "--profile",  "loopback"};
    auto observer = armada::dds::Participant::create({.domain_id = domain, .profile = "loopback"});
    REQUIRE(observer.ok());
    armada::test::Collector<msg::OperatorStatus> statuses(*observer.value());
    Process first(binary, op1);
    REQUIRE(statuses.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    Process second(binary, op1);
    CHECK(second.wait(30s) == 2);
    CHECK_THAT(second.stderr_text(),
               Catch::Contains("operator 'op1' already runs in 'armada operator op1', which started first"));
    CHECK_THAT(first.stderr_text(), Catch::Contains("started later with this process's identity operator/op1"));
    CHECK(first.running());
    first.interrupt();
    CHECK(first.wait(30s) == 0);
}

TEST_CASE("make-credentials.sh keeps the CA's key apart, refuses bad identities, and revokes") {
    namespace fs = std::filesystem;
    const std::string dir = armada::test::scratch_dir("deploy-credentials");
    const std::string script = ARMADA_SOURCE_DIR "/deploy/security/make-credentials.sh";
    const auto run = [&](std::vector<std::string> args) {
        args.insert(args.begin(), script);
        Process make("/bin/bash", args);
        const auto code = make.wait(120s);
        return std::make_pair(code.value_or(-1), make.stderr_text());
    };
    REQUIRE(run({dir + "/sec", "robot:r1", "operator:op1"}).first == 0);
    CHECK(fs::exists(dir + "/sec-ca/ca.key"));
    CHECK_FALSE(fs::exists(dir + "/sec/ca.key"));
    CHECK(fs::exists(dir + "/sec/crl.pem"));
    CHECK((fs::status(dir + "/sec/r1.key").permissions() & fs::perms::others_read) == fs::perms::none);

    const auto typo = run({dir + "/sec", "robt:r2"});
    CHECK(typo.first == 2);
    CHECK_THAT(typo.second, Catch::Contains("unknown role 'robt'"));
    const auto retyped = run({dir + "/sec", "operator:r1"});
    CHECK(retyped.first == 2);
    CHECK_THAT(retyped.second, Catch::Contains("r1 is already robot:r1"));
    const auto bad_id = run({dir + "/sec", "robot:r 3"});
    CHECK(bad_id.first == 2);
    const auto no_user = run({dir + "/sec", "--owner", "no-such-user-here", "robot:r4"});
    CHECK(no_user.first == 2);
    CHECK_THAT(no_user.second, Catch::Contains("no user 'no-such-user-here'"));
    CHECK_FALSE(fs::exists(dir + "/sec/r4.pem"));

    REQUIRE(run({dir + "/sec", "--revoke", "op1"}).first == 0);
    CHECK_FALSE(fs::exists(dir + "/sec/op1.pem"));
    std::ifstream permissions(dir + "/sec/permissions.xml");
    const std::string text((std::istreambuf_iterator<char>(permissions)), std::istreambuf_iterator<char>());
    CHECK_THAT(text, Catch::Contains("<partition>robot/r1</partition>"));
    CHECK_THAT(text, !Catch::Contains("op1"));
    CHECK(run({dir + "/sec", "--revoke", "op1"}).first == 2);  // no longer an identity
}
