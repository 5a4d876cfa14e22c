#include "armada/robot/rewind_player.hpp"

#include <algorithm>
#include <cmath>

namespace armada::robot {

void RewindPlayer::start(std::vector<Vec3> path, std::vector<double> grippers, const Vec3& from) {
    path_ = std::move(path);
    grippers_ = std::move(grippers);
    next_ = 0;
    point_ = from;
    speed_ = 0.0;
    distance_ = 0.0;
}

// The fastest speed from which the arm still stops within `remaining`, its
// speed dropping at most accel dt a period and the last period's at most
// accel dt: from v in (K u, (K + 1) u], u = accel dt, the stop takes K + 1
// periods covering dt ((K + 1) v - u K (K + 1) / 2).
double RewindPlayer::braking_speed(double remaining, double dt) const {
    const double u = accel_ * dt;
    if (!(u > 0.0) || !std::isfinite(remaining) || remaining <= 0.0) return 0.0;
    // The fewest stopping periods K + 1 with (K + 1)(K + 2) >= 2 remaining / (u dt); rounding up errs slower.
    const double k = std::max(0.0, std::ceil((std::sqrt(1.0 + 8.0 * remaining / (u * dt)) - 3.0) / 2.0));
    return remaining / (dt * (k + 1.0)) + u * k / 2.0;
}

MotionCommand RewindPlayer::next(double dt, double current_gripper) {
    double remaining = 0.0;
    Vec3 from = point_;
    for (std::size_t k = next_; k < path_.size(); ++k) {
        remaining += (path_[k] - from).norm();
        from = path_[k];
    }
    speed_ = std::min({max_speed_, speed_ + accel_ * dt, braking_speed(remaining, dt)});
    double budget = speed_ * dt;
    double gripper = grippers_.empty() ? current_gripper : grippers_[0];
    // Points the budget reaches are passed (those where the arm already is, too).
    while (next_ < path_.size()) {
        const Vec3 to_next = path_[next_] - point_;
        const double length = to_next.norm();
        gripper = grippers_[next_];
        if (length > budget) {
            point_ += to_next * (budget / length);
            break;
        }
        point_ = path_[next_];
        budget -= length;
        ++next_;
    }
    return {point_, gripper};
}

}  // namespace armada::robot
