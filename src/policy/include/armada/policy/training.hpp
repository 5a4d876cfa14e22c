#pragma once

// Behaviour cloning of a VisuomotorPolicy from a ReplayBuffer (the zarr
// export): row i's images and proprioception -> the chunk of the per-step
// actions from row i on (held still past the episode's end), by the model's
// loss (the mixture's negative log-likelihood plus a regression term on its
// heaviest mode, docs/policy.md), weighted by the buffer's sample_weight when
// it has one. Random image shifts augment; a share of whole episodes is held out to
// report a validation loss. Fine-tuning is train() on a loaded policy.

#include <functional>
#include <string>

#include "armada/common/result.hpp"
#include "armada/policy/visuomotor_policy.hpp"
#include "armada/zarr/replay_buffer.hpp"

namespace armada::policy {

struct TrainingOptions {
    int epochs = 30;
    int batch_size = 64;
    double learning_rate = 1e-3;
    double weight_decay = 1e-5;
    int shift = 4;                  // random image shift, pixels at the model's image size
    double validation_share = 0.1;  // of the episodes, held out: at least one of two or more; [0, 1)
    std::uint32_t seed = 1;
    int threads = 0;  // LibTorch's threads; 0: every core
    // After every epoch: done epochs, total, the epoch's mean training loss.
    std::function<void(int, int, double)> progress;
};

struct TrainingReport {
    std::size_t rows = 0, episodes = 0;
    std::size_t training_rows = 0, validation_rows = 0;
    int epochs = 0;
    double first_loss = 0.0, final_loss = 0.0;  // mean training loss of the first and last epoch
    std::optional<double> validation_loss;      // mean loss on the held-out episodes, after training
    double seconds = 0.0;
    nlohmann::json to_json() const;
};

// The policy's normalisation from the data: proprio mean and spread, action scale.
Normalisation normalisation_of(const zarr::ReplayBuffer& data);

// The per-step actions a row's chunk holds: (target - pose) xyz, gripper command.
StepAction step_action(const zarr::ReplayBuffer& data, std::size_t row);

Result<TrainingReport> train(VisuomotorPolicy& policy, const zarr::ReplayBuffer& data, const TrainingOptions& options);

// armada.json after training: the task and version, what it was trained on
// (a path or a list of them) and how, and the simulation engine the data's
// episodes name (`armada policy eval` runs there; absent when they name none
// or several); `lineage` names a fine-tuned file's parent (null for fresh weights).
nlohmann::json training_metadata(const std::string& task, const std::string& version, const nlohmann::json& trained_on,
                                 const zarr::ReplayBuffer& data, const TrainingReport& report,
                                 const TrainingOptions& options, const nlohmann::json& lineage);

}  // namespace armada::policy
