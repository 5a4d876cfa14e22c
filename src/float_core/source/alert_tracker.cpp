#include "armada/float_core/alert_tracker.hpp"

#include <algorithm>

namespace armada::float_core {

std::optional<Alert> AlertTracker::observe(int step, double index, bool may_alert) {
    if (!history_.empty() && history_.back().step == step) {
        history_.back().index = index;  // the same step evaluated again
    } else {
        history_.push_back({step, index});
    }
    if (!would_alert(index, may_alert)) {
        return std::nullopt;
    }
    alert_ = Alert{step, index, *threshold_, rewind_step(history_, step, index, rewind_ratio_, human_floor_)};
    return alert_;
}

void AlertTracker::truncate(int steps, int human_floor) {
    std::erase_if(history_, [steps](const IndexPoint& point) { return point.step > steps; });
    human_floor_ = human_floor;
    alert_.reset();
}

}  // namespace armada::float_core
