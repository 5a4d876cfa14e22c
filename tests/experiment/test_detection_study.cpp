// `armada experiment detection` end to end on a small study: every detector
// scored with intervals that hold their value, the OR-combination at least
// as sensitive and at most as quiet as its parts, results written to files.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "process.hpp"

using namespace std::chrono_literals;

namespace {

const nlohmann::json* detector(const nlohmann::json& task, const std::string& name) {
    for (const auto& d : task["detectors"]) {
        if (d["detector"] == name) return &d;
    }
    return nullptr;
}

}  // namespace

TEST_CASE("the detection study scores FLOAT, STAC, FLOAT + action and nearest neighbour with intervals") {
    const std::string out = armada::test::scratch_dir("detection-study");
    const auto run = armada::test::run_armada(
        {"experiment", "detection", "--policy", "nearest_neighbour", "--tasks", "push", "--demos", "12",
         "--calibration", "30", "--episodes", "40", "--output", out, "--json"},
        240s);
    REQUIRE(run.exit_code == 0);
    const auto study = nlohmann::json::parse(run.out);
    REQUIRE(study["tasks"].size() == 1);
    const auto& task = study["tasks"][0];
    CHECK(task["test_episodes"] == 40);
    int outcomes = 0;
    for (const auto& [mode, n] : task["outcomes"].items()) outcomes += n.get<int>();
    CHECK(outcomes == 40);
    for (const std::string name : {"float", "stac", "float+stac", "nearest_neighbour", "clock"}) {
        INFO(name);
        const auto* d = detector(task, name);
        REQUIRE(d != nullptr);
        // Caught within K steps of the onset is a subset of caught.
        if ((*d)["tpr"].is_object()) {
            CHECK((*d)["tpr_within_window"]["value"].get<double>() <= (*d)["tpr"]["value"].get<double>());
            CHECK((*d)["delay_steps"].is_object() == ((*d)["tpr"]["value"].get<double>() > 0.0));
        }
        for (const std::string metric : {"tpr", "tnr", "accuracy", "weighted_accuracy", "sample_tnr"}) {
            INFO(metric);
            const auto& m = (*d)[metric];
            REQUIRE(m.is_object());
            CHECK(m["low"].get<double>() <= m["value"].get<double>());
            CHECK(m["value"].get<double>() <= m["high"].get<double>());
            CHECK(m["low"].get<double>() >= 0.0);
            CHECK(m["high"].get<double>() <= 1.0);
        }
    }
    const auto value = [&](const std::string& name, const std::string& metric) {
        return (*detector(task, name))[metric]["value"].get<double>();
    };
    CHECK(value("float+stac", "tpr") >= std::max(value("float", "tpr"), value("stac", "tpr")));
    CHECK(value("float+stac", "tnr") <= std::min(value("float", "tnr"), value("stac", "tnr")));
    CHECK((*detector(task, "stac"))["percentile"] == 95.0);
    // The clock's threshold is an episode length: the 90th percentile of the calibration successes'.
    const double clock = (*detector(task, "clock"))["threshold"].get<double>();
    CHECK(clock >= 1.0);
    CHECK(clock <= 160.0);
    CHECK(detector(task, "float_random_embedding") == nullptr);  // only for the learned policy
    // Per outcome: every test episode counted once, the OR alerting wherever either part does.
    for (const auto& [outcome, n] : task["outcomes"].items()) {
        INFO(outcome);
        const auto alerted = [&](const std::string& name) {
            const auto& by = (*detector(task, name))["alerted_by_outcome"][outcome];
            CHECK(by["episodes"] == n);
            return by["alerted"].get<int>();
        };
        CHECK(alerted("float+stac") >= std::max(alerted("float"), alerted("stac")));
        CHECK(alerted("float+stac") <= alerted("float") + alerted("stac"));
    }
    CHECK(std::filesystem::exists(out + "/detection.json"));
    std::stringstream table;
    table << std::ifstream(out + "/detection.md").rdbuf();
    const std::string text = table.str();
    CHECK(text.find("| push | stac |") != std::string::npos);
}

TEST_CASE("the detection study is deterministic under its seed, and --seed draws other scenes") {
    // Three studies: on the planar world, to stay cheap (the study on MuJoCo is
    // above; MuJoCo's own determinism is test_mujoco's).
    const auto study = [](const std::string& seed) {
        const auto run = armada::test::run_armada(
            {"experiment", "detection", "--engine", "planar", "--policy", "nearest_neighbour", "--tasks", "pick_place",
             "--demos", "6", "--calibration", "10", "--episodes", "12", "--seed", seed, "--json"},
            180s);
        REQUIRE(run.exit_code == 0);
        auto json = nlohmann::json::parse(run.out);
        for (auto& task : json["tasks"]) task.erase("seconds");
        return json;
    };
    const auto first = study("0");
    CHECK(study("0") == first);
    const auto other = study("7");
    CHECK(other["seed"] == 7);
    CHECK(other["tasks"] != first["tasks"]);
}

TEST_CASE("the detection study refuses bad options, naming them") {
    const auto run = armada::test::run_armada({"experiment", "detection", "--horizon", "1"}, 30s);
    CHECK(run.exit_code == 2);
    CHECK(run.err.find("--horizon") != std::string::npos);
    const auto tasks = armada::test::run_armada({"experiment", "detection", "--tasks", "stack"}, 30s);
    CHECK(tasks.exit_code == 2);
    CHECK(tasks.err.find("--tasks") != std::string::npos);
}
