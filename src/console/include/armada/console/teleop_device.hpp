#pragma once

// Teleoperation devices behind one interface: the keyboard (keys from the
// console window), a 3Dconnexion SpaceMouse through libspnav (spacenavd), the
// simulated device (the recovery controller on sim_state), and a Force
// Dimension haptic device, compiled in only where its SDK is found. A device
// that is absent is an Error at creation, never a crash.

#include <Eigen/Core>

#include <armada/msg/control.h>
#include <armada/msg/sim.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "armada/common/result.hpp"
#include "armada/config/operator_config.hpp"

namespace armada::console {

// The device's handle, integrated: a position offset in metres (device frame
// = robot base frame), the gripper command and whether the clutch is engaged.
struct DeviceSample {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    double gripper = 0.0;
    bool clutch = true;
};

// What a device may need from the session: the robot's state and, in the
// simulation, the scene.
struct DeviceContext {
    std::optional<msg::RobotState> robot;
    std::optional<msg::SimState> scene;
    Eigen::Vector3d takeover_pose = Eigen::Vector3d::Zero();
};

class TeleopDevice {
public:
    virtual ~TeleopDevice() = default;
    virtual std::string name() const = 0;
    // The handle now; an Error when the device went away.
    virtual Result<DeviceSample> poll(const DeviceContext& context) = 0;
    // A key pressed in the console (the keyboard device moves with them).
    virtual void on_key(int /*key*/) {}
    // Sets the handle's zero at a takeover (relative commands start at 0).
    virtual void recentre() = 0;
    virtual bool has_force_feedback() const { return false; }
    // Force in newtons to render on the handle (from RobotState.wrench).
    virtual void render_force(const Eigen::Vector3d& /*force*/) {}
};

Result<std::unique_ptr<TeleopDevice>> make_device(config::Device kind);

// Whether this build has the device's driver (force_dimension needs its SDK).
bool device_available(config::Device kind);

}  // namespace armada::console
