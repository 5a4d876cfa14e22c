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
#include <vector>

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

// The learned policy's post-training: real fine-tuning from the parent's
// weights (and normalisation) on its training data plus the round's, which
// is the store's successes exported as a ReplayBuffer (<output>/round.zarr)
// with the rows `options` keeps — human segments split into episodes of
// their own when the policy's steps are left out; Sirius: every row with the
// export's intervention weights (docs/export.md). <output>/policy.pt is the
// new version; with nothing added it is the parent's weights, relabelled.
struct FineTuneOptions {
    std::vector<std::string> parent_data;  // the ReplayBuffers the parent was trained on
    std::string version;                   // the new version's name
    int epochs = 5;
    double learning_rate = 3e-4;
    std::uint32_t seed = 1;
};

struct FineTuneResult {
    PostTrainingResult added;
    std::string policy_file;        // <output>/policy.pt
    std::vector<std::string> data;  // parent_data + the round's buffer: the new version's data
    double seconds = 0.0;           // training time
};

Result<FineTuneResult> fine_tune(const std::string& parent, const std::string& store, const std::string& output,
                                 const PostTrainingOptions& options, const FineTuneOptions& fine_tuning);

}  // namespace armada::experiment
