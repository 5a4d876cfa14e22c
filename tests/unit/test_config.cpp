// Each configuration error yields the message documented in
// docs/configuration.md, naming the file, the line and the key.

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>

#include "armada/config/dispatch_config.hpp"
#include "armada/config/float_config.hpp"
#include "armada/config/operator_config.hpp"
#include "armada/config/record_config.hpp"
#include "armada/config/robot_config.hpp"
#include "armada/config/service_config.hpp"
#include "process.hpp"

namespace {

namespace config = armada::config;

std::string write_yaml(const std::string& name, const std::string& text) {
    const std::string path = armada::test::scratch_dir("config-" + name) + "/" + name + ".yaml";
    std::ofstream(path) << text;
    return path;
}

std::string robot_error(const std::string& name, const std::string& text) {
    const std::string path = write_yaml(name, text);
    auto loaded = config::load_robot_config(path);
    REQUIRE_FALSE(loaded.ok());
    return loaded.error().message;
}

const std::string valid_robot = "robot_id: robot_1\ntask: pick_place\n";

}  // namespace

TEST_CASE("the shipped example configurations are valid") {
    const std::string dir = std::string(ARMADA_SOURCE_DIR) + "/config/";
    for (const auto& kind : config::service_kinds()) {
        INFO(kind);
        auto checked = config::check_config(kind, dir + kind + ".yaml");
        CHECK(checked.ok());
        if (!checked) {
            FAIL_CHECK(checked.error().message);
        }
    }
}

TEST_CASE("a valid robot configuration loads with defaults and values") {
    auto loaded = config::load_robot_config(
        write_yaml("robot_ok", valid_robot + "control_rate_hz: 20\ndds:\n  domain_id: 7\n  profile: lan\n"));
    REQUIRE(loaded.ok());
    CHECK(loaded->robot_id == "robot_1");
    CHECK(loaded->control_rate_hz == 20.0);
    CHECK(loaded->max_steps == 300);
    CHECK(loaded->common.dds.domain_id == 7);
    CHECK(loaded->common.dds.profile == "lan");
}

TEST_CASE("a missing file is named, and so is one that is not a regular file") {
    auto loaded = config::load_robot_config("/nonexistent/robot.yaml");
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message == "/nonexistent/robot.yaml: cannot read the file (missing or not readable)");
    auto endless = config::load_robot_config("/dev/zero");  // read whole, it would never end
    REQUIRE_FALSE(endless.ok());
    CHECK(endless.error().message == "/dev/zero: not a regular file");
}

TEST_CASE("a YAML syntax error names the line and column") {
    const std::string path = write_yaml("syntax", "robot_id: [unclosed\ntask: x\n");
    auto loaded = config::load_robot_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK_THAT(loaded.error().message,
               Catch::StartsWith(path + ":2:5: YAML syntax error: end of sequence flow not found"));
}

TEST_CASE("a missing required key is named at its parent mapping") {
    const std::string path = write_yaml("missing", "task: pick_place\n");
    auto loaded = config::load_robot_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message == path + ":1:1: robot_id: required key is missing");
}

TEST_CASE("a value of the wrong type names key, line and what was found") {
    const std::string path = write_yaml("type", valid_robot + "max_steps: many\n");
    CHECK(robot_error("type", valid_robot + "max_steps: many\n") ==
          path + ":3:12: max_steps: expected an integer, got 'many'");
}

TEST_CASE("a number out of range gives the range") {
    const std::string text = valid_robot + "dds:\n  domain_id: 300\n";
    const std::string path = write_yaml("range", text);
    CHECK(robot_error("range", text) == path + ":4:14: dds.domain_id: must be between 0 and 232, got 300");
}

TEST_CASE("a choice outside the allowed set lists the choices") {
    const std::string path = write_yaml("choice", "policy: lifo\n");
    auto loaded = config::load_dispatch_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message ==
          path + ":1:9: policy: must be one of fifo, margin, ageing, fleet_dagger, got 'lifo'");
}

TEST_CASE("an unknown key, usually a typo, is reported") {
    const std::string text = valid_robot + "control_rate: 10\n";
    const std::string path = write_yaml("unknown", text);
    CHECK(robot_error("unknown", text) == path + ":3:1: control_rate: unknown key (misspelt, or not valid here)");
}

TEST_CASE("an id that cannot travel in a DDS key is refused") {
    const std::string text = "robot_id: robot 1\ntask: pick_place\n";
    const std::string path = write_yaml("id", text);
    CHECK(robot_error("id", text) ==
          path + ":1:11: robot_id: may hold only letters, digits, '_', '-' and '.', got 'robot 1'");
}

TEST_CASE("an id longer than 64 characters is refused") {
    const std::string text = "robot_id: " + std::string(70, 'r') + "\ntask: pick_place\n";
    const std::string path = write_yaml("long_id", text);
    CHECK(robot_error("long_id", text) == path + ":1:11: robot_id: must be 1 to 64 characters long, got 70");
}

TEST_CASE("a section that is not a mapping is refused") {
    const std::string text = valid_robot + "camera: [96, 96]\n";
    const std::string path = write_yaml("not_map", text);
    CHECK(robot_error("not_map", text) == path + ":3:9: camera: must be a mapping of keys to values, got a list");
}

TEST_CASE("an unknown DDS profile is refused with the choices") {
    const std::string text = valid_robot + "dds:\n  profile: wifi\n";
    const std::string path = write_yaml("profile", text);
    CHECK(robot_error("profile", text) == path +
                                              ":4:12: dds.profile: must be loopback, loopback-udp, "
                                              "loopback-long-lease, lan, discovery-client or a path to a "
                                              "Fast DDS XML file, got 'wifi'");
}

TEST_CASE("an unknown log level lists the levels") {
    const std::string text = valid_robot + "log:\n  level: loud\n";
    const std::string path = write_yaml("level", text);
    CHECK(robot_error("level", text) ==
          path +
              ":4:10: log.level: unknown log level 'loud' (expected trace, debug, info, warn, "
              "error, critical or off)");
}

TEST_CASE("a workspace whose max is not above its min is refused") {
    const std::string text = valid_robot + "teleop:\n  workspace:\n    min: {x: 0.5}\n    max: {x: 0.1}\n";
    const std::string path = write_yaml("workspace", text);
    CHECK(robot_error("workspace", text) ==
          path + ":6:10: teleop.workspace.max: every axis of max must be greater than min");
}

TEST_CASE("a torchscript policy without its file is refused, and an unknown policy lists the choices") {
    const auto missing = robot_error("policy-file", valid_robot + "policy:\n  kind: torchscript\n");
    CHECK_THAT(missing, Catch::Contains("policy.file: required when policy.kind is torchscript"));
    const auto moved = robot_error("policy-moved", valid_robot + "sim:\n  policy: torchscript\n");
    CHECK_THAT(moved, Catch::Contains("sim.policy: moved to policy.kind, policy.file and policy.action_samples"));
    const auto unknown = robot_error("policy-kind", valid_robot + "policy:\n  kind: diffusion\n");
    CHECK_THAT(unknown, Catch::Contains("policy.kind"));
    CHECK_THAT(unknown, Catch::Contains("torchscript") && Catch::Contains("external"));
    const std::string ok = write_yaml("policy-ok", valid_robot + "policy:\n  kind: torchscript\n  file: /x/p.pt\n");
    auto loaded = config::load_robot_config(ok);
    REQUIRE(loaded.ok());
    CHECK(loaded->policy.file == "/x/p.pt");
}

TEST_CASE("backend and policy are checked together: plugin needs its path, nearest_neighbour the simulation") {
    const auto no_path = robot_error("plugin-no-path", valid_robot + "backend: plugin\npolicy:\n  kind: external\n");
    CHECK_THAT(no_path, Catch::Contains("plugin.path: required when backend is plugin"));
    const auto cloning = robot_error("external-cloning", valid_robot + "backend: external\n");
    CHECK_THAT(cloning, Catch::Contains("policy.kind: nearest_neighbour clones the simulation's demonstrations"));
    const auto not_a_map = robot_error("plugin-config", valid_robot +
                                                            "backend: plugin\nplugin:\n  path: /x.so\n  config: 3\n"
                                                            "policy:\n  kind: external\n");
    CHECK_THAT(not_a_map, Catch::Contains("plugin.config: expected a mapping"));
    const std::string ok =
        write_yaml("plugin-ok", valid_robot +
                                    "backend: plugin\nplugin:\n  path: /x.so\n  config: {port: /dev/ttyUSB0, "
                                    "gains: [1, 2]}\npolicy:\n  kind: external\n  deadline_ms: 250\n");
    auto loaded = config::load_robot_config(ok);
    REQUIRE(loaded.ok());
    CHECK(loaded->backend == config::Backend::plugin);
    CHECK_THAT(loaded->plugin.config_yaml, Catch::Contains("port: /dev/ttyUSB0"));
    CHECK(loaded->policy.deadline_ms == 250.0);
    // The policy process publishes the embeddings with its actions.
    CHECK(loaded->embeddings == config::EmbeddingSource::external);
}

TEST_CASE("sim.engine picks the simulator's engine, mujoco unless set, and an unknown one lists the choices") {
    auto mujoco = config::load_robot_config(write_yaml("engine-default", valid_robot));
    REQUIRE(mujoco.ok());
    CHECK(mujoco->sim.engine == armada::sim::Engine::mujoco);
    auto planar = config::load_robot_config(write_yaml("engine-planar", valid_robot + "sim:\n  engine: planar\n"));
    REQUIRE(planar.ok());
    CHECK(planar->sim.engine == armada::sim::Engine::planar);
    const auto unknown = robot_error("engine-bullet", valid_robot + "sim:\n  engine: bullet\n");
    CHECK_THAT(unknown, Catch::Contains("sim.engine") && Catch::Contains("mujoco") && Catch::Contains("bullet"));
    std::string drawer = valid_robot;
    drawer.replace(drawer.find("task: pick_place"), std::string("task: pick_place").size(), "task: drawer");
    CHECK(config::load_robot_config(write_yaml("engine-drawer-ok", drawer)).ok());
    CHECK_THAT(robot_error("engine-drawer", drawer + "sim:\n  engine: planar\n"),
               Catch::Contains("sim.engine") && Catch::Contains("drawer"));
}

TEST_CASE("sim.failures takes a stuck drawer's rate and force, and refuses to force what only the physics does") {
    auto jammed = config::load_robot_config(
        write_yaml("failures-stuck", valid_robot + "sim:\n  failures:\n    stuck_drawer_rate: 0.2\n"));
    REQUIRE(jammed.ok());
    CHECK(jammed->sim.failures.stuck_drawer_rate == 0.2);
    auto forced = config::load_robot_config(
        write_yaml("failures-force-stuck", valid_robot + "sim:\n  failures:\n    force: stuck_drawer\n"));
    REQUIRE(forced.ok());
    CHECK(forced->sim.failures.force == armada::sim::FailureMode::stuck_drawer);
    for (const std::string observed : {"drop", "collision"}) {
        INFO(observed);
        CHECK_THAT(
            robot_error("failures-force-" + observed, valid_robot + "sim:\n  failures:\n    force: " + observed + "\n"),
            Catch::Contains("sim.failures.force") && Catch::Contains(observed));
    }
}

TEST_CASE("every problem of a file is reported, not only the first") {
    const std::string text = "task: pick_place\nmax_steps: -1\ncamera:\n  width: 5\n";
    const std::string path = write_yaml("several", text);
    const std::string message = robot_error("several", text);
    CHECK(message == path + ":1:1: robot_id: required key is missing\n" + path +
                         ":2:12: max_steps: must be between 1 and 1000, got -1\n" + path +
                         ":4:10: camera.width: must be between 16 and 4096, got 5");
}

TEST_CASE("a duplicate expert library is refused") {
    const std::string text =
        "libraries:\n"
        "  - {task: push, policy_version: v1, path: a}\n"
        "  - {task: push, policy_version: v1, path: b}\n";
    const std::string path = write_yaml("duplicate", text);
    auto loaded = config::load_float_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message ==
          path + ":3:34: libraries[1].policy_version: duplicate library for task 'push' version 'v1'");
}

TEST_CASE("an operator serving more tasks than fit in OperatorStatus is refused") {
    const std::string text = "operator_id: op\ntasks: [a, b, c, d, e, f, g, h, i]\n";
    const std::string path = write_yaml("tasks", text);
    auto loaded = config::load_operator_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message == path + ":2:8: tasks: at most 8 tasks, got 9");
}

TEST_CASE("an operator's judgement error outside [0, 1] and a robot's negative review wait are refused") {
    const std::string text = "operator_id: op\njudgement_error: 1.5\n";
    const std::string path = write_yaml("judgement", text);
    auto loaded = config::load_operator_config(path);
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message == path + ":2:18: judgement_error: must be between 0 and 1, got 1.5");
    const std::string robot = valid_robot + "review_wait_s: -1\n";
    CHECK(robot_error("review-wait", robot) ==
          write_yaml("review-wait", robot) + ":3:16: review_wait_s: must be between 0 and 3600, got -1");
    auto fine = config::load_operator_config(write_yaml("judgement-fine", "operator_id: op\njudgement_error: 0.1\n"));
    REQUIRE(fine.ok());
    CHECK(fine->judgement_error == 0.1);
}

TEST_CASE("ARMADA_DOMAIN_ID and ARMADA_DDS_PROFILE override the file, and bad values are named") {
    const std::string path = write_yaml("env", valid_robot);
    setenv("ARMADA_DOMAIN_ID", "42", 1);
    setenv("ARMADA_DDS_PROFILE", "/etc/armada/site.xml", 1);
    auto loaded = config::load_robot_config(path);
    REQUIRE(loaded.ok());
    CHECK(loaded->common.dds.domain_id == 42);
    CHECK(loaded->common.dds.profile == "/etc/armada/site.xml");

    setenv("ARMADA_DOMAIN_ID", "forty", 1);
    auto bad = config::load_robot_config(path);
    unsetenv("ARMADA_DOMAIN_ID");
    unsetenv("ARMADA_DDS_PROFILE");
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().message ==
          "environment variable ARMADA_DOMAIN_ID: must be an integer between 0 and 232, got "
          "'forty'");
}

TEST_CASE("choices are parsed into their enums at load, and an unknown one names every choice") {
    auto dispatch = config::load_dispatch_config(write_yaml("dispatch-policy", "policy: fleet_dagger\n"));
    REQUIRE(dispatch.ok());
    CHECK(dispatch->policy == config::DispatchPolicy::fleet_dagger);
    auto operator_config = config::load_operator_config(write_yaml(
        "operator-choices", "operator_id: op1\ndevice: keyboard\nsimulated_behaviour: hold\nverdict: false_alarm\n"));
    REQUIRE(operator_config.ok());
    CHECK(operator_config->device == config::Device::keyboard);
    CHECK(operator_config->simulated_behaviour == config::SimulatedBehaviour::hold);
    CHECK(operator_config->verdict == config::ReleaseVerdict::false_alarm);
    auto float_config = config::load_float_config(
        write_yaml("float-choices",
                   "detectors:\n  - {name: s, kind: stac, expert_selection: balanced_argmin, precision: reference}\n"));
    REQUIRE(float_config.ok());
    CHECK(float_config->detectors.at(0).kind == config::DetectorKind::stac);
    CHECK(float_config->detectors.at(0).expert_selection == config::ExpertSelection::balanced_argmin);
    CHECK(float_config->detectors.at(0).precision == config::Precision::reference);

    const std::string path = write_yaml("dispatch-lifo", "policy: lifo\n");
    auto unknown = config::load_dispatch_config(path);
    REQUIRE_FALSE(unknown.ok());
    CHECK(unknown.error().message ==
          path + ":1:9: policy: must be one of fifo, margin, ageing, fleet_dagger, got 'lifo'");
    CHECK(unknown.error().kind == armada::ErrorKind::config);
}

TEST_CASE(
    "the recorder rotates, keeps 100 GiB and writes Foxglove views by default, and a retention smaller than one file "
    "is refused") {
    auto defaults = config::load_record_config(write_yaml("record_ok", "output_dir: rec\n"));
    REQUIRE(defaults.ok());
    CHECK(defaults->rotate_size_mb == 1024);
    CHECK(defaults->rotate_minutes == 60);
    CHECK(defaults->retention_max_total_mb == 102400);
    CHECK(defaults->retention_min_free_mb == 0);
    CHECK(defaults->foxglove_views);
    const std::string views = write_yaml("record_views", "foxglove_views: sometimes\n");
    auto not_bool = config::load_record_config(views);
    REQUIRE_FALSE(not_bool.ok());
    CHECK_THAT(not_bool.error().message, Catch::Contains(views + ":1:17: foxglove_views"));
    auto off = config::load_record_config(write_yaml("record_views_off", "foxglove_views: false\n"));
    REQUIRE(off.ok());
    CHECK_FALSE(off->foxglove_views);
    const std::string small = write_yaml("record_small", "rotate: {size_mb: 512}\nretention: {max_total_mb: 256}\n");
    auto refused = config::load_record_config(small);
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message,
               Catch::Contains("retention.max_total_mb: must be larger than rotate.size_mb (the open file counts too), "
                               "or 0"));
    const std::string chunk = write_yaml("record_chunk", "chunk_size_kb: 1048576\n");
    auto oversized = config::load_record_config(chunk);
    REQUIRE_FALSE(oversized.ok());
    CHECK_THAT(oversized.error().message, Catch::Contains("chunk_size_kb"));
    CHECK(defaults->chunk_max_age_s == 1.0);
    const std::string age = write_yaml("record_chunk_age", "chunk_max_age_s: 0\n");
    auto too_young = config::load_record_config(age);
    REQUIRE_FALSE(too_young.ok());
    CHECK_THAT(too_young.error().message, Catch::Contains(age + ":1:18: chunk_max_age_s"));
}
