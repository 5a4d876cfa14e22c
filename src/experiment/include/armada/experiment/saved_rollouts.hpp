#pragma once

// FLOAT over saved rollouts: the folders `armada sim rollouts` writes
// (episode_*.json, the .npy of per-step embeddings beside each). What
// `armada sim evaluate` reports and `armada sim calibrate` seeds a
// calibration with. Outcomes are the simulator's ground truth.

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/detection_counts.hpp"
#include "armada/common/result.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::experiment {

// The record's embeddings as an .npy matrix (one row per step).
Result<void> write_embeddings(const sim::EpisodeRecord& record, const std::string& path);

struct ScoredRollout {
    sim::EpisodeRecord record;      // without its embeddings
    double final_index = 0.0;       // FLOAT's index after the last step
    std::optional<int> alert_step;  // the first step above the threshold
};

// FLOAT (default options) over every rollout of `folder`; without a threshold, no alerts.
Result<std::vector<ScoredRollout>> score_rollouts(const std::string& folder,
                                                  const std::shared_ptr<const float_core::ExpertLibrary>& library,
                                                  std::optional<double> threshold);
// The final indices of the successful ones: a calibration set.
std::vector<double> success_indices(const std::vector<ScoredRollout>& rollouts);

// The paper's detection metrics (eqs. 6-7) on test rollouts scored with the
// threshold calibrated on other rollouts' successes.
struct RolloutEvaluation {
    double threshold = 0.0;
    double delta = 0.0;
    std::size_t calibration_successes = 0;
    std::size_t episodes = 0;
    DetectionCounts counts;
    SafeSteps safe;
    std::map<std::string, int> outcomes;  // by sim::outcome_name
};
RolloutEvaluation evaluate_rollouts(const std::vector<ScoredRollout>& test, double threshold, double delta,
                                    std::size_t calibration_successes);
nlohmann::json to_json(const RolloutEvaluation& evaluation);

}  // namespace armada::experiment
