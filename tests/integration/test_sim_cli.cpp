// `armada sim` end to end: demonstrations and an expert library that
// `armada float eval` reads, rollouts with ground truth, a contact sheet.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using armada::test::run_armada;

}  // namespace

TEST_CASE("armada sim tasks prints one task a line") {
    const auto result = run_armada({"sim", "tasks"}, 20s);
    CHECK(result.exit_code == 0);
    CHECK(result.out == "pick_place\npush\ndrawer\n");
}

TEST_CASE("sim demos, rollouts and render work together, and FLOAT reads their output") {
    const std::string dir = armada::test::scratch_dir("sim-cli");
    const auto demos = run_armada(
        {"sim", "demos", "--task", "push", "--count", "8", "--seed", "3", "--output", dir + "/demos", "--json"}, 120s);
    INFO(demos.err);
    REQUIRE(demos.exit_code == 0);
    CHECK(nlohmann::json::parse(demos.out)["count"] == 8);
    CHECK(nlohmann::json::parse(demos.out)["engine"] == "mujoco");  // the default
    CHECK(std::filesystem::exists(dir + "/demos/experts/demo_0007.npy"));
    CHECK(std::filesystem::exists(dir + "/demos/episodes/episode_0007.json"));

    const auto rollouts = run_armada({"sim", "rollouts", "--task", "push", "--count", "6", "--seed", "50", "--demos",
                                      dir + "/demos", "--output", dir + "/rollouts", "--json"},
                                     120s);
    INFO(rollouts.err);
    REQUIRE(rollouts.exit_code == 0);
    const auto summary = nlohmann::json::parse(rollouts.out);
    CHECK(summary["count"] == 6);
    CHECK(summary["engine"] == "mujoco");
    for (int n = 0; n < 6; ++n) {
        const std::string stem = dir + "/rollouts/episode_000" + std::to_string(n);
        std::ifstream in(stem + ".json");
        const auto episode = nlohmann::json::parse(in);
        CHECK(episode.contains("success"));
        if (!episode["success"].get<bool>()) {
            CHECK(episode["failure_step"].is_number_integer());
        }
        CHECK(std::filesystem::exists(stem + ".npy"));
    }

    const auto eval = run_armada({"float", "eval", "--experts", dir + "/demos/experts", "--rollout",
                                  dir + "/rollouts/episode_0000.npy", "--json"},
                                 120s);
    INFO(eval.err);
    REQUIRE(eval.exit_code == 0);
    CHECK_FALSE(nlohmann::json::parse(eval.out)["evaluations"].empty());

    const auto evaluate = run_armada({"sim", "evaluate", "--demos", dir + "/demos", "--calibration", dir + "/rollouts",
                                      "--rollouts", dir + "/rollouts", "--json"},
                                     120s);
    INFO(evaluate.err);
    if (summary["success_rate"].get<double>() > 0.0) {
        REQUIRE(evaluate.exit_code == 0);
        const auto metrics = nlohmann::json::parse(evaluate.out);
        for (const char* key : {"tpr", "tnr", "accuracy", "weighted_accuracy", "sample_tnr", "success_rate"}) {
            INFO(key);
            if (metrics[key].is_null()) continue;  // nothing to count: undefined, never 0
            CHECK(metrics[key].get<double>() >= 0.0);
            CHECK(metrics[key].get<double>() <= 1.0);
        }
        CHECK(metrics["tnr"].is_number());  // some rollout succeeded
        CHECK(metrics["tpr"].is_null() == (summary["success_rate"].get<double>() == 1.0));
        CHECK(metrics["episodes"] == 6);
        CHECK(metrics["success_rate"] == summary["success_rate"]);
    }

    const auto render =
        run_armada({"sim", "render", dir + "/rollouts/episode_0000.json", "--output", dir + "/sheet.png"}, 60s);
    REQUIRE(render.exit_code == 0);
    const cv::Mat sheet = cv::imread(dir + "/sheet.png");
    REQUIRE_FALSE(sheet.empty());
    CHECK(sheet.cols == 8 * 96);
}

TEST_CASE("sim calibrate seeds a version's threshold, and a fine-tuned version inherits its parent's delta, flagged") {
    const std::string dir = armada::test::scratch_dir("sim-calibrate");
    // Cloning pushes on MuJoCo well from 30 demonstrations (3 of these 6 rollouts succeed; 0 of 10 from 8).
    REQUIRE(
        run_armada({"sim", "demos", "--task", "push", "--count", "30", "--output", dir + "/demos"}, 120s).exit_code ==
        0);
    // Calibration rollouts without injected failures.
    REQUIRE(run_armada({"sim",
                        "rollouts",
                        "--task",
                        "push",
                        "--count",
                        "6",
                        "--seed",
                        "40",
                        "--demos",
                        dir + "/demos",
                        "--slip-rate",
                        "0",
                        "--knock-over-rate",
                        "0",
                        "--stall-rate",
                        "0",
                        "--wrong-target-rate",
                        "0",
                        "--lighting-change-rate",
                        "0",
                        "--distractors",
                        "0",
                        "--output",
                        dir + "/calibration"},
                       120s)
                .exit_code == 0);
    const std::string state = dir + "/calibration.yaml";
    const auto calibrate = [&](const std::vector<std::string>& extra) {
        std::vector<std::string> args{"sim",          "calibrate",  "--demos",
                                      dir + "/demos", "--rollouts", dir + "/calibration",
                                      "--state-file", state,        "--json"};
        args.insert(args.end(), extra.begin(), extra.end());
        return run_armada(args, 120s);
    };
    const auto first = calibrate({"--policy-version", "v1", "--delta", "25"});
    INFO(first.err);
    REQUIRE(first.exit_code == 0);
    const auto v1 = nlohmann::json::parse(first.out);
    CHECK(v1["successes"].get<int>() >= 1);
    CHECK(v1["delta"] == 25.0);
    CHECK(v1["inherited_from"].is_null());

    const auto second = calibrate({"--policy-version", "v2", "--inherit-from", "v1"});
    INFO(second.err);
    REQUIRE(second.exit_code == 0);
    const auto v2 = nlohmann::json::parse(second.out);
    CHECK(v2["delta"] == 25.0);
    CHECK(v2["inherited_from"] == "v1");
    std::ifstream saved(state);
    std::stringstream text;
    text << saved.rdbuf();
    CHECK_THAT(text.str(), Catch::Contains("inherited_from: v1"));

    const auto orphan = calibrate({"--policy-version", "v3", "--inherit-from", "v9"});
    CHECK(orphan.exit_code == 2);
    CHECK_THAT(orphan.err, Catch::Contains("--inherit-from") && Catch::Contains("v9"));
}

TEST_CASE("sim rollouts run in the world their demonstrations were recorded in unless told otherwise") {
    const std::string dir = armada::test::scratch_dir("sim-cli-engine");
    REQUIRE(
        run_armada({"sim", "demos", "--task", "push", "--engine", "planar", "--count", "3", "--output", dir + "/demos"},
                   60s)
            .exit_code == 0);
    const auto inherited = run_armada({"sim", "rollouts", "--task", "push", "--count", "1", "--demos", dir + "/demos",
                                       "--output", dir + "/a", "--json"},
                                      60s);
    REQUIRE(inherited.exit_code == 0);
    CHECK(nlohmann::json::parse(inherited.out)["engine"] == "planar");
    const auto told = run_armada({"sim", "rollouts", "--task", "push", "--count", "1", "--engine", "mujoco", "--demos",
                                  dir + "/demos", "--output", dir + "/b", "--json"},
                                 60s);
    REQUIRE(told.exit_code == 0);
    CHECK(nlohmann::json::parse(told.out)["engine"] == "mujoco");
    CHECK_THAT(told.err, Catch::Contains("recorded on the planar engine"));
}

TEST_CASE("sim commands refuse bad input with exit code 2") {
    const std::string dir = armada::test::scratch_dir("sim-cli-bad");
    CHECK(run_armada({"sim", "demos", "--task", "stack", "--output", dir}, 20s).exit_code == 2);
    const auto no_demos =
        run_armada({"sim", "rollouts", "--task", "push", "--demos", dir + "/none", "--output", dir}, 20s);
    CHECK(no_demos.exit_code == 2);
    CHECK_THAT(no_demos.err, Catch::Contains("none has no episodes/ folder"));
    std::ofstream(dir + "/episode.json") << "not json";
    const auto bad = run_armada({"sim", "render", dir + "/episode.json", "--output", dir + "/x.png"}, 20s);
    CHECK(bad.exit_code == 2);
    CHECK_THAT(bad.err, Catch::Contains("not an episode (invalid JSON)"));
    const auto planar_drawer =
        run_armada({"sim", "demos", "--task", "drawer", "--engine", "planar", "--output", dir + "/drawer"}, 20s);
    CHECK(planar_drawer.exit_code == 2);
    CHECK_THAT(planar_drawer.err, Catch::Contains("--engine mujoco"));
    CHECK(run_armada({"sim", "demos", "--task", "push", "--engine", "bullet", "--output", dir}, 20s).exit_code == 2);
}
