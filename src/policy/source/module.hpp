#pragma once

// Internal: the TorchScript module behind VisuomotorPolicy, for the training code.

#include <torch/script.h>

#include "armada/policy/visuomotor_policy.hpp"

namespace armada::policy {

struct VisuomotorPolicy::Module {
    torch::jit::Module script;
};

// Observation -> the model's inputs: [1, H, W, 3] uint8 RGB images, [1, 10] proprio.
struct Inputs {
    torch::Tensor side, wrist, proprio;
};
Result<Inputs> to_inputs(const Observation& observation);

}  // namespace armada::policy
