#pragma once

// The index history of one rollout, its threshold, and the first alert with
// its rewind target. Detector-independent: FLOAT's index or any other score
// that grows as a rollout drifts from the demonstrations.

#include <algorithm>
#include <optional>
#include <vector>

#include "armada/float_core/rewind.hpp"

namespace armada::float_core {

struct Alert {
    int step = 0;  // t0: the first step with lambda > threshold
    double index = 0.0;
    double threshold = 0.0;
    int rewind_step = 0;  // t*; 0 is the episode start
};

class AlertTracker {
public:
    explicit AlertTracker(double rewind_ratio) : rewind_ratio_(rewind_ratio) {}

    // None: no calibration yet, so no alert is possible.
    void set_threshold(std::optional<double> threshold) { threshold_ = threshold; }
    const std::optional<double>& threshold() const { return threshold_; }
    // A step a human controlled (or an operator vetted): rewinds never reach
    // back beyond the latest such step. Only raises the floor.
    void set_human_floor(int step) { human_floor_ = std::max(human_floor_, step); }

    // Records index(step), steps increasing. Returns the alert when this is
    // the first step above the threshold; `may_alert` false (a human drove
    // this step) records the index without alerting.
    std::optional<Alert> observe(int step, double index, bool may_alert = true);
    // Whether observing `index` now would raise the alert (the rule observe() applies).
    bool would_alert(double index, bool may_alert = true) const {
        return !alert_ && may_alert && threshold_ && index > *threshold_;  // a NaN never alerts
    }
    // Forgets every evaluation after `steps` and re-arms the alert (a rewind);
    // `human_floor` is the floor from now on (it may lie past `steps`: an
    // alert an operator vetted is never rewound through).
    void truncate(int steps, int human_floor);
    int human_floor() const { return human_floor_; }

    const std::vector<IndexPoint>& history() const { return history_; }
    const std::optional<Alert>& alert() const { return alert_; }

private:
    double rewind_ratio_;
    std::optional<double> threshold_;
    int human_floor_ = 0;
    std::vector<IndexPoint> history_;
    std::optional<Alert> alert_;
};

}  // namespace armada::float_core
