#pragma once

// The failure-detection study (paper §V-A) in simulation: per task, policy
// rollouts with the simulation's failure modes, every detector calibrated on
// held-apart rollouts' successes and scored on the test rollouts: TPR, TNR,
// accuracy, weighted accuracy and sample-level TNR with 95 % intervals,
// FLOAT's accuracy gain over each baseline with its own interval, and how
// soon after the failure's onset each alerts. Baselines include a clock
// (alert once the episode outlasts the calibration successes) and, for the
// learned policy, FLOAT on random-projection embeddings of the same images.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/common/estimate.hpp"
#include "armada/sim/world.hpp"

namespace armada::experiment {

struct DetectionOptions {
    std::vector<std::string> tasks{"pick_place", "push"};
    sim::Engine engine = sim::Engine::mujoco;
    // nearest_neighbour: cloning over object positions, embedded by the
    // random-feature encoder; learned: the visuomotor policy trained on the
    // demonstrations (cached), embedded by its own latent.
    std::string policy = "learned";
    std::uint32_t seed = 0;           // added to every scene seed (demonstrations, calibration, test)
    int demonstrations = 30;          // FLOAT's expert library (and the nearest-neighbour policy's data)
    int policy_demonstrations = 200;  // learned: its training data (the library is the first `demonstrations`)
    int calibration_episodes = 100;
    int test_episodes = 300;
    sim::FailureOptions failures = sim::standard_failure_mix();  // on top of the policy's own mistakes
    int action_samples = 16;                                     // STAC's batch: chunks per sampling time
    int horizon = 8;                                             // actions per sampled chunk
    double float_delta = 10.0;  // thresholds: the (100 - delta)-th percentile of calibration successes
    double stac_delta = 5.0;    // STAC's own calibration: the 95th percentile
    double nn_delta = 10.0;
    double clock_delta = 10.0;  // the clock alerts past the (100 - delta)-th percentile of success lengths
    int onset_window = 20;      // K: a failure counts as caught early when alerted within K steps of its onset
    int policy_epochs = 30;     // learned: training epochs
    std::string cache_dir;      // learned: where trained policies are kept (empty: the default cache)
    std::function<void(const std::string& stage, int done, int total)> progress;
};

struct DetectorResult {
    std::string name;        // float, stac, nearest_neighbour, float+stac
    double threshold = 0.0;  // for float+stac: FLOAT's (STAC's is its own row)
    double percentile = 0.0;
    Estimate tpr, tnr, accuracy, weighted_accuracy, sample_tnr;
    Estimate accuracy_gain_of_float;  // FLOAT's accuracy minus this one's, paired over episodes
    std::map<std::string, std::pair<int, int>> alerted_by_outcome;  // outcome -> (episodes alerted, episodes)
    // Alert step minus the failure's onset step, over alerted failures (negative: before the onset).
    std::optional<double> delay_median, delay_q25, delay_q75;
    Estimate tpr_within_window;  // failures alerted no later than onset + onset_window
};

struct TaskResult {
    std::string task;
    int calibration_episodes = 0;
    int calibration_successes = 0;
    int test_episodes = 0;
    Estimate success_rate;
    std::map<std::string, int> outcomes;  // success, policy, slip, ...
    std::vector<DetectorResult> detectors;
    std::string policy_file;  // learned: the policy's file (in the cache)
    double seconds = 0.0;
};

struct DetectionStudy {
    DetectionOptions options;
    std::vector<TaskResult> tasks;
};

Result<DetectionStudy> run_detection(const DetectionOptions& options);

nlohmann::json to_json(const DetectionStudy& study);
// One row per task and detector: value [low, high] per metric.
std::string markdown_table(const DetectionStudy& study);

}  // namespace armada::experiment
