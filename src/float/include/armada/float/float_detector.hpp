#pragma once

// One rollout's failure detection: the online FLOAT index, its history, the
// threshold, and the first alert with its rewind target. The FLOAT service
// and `armada float eval` both run this, so they produce the same numbers.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "armada/float/online_float.hpp"
#include "armada/float/rewind.hpp"

namespace armada::float_core {

struct Alert {
    int step = 0;            // t0: the first step with lambda > threshold
    double index = 0.0;
    double threshold = 0.0;
    int rewind_step = 0;     // t*; 0 is the episode start
};

struct Decision {
    Evaluation evaluation;
    std::optional<double> threshold;  // none: no calibration yet, no alert possible
    std::optional<Alert> alert;       // set on the evaluation that raised it, once per episode
};

class FloatDetector {
public:
    FloatDetector(std::shared_ptr<const ExpertLibrary> library, FloatOptions options,
                  double rewind_ratio);

    void set_threshold(std::optional<double> threshold) { threshold_ = threshold; }
    // The last step a human controlled: rewinds never reach back beyond it.
    void set_human_floor(int step) { human_floor_ = step; }

    Result<void> append(std::span<const float> embedding) { return online_.append(embedding); }
    Result<Decision> evaluate();
    // append(), then evaluate() on the stride.
    Result<std::optional<Decision>> step(std::span<const float> embedding);

    const std::vector<IndexPoint>& history() const { return history_; }
    const std::optional<Alert>& alert() const { return alert_; }
    int steps() const { return online_.steps(); }
    const OnlineFloat& online() const { return online_; }

private:
    Decision decide(Evaluation evaluation);

    OnlineFloat online_;
    double rewind_ratio_;
    std::optional<double> threshold_;
    int human_floor_ = 0;
    std::vector<IndexPoint> history_;
    std::optional<Alert> alert_;
};

}  // namespace armada::float_core
