// `armada robot` as a process with a FLOAT service, a dispatcher and
// simulated operators, all separate processes on the loopback-udp profile:
// the clean episode, the alert -> rewind -> takeover -> success cycle, an
// operator lost mid-takeover, bad teleop commands, a killed robot's episode
// store, and systemd readiness and watchdog.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "armada/robot/backend.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "notify_socket.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
namespace robot = armada::robot;
using armada::test::Collector;
using armada::test::Process;
using armada::test::run_armada;

const std::string profile = "loopback-udp";  // processes are killed and restarted (loopback.xml)
// FLOAT's index of a forced failure on MuJoCo passes this within its episode
// (measured: clean successes up to 0.045, knock-overs 0.08-0.11 by step 82).
constexpr double alerting_threshold = 0.05;

// The files of one simulated cell: demonstrations and expert library, a FLOAT
// calibration whose threshold is exactly `threshold`, service configurations.
struct Cell {
    Cell(const std::string& name, int domain_id, double threshold, const std::string& engine = "mujoco")
        : dir(armada::test::scratch_dir("robot-" + name)), domain(domain_id) {
        const auto demos_made = run_armada({"sim", "demos", "--task", "pick_place", "--count", "12", "--seed", "1",
                                            "--engine", engine, "--output", dir + "/demos"},
                                           60s);
        REQUIRE(demos_made.exit_code == 0);
        state_file = dir + "/calibration.yaml";
        std::ofstream(state_file) << fmt::format(
            "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
            "  - {{task: pick_place, policy_version: v1, detector: float, delta: 0, successes: [{:.17g}]}}\n",
            threshold);
        std::ofstream(dir + "/float.yaml") << fmt::format(
            "dds: {{domain_id: {}, profile: {}}}\ncalibration: {{state_file: {}}}\n"
            "libraries:\n  - {{task: pick_place, policy_version: v1, path: {}/demos/experts}}\n",
            domain, profile, state_file, dir);
        std::ofstream(dir + "/dispatch.yaml") << fmt::format("dds: {{domain_id: {}, profile: {}}}\n", domain, profile);
    }

    std::unique_ptr<Process> float_service() const {
        return std::make_unique<Process>(armada::test::armada_binary(),
                                         std::vector<std::string>{"float", "serve", "--config", dir + "/float.yaml"});
    }
    std::unique_ptr<Process> dispatcher() const {
        return std::make_unique<Process>(armada::test::armada_binary(),
                                         std::vector<std::string>{"dispatch", "--config", dir + "/dispatch.yaml"});
    }
    std::unique_ptr<Process> simulated_operator(const std::string& id) const {
        return std::make_unique<Process>(
            armada::test::armada_binary(),
            std::vector<std::string>{"operator", "--headless", "--simulated", "--id", id, "--domain",
                                     std::to_string(domain), "--profile", profile, "--json"});
    }
    std::unique_ptr<Process> robot(std::vector<std::string> extra, std::vector<std::string> env = {}) const {
        std::vector<std::string> args{"robot",        "--id",        "r1",
                                      "--task",       "pick_place",  "--demos",
                                      dir + "/demos", "--domain",    std::to_string(domain),
                                      "--profile",    profile,       "--data-dir",
                                      dir + "/store", "--max-steps", "160",
                                      "--json"};
        args.insert(args.end(), extra.begin(), extra.end());
        return std::make_unique<Process>(armada::test::armada_binary(), args, env);
    }
    std::optional<episode_store::EpisodeLog> episode(std::size_t n = 0) const {
        const auto folders = episode_store::list_episodes(dir + "/store", "r1");
        if (folders.size() <= n) {
            return std::nullopt;
        }
        auto log = episode_store::read_episode(folders[n]);
        REQUIRE(log.ok());
        return std::move(log).value();
    }

    std::string dir;
    int domain;
    std::string state_file;
};

std::shared_ptr<armada::dds::Participant> observer(int domain) {
    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    return participant.value();
}

nlohmann::json finished(Process& process, std::chrono::milliseconds timeout) {
    const auto code = process.wait(timeout);
    INFO(process.stderr_text());
    REQUIRE(code.has_value());
    REQUIRE(*code == 0);
    return nlohmann::json::parse(process.stdout_text());
}

void stop(Process& process) {
    process.interrupt();
    const auto code = process.wait(30s);
    INFO(process.stderr_text());
    REQUIRE(code.has_value());
    CHECK(*code == 0);
}

bool saw_mode(const std::vector<msg::RobotState>& states, msg::RobotMode mode, const std::string& op = "") {
    return std::any_of(states.begin(), states.end(), [&](const msg::RobotState& s) {
        return s.mode() == mode && (op.empty() || s.operator_id() == op);
    });
}

// The modes in the order they came, each once per stretch.
std::vector<msg::RobotMode> mode_sequence(const std::vector<msg::RobotState>& states) {
    std::vector<msg::RobotMode> modes;
    for (const auto& s : states) {
        if (modes.empty() || modes.back() != s.mode()) {
            modes.push_back(s.mode());
        }
    }
    return modes;
}

robot::Vec3 position(const msg::EePose& pose) {
    return {pose.position()[0], pose.position()[1], pose.position()[2]};
}

}  // namespace

TEST_CASE("a clean episode runs under the policy, is stored step by step and adds to FLOAT's calibration") {
    Cell cell("clean", armada::test::domain::robot_clean_episode, 5.0);  // no alert below 5
    auto participant = observer(cell.domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    Collector<msg::EpisodeEvent> events(*participant);
    Collector<msg::ThresholdState> thresholds(*participant);
    Collector<msg::FailureAlert> alerts(*participant);
    auto service = cell.float_service();
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    auto node = cell.robot({"--seed", "1", "--episodes", "1", "--rate", "50"});
    const auto summary = finished(*node, 60s);
    CHECK(summary["episodes"] == 1);
    CHECK(summary["successes"] == 1);
    CHECK(summary["alerts"] == 0);

    const auto log = cell.episode();
    REQUIRE(log.has_value());
    REQUIRE(log->summary.has_value());
    CHECK(log->summary->at("verdict") == "success");
    CHECK(log->summary->at("ground_truth").at("engine") == "mujoco");
    const std::size_t steps = log->steps.size();
    CHECK(steps == log->summary->at("steps").get<std::size_t>());
    // Every step reached the FLOAT service's topic, in order, with the stored embedding.
    REQUIRE(embeddings.wait_until([&](const auto& e) { return e.size() >= steps; }, 20s));
    const auto received = embeddings.samples();
    for (std::size_t i = 0; i < steps; ++i) {
        CHECK(received[i].step() == i + 1);
        CHECK(received[i].embedding() == log->steps[i].embedding);
        CHECK(log->steps[i].source == episode_store::ControlSource::robot);
    }
    // The robot's success verdict calibrates: a second success in the set.
    CHECK(thresholds.wait_until([](const auto& t) { return !t.empty() && t.back().calibration_count() == 2; }, 20s));
    const auto all_events = events.samples();
    REQUIRE(all_events.size() >= 3);
    CHECK(all_events.front().kind() == msg::EVENT_EPISODE_START);
    CHECK(all_events.back().kind() == msg::EVENT_VERDICT);
    CHECK(all_events.back().verdict() == msg::VERDICT_SUCCESS);
    CHECK(alerts.samples().empty());
    stop(*service);
}

TEST_CASE(
    "on the planar engine a clean episode runs under the policy and is stored, its ground truth naming the engine") {
    Cell cell("planar", armada::test::domain::robot_planar_episode, 5.0, "planar");
    auto participant = observer(cell.domain);
    Collector<msg::ThresholdState> thresholds(*participant);
    auto service = cell.float_service();
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    auto node = cell.robot({"--engine", "planar", "--seed", "3", "--episodes", "1", "--rate", "50"});
    const auto summary = finished(*node, 120s);
    CHECK(summary["episodes"] == 1);
    CHECK(summary["successes"] == 1);

    const auto log = cell.episode();
    REQUIRE(log.has_value());
    REQUIRE(log->summary.has_value());
    CHECK(log->summary->at("verdict") == "success");
    CHECK(log->summary->at("ground_truth").at("engine") == "planar");
    CHECK(log->steps.size() == log->summary->at("steps").get<std::size_t>());
    stop(*service);
}

TEST_CASE("a forced failure is detected, rewound to exactly t*, taken over by the simulated operator and finished") {
    Cell cell("takeover", armada::test::domain::robot_alert_takeover, alerting_threshold);
    auto participant = observer(cell.domain);
    Collector<msg::FailureAlert> alerts(*participant);
    Collector<msg::RobotState> states(*participant);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    Collector<msg::RewindReference> references(*participant);
    Collector<msg::ThresholdState> thresholds(*participant);
    auto service = cell.float_service();
    auto dispatcher = cell.dispatcher();
    auto op = cell.simulated_operator("op1");
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    auto node = cell.robot({"--seed", "100", "--force-failure", "knock_over", "--episodes", "1", "--rate", "20"});
    const auto summary = finished(*node, 120s);
    CHECK(summary["alerts"] == 1);
    CHECK(summary["takeovers"] == 1);
    CHECK(summary["successes"] == 1);

    REQUIRE(alerts.wait_until([](const auto& a) { return !a.empty(); }, 5s));
    const auto alert = alerts.samples().front();
    const unsigned t_star = alert.rewind_step();
    INFO("alert at step " << alert.step() << ", rewind to " << t_star);
    CHECK(t_star < alert.step());

    const auto modes = mode_sequence(states.samples());
    const std::vector<msg::RobotMode> expected{msg::MODE_POLICY, msg::MODE_REWINDING, msg::MODE_WAITING_FOR_OPERATOR,
                                               msg::MODE_SCENE_RESET, msg::MODE_TELEOP};
    auto at = modes.begin();
    for (const auto mode : expected) {
        at = std::find(at, modes.end(), mode);
        CHECK(at != modes.end());  // in this order
    }

    const auto log = cell.episode();
    REQUIRE(log.has_value());
    REQUIRE(log->summary.has_value());
    CHECK(log->summary->at("verdict") == "success");
    CHECK(log->summary->at("verdict_source") == "op1");
    CHECK(log->summary->at("intervention_steps").get<int>() > 0);
    // The steps after t* left the episode; the operator's continue it in segment 1.
    REQUIRE(log->steps.size() > t_star);
    CHECK(log->steps[t_star - 1].step == static_cast<int>(t_star));
    CHECK(log->steps[t_star].step == static_cast<int>(t_star) + 1);
    CHECK(log->steps[t_star].segment == 1);
    CHECK(log->steps[t_star].source == episode_store::ControlSource::intervention);
    // The rewind ended where the arm was after step t*.
    const auto rewind = std::find_if(log->events.begin(), log->events.end(),
                                     [](const nlohmann::json& e) { return e["kind"] == "rewind"; });
    REQUIRE(rewind != log->events.end());
    CHECK((*rewind)["to"] == t_star);
    const auto& recorded = log->steps[t_star - 1].pose;
    const auto& ended = (*rewind)["pose"];
    for (int i = 0; i < 3; ++i) {
        CHECK(ended[i].get<double>() == Approx(recorded[i]).margin(1e-3));
    }
    // The operator got the reference views of t*, and FLOAT the new segment's human steps.
    REQUIRE(references.wait_until([](const auto& r) { return !r.empty(); }, 5s));
    CHECK(references.samples().front().rewind_step() == t_star);
    CHECK(!references.samples().front().side_cam().data().empty());
    const auto received = embeddings.samples();
    const auto first_of_segment =
        std::find_if(received.begin(), received.end(), [](const msg::PolicyEmbedding& e) { return e.segment() == 1; });
    REQUIRE(first_of_segment != received.end());
    CHECK(first_of_segment->step() == t_star + 1);
    CHECK(first_of_segment->human_control());

    op->interrupt();
    REQUIRE(op->wait(30s).has_value());
    const auto op_summary = nlohmann::json::parse(op->stdout_text());
    CHECK(op_summary["accepted"] == 1);
    CHECK(op_summary["takeovers"] == 1);
    stop(*dispatcher);
    stop(*service);
}

TEST_CASE(
    "an alert on a robot that was not failing is called a false alarm by the simulated operator, which raises Λ "
    "through the service") {
    Cell cell("false-alarm", armada::test::domain::robot_false_alarm, 0.0);
    // 20 tiny and 20 huge successes: at δ 52.5 the threshold sits on the tiny ones
    // (every episode alerts at once), one false alarm (δ 50) puts it among the huge ones.
    std::string successes;
    for (int k = 0; k < 40; ++k) successes += fmt::format("{}{}", k == 0 ? "" : ", ", k < 20 ? 0.001 : 100.0);
    std::ofstream(cell.state_file)
        << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
           "  - {task: pick_place, policy_version: v1, detector: float, delta: 52.5, successes: ["
        << successes << "]}\n";
    auto participant = observer(cell.domain);
    Collector<msg::ThresholdState> thresholds(*participant);
    Collector<msg::EpisodeEvent> events(*participant);
    Collector<msg::FailureAlert> alerts(*participant);
    auto service = cell.float_service();
    auto dispatcher = cell.dispatcher();
    auto op = cell.simulated_operator("op1");
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    CHECK(thresholds.samples().back().threshold() == Approx(0.001));
    // Seed 1's clean episode: the policy alone finishes it (the clean-episode test).
    auto node = cell.robot({"--seed", "1", "--episodes", "1", "--rate", "20"});
    const auto summary = finished(*node, 120s);
    CHECK(summary["alerts"] == 1);
    CHECK(summary["takeovers"] == 0);

    // The operator said false alarm, and only that.
    REQUIRE(events.wait_until(
        [](const auto& all) {
            return std::any_of(all.begin(), all.end(),
                               [](const auto& e) { return e.verdict() == msg::VERDICT_FALSE_ALARM; });
        },
        10s));
    for (const auto& e : events.samples()) {
        if (e.source_id() == "op1") {
            CHECK((e.kind() != msg::EVENT_VERDICT || e.verdict() == msg::VERDICT_FALSE_ALARM));
            CHECK(e.kind() != msg::EVENT_TAKEOVER_START);
        }
    }
    // δ went down one step: Λ is up among the huge successes.
    REQUIRE(thresholds.wait_until([](const auto& t) { return t.back().delta() == Approx(50.0); }, 20s));
    CHECK(thresholds.samples().back().threshold() > 10.0);
    CHECK(alerts.samples().size() == 1);

    const auto log = cell.episode();
    REQUIRE(log.has_value());
    REQUIRE(log->summary.has_value());
    CHECK(log->summary->at("policy_would_succeed") == true);  // what the operator judged by
    CHECK(log->summary->at("intervention_steps") == 0);
    stop(*op);
    CHECK(nlohmann::json::parse(op->stdout_text())["false_alarms"] == 1);
    stop(*service);
}

TEST_CASE("an operator lost mid-takeover leaves the robot holding still until another operator takes over") {
    Cell cell("operator-lost", armada::test::domain::robot_operator_lost, alerting_threshold);
    auto participant = observer(cell.domain);
    Collector<msg::RobotState> states(*participant);
    Collector<msg::ThresholdState> thresholds(*participant);
    auto service = cell.float_service();
    auto dispatcher = cell.dispatcher();
    auto first = cell.simulated_operator("op1");
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    auto node = cell.robot({"--seed", "100", "--force-failure", "knock_over", "--episodes", "1", "--rate", "10"});
    REQUIRE(states.wait_until([](const auto& s) { return saw_mode(s, msg::MODE_TELEOP, "op1"); }, 90s));
    first->kill();
    const std::size_t killed_at = states.samples().size();
    // Commands stop: it holds; the dispatcher notices the operator gone and the robot asks again.
    REQUIRE(states.wait_until(
        [&](const auto& s) {
            return std::any_of(s.begin() + static_cast<long>(killed_at), s.end(),
                               [](const msg::RobotState& r) { return r.mode() == msg::MODE_HOLDING; });
        },
        10s));
    REQUIRE(states.wait_until(
        [&](const auto& s) {
            return std::any_of(s.begin() + static_cast<long>(killed_at), s.end(), [](const msg::RobotState& r) {
                return r.mode() == msg::MODE_WAITING_FOR_OPERATOR ||
                       (r.mode() == msg::MODE_HOLDING && r.operator_id().size() == 0);
            });
        },
        20s));
    auto second = cell.simulated_operator("op2");
    const auto summary = finished(*node, 120s);
    CHECK(summary["takeovers"] == 2);
    CHECK(summary["successes"] == 1);

    // Between the kill and the second takeover the arm did not move.
    const auto all = states.samples();
    std::optional<robot::Vec3> held;
    bool moved = false;
    for (std::size_t i = killed_at; i < all.size(); ++i) {
        if (all[i].mode() == msg::MODE_TELEOP && all[i].operator_id() == "op2") {
            break;
        }
        if (all[i].mode() == msg::MODE_HOLDING || all[i].mode() == msg::MODE_SCENE_RESET) {
            const auto p = position(all[i].ee_pose());
            if (held && (p - *held).norm() > 1e-6) {
                moved = true;
            }
            held = held.value_or(p);
        }
    }
    CHECK(held.has_value());
    CHECK_FALSE(moved);
    CHECK(saw_mode(all, msg::MODE_TELEOP, "op2"));
    const auto log = cell.episode();
    REQUIRE(log.has_value());
    CHECK(log->summary->at("verdict_source") == "op2");
    stop(*second);
    stop(*dispatcher);
    stop(*service);
}

TEST_CASE(
    "stale, out-of-order and foreign teleop commands are ignored, targets outside the workspace are clamped, and a "
    "silent operator is replaced") {
    Cell cell("teleop-commands", armada::test::domain::robot_teleop_commands, alerting_threshold);
    const std::string robot_config = cell.dir + "/robot.yaml";
    std::ofstream(robot_config) << "robot_id: r1\ntask: pick_place\n"
                                   "teleop:\n  command_deadline_ms: 300\n  reassign_after_s: 2\n"
                                   "  workspace: {min: {x: -0.3, y: -0.3, z: 0.06}, max: {x: 0.2, y: 0.3, z: 0.4}}\n";
    auto participant = observer(cell.domain);
    Collector<msg::RobotState> states(*participant);
    Collector<msg::ThresholdState> thresholds(*participant);
    auto service = cell.float_service();
    auto dispatcher = cell.dispatcher();

    // This test is the operator: a real participant on the queue, sending commands by hand
    // in op1's partition (the robot reads teleop from its session's operator only).
    auto as_op1 = armada::dds::Participant::create({.domain_id = cell.domain,
                                                    .profile = profile,
                                                    .name = "test operator op1",
                                                    .writes_in = armada::dds::operator_partition("op1")});
    REQUIRE(as_op1.ok());
    std::mutex mutex;
    std::optional<msg::Assignment> session;
    armada::fleet::OperatorAgentOptions options;
    options.operator_id = "op1";
    options.participant = as_op1.value();
    options.on_session_start = [&](const msg::Assignment& a) {
        std::lock_guard lock(mutex);
        session = a;
    };
    auto agent = armada::fleet::OperatorAgent::start(options);
    REQUIRE(agent.ok());
    auto commands = as_op1.value()->create_writer<msg::TeleopCommand>();
    REQUIRE(commands.ok());
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    auto node = cell.robot({"--config", robot_config, "--seed", "100", "--force-failure", "knock_over", "--episodes",
                            "1", "--rate", "20"});
    REQUIRE(states.wait_until([](const auto& s) { return saw_mode(s, msg::MODE_SCENE_RESET, "op1"); }, 90s));
    REQUIRE(agent.value()->take_over().ok());
    REQUIRE(states.wait_until([](const auto& s) { return saw_mode(s, msg::MODE_TELEOP); }, 10s));
    const auto assignment_id = [&] {
        std::lock_guard lock(mutex);
        return session->assignment_id().to_string();
    }();
    std::uint64_t seq = 0;
    const auto send = [&](robot::Vec3 target, std::uint64_t number, std::int64_t stamp, const std::string& id) {
        msg::TeleopCommand c;
        c.robot_id("r1");
        c.operator_id("op1");
        c.assignment_id(id);
        c.seq(number);
        c.stamp_ns(stamp);
        c.target().position({target.x(), target.y(), target.z()});
        c.gripper(0.0F);
        c.clutch(true);
        REQUIRE(commands.value().write(c).ok());
    };
    const auto latest = [&] { return states.samples().back(); };
    const auto stream = [&](robot::Vec3 target, std::chrono::milliseconds how_long) {
        const auto until = std::chrono::steady_clock::now() + how_long;
        while (std::chrono::steady_clock::now() < until) {
            send(target, ++seq, armada::now_ns(), assignment_id);
            std::this_thread::sleep_for(20ms);
        }
    };
    // Valid, relative to the takeover pose: a zero target holds the pose.
    stream(robot::Vec3::Zero(), 500ms);
    const robot::Vec3 start = position(latest().ee_pose());
    // Stale, out of order, for another assignment: none moves the arm.
    const auto bad_for = [&](std::chrono::milliseconds how_long) {
        const auto until = std::chrono::steady_clock::now() + how_long;
        while (std::chrono::steady_clock::now() < until) {
            send({0.1, 0.0, 0.0}, seq + 100, armada::now_ns() - 2'000'000'000, assignment_id);  // stale
            send({0.1, 0.0, 0.0}, 1, armada::now_ns(), assignment_id);                          // out of order
            send({0.1, 0.0, 0.0}, seq + 200, armada::now_ns(), "someone-else");                 // foreign
            std::this_thread::sleep_for(20ms);
        }
    };
    bad_for(800ms);
    CHECK((position(latest().ee_pose()) - start).norm() < 1e-6);
    CHECK(latest().mode() == msg::MODE_HOLDING);  // nothing valid for longer than the deadline
    // Far below the table and beyond the workspace's x: clamped to the workspace.
    stream({0.0, 0.0, 0.0}, 300ms);  // back: re-anchored where the arm holds
    stream({1.0, 0.0, -1.0}, 3000ms);
    const auto clamped = position(latest().ee_pose());
    CHECK(clamped.z() == Approx(0.06).margin(1e-6));
    CHECK(clamped.x() == Approx(0.2).margin(1e-6));
    // This operator falls silent (alive, away from the desk): after reassign_after_s
    // the robot gives the session up and another operator finishes the episode.
    agent.value()->set_away(true);
    auto second = cell.simulated_operator("op2");
    const auto summary = finished(*node, 90s);
    CHECK(summary["teleop"]["stale"].get<int>() > 0);
    CHECK(summary["teleop"]["out_of_order"].get<int>() > 0);
    CHECK(summary["teleop"]["wrong_sender"].get<int>() > 0);
    CHECK(summary["teleop"]["clamped"].get<int>() > 0);
    CHECK(summary["takeovers"] == 2);
    const auto log = cell.episode();
    REQUIRE(log.has_value());
    CHECK(log->summary->at("verdict_source") == "op2");
    CHECK(std::any_of(log->events.begin(), log->events.end(),
                      [](const nlohmann::json& e) { return e["kind"] == "gave_up" && e["operator_id"] == "op1"; }));
    stop(*second);
    agent.value().reset();
    stop(*dispatcher);
    stop(*service);
}

TEST_CASE("a SIGKILLed robot's episode store keeps every step it published") {
    Cell cell("killed", armada::test::domain::robot_killed, 5.0);
    auto participant = observer(cell.domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    // As under systemd, whose StateDirectory= sets this.
    const std::vector<std::string> state{"STATE_DIRECTORY=" + cell.dir + "/state"};
    auto node = cell.robot({"--seed", "1", "--rate", "50"}, state);
    REQUIRE(embeddings.wait_until([](const auto& e) { return e.size() >= 30; }, 60s));
    node->kill();
    const auto received = embeddings.samples();
    const auto log = cell.episode();
    REQUIRE(log.has_value());
    CHECK_FALSE(log->summary.has_value());
    REQUIRE(log->steps.size() >= received.size());
    for (std::size_t i = 0; i < received.size(); ++i) {
        CHECK(log->steps[i].embedding == received[i].embedding());
    }
    // A restarted node continues with the next episode number.
    auto again = cell.robot({"--seed", "1", "--rate", "200", "--episodes", "1"}, state);
    finished(*again, 60s);
    REQUIRE(cell.episode(1).has_value());
    CHECK(cell.episode(1)->header["episode"] == 1);
    // And so does one whose store is gone: its counter is kept apart.
    std::filesystem::remove_all(cell.dir + "/store");
    auto without_store = cell.robot({"--seed", "1", "--rate", "200", "--episodes", "1"}, state);
    finished(*without_store, 60s);
    REQUIRE(cell.episode(0).has_value());
    CHECK(cell.episode(0)->header["episode"] == 2);
    CHECK(armada::episode_store::read_episode_counter(cell.dir + "/state/robot-r1.next_episode").value() == 3);
}

TEST_CASE("armada robot tells systemd when it is ready and feeds the watchdog from its control loop") {
    Cell cell("systemd", armada::test::domain::robot_systemd, 5.0);
    armada::test::NotifySocket notify(cell.dir + "/notify.sock");
    REQUIRE(notify.bound());
    auto node = cell.robot({"--seed", "1", "--rate", "20"}, {"NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=400000"});
    const auto messages = notify.receive_until_pings(5);
    REQUIRE(!messages.empty());
    CHECK_THAT(messages.front(), Catch::StartsWith("READY=1"));
    CHECK(std::count(messages.begin(), messages.end(), "WATCHDOG=1") >= 5);
    stop(*node);
}
