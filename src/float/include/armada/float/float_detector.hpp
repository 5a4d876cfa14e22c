#pragma once

// One rollout's FLOAT failure detection: the online index and its alert
// tracker. `armada float eval` and `armada sim evaluate` run this; the FLOAT
// service runs the same parts through the Detector interface.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "armada/float/alert_tracker.hpp"
#include "armada/float/online_float.hpp"

namespace armada::float_core {

struct Decision {
    Evaluation evaluation;
    std::optional<double> threshold;  // none: no calibration yet, no alert possible
    std::optional<Alert> alert;       // set on the evaluation that raised it, once per episode
};

class FloatDetector {
public:
    FloatDetector(std::shared_ptr<const ExpertLibrary> library, FloatOptions options,
                  double rewind_ratio);

    void set_threshold(std::optional<double> threshold) { tracker_.set_threshold(threshold); }
    void set_human_floor(int step) { tracker_.set_human_floor(step); }

    Result<void> append(std::span<const float> embedding) { return online_.append(embedding); }
    Result<Decision> evaluate();
    // append(), then evaluate() on the stride.
    Result<std::optional<Decision>> step(std::span<const float> embedding);

    const std::vector<IndexPoint>& history() const { return tracker_.history(); }
    const std::optional<Alert>& alert() const { return tracker_.alert(); }
    int steps() const { return online_.steps(); }
    const OnlineFloat& online() const { return online_; }

private:
    Decision decide(Evaluation evaluation);

    OnlineFloat online_;
    AlertTracker tracker_;
};

}  // namespace armada::float_core
