// The Sirius-style arm's parts over real DDS: a robot whose policy stalls, a
// simulated full-time supervisor, the dispatcher and a simulated operator.
// The supervisor sees the failure and raises a "human" alert; the robot asks
// for help without rewinding; the operator finishes the task from where it
// went wrong. The store keeps the scene features post-training reads.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "armada/robot/episode_store.hpp"
#include "domains.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using armada::test::Process;

TEST_CASE("a full-time supervisor's alert brings an operator without a rewind") {
    const std::string dir = armada::test::scratch_dir("supervised-fleet");
    const std::vector<std::string> dds{"--domain", std::to_string(armada::test::domain::supervised_fleet), "--profile", "loopback"};
    const auto with_dds = [&](std::vector<std::string> args) {
        args.insert(args.end(), dds.begin(), dds.end());
        return args;
    };
    REQUIRE(armada::test::run_armada({"sim", "demos", "--task", "push", "--count", "12", "--seed", "1", "--output", dir + "/demos"}, 60s)
                .exit_code == 0);
    Process supervisor(armada::test::armada_binary(), with_dds({"sim", "supervise", "--json"}));
    Process dispatcher(armada::test::armada_binary(), with_dds({"dispatch"}));
    Process op(armada::test::armada_binary(), with_dds({"operator", "--headless", "--simulated", "--id", "op1"}));
    Process robot(armada::test::armada_binary(),
                  with_dds({"robot", "--id", "r1", "--task", "push", "--demos", dir + "/demos", "--data-dir", dir + "/store",
                            "--seed", "40", "--force-failure", "stall", "--episodes", "1", "--max-steps", "160", "--rate",
                            "20", "--json"}));
    REQUIRE(robot.wait(150s) == 0);
    supervisor.interrupt();
    REQUIRE(supervisor.wait(30s) == 0);
    const auto counters = nlohmann::json::parse(supervisor.stdout_text());
    CHECK(counters["alerts"] == 1);
    CHECK(counters["failures_seen"] == 1);

    const auto episodes = armada::robot::list_episodes(dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    auto log = armada::robot::read_episode(episodes[0]);
    REQUIRE(log.ok());
    REQUIRE(log->summary.has_value());
    INFO(log->summary->dump());
    CHECK(log->summary->at("verdict") == "success");
    REQUIRE(log->summary->at("alerts").size() == 1);
    const auto& alert = log->summary->at("alerts")[0];
    CHECK(alert["detector"] == "human");
    CHECK(alert["rewind_step"] == alert["robot_step"]);  // no rewind
    CHECK(log->rewound.empty());
    CHECK(std::none_of(log->events.begin(), log->events.end(), [](const auto& e) { return e.value("kind", "") == "rewind"; }));
    CHECK(log->summary->at("intervention_steps").get<int>() > 0);
    REQUIRE(log->start.has_value());
    CHECK(log->start->scene_features.size() == 10);
    for (const auto& s : log->steps) CHECK(s.scene_features.size() == 10);
}
