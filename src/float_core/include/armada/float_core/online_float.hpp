#pragma once

// FLOAT's online index for one rollout: one embedding per step, every
// expert's partial-OT cost lambda_n(t0) updated without starting over.
//
// Per step: one product of all expert rows with the new (unit) embedding
// gives every expert's new cost column; each expert's Sinkhorn state resumes
// from the previous step's scalings. An expert is skipped (pruned) only when
// a lower bound proves it cannot be the minimum: its exact partial-OT cost is
// at least sum_j min_i C_ij / L, and the entropic cost at least that.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/float_core/sinkhorn.hpp"

namespace armada::float_core {

enum class ExpertSelection {
    minimum,          // lambda = min_n lambda_n (paper; default)
    balanced_argmin,  // the expert with the lowest balanced OT cost; its partial cost (authors' release)
};

enum class Precision {
    fast,       // 2-byte stabilised kernels, warm-started, error checked every iteration
    reference,  // float64, every evaluation cold-started exactly as POT's ot.sinkhorn
};

enum class Budget { configured, unlimited };

struct FloatOptions {
    SinkhornOptions sinkhorn;  // the reference path uses these exactly as POT
    // The fast path stops on the L1 norm of the column-marginal error. Not a
    // proven bound on lambda's error (over-relaxation leaves the rows inexact
    // too): measured within 1e-4 of the converged value, and the alert step
    // equal to the converged solve's, in the tests (docs/float.md).
    double fast_tolerance = 1e-4;
    double over_relaxation = 1.5;  // fast path; dropped to 1 when it stops helping
    ExpertSelection selection = ExpertSelection::minimum;
    Precision precision = Precision::fast;
    int stride = 1;                       // step(): evaluate every stride-th step
    bool prune = true;                    // skip experts a bound proves cannot be the minimum
    std::chrono::microseconds budget{0};  // per evaluation; 0: none
};

struct Evaluation {
    int step = 0;                        // t0
    double index = 0.0;                  // lambda(t0)
    int expert = -1;                     // the selected demonstration
    std::vector<double> expert_indices;  // lambda_n(t0); NaN where pruned or not solved
    int experts_solved = 0;
    int experts_pruned = 0;
    int iterations = 0;           // Sinkhorn iterations, all experts
    double marginal_error = 0.0;  // the worst over the solved experts
    bool converged = true;        // every solve reached the tolerance
    bool out_of_time = false;     // the budget cut some solves short
    double seconds = 0.0;         // wall time of this evaluation
};

class OnlineFloat {
public:
    OnlineFloat(std::shared_ptr<const ExpertLibrary> library, FloatOptions options);
    ~OnlineFloat();
    OnlineFloat(OnlineFloat&&) noexcept;
    OnlineFloat& operator=(OnlineFloat&&) noexcept;

    // Adds the next step's embedding (any norm > 0; dimension of the library).
    // Fails, changing nothing, on a wrong dimension, a non-finite or zero
    // vector, or a rollout longer than the library's L.
    Result<void> append(std::span<const float> embedding);
    // Evaluates lambda(t0) for the steps appended so far (t0 >= 1), within
    // the options' budget or, `unlimited`, to convergence (a second call
    // after a cut-short one resumes from its scalings).
    Result<Evaluation> evaluate(Budget budget = Budget::configured);
    // append(), then evaluate() when the step count is a multiple of the stride.
    Result<std::optional<Evaluation>> step(std::span<const float> embedding);

    int steps() const;
    const FloatOptions& options() const;
    const ExpertLibrary& library() const;

    class Impl;

private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::float_core
