#pragma once

// The paper's detection metrics (eqs. 6-7) from episode-level counts, the one
// definition `armada sim evaluate`, `armada experiment detection` and
// `armada analyze` report: a rollout the policy failed is a positive, an
// alert in it a true positive; a success without an alert a true negative.
// A rate with nothing to count is undefined (none), never 0; accuracy and
// weighted accuracy need both classes.

#include <algorithm>
#include <cstdint>
#include <optional>

#include "armada/common/estimate.hpp"

namespace armada {

struct DetectionCounts {
    std::uint64_t successes = 0;
    std::uint64_t failures = 0;
    std::uint64_t detected = 0;  // failures with an alert: true positives
    std::uint64_t quiet = 0;     // successes without one: true negatives

    void add(bool policy_failed, bool alerted) {
        if (policy_failed) {
            ++failures;
            detected += alerted ? 1 : 0;
        } else {
            ++successes;
            quiet += alerted ? 0 : 1;
        }
    }

    std::uint64_t episodes() const { return successes + failures; }
    std::optional<double> tpr() const { return ratio(detected, failures); }
    std::optional<double> tnr() const { return ratio(quiet, successes); }
    std::optional<double> success_rate() const { return ratio(successes, episodes()); }
    std::optional<double> accuracy() const {
        if (!tpr() || !tnr()) return std::nullopt;
        return (*tpr() + *tnr()) / 2.0;
    }
    // TPR and TNR weighted by how often each class occurs (eq. 7).
    std::optional<double> weighted_accuracy() const {
        if (!tpr() || !tnr()) return std::nullopt;
        return *tpr() * *success_rate() + *tnr() * (1.0 - *success_rate());
    }
    Estimate tpr_interval() const { return wilson(static_cast<long long>(detected), static_cast<long long>(failures)); }
    Estimate tnr_interval() const { return wilson(static_cast<long long>(quiet), static_cast<long long>(successes)); }

    static std::optional<double> ratio(std::uint64_t part, std::uint64_t whole) {
        if (whole == 0) return std::nullopt;
        return static_cast<double>(part) / static_cast<double>(whole);
    }
};

// Sample-level TNR where the failure step is known (simulation): the steps
// before it (every step of a success) that passed without an alert.
struct SafeSteps {
    std::uint64_t steps = 0;
    std::uint64_t quiet = 0;

    // `alert_step` <= 0: no alert; `failure_step` < 0 on a success.
    void add(bool success, int steps_in_episode, int failure_step, int alert_step) {
        const int horizon = success ? steps_in_episode : (failure_step > 0 ? failure_step : 0);
        steps += static_cast<std::uint64_t>(horizon);
        quiet += static_cast<std::uint64_t>(alert_step > 0 ? std::min(horizon, alert_step - 1) : horizon);
    }
    std::optional<double> tnr() const { return DetectionCounts::ratio(quiet, steps); }
};

}  // namespace armada
