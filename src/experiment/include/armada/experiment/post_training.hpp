#pragma once

// Post-training the simulated policy on what a deployment round collected:
// the policy's data (its demonstrations and earlier rounds' additions) plus
// the stored episodes that ended in success, as demonstrations of (scene
// features before the step, the step's action).
//   robot steps: autonomous  the human's corrections (each contiguous human
//                segment a demonstration; after a rewind it starts where the
//                rewind left the scene) and the episodes the policy finished
//                alone; the policy's own steps of an episode that needed help
//                are left out (the default for ARMADA: with them the simulated
//                policy got worse, docs/results.md)
//   robot steps: all         every step of every successful episode
//   reweighting sirius       intervention reweighting (Liu et al.): human steps
//                weigh `intervention_weight`, the robot steps just before a
//                takeover (the ones that led there) weigh 0, the rest 1
// The nearest-neighbour policy "trains" by holding the samples; a weight
// scales how likely a neighbour's chunk is drawn.

#include <string>

#include "armada/common/result.hpp"

namespace armada::experiment {

enum class Reweighting { none, sirius };
enum class RobotSteps { autonomous, all };

struct PostTrainingOptions {
    std::string task;
    Reweighting reweighting = Reweighting::none;
    RobotSteps robot_steps = RobotSteps::autonomous;
    double intervention_weight = 2.0;
    int pre_intervention_steps = 15;
    std::string label = "online";  // names the added demonstration files
};

struct PostTrainingResult {
    int episodes_added = 0;
    int episodes_skipped = 0;  // not a success, another task, or no scene features
    int samples_added = 0;
    int human_samples = 0;
};

// Writes <output>/episodes: <policy>/episodes/* and the store's successes.
Result<PostTrainingResult> post_train(const std::string& policy, const std::string& store, const std::string& output,
                                      const PostTrainingOptions& options);

}  // namespace armada::experiment
