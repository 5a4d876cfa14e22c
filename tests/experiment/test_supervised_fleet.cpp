// The Sirius-style arm's parts over real DDS: a robot whose policy stalls, a
// simulated full-time supervisor, the dispatcher and a simulated operator.
// The supervisor sees the failure and raises a "human" alert; the robot asks
// for help without rewinding; the operator finishes the task from where it
// went wrong. The store keeps the scene features post-training reads. And
// the baselines' other live part: STAC in the FLOAT service, reading the
// action chunks the robot samples and sends with its embeddings.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <thread>

#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "fleet_cell.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

using namespace std::chrono_literals;
using armada::test::Process;

TEST_CASE("a full-time supervisor's alert brings an operator without a rewind") {
    const std::string dir = armada::test::scratch_dir("supervised-fleet");
    const std::vector<std::string> dds{"--domain", std::to_string(armada::test::domain::supervised_fleet), "--profile",
                                       "loopback"};
    const auto with_dds = [&](std::vector<std::string> args) {
        args.insert(args.end(), dds.begin(), dds.end());
        return args;
    };
    REQUIRE(armada::test::run_armada(
                {"sim", "demos", "--task", "push", "--count", "12", "--seed", "1", "--output", dir + "/demos"}, 60s)
                .exit_code == 0);
    Process supervisor(armada::test::armada_binary(), with_dds({"sim", "supervise", "--json"}));
    // A malformed scene (one object, a NaN arm) first: ignored and counted, the supervisor keeps watching.
    auto participant =
        armada::dds::Participant::create({armada::test::domain::supervised_fleet, "loopback", "bad scenes", nullptr});
    REQUIRE(participant.ok());
    auto scenes = participant.value()->create_writer<armada::msg::SimState>();
    REQUIRE(scenes.ok());
    REQUIRE(scenes->wait_for_matched(1, 30s));
    armada::msg::SimState bad;
    bad.robot_id("r1");
    bad.object_count(1);
    bad.ee({std::nan(""), 0.0, 0.0});
    // sim_state is best effort: send it until the supervisor says it ignored one.
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (supervisor.stderr_text().find("ignored") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
        REQUIRE(scenes->write(bad).ok());
        std::this_thread::sleep_for(50ms);
    }
    REQUIRE(supervisor.stderr_text().find("a sim_state sample with 1 objects or non-finite values") !=
            std::string::npos);
    Process dispatcher(armada::test::armada_binary(), with_dds({"dispatch"}));
    Process op(armada::test::armada_binary(), with_dds({"operator", "--headless", "--simulated", "--id", "op1"}));
    Process robot(armada::test::armada_binary(), with_dds({"robot",        "--id",       "r1",
                                                           "--task",       "push",       "--demos",
                                                           dir + "/demos", "--data-dir", dir + "/store",
                                                           "--seed",       "40",         "--force-failure",
                                                           "stall",        "--episodes", "1",
                                                           "--max-steps",  "160",        "--rate",
                                                           "20",           "--json"}));
    REQUIRE(robot.wait(150s) == 0);
    supervisor.interrupt();
    REQUIRE(supervisor.wait(30s) == 0);
    const auto counters = nlohmann::json::parse(supervisor.stdout_text());
    CHECK(counters["alerts"] == 1);
    CHECK(counters["failures_seen"] == 1);
    CHECK(counters["malformed_scenes"].get<int>() >= 1);

    const auto episodes = armada::episode_store::list_episodes(dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    auto log = armada::episode_store::read_episode(episodes[0]);
    REQUIRE(log.ok());
    REQUIRE(log->summary.has_value());
    INFO(log->summary->dump());
    CHECK(log->summary->at("verdict") == "success");
    REQUIRE(log->summary->at("alerts").size() == 1);
    const auto& alert = log->summary->at("alerts")[0];
    CHECK(alert["detector"] == "human");
    CHECK(alert["rewind_step"] == alert["robot_step"]);  // no rewind
    CHECK(log->rewound.empty());
    CHECK(std::none_of(log->events.begin(), log->events.end(),
                       [](const auto& e) { return e.value("kind", "") == "rewind"; }));
    CHECK(log->summary->at("intervention_steps").get<int>() > 0);
    REQUIRE(log->start.has_value());
    CHECK(log->start->scene_features.size() == 10);
    for (const auto& s : log->steps) CHECK(s.scene_features.size() == 10);
}

TEST_CASE("STAC runs live in the FLOAT service on the chunks the robot samples") {
    const std::string dir = armada::test::scratch_dir("live-stac");
    const int domain = armada::test::domain::live_stac;
    armada::test::write_fleet_cell(dir, domain, "loopback");
    // STAC beside FLOAT; only STAC may alert, and it has no calibration yet: no alerts, no operator needed.
    std::ofstream(dir + "/float.yaml") << fmt::format(
        "dds: {{domain_id: {}, profile: loopback}}\ncalibration: {{state_file: {}/calibration.yaml}}\n"
        "detectors:\n  - {{name: float}}\n  - {{name: stac, kind: stac}}\nalert_when: stac\n"
        "libraries:\n  - {{task: pick_place, policy_version: v1, path: {}/demos/experts}}\n",
        domain, dir, dir);
    auto participant = armada::dds::Participant::create({domain, "loopback", "live stac test", nullptr});
    REQUIRE(participant.ok());
    armada::test::Collector<armada::msg::FloatIndex> indices(*participant.value());
    Process service(armada::test::armada_binary(), {"float", "serve", "--config", dir + "/float.yaml"});
    REQUIRE(indices.wait_for_matched(1, 30s));
    Process robot(armada::test::armada_binary(), {"robot",
                                                  "--id",
                                                  "r1",
                                                  "--task",
                                                  "pick_place",
                                                  "--demos",
                                                  dir + "/demos",
                                                  "--seed",
                                                  "60",
                                                  "--episodes",
                                                  "1",
                                                  "--max-steps",
                                                  "60",
                                                  "--rate",
                                                  "20",
                                                  "--domain",
                                                  std::to_string(domain),
                                                  "--profile",
                                                  "loopback",
                                                  "--json"});
    REQUIRE(robot.wait(120s) == 0);
    REQUIRE(indices.wait_until(
        [](const auto& all) {
            return std::count_if(all.begin(), all.end(), [](const auto& i) { return i.detector() == "stac"; }) >= 20;
        },
        30s));
    double most = 0.0;
    int float_indices = 0;
    for (const auto& i : indices.samples()) {
        if (i.detector() == "stac") most = std::max(most, i.index());
        float_indices += i.detector() == "float" ? 1 : 0;
    }
    CHECK(float_indices >= 20);
    CHECK(most > 0.0);  // consecutive batches of sampled chunks were compared
    service.interrupt();
    CHECK(service.wait(30s) == 0);
}
