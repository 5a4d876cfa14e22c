#pragma once

// Plays a recorded trajectory backwards: the pose after step t-1, t-2, ...,
// t*, at a trapezoidal speed (accelerate, cruise, brake to stop at t*).

#include <cstddef>
#include <vector>

#include "armada/robot/backend.hpp"

namespace armada::robot {

class RewindPlayer {
public:
    RewindPlayer(double max_speed_mps, double max_accel_mps2) : max_speed_(max_speed_mps), accel_(max_accel_mps2) {}

    // `path[k]` is the k-th pose to pass through, with its gripper.
    void start(std::vector<Vec3> path, std::vector<double> grippers, const Vec3& from);
    // Where the arm goes in the next `dt` seconds.
    MotionCommand next(double dt, double current_gripper);
    // Every point passed.
    bool path_done() const { return next_ == path_.size(); }
    void add_distance(double metres) { distance_ += metres; }
    double distance() const { return distance_; }

private:
    double braking_speed(double remaining, double dt) const;

    double max_speed_;
    double accel_;
    std::vector<Vec3> path_;
    std::vector<double> grippers_;
    std::size_t next_ = 0;
    Vec3 point_ = Vec3::Zero();
    double speed_ = 0.0;
    double distance_ = 0.0;
};

}  // namespace armada::robot
