#pragma once

// Small deterministic FLOAT inputs for tests: an expert library of noisy
// copies of one base trajectory, and rollouts that follow it and, from a
// chosen step on, drift away (a failure).

#include <string>

#include "armada/float_core/npy.hpp"

namespace armada::test {

struct SyntheticShape {
    int experts = 6;
    int length = 60;  // L
    int dimension = 16;
};

// Writes <dir>/demo_XX.npy and returns dir.
std::string write_synthetic_library(const std::string& dir, const SyntheticShape& shape, unsigned seed = 1);

// A rollout of `steps` steps; from `diverge_at` (1-based; 0: never) it drifts away.
float_core::EmbeddingMatrix synthetic_rollout(const SyntheticShape& shape, int steps, int diverge_at, unsigned seed);

}  // namespace armada::test
