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

MotionCommand RewindPlayer::next(double dt, double current_gripper) {
    double remaining = 0.0;
    Vec3 from = point_;
    for (std::size_t k = next_; k < path_.size(); ++k) {
        remaining += (path_[k] - from).norm();
        from = path_[k];
    }
    speed_ = std::min({max_speed_, speed_ + accel_ * dt, std::max(std::sqrt(2.0 * accel_ * remaining), accel_ * dt)});
    double budget = speed_ * dt;
    double gripper = grippers_.empty() ? current_gripper : grippers_[0];
    while (budget > 0.0 && next_ < path_.size()) {
        const Vec3 to_next = path_[next_] - point_;
        const double length = to_next.norm();
        gripper = grippers_[next_];
        if (length <= budget) {
            point_ = path_[next_];
            budget -= length;
            ++next_;
        } else {
            point_ += to_next * (budget / length);
            budget = 0.0;
        }
    }
    return {point_, gripper};
}

}  // namespace armada::robot
