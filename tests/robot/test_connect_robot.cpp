// A robot that is not the simulation: the robot node on `backend: external`
// with the example Python arm driver, on `policy.kind: external` with the
// example Python policy process, on the learned TorchScript policy, and on
// the example backend plugin. Every part is a real process on real DDS.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/policy/visuomotor_policy.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Collector;
using armada::test::Process;
using armada::test::run_armada;

const std::string profile = "loopback-udp";  // processes are killed and restarted (loopback.xml)
const std::string examples = std::string(ARMADA_SOURCE_DIR) + "/examples/python/";
constexpr double goal[3] = {0.2, 0.1, 0.1};

std::unique_ptr<Process> python(const std::string& script, std::vector<std::string> args) {
    args.insert(args.begin(), examples + script);
    return std::make_unique<Process>(ARMADA_PYTHON, std::move(args),
                                     std::vector<std::string>{"PYTHONPATH=" ARMADA_PYTHON_MODULE_DIR});
}

std::unique_ptr<Process> arm_driver(int domain, std::vector<std::string> extra = {}, const std::string& id = "r1") {
    std::vector<std::string> args{"--robot-id", id, "--domain-id", std::to_string(domain), "--profile", profile};
    args.insert(args.end(), extra.begin(), extra.end());
    return python("arm_driver.py", std::move(args));
}

std::unique_ptr<Process> reach_policy(int domain, const std::string& id = "r1") {
    return python("policy.py", {"--robot-id", id, "--domain-id", std::to_string(domain), "--profile", profile, "--goal",
                                "0.2", "0.1", "0.1"});
}

// robot-<id>.yaml, with `more` appended.
std::string robot_config(const std::string& dir, int domain, const std::string& more, const std::string& id = "r1") {
    const std::string path = dir + "/robot-" + id + ".yaml";
    std::ofstream(path) << fmt::format(
        "robot_id: {}\ntask: reach\npause_between_episodes_s: 0.2\ndata_dir: {}/store\n"
        "dds: {{domain_id: {}, profile: {}}}\n{}",
        id, dir, domain, profile, more);
    return path;
}

std::unique_ptr<Process> robot(const std::string& config) {
    return std::make_unique<Process>(armada::test::armada_binary(),
                                     std::vector<std::string>{"robot", "--config", config, "--json"});
}

std::shared_ptr<armada::dds::Participant> test_participant(int domain) {
    auto participant = armada::dds::Participant::create({domain, profile, "test", nullptr});
    REQUIRE(participant.ok());
    return participant.value();
}

double distance_to_goal(const msg::ArmState& s) {
    const auto& p = s.ee_pose().position();
    return std::hypot(p[0] - goal[0], p[1] - goal[1], p[2] - goal[2]);
}

// A tiny untrained visuomotor policy: what it commands does not matter here, that it runs does.
std::string tiny_policy(const std::string& dir) {
    armada::policy::PolicyShape shape;
    shape.embedding_dim = 24;
    shape.image_size = 24;
    shape.channels = 8;
    shape.hidden = 32;
    shape.modes = 2;
    armada::policy::Normalisation n;
    n.proprio_std.fill(1.0F);
    n.action_scale.fill(0.01F);
    auto model = armada::policy::VisuomotorPolicy::create(shape, n, 1);
    REQUIRE(model.ok());
    const std::string path = dir + "/tiny.pt";
    REQUIRE(model->save(path).ok());
    return path;
}

std::set<std::uint32_t> steps_of(const std::vector<msg::PolicyEmbedding>& embeddings, std::uint32_t episode) {
    std::set<std::uint32_t> steps;
    for (const auto& e : embeddings) {
        if (e.episode().episode() == episode) steps.insert(e.step());
    }
    return steps;
}

}  // namespace

TEST_CASE("a Python arm driver and a Python policy process run a robot: the arm goes where the policy sends it") {
    const int domain = armada::test::domain::python_fleet;
    const std::string dir = armada::test::scratch_dir("connect-python-fleet");
    auto participant = test_participant(domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    Collector<msg::ArmState> states(*participant);
    Collector<msg::ArmCommand> commands(*participant);

    auto driver = arm_driver(domain);
    auto policy = reach_policy(domain);
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    REQUIRE(embeddings.wait_for_matched(1, 30s));  // the policy process is up
    auto node = robot(robot_config(dir, domain,
                                   "backend: external\npolicy: {kind: external}\nmax_steps: 30\n"
                                   "episodes: 2\n"));
    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["episodes"] == 2);
    CHECK(summary["policy_steps"] == 60);
    CHECK(summary["interrupted_episodes"] == 0);

    // One command per step; the policy's embeddings and chunks for every step from 1 on, of both episodes.
    CHECK(commands.samples().size() <= 60);  // best effort: all but a lost one
    CHECK(commands.samples().size() >= 55);
    REQUIRE(embeddings.wait_until([](const auto& e) { return e.size() >= 60; }, 10s));
    std::set<std::uint32_t> all_steps;
    for (std::uint32_t t = 1; t <= 30; ++t) all_steps.insert(t);
    CHECK(steps_of(embeddings.samples(), 0) == all_steps);
    CHECK(steps_of(embeddings.samples(), 1) == all_steps);
    const auto first = embeddings.samples().front();
    CHECK(first.embedding().size() == 64);
    CHECK(first.action_sample_count() == 16);
    CHECK(first.action_horizon() == 8);
    CHECK(first.action_dim() == 4);
    // The reach is 0.3 m at 2 cm a step: the arm is at the goal long before step 30. Where it came closest, not
    // where it stopped: on a loaded machine the driver once lagged the last steps and stopped 5 mm short when the
    // node's commands ended.
    double closest = 1e9;
    for (const auto& s : states.samples()) closest = std::min(closest, distance_to_goal(s));
    CHECK(closest < 0.005);
    CHECK(distance_to_goal(states.samples().back()) < 0.02);

    // The store keeps the policy process's embedding with every step (what FLOAT's library is built from).
    auto stored = armada::episode_store::list_store_episodes(dir + "/store");
    REQUIRE(stored.ok());
    REQUIRE(stored->size() == 2);
    CHECK(summary["stored_embeddings"].get<int>() >= 58);  // best effort, as the commands
    CHECK(summary["refused_embeddings"] == 0);
    for (const auto& episode : *stored) {
        auto log = armada::episode_store::read_episode(episode);
        REQUIRE(log.ok());
        REQUIRE(log->steps.size() == 30);
        const auto embedded = std::count_if(log->steps.begin(), log->steps.end(),
                                            [](const auto& step) { return step.embedding.size() == 64; });
        CHECK(embedded >= 29);  // the last one may come after the node stopped listening
    }
    policy->terminate();
    driver->terminate();
    CHECK(driver->wait(10s) == 0);
    CHECK(policy->wait(10s) == 0);
}

TEST_CASE(
    "two robots, each with its own Python driver and policy process, beside a dispatcher and an operator: an alert "
    "rewinds one through its driver and the operator serves it, the other runs on") {
    const int domain = armada::test::domain::python_fleet_served;
    const std::string dir = armada::test::scratch_dir("connect-python-served");
    const std::string d = std::to_string(domain);
    auto participant = test_participant(domain);
    Collector<msg::Observation> observations(*participant);
    Collector<msg::RobotState> states(*participant);
    auto alert_writer = participant->create_writer<msg::FailureAlert>();
    REQUIRE(alert_writer.ok());

    Process dispatcher(armada::test::armada_binary(), {"dispatch", "--domain", d, "--profile", profile});
    Process op(armada::test::armada_binary(),
               {"operator", "--headless", "--simulated", "--id", "op1", "--behaviour", "hold", "--hold", "0.5",
                "--verdict", "success", "--domain", d, "--profile", profile, "--json"});
    std::map<std::string, std::unique_ptr<Process>> drivers, policies, nodes;
    for (const std::string id : {"r1", "r2"}) {
        drivers[id] = arm_driver(domain, {}, id);
        policies[id] = reach_policy(domain, id);
        nodes[id] = robot(
            robot_config(dir, domain, "backend: external\npolicy: {kind: external}\nmax_steps: 60\nepisodes: 1\n", id));
    }
    // FLOAT's alert for r2 at the step it has reached, rewinding it to step 5 (the test stands in for the service,
    // whose detection the simulated fleet's tests cover).
    const auto r2_at = [](std::uint32_t step) {
        return [step](const std::vector<msg::Observation>& all) {
            return std::any_of(all.begin(), all.end(),
                               [step](const auto& o) { return o.robot_id() == "r2" && o.step() >= step; });
        };
    };
    REQUIRE(observations.wait_until(r2_at(10), 60s));
    REQUIRE(alert_writer->wait_for_matched(2, 30s));
    const auto seen = observations.samples();
    const auto last = std::find_if(seen.rbegin(), seen.rend(), [](const auto& o) { return o.robot_id() == "r2"; });
    msg::FailureAlert alert;
    alert.robot_id("r2");
    alert.episode(last->episode());
    alert.segment(last->segment());
    alert.step(last->step());
    alert.detector("float");
    alert.index(1.0);
    alert.threshold(0.5);
    alert.rewind_step(5);
    alert.stamp_ns(armada::now_ns());
    REQUIRE(alert_writer->write(alert).ok());

    std::map<std::string, nlohmann::json> summaries;
    for (auto& [id, node] : nodes) {
        REQUIRE(node->wait(120s) == 0);
        INFO(node->stderr_text());
        summaries[id] = nlohmann::json::parse(node->stdout_text());
    }
    CHECK(summaries["r2"]["alerts"] == 1);
    CHECK(summaries["r2"]["episodes"] == 1);
    CHECK(summaries["r1"]["alerts"] == 0);
    CHECK(summaries["r1"]["policy_steps"] == 60);  // r2's alert and service never held it

    // r2 went back through its driver to where it was after step 5, waited, and op1's verdict ended its episode.
    const auto modes_of = [&](const std::string& id) {
        std::set<msg::RobotMode> modes;
        for (const auto& s : states.samples()) {
            if (s.robot_id() == id) modes.insert(s.mode());
        }
        return modes;
    };
    CHECK(modes_of("r2").count(msg::MODE_REWINDING) == 1);
    CHECK(modes_of("r2").count(msg::MODE_WAITING_FOR_OPERATOR) == 1);
    CHECK(modes_of("r1").count(msg::MODE_REWINDING) == 0);
    auto stored = armada::episode_store::list_store_episodes(dir + "/store");
    REQUIRE(stored.ok());
    REQUIRE(stored->size() == 2);
    std::optional<armada::episode_store::EpisodeLog> r2_log;
    for (const auto& episode : *stored) {
        if (episode.find("/r2/") != std::string::npos) r2_log = armada::episode_store::read_episode(episode).value();
    }
    REQUIRE(r2_log.has_value());
    REQUIRE(r2_log->summary.has_value());
    CHECK(r2_log->summary->at("verdict") == "success");
    CHECK(r2_log->summary->at("verdict_source") == "op1");
    const auto rewind = std::find_if(r2_log->events.begin(), r2_log->events.end(),
                                     [](const nlohmann::json& e) { return e["kind"] == "rewind"; });
    REQUIRE(rewind != r2_log->events.end());
    CHECK((*rewind)["to"] == 5);
    REQUIRE(r2_log->steps.size() >= 5);
    for (int i = 0; i < 3; ++i) {
        CHECK((*rewind)["pose"][i].get<double>() == Approx(r2_log->steps[4].pose[i]).margin(5e-3));
    }
    CHECK_FALSE(r2_log->rewound.empty());

    op.interrupt();
    REQUIRE(op.wait(30s).has_value());
    CHECK(nlohmann::json::parse(op.stdout_text())["accepted"] == 1);
    dispatcher.interrupt();
    CHECK(dispatcher.wait(30s) == 0);
    for (auto* processes : {&policies, &drivers}) {
        for (auto& [id, process] : *processes) process->terminate();
        for (auto& [id, process] : *processes) CHECK(process->wait(10s) == 0);
    }
}

TEST_CASE("the node holds still while its arm driver is gone, ends that episode, and goes on once a driver is back") {
    const int domain = armada::test::domain::driver_silent;
    const std::string dir = armada::test::scratch_dir("connect-driver-silent");
    auto participant = test_participant(domain);
    Collector<msg::RobotState> robot_states(*participant);
    Collector<msg::ArmCommand> commands(*participant);
    Collector<msg::ArmState> states(*participant);

    auto driver = arm_driver(domain);
    auto policy = reach_policy(domain);
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    auto node = robot(robot_config(dir, domain,
                                   "backend: external\npolicy: {kind: external}\nmax_steps: 60\n"
                                   "episodes: 2\n"));
    REQUIRE(robot_states.wait_until([](const auto& s) { return !s.empty() && s.back().step() >= 5; }, 60s));
    driver->kill();
    // external.timeout_ms (200 ms) after the last arm_state the node stops commanding; then a quiet second.
    std::this_thread::sleep_for(400ms);
    const auto sent = commands.samples().size();
    std::this_thread::sleep_for(1s);  // the quiet period being measured
    CHECK(commands.samples().size() == sent);
    CHECK(node->running());

    driver = arm_driver(domain, {"--start", "0.1", "0.0", "0.3"});
    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["episodes"] == 2);
    CHECK(summary["interrupted_episodes"] == 1);  // the one the driver left
    CHECK(summary["failed_moves"] >= 10);
    CHECK(commands.samples().size() > sent);
    CHECK_THAT(node->stderr_text(), Catch::Contains("the arm driver of robot 'r1'"));
    policy->terminate();
    driver->terminate();
}

TEST_CASE("a driver that stalls for a few periods holds the episode, which goes on with the step it was at") {
    const int domain = armada::test::domain::driver_stall;
    const std::string dir = armada::test::scratch_dir("connect-driver-stall");
    auto participant = test_participant(domain);
    Collector<msg::RobotState> robot_states(*participant);
    Collector<msg::ArmState> states(*participant);
    auto driver = arm_driver(domain);
    auto policy = reach_policy(domain);
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    auto node = robot(robot_config(dir, domain,
                                   "backend: external\npolicy: {kind: external}\nmax_steps: 40\n"
                                   "episodes: 1\n"));
    REQUIRE(robot_states.wait_until([](const auto& s) { return !s.empty() && s.back().step() >= 5; }, 60s));
    // Silent past external.timeout_ms for about five periods: the node holds, the policy's answer waits.
    driver->pause();
    std::this_thread::sleep_for(700ms);  // the stall being survived
    driver->resume();
    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["interrupted_episodes"] == 0);
    CHECK(summary["policy_steps"] == 40);
    CHECK(summary["failed_moves"] >= 2);
    CHECK(summary["backend"]["silent_periods"] >= 2);
    CHECK(summary["policy"]["executed"] == 40);  // each step's action once, also the one held over
    policy->terminate();
    driver->terminate();
}

TEST_CASE("the node waits for a policy process, holds while it stalls past its deadline, and goes on when it answers") {
    const int domain = armada::test::domain::policy_silent;
    const std::string dir = armada::test::scratch_dir("connect-policy-silent");
    auto participant = test_participant(domain);
    Collector<msg::RobotState> robot_states(*participant);
    Collector<msg::ArmCommand> commands(*participant);
    Collector<msg::ArmState> states(*participant);

    auto driver = arm_driver(domain);
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    // No policy process yet: the node starts no episode and commands nothing.
    auto node = robot(robot_config(dir, domain,
                                   "backend: external\npolicy: {kind: external}\nmax_steps: 40\n"
                                   "episodes: 1\n"));
    REQUIRE(robot_states.wait_until([](const auto& s) { return s.size() >= 20; }, 30s));
    CHECK(commands.samples().empty());
    for (const auto& s : robot_states.samples()) CHECK(s.mode() == msg::MODE_IDLE);

    auto policy = reach_policy(domain);
    REQUIRE(commands.wait_until([](const auto& c) { return c.size() >= 5; }, 30s));
    // Stalled for half a second: five control periods without an answer (ten would end the episode).
    policy->pause();
    std::this_thread::sleep_for(150ms);  // answers already on their way land
    const auto sent = commands.samples().size();
    const auto step = robot_states.samples().back().step();
    std::this_thread::sleep_for(350ms);  // the quiet period being measured
    CHECK(commands.samples().size() == sent);
    CHECK(robot_states.samples().back().step() == step);
    policy->resume();

    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["episodes"] == 1);
    CHECK(summary["interrupted_episodes"] == 0);
    CHECK(summary["policy_steps"] == 40);
    CHECK(summary["failed_moves"] >= 2);
    CHECK_THAT(node->stderr_text(), Catch::Contains("no policy_action for step"));
    policy->terminate();
    driver->terminate();
}

TEST_CASE("the learned TorchScript policy drives an external arm, in the node and in a Python policy process") {
    const int domain = armada::test::domain::torchscript_external;
    const std::string dir = armada::test::scratch_dir("connect-torchscript");
    const std::string model = tiny_policy(dir);
    auto participant = test_participant(domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    Collector<msg::ArmState> states(*participant);
    auto driver = arm_driver(domain, {"--image-size", "48"});
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));

    SECTION("in the node") {
        auto node =
            robot(robot_config(dir, domain,
                               fmt::format("backend: external\npolicy: {{kind: torchscript, file: {}}}\nmax_steps: 10\n"
                                           "episodes: 1\n",
                                           model)));
        REQUIRE(node->wait(90s) == 0);
        const auto summary = nlohmann::json::parse(node->stdout_text());
        CHECK(summary["policy_steps"] == 10);
        CHECK(summary["interrupted_episodes"] == 0);  // a loaded machine may cost the driver a period
        CHECK(summary["policy"]["kind"] == "torchscript");
    }
    SECTION("in a Python process") {
        auto policy = python("policy.py", {"--robot-id", "r1", "--domain-id", std::to_string(domain), "--profile",
                                           profile, "--policy-file", model});
        REQUIRE(embeddings.wait_for_matched(1, 30s));
        auto node = robot(robot_config(dir, domain,
                                       "backend: external\npolicy: {kind: external}\nmax_steps: 10\n"
                                       "episodes: 1\n"));
        REQUIRE(node->wait(90s) == 0);
        const auto summary = nlohmann::json::parse(node->stdout_text());
        CHECK(summary["policy_steps"] == 10);
        CHECK(summary["policy"]["executed"] == 10);
        policy->terminate();
        CHECK(policy->wait(10s) == 0);
        INFO(policy->stderr_text());
    }
    // Either way FLOAT gets the policy's own latent for every step, with sampled chunks.
    REQUIRE(embeddings.wait_until([](const auto& e) { return e.size() >= 10; }, 10s));
    CHECK(steps_of(embeddings.samples(), 0).size() == 10);
    for (const auto& e : embeddings.samples()) {
        CHECK(e.embedding().size() == 24);
        if (e.action_sample_count() > 0) CHECK(e.action_samples().size() == e.action_sample_count() * 8u * 4u);
    }
    const auto received = embeddings.samples();
    CHECK(std::any_of(received.begin(), received.end(), [](const auto& e) { return e.action_sample_count() == 16; }));
    driver->terminate();
}

TEST_CASE("the example backend plugin is loaded by path and runs a robot to the goal it can see") {
    const int domain = armada::test::domain::backend_plugin;
    const std::string dir = armada::test::scratch_dir("connect-plugin");
    auto participant = test_participant(domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    auto policy = reach_policy(domain);
    REQUIRE(embeddings.wait_for_matched(1, 30s));
    auto node = robot(robot_config(
        dir, domain,
        fmt::format(
            "backend: plugin\nplugin:\n  path: {}\n  config: {{start: [0.0, 0.0, 0.3], goal: [0.2, 0.1, 0.1]}}\n"
            "policy: {{kind: external}}\nmax_steps: 40\nepisodes: 2\n",
            ARMADA_BACKEND_PLUGIN)));
    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    // The plugin tells when its arm is at the goal: both episodes end as successes, well before the cap.
    CHECK(summary["episodes"] == 2);
    CHECK(summary["successes"] == 2);
    CHECK(summary["policy_steps"] < 40);
    CHECK(summary["backend"]["name"] == "point_arm");
    policy->terminate();
}

TEST_CASE("a plugin that cannot be loaded, is not a plugin or refuses its config stops the node with the reason") {
    const std::string dir = armada::test::scratch_dir("connect-bad-plugin");
    const auto refused = [&](const std::string& plugin) {
        return run_armada({"robot", "--config",
                           robot_config(dir, armada::test::domain::backend_plugin,
                                        "backend: plugin\n" + plugin + "policy: {kind: external}\nepisodes: 1\n")},
                          30s);
    };
    const auto missing = refused("plugin: {path: " + dir + "/nothing.so}\n");
    CHECK(missing.exit_code == 2);
    CHECK_THAT(missing.err, Catch::Contains("plugin.path: cannot load " + dir + "/nothing.so"));
    const auto not_a_plugin = refused("plugin: {path: libm.so.6}\n");
    CHECK(not_a_plugin.exit_code == 2);
    CHECK_THAT(not_a_plugin.err, Catch::Contains("not an armada backend plugin"));
    const auto bad_config =
        refused(fmt::format("plugin: {{path: {}, config: {{start: [1, 2]}}}}\n", ARMADA_BACKEND_PLUGIN));
    CHECK(bad_config.exit_code == 2);
    CHECK_THAT(bad_config.err, Catch::Contains("the plugin refused to start: plugin.config.start: expected [x, y, z]"));
}

TEST_CASE(
    "a driver's non-finite pose, undecodable frames and a non-finite action are refused and counted, and the robot "
    "runs on") {
    const int domain = armada::test::domain::driver_bad_samples;
    const std::string dir = armada::test::scratch_dir("connect-bad-samples");
    auto participant = test_participant(domain);
    Collector<msg::ArmState> states(*participant);
    auto bad_states = participant->create_writer<msg::ArmState>();
    auto bad_frames = participant->create_writer<msg::CameraFrames>();
    REQUIRE(bad_states.ok());
    REQUIRE(bad_frames.ok());
    auto bad_actions = participant->create_writer<msg::PolicyAction>();
    REQUIRE(bad_actions.ok());
    auto driver = arm_driver(domain);
    auto policy = reach_policy(domain);
    REQUIRE(states.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    auto node = robot(robot_config(dir, domain,
                                   "backend: external\npolicy: {kind: external}\nmax_steps: 30\n"
                                   "episodes: 1\n"));
    REQUIRE(bad_states->wait_for_matched(2, 30s));  // the node's reader beside the test's own
    msg::ArmState nan_pose;
    nan_pose.robot_id("r1");
    nan_pose.ee_pose().position({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.3});
    msg::CameraFrames garbage;
    garbage.robot_id("r1");
    garbage.seq(1'000'000);
    garbage.side_cam().format("jpeg");
    garbage.side_cam().width(96);
    garbage.side_cam().height(96);
    garbage.side_cam().data(std::vector<std::uint8_t>(500, 0x42));
    garbage.wrist_cam(garbage.side_cam());
    for (int i = 0; i < 5; ++i) {
        REQUIRE(bad_states->write(nan_pose).ok());
        REQUIRE(bad_frames->write(garbage).ok());
        std::this_thread::sleep_for(100ms);  // among the driver's own samples, one period apart
    }
    REQUIRE(bad_actions->wait_for_matched(1, 30s));  // the node's reader: reliable, so it arrives
    msg::PolicyAction nan_action;
    nan_action.robot_id("r1");
    nan_action.step(3);
    nan_action.displacement({0.0, std::numeric_limits<double>::infinity(), 0.0});
    REQUIRE(bad_actions->write(nan_action).ok());
    REQUIRE(node->wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["episodes"] == 1);
    CHECK(summary["policy_steps"] == 30);
    CHECK(summary["policy"]["rejected"] == 1);
    CHECK_THAT(node->stderr_text(), Catch::Contains("the displacement or gripper is not finite"));
    CHECK(summary["backend"]["rejected"] >= 1);  // best effort: most of the five, not all, need arrive
    CHECK_THAT(node->stderr_text(), Catch::Contains("the pose, gripper or wrench is not finite"));
    policy->terminate();
    driver->terminate();
}

TEST_CASE("an installed armada builds the example backend plugin out of tree, and its robot node runs it") {
    const std::string dir = armada::test::scratch_dir("connect-installed-plugin");
    const std::string prefix = dir + "/usr";
    const auto installed =
        armada::test::run_program(ARMADA_CMAKE, {"--install", ARMADA_BUILD_DIR, "--prefix", prefix}, 120s);
    REQUIRE(installed.exit_code == 0);
    const auto configured = armada::test::run_program(
        ARMADA_CMAKE,
        {"-S", ARMADA_SOURCE_DIR "/examples/backend_plugin", "-B", dir + "/plugin", "-DCMAKE_PREFIX_PATH=" + prefix},
        120s);
    INFO(configured.out << configured.err);
    REQUIRE(configured.exit_code == 0);
    const auto built = armada::test::run_program(ARMADA_CMAKE, {"--build", dir + "/plugin"}, 240s);
    INFO(built.out << built.err);
    REQUIRE(built.exit_code == 0);

    // The installed executable with the plugin, and the installed Python module for the policy.
    const int domain = armada::test::domain::installed_plugin;
    auto participant = test_participant(domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    Process policy(ARMADA_PYTHON,
                   {examples + "policy.py", "--robot-id", "r1", "--domain-id", std::to_string(domain), "--profile",
                    profile, "--goal", "0.2", "0.1", "0.1"},
                   {"PYTHONPATH=" + prefix + "/" ARMADA_PYTHON_INSTALL_DIR});
    REQUIRE(embeddings.wait_for_matched(1, 30s));
    const std::string config = robot_config(
        dir, domain,
        fmt::format("backend: plugin\nplugin: {{path: {}/plugin/libpoint_arm_backend.so}}\npolicy: {{kind: external}}\n"
                    "max_steps: 40\nepisodes: 1\n",
                    dir));
    Process node(prefix + "/bin/armada", {"robot", "--config", config, "--json"});
    REQUIRE(node.wait(90s) == 0);
    const auto summary = nlohmann::json::parse(node.stdout_text());
    CHECK(summary["successes"] == 1);
    CHECK(summary["backend"]["name"] == "point_arm");
    policy.terminate();
}

TEST_CASE("a plugin whose state() throws is never moved: every period fails and the episode ends interrupted") {
    const int domain = armada::test::domain::throwing_plugin;
    const std::string dir = armada::test::scratch_dir("connect-throwing-plugin");
    auto participant = test_participant(domain);
    Collector<msg::PolicyEmbedding> embeddings(*participant);
    auto policy = reach_policy(domain);
    REQUIRE(embeddings.wait_for_matched(1, 30s));
    auto node =
        robot(robot_config(dir, domain,
                           fmt::format("backend: plugin\nplugin: {{path: {}, config: {{moves: {}/moves.txt}}}}\n"
                                       "policy: {{kind: external}}\nmax_steps: 20\nepisodes: 1\n",
                                       ARMADA_THROWING_PLUGIN, dir)));
    REQUIRE(node->wait(90s) == 1);  // its only episode was interrupted
    const auto summary = nlohmann::json::parse(node->stdout_text());
    CHECK(summary["interrupted_episodes"] == 1);
    CHECK(summary["failed_moves"] >= 10);
    CHECK_FALSE(std::filesystem::exists(dir + "/moves.txt"));  // not one command reached the arm
    CHECK_THAT(node->stderr_text(), Catch::Contains("state() threw: the arm's connection is gone"));
    policy->terminate();
}
