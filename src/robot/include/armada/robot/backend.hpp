#pragma once

// What the robot node drives: an arm with cameras. Backends: the simulation
// (sim_backend.hpp), an arm driver in another process (external_backend.hpp)
// and a shared library loaded by path (backend_plugin.hpp, whose ABI this
// header is: it needs Eigen, nlohmann/json, OpenCV's core and armada/common
// only). The policy that commands the arm is policy.hpp's.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::robot {

using Vec3 = Eigen::Vector3d;

struct ArmState {
    Vec3 position = Vec3::Zero();  // end effector, metres, robot base frame
    std::array<double, 6> rot6d{1, 0, 0, 0, 1, 0};
    double gripper = 0.0;            // 0 open, 1 closed
    std::array<double, 6> wrench{};  // force (N) and torque (Nm) at the end effector
};

struct ArmLimits {
    Vec3 workspace_min = Vec3(-0.5, -0.5, 0.0);
    Vec3 workspace_max = Vec3(0.5, 0.5, 0.6);
    double max_speed_mps = 0.25;  // the arm's own limit; the node's may be lower
};

struct CameraFrames {
    cv::Mat side;   // CV_8UC3, BGR
    cv::Mat wrist;  // CV_8UC3, BGR
};

// One control period's motion: towards `position` (the arm may get less far:
// its own speed limit) with the gripper commanded to `gripper`.
struct MotionCommand {
    Vec3 position = Vec3::Zero();
    double gripper = 0.0;
};

class RobotBackend {
public:
    virtual ~RobotBackend() = default;

    virtual std::string name() const = 0;
    virtual ArmState state() const = 0;
    virtual ArmLimits limits() const = 0;
    // How much of the arm's time one move() takes: the control period for a
    // real arm (nullopt); the simulation's fixed step, which it runs faster or
    // slower than real time with the control rate. Speed limits use it.
    virtual std::optional<double> step_duration_s() const { return std::nullopt; }
    // Executes one control period.
    virtual Result<void> move(const MotionCommand& command) = 0;
    virtual Result<CameraFrames> capture() = 0;

    // A new episode's scene (the simulation builds it from its seed; a real
    // cell is reset by its staff before the node starts the episode).
    virtual Result<void> start_episode(std::uint32_t episode) = 0;
    // The scene after episode step `step` is final for now: the simulation
    // keeps a snapshot for a later scene reset.
    virtual void mark_step(int /*step*/) {}
    // Puts the scene back as it was after `step` (rewind): a human does this
    // at a real cell; the simulation restores its snapshot.
    virtual void scene_reset(int /*step*/) {}
    // Whether the task is done, where the backend can tell (the simulation's
    // ground truth); nullopt where only a human can.
    virtual std::optional<bool> task_done() const { return std::nullopt; }
    // What the backend knows of the episode's truth for evaluation (the
    // simulation: the injected failure and when it struck); null when nothing.
    virtual nlohmann::json ground_truth() const { return nullptr; }
    // The scene as a state-based policy reads it, stored with every step for
    // post-training (StepRecord::scene_features); empty when the backend has none.
    virtual std::vector<double> scene_features() const { return {}; }
};

}  // namespace armada::robot
