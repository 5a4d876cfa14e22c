// The command-line contract: --help everywhere, JSON for scripts, exit codes
// 0 success, 2 usage or configuration error, 1 runtime failure.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <regex>

#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using armada::test::run_armada;

}  // namespace

TEST_CASE("armada --help lists the subcommands that exist") {
    const auto result = run_armada({"--help"}, 20s);
    CHECK(result.exit_code == 0);
    for (const char* command : {"doctor", "config", "topics", "float", "sim", "dispatch", "operator", "robot", "record",
                                "analyze", "export", "demo"}) {
        CHECK_THAT(result.out, Catch::Contains(command));
    }
}

TEST_CASE("armada operator --headless needs --simulated, and the console needs a display") {
    const auto headless = run_armada({"operator", "--headless", "--id", "op"}, 20s);
    CHECK(headless.exit_code == 2);
    CHECK_THAT(headless.err, Catch::Contains("--headless needs --simulated"));
    const auto no_display = run_armada({"operator", "--id", "op"}, 20s, {"DISPLAY="});
    CHECK(no_display.exit_code == 1);
    CHECK_THAT(no_display.err, Catch::Contains("no display (DISPLAY is not set)"));
}

TEST_CASE("every subcommand has --help") {
    for (const auto& args : std::vector<std::vector<std::string>>{{"doctor", "--help"},
                                                                  {"config", "--help"},
                                                                  {"config", "check", "--help"},
                                                                  {"topics", "--help"},
                                                                  {"float", "--help"},
                                                                  {"float", "eval", "--help"},
                                                                  {"sim", "--help"},
                                                                  {"sim", "tasks", "--help"},
                                                                  {"sim", "demos", "--help"},
                                                                  {"sim", "rollouts", "--help"},
                                                                  {"sim", "evaluate", "--help"},
                                                                  {"sim", "render", "--help"},
                                                                  {"sim", "view", "--help"},
                                                                  {"float", "serve", "--help"},
                                                                  {"float", "feed", "--help"},
                                                                  {"float", "bench", "--help"},
                                                                  {"dispatch", "--help"},
                                                                  {"operator", "--help"},
                                                                  {"robot", "--help"},
                                                                  {"sim", "calibrate", "--help"},
                                                                  {"record", "--help"},
                                                                  {"analyze", "--help"},
                                                                  {"export", "--help"},
                                                                  {"float", "build-library", "--help"},
                                                                  {"demo", "--help"}}) {
        const auto result = run_armada(args, 20s);
        INFO(args[0]);
        CHECK(result.exit_code == 0);
        CHECK_THAT(result.out, Catch::Contains("Usage:"));
    }
}

TEST_CASE("usage errors exit with 2") {
    CHECK(run_armada({}, 20s).exit_code == 2);
    CHECK(run_armada({"fly"}, 20s).exit_code == 2);
    CHECK(run_armada({"doctor", "--domain", "999"}, 20s).exit_code == 2);
    CHECK(run_armada({"--log-level", "loud", "topics"}, 20s).exit_code == 2);
    const auto bad_profile = run_armada({"doctor", "--profile", "wifi"}, 20s);
    CHECK(bad_profile.exit_code == 2);
    CHECK_THAT(bad_profile.err, Catch::Contains("unknown DDS profile 'wifi'"));
}

TEST_CASE("armada robot refuses a bad configuration with exit 2, naming what is wrong") {
    const auto no_id = run_armada({"robot", "--task", "pick_place"}, 20s);
    CHECK(no_id.exit_code == 2);
    CHECK_THAT(no_id.err, Catch::Contains("--id and --task"));
    const auto no_demos = run_armada({"robot", "--id", "r1", "--task", "pick_place", "--demos", "/nonexistent"}, 20s);
    CHECK(no_demos.exit_code == 2);
    CHECK_THAT(no_demos.err, Catch::Contains("sim.demos: /nonexistent has no episodes/ folder"));
    const auto bad_task = run_armada({"robot", "--id", "r1", "--task", "juggle", "--demos", "/nonexistent"}, 20s);
    CHECK(bad_task.exit_code == 2);
    CHECK_THAT(bad_task.err, Catch::Contains("task: "));
    const std::string dir = armada::test::scratch_dir("cli-robot-config");
    std::ofstream(dir + "/robot.yaml") << "robot_id: r1\ntask: pick_place\nteleop: {command_deadline_ms: -5}\n";
    const auto bad_file = run_armada({"robot", "--config", dir + "/robot.yaml"}, 20s);
    CHECK(bad_file.exit_code == 2);
    CHECK_THAT(bad_file.err,
               Catch::Contains("robot.yaml:3:31: teleop.command_deadline_ms: must be between 1 and 10000"));
}

TEST_CASE("a runtime failure exits with 1 and logs a timestamped error line") {
    const auto dir = armada::test::scratch_dir("cli-runtime");
    const std::string xml = dir + "/broken.xml";
    std::ofstream(xml) << "<dds><profiles><participant";
    const auto result = run_armada({"doctor", "--profile", xml, "--role", "subscribe", "--timeout", "1"}, 30s);
    CHECK(result.exit_code == 1);
    const std::regex line(
        R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3}Z error +\[armada\] Fast DDS rejected the profile file )");
    CHECK(std::regex_search(result.err, line));
}

TEST_CASE("armada topics lists every topic, as a table and as JSON") {
    const auto table = run_armada({"topics"}, 20s);
    CHECK(table.exit_code == 0);
    CHECK_THAT(table.out, Catch::Contains("armada/policy_embedding"));
    const auto json = run_armada({"topics", "--json"}, 20s);
    REQUIRE(json.exit_code == 0);
    const auto topics = nlohmann::json::parse(json.out);
    REQUIRE(topics.size() == 21);
    CHECK(topics[0]["name"] == "armada/observation");
    CHECK(topics[0]["writer_profile"] == "observation.writer");
}

TEST_CASE("armada config check reports validity with exit codes and JSON") {
    const auto ok =
        run_armada({"config", "check", "robot", std::string(ARMADA_SOURCE_DIR) + "/config/robot.yaml"}, 20s);
    CHECK(ok.exit_code == 0);
    CHECK_THAT(ok.out, Catch::Contains("valid robot configuration"));

    const auto dir = armada::test::scratch_dir("cli-config");
    const std::string path = dir + "/robot.yaml";
    std::ofstream(path) << "task: pick_place\nmax_steps: lots\n";
    const auto bad = run_armada({"config", "check", "robot", path, "--json"}, 20s);
    CHECK(bad.exit_code == 2);
    const auto report = nlohmann::json::parse(bad.out);
    CHECK_FALSE(report["valid"].get<bool>());
    REQUIRE(report["errors"].size() == 2);
    CHECK(report["errors"][0] == path + ":1:1: robot_id: required key is missing");
    CHECK(report["errors"][1] == path + ":2:12: max_steps: expected an integer, got 'lots'");

    CHECK(run_armada({"config", "check", "spaceship", path}, 20s).exit_code == 2);
}
