#pragma once

// A failure detector's state for one rollout: a step's inputs in (the
// policy's embedding, and the action chunks it sampled when it sent them), a
// score out that grows as the rollout drifts from what success looks like.
// Every detector is calibrated the same way (a percentile of successful
// episodes' final scores), so they can run side by side and be OR-combined.
//
//   float             FLOAT: partial optimal transport to the expert library
//   stac              STAC (Agia et al.): MMD^2 (RBF kernel, median-heuristic
//                     bandwidth) between the overlapping parts of consecutive
//                     batches of sampled action chunks, summed over the episode
//   nearest_neighbour each step's 1 - cos distance to the closest expert
//                     embedding, summed with FLOAT's mass 1/L: FLOAT without
//                     the transport's temporal alignment

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "armada/common/result.hpp"
#include "armada/float_core/expert_library.hpp"
#include "armada/float_core/online_float.hpp"

namespace armada::float_core {

struct Reading {
    int step = 0;  // the last step of the evaluated prefix
    double index = 0.0;
    int best_expert = -1;      // the matched demonstration, -1 when not applicable
    bool converged = true;     // every solve reached its tolerance
    bool out_of_time = false;  // the time budget cut a solve short
    double seconds = 0.0;
    // FLOAT's solver: Sinkhorn iterations over all experts, the worst
    // marginal error, experts pruned by their bound (zero for the others).
    int iterations = 0;
    double marginal_error = 0.0;
    int experts_pruned = 0;
};

// A batch of `count` action chunks of `horizon` actions of `dim` values,
// row-major, sampled before the step it arrives with.
struct ActionBatch {
    std::span<const float> values;
    int count = 0;
    int horizon = 0;
    int dim = 0;
};

// An owned batch: what a policy samples and the FLOAT service keeps per step.
struct ActionSamples {
    std::vector<float> values;
    int count = 0;
    int horizon = 0;
    int dim = 0;

    ActionBatch batch() const { return {values, count, horizon, dim}; }
};

// A batch is usable when its values make count (>= 2) chunks of horizon x
// dim and are all finite; the error says which is wrong.
Result<void> check_action_batch(const ActionBatch& batch);

struct StepInput {
    std::span<const float> embedding;
    std::optional<ActionBatch> actions;  // none: the policy sampled no batch at this step
};

class Detector {
public:
    virtual ~Detector() = default;
    // The next step's inputs; fails, changing nothing, on bad input.
    virtual Result<void> append(const StepInput& input) = 0;
    // The index of the steps appended so far (at least one).
    virtual Result<Reading> evaluate() = 0;
    // The same evaluation carried on to convergence without the time budget,
    // for a reading that was cut short (warm: it resumes where that one stopped).
    virtual Result<Reading> finish() { return evaluate(); }
    virtual int steps() const = 0;
};

enum class DetectorKind { float_ot, stac, nearest_neighbour };

const char* detector_kind_name(DetectorKind kind);
// Whether the detector reads action samples (the robot must send them).
bool needs_action_samples(DetectorKind kind);

// STAC's statistic between two sample sets (rows): the biased MMD^2 estimate
// with an RBF kernel whose bandwidth is the median pairwise distance of the
// pooled samples.
double mmd2_rbf_median(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

struct DetectorSpec {
    std::string name = "float";  // published as FloatIndex.detector
    DetectorKind kind = DetectorKind::float_ot;
    FloatOptions float_options;
    double rewind_ratio = 0.2;  // epsilon_r of the rewind rule on this detector's index
};

std::unique_ptr<Detector> make_detector(const DetectorSpec& spec, std::shared_ptr<const ExpertLibrary> library);

}  // namespace armada::float_core
