#pragma once

// A failure detector's state for one rollout: embeddings in, a score that
// grows as the rollout drifts from the demonstrations out. The FLOAT service
// runs several side by side (each with its own threshold); an alert rule over
// them (any of them, or one) is configuration. FLOAT is the first; STAC
// (sampled action chunks) comes with the robot's action samples.

#include <memory>
#include <span>
#include <string>

#include "armada/common/result.hpp"
#include "armada/float/expert_library.hpp"
#include "armada/float/online_float.hpp"

namespace armada::float_core {

struct Reading {
    int step = 0;          // the last step of the evaluated prefix
    double index = 0.0;
    int best_expert = -1;  // the matched demonstration, -1 when not applicable
    bool converged = true;
    bool out_of_time = false;
    double seconds = 0.0;
};

class Detector {
public:
    virtual ~Detector() = default;
    // The next step's embedding; fails, changing nothing, on bad input.
    virtual Result<void> append(std::span<const float> embedding) = 0;
    // The index of the steps appended so far (at least one).
    virtual Result<Reading> evaluate() = 0;
    virtual int steps() const = 0;
};

enum class DetectorKind { float_ot };

struct DetectorSpec {
    std::string name = "float";  // published as FloatIndex.detector
    DetectorKind kind = DetectorKind::float_ot;
    FloatOptions float_options;
    double rewind_ratio = 0.2;   // epsilon_r of the rewind rule on this detector's index
};

std::unique_ptr<Detector> make_detector(const DetectorSpec& spec,
                                        std::shared_ptr<const ExpertLibrary> library);

}  // namespace armada::float_core
