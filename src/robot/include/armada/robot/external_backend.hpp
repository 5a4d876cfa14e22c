#pragma once

// Robot backend "external": the arm and its cameras belong to a driver
// process (a vendor SDK, a ROS bridge, the Python driver of
// examples/python) that speaks three topics (docs/connect-your-robot.md):
//
//   in:  ArmState (armada/arm_state), CameraFrames (armada/camera_frames)
//   out: ArmCommand (armada/arm_command), one per control period
//
// The driver is live while its arm_state keeps coming (external.timeout_ms,
// the reader's deadline) and its writer's liveliness holds; otherwise, or
// while it reports a fault, move() sends nothing and fails: the node holds.

#include <memory>
#include <string>

#include "armada/config/robot_config.hpp"
#include "armada/robot/backend.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::robot {

struct ExternalBackendCounters {
    std::uint64_t states = 0;          // arm_state samples taken for this robot
    std::uint64_t frames = 0;          // camera_frames samples taken for this robot
    std::uint64_t rejected = 0;        // samples refused (non-finite pose, undecodable image)
    std::uint64_t commands = 0;        // arm_command samples written
    std::uint64_t silent_periods = 0;  // move() refused because the driver was silent or faulted
};

class ExternalBackend final : public RobotBackend {
public:
    // `limits`: the workspace and speed the node plans with (the driver
    // enforces its own arm's as well).
    static Result<std::unique_ptr<ExternalBackend>> create(std::shared_ptr<dds::Participant> participant,
                                                           const std::string& robot_id,
                                                           const config::ExternalBackendSettings& settings,
                                                           const ArmLimits& limits, double control_period_s);
    ~ExternalBackend() override;

    std::string name() const override { return "external"; }
    ArmState state() const override;
    ArmLimits limits() const override { return limits_; }
    Result<void> move(const MotionCommand& command) override;
    Result<CameraFrames> capture() override;
    // A live driver that reports no fault: the staff reset the cell before.
    Result<void> start_episode(std::uint32_t episode) override;

    ExternalBackendCounters counters() const;

    class Impl;

private:
    ExternalBackend(std::unique_ptr<Impl> impl, ArmLimits limits);
    std::unique_ptr<Impl> impl_;
    ArmLimits limits_;
};

}  // namespace armada::robot
