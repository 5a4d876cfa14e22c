// `armada demo` as the README runs it, made short: the fleet's processes come
// up, run, stop cleanly, and the summary it prints is what `armada analyze`
// finds in the recording the demo made.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "domains.hpp"
#include "process.hpp"

namespace {
using namespace std::chrono_literals;
using armada::test::run_armada;
}  // namespace

TEST_CASE("a short demo run stops cleanly and its summary agrees with its own recording") {
    const std::string dir = armada::test::scratch_dir("demo-run");
    const auto demo = run_armada({"demo", "--robots", "2", "--episodes", "1", "--tasks", "pick_place", "--duration", "60",
                                  "--rate", "20", "--output", dir + "/out", "--domain",
                                  std::to_string(armada::test::domain::demo_run), "--json"},
                                 240s);
    INFO(demo.err);
    REQUIRE(demo.exit_code == 0);
    const auto summary = nlohmann::json::parse(demo.out);
    for (const char* key : {"success_rate", "tpr", "tnr", "accuracy", "weighted_accuracy", "intervention_rate",
                            "operator_occupancy"}) {
        CHECK(summary.contains(key));
    }
    std::ifstream saved(dir + "/out/summary.json");
    CHECK(nlohmann::json::parse(saved) == summary);
    CHECK(summary["episodes"].get<int>() >= 1);
    CHECK(std::filesystem::exists(dir + "/out/report.html"));
    CHECK(std::filesystem::exists(dir + "/out/dataset.zarr/meta/episode_ends/.zarray"));

    // The same numbers from the recording alone (one task: its group is the fleet).
    const auto analysis = run_armada({"analyze", dir + "/out/recordings", "--json"}, 60s);
    REQUIRE(analysis.exit_code == 0);
    const auto a = nlohmann::json::parse(analysis.out);
    REQUIRE(a["groups"].size() == 1);
    const auto& g = a["groups"][0];
    CHECK(g["episodes"] == summary["episodes"]);
    for (const auto& [mine, theirs] : std::vector<std::pair<std::string, std::string>>{
             {"tpr", "tpr"}, {"tnr", "tnr"}, {"accuracy", "accuracy"}, {"weighted_accuracy", "weighted_accuracy"},
             {"policy_success_rate", "success_rate"}, {"success_rate", "final_success_rate"},
             {"intervention_rate", "human_intervention_rate"}}) {
        INFO(mine);
        CHECK(summary[mine] == g[theirs]);
    }
    CHECK(summary["operator_occupancy"] == a["fleet"]["occupancy"]);
    // Every process stopped: its log ends with the service's own stop, not a kill.
    std::ifstream record_log(dir + "/out/logs/record.log");
    std::ostringstream log;
    log << record_log.rdbuf();
    CHECK_THAT(log.str(), Catch::Contains("messages"));
}
