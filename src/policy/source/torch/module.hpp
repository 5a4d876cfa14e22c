#pragma once

// Internal: the TorchScript module behind VisuomotorPolicy, shared with the training code.

#include <torch/script.h>

#include "armada/policy/visuomotor_policy.hpp"

namespace armada::policy {

struct VisuomotorPolicy::Module {
    torch::jit::Module script;
};

}  // namespace armada::policy
