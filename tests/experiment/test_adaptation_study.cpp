// `armada experiment adaptation` end to end, small: every arm's rounds ran
// as fleets of processes, post-training grew the policy's data between
// rounds, the Sirius arm's help came from its supervisor without rewinds,
// the single-robot arm ran as long as the three-robot one, and the report
// draws the figures.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "domains.hpp"
#include "process.hpp"

using namespace std::chrono_literals;

TEST_CASE("the adaptation study runs every arm's rounds and reports them") {
    const std::string out = armada::test::scratch_dir("adaptation-study");
    const auto run = armada::test::run_armada(
        {"experiment", "adaptation", "--policy", "nearest_neighbour", "--tasks", "push", "--rounds", "2", "--episodes",
         "2", "--robots", "2", "--evaluation-episodes", "10", "--domain",
         std::to_string(armada::test::domain::adaptation_study), "--output", out, "--json"},
        540s);
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const auto results = nlohmann::json::parse(run.out)["adaptation"]["results"];
    REQUIRE(results.size() == 6);
    std::map<std::pair<std::string, int>, nlohmann::json> by;
    for (const auto& r : results) by[{r["arm"].get<std::string>(), r["round"].get<int>()}] = r;
    for (const std::string arm : {"armada", "sirius", "single"}) {
        INFO(arm);
        REQUIRE(by.contains({arm, 1}));
        REQUIRE(by.contains({arm, 2}));
        const auto& first = by[{arm, 1}];
        const auto& second = by[{arm, 2}];
        CHECK(first["policy_version"] == "v1");
        CHECK(second["policy_version"] == "v2");
        // Round 1 deploys the initial policy: the same for every arm, evaluated on the same scenes.
        CHECK(first["evaluation_success_rate"] == by[{"armada", 1}]["evaluation_success_rate"]);
        CHECK(first["training_samples"] == by[{"armada", 1}]["training_samples"]);
        const auto& d = first["deployment"];
        CHECK(d["episodes"].get<int>() >= 1);
        for (const char* key : {"success_rate", "intervention_rate", "operator_busy_s", "duration_s"}) {
            INFO(key);
            CHECK(d[key].is_number());
        }
        // Post-training adds what round 1 collected successfully.
        const int successes =
            static_cast<int>(std::lround(d["success_rate"].get<double>() * d["episodes"].get<double>()));
        if (successes > 0) CHECK(second["training_samples"].get<int>() > first["training_samples"].get<int>());
    }
    // Sirius: a person watching full time, no rewinds.
    for (int round : {1, 2}) CHECK(by[{"sirius", round}]["deployment"]["rewinds"] == 0);
    // The single robot ran about as long as the two-robot round (its stop ends an episode in progress).
    const double armada_s = by[{"armada", 1}]["deployment"]["duration_s"].get<double>();
    const double single_s = by[{"single", 1}]["deployment"]["duration_s"].get<double>();
    CHECK(single_s < armada_s + 15.0);
    CHECK(single_s > 0.4 * armada_s);

    std::stringstream report;
    report << std::ifstream(out + "/report.html").rdbuf();
    const std::string html = report.str();
    CHECK(html.find("policy success rate") != std::string::npos);
    CHECK(html.find("human intervention rate") != std::string::npos);
    CHECK(html.find("human intervention time") != std::string::npos);
    CHECK(html.find("<svg") != std::string::npos);
    CHECK(html.find("Nearest-neighbour cloning over object positions") != std::string::npos);  // which policy it was
    std::ifstream saved(out + "/results.json");
    CHECK(nlohmann::json::parse(saved)["adaptation"]["results"].size() == 6);
}

TEST_CASE("the adaptation study refuses an unknown arm, naming it") {
    const auto run = armada::test::run_armada({"experiment", "adaptation", "--arms", "dagger"}, 30s);
    CHECK(run.exit_code == 2);
    CHECK(run.err.find("--arms") != std::string::npos);
}
