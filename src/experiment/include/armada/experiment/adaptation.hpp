#pragma once

// The deployment-adaptation study (paper §V-B to V-D) in simulation: rounds
// of deployment — a fleet of separate armada processes over DDS collecting
// data with human help — alternating with post-training of the simulated
// policy on everything collected, per arm:
//   armada  FLOAT + rewind, 3 robots per task sharing 1 operator
//   sirius  no detector and no rewind: a person watches every robot full
//           time (one operator per robot) and takes over when one fails;
//           intervention-reweighted post-training on every sample
//   single  ARMADA with 1 robot and 1 operator for as long as the armada
//           arm's round took (the paper's 1 vs 3 robots comparison)
// Each round's policy is also evaluated alone, offline, on the same fixed
// scenes for every arm and round.

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/common/estimate.hpp"
#include "armada/sim/engine.hpp"

namespace armada::experiment {

struct AdaptationOptions {
    std::vector<std::string> tasks{"pick_place", "push"};
    sim::Engine engine = sim::Engine::mujoco;
    std::vector<std::string> arms{"armada", "sirius", "single"};
    int rounds = 3;
    int episodes = 18;              // deployment episodes per task, round and arm (single: as long as armada took)
    int robots = 3;                 // per task in the armada and sirius arms
    int demonstrations = 30;        // the initial training data per task
    int evaluation_episodes = 200;  // offline evaluation per task and round
    // Post-training of the ARMADA arms: the policy's own steps of episodes a
    // human helped with are left out ("autonomous") or kept ("all").
    std::string armada_robot_steps = "autonomous";
    // learned: the visuomotor policy (trained on first use and cached, like the
    // demo's), fine-tuned from the previous version each round; nearest_neighbour:
    // cloning over object positions, "post-trained" by holding the new samples.
    std::string policy = "learned";
    int policy_demonstrations = 200;  // learned: the initial version's training data
    int policy_epochs = 30;
    int fine_tune_epochs = 5;
    std::string cache_dir;  // empty: policy::default_cache_dir()
    std::string output;
    int domain = 90;
    std::string profile = "loopback";
    double rate_hz = 10.0;
    std::function<void(const std::string& line)> progress;
    std::function<bool()> stop;
};

struct RoundResult {
    std::string arm, task;
    int round = 0;
    std::string policy_version;
    Estimate evaluation_success_rate;  // the round's policy alone, offline
    nlohmann::json deployment;         // the fleet run's summary (armada demo's keys)
    int training_samples = 0;          // the round's policy's data (learned: rows it was trained on)
    int human_samples_added = 0;       // by post-training after this round
};

struct AdaptationStudy {
    AdaptationOptions options;
    std::vector<RoundResult> rounds;
};

Result<AdaptationStudy> run_adaptation(const AdaptationOptions& options);

nlohmann::json to_json(const AdaptationStudy& study);
// The paper's figures: success rate and human intervention rate over the
// rounds per arm, human intervention time with 1 vs 3 robots; and a table.
std::string render_html(const AdaptationStudy& study, const nlohmann::json& detection);

}  // namespace armada::experiment
