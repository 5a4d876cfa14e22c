#include "armada/console/teleop_device.hpp"

#include <fmt/format.h>
#include <spnav.h>

#include <chrono>

#include "armada/operator_app/recovery.hpp"

#ifdef ARMADA_HAVE_DHD
#include <dhdc.h>
#endif

namespace armada::console {

namespace {

using Vec3 = Eigen::Vector3d;

// Letters, so that they mean the same under every keyboard layout and backend.
class KeyboardDevice final : public TeleopDevice {
public:
    std::string name() const override { return "keyboard"; }
    Result<DeviceSample> poll(const DeviceContext&) override { return sample_; }
    void recentre() override { sample_.position = Vec3::Zero(); }
    void on_key(int key) override {
        constexpr double step_m = 0.01;
        switch (key) {
            case 'd': sample_.position.x() += step_m; break;
            case 'a': sample_.position.x() -= step_m; break;
            case 'w': sample_.position.y() += step_m; break;
            case 's': sample_.position.y() -= step_m; break;
            case 'r': sample_.position.z() += step_m; break;
            case 'f': sample_.position.z() -= step_m; break;
            case 'g': sample_.gripper = sample_.gripper >= 0.5 ? 0.0 : 1.0; break;
            case 'c': sample_.clutch = !sample_.clutch; break;
            default: break;
        }
    }

private:
    DeviceSample sample_;
};

// spacenavd reports deflections (about ±350 at full travel); a deflection
// moves the handle's position at up to full_speed_mps, as a velocity device.
class SpaceMouseDevice final : public TeleopDevice {
public:
    static Result<std::unique_ptr<TeleopDevice>> open() {
        if (spnav_open() == -1) {
            return Error{
                "device spacemouse: cannot connect to spacenavd (is it running, and is a "
                "SpaceMouse plugged in?)"};
        }
        return std::unique_ptr<TeleopDevice>(new SpaceMouseDevice());
    }
    ~SpaceMouseDevice() override { spnav_close(); }

    std::string name() const override { return "spacemouse"; }
    void recentre() override { sample_.position = Vec3::Zero(); }

    Result<DeviceSample> poll(const DeviceContext&) override {
        spnav_event event;
        while (spnav_poll_event(&event) > 0) {
            if (event.type == SPNAV_EVENT_MOTION) {
                deflection_ = Vec3(event.motion.x, event.motion.z, event.motion.y) / full_deflection;
            } else if (event.type == SPNAV_EVENT_BUTTON && event.button.press) {
                if (event.button.bnum == 0) sample_.gripper = sample_.gripper >= 0.5 ? 0.0 : 1.0;
                if (event.button.bnum == 1) sample_.clutch = !sample_.clutch;
            }
        }
        const auto now = std::chrono::steady_clock::now();
        const double dt = std::chrono::duration<double>(now - last_).count();
        last_ = now;
        sample_.position += deflection_.cwiseMax(-1.0).cwiseMin(1.0) * full_speed_mps * std::min(dt, 0.1);
        return sample_;
    }

private:
    SpaceMouseDevice() = default;
    static constexpr double full_deflection = 350.0;
    static constexpr double full_speed_mps = 0.15;
    DeviceSample sample_;
    Vec3 deflection_ = Vec3::Zero();
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// A person played by the recovery controller, for tests and demos.
class SimulatedDevice final : public TeleopDevice {
public:
    std::string name() const override { return "simulated"; }
    void recentre() override {}
    Result<DeviceSample> poll(const DeviceContext& context) override {
        if (!context.scene) {
            return Error{"device simulated: no sim_state from the robot (only simulated robots have one)"};
        }
        const auto target = operator_app::recovery_target(controller_, *context.scene, context.takeover_pose);
        return DeviceSample{target.displacement, target.gripper, true};
    }

private:
    sim::ScriptedExpert controller_;
};

#ifdef ARMADA_HAVE_DHD
// A Force Dimension device (omega, sigma, delta) through the vendor's DHD SDK.
class ForceDimensionDevice final : public TeleopDevice {
public:
    static Result<std::unique_ptr<TeleopDevice>> open() {
        if (dhdOpen() < 0) {
            return Error{fmt::format("device force_dimension: no device ({})", dhdErrorGetLastStr())};
        }
        dhdEnableForce(DHD_ON);
        return std::unique_ptr<TeleopDevice>(new ForceDimensionDevice());
    }
    ~ForceDimensionDevice() override { dhdClose(); }

    std::string name() const override { return "force_dimension"; }
    bool has_force_feedback() const override { return true; }
    void recentre() override { zero_ = read_position(); }
    Result<DeviceSample> poll(const DeviceContext&) override {
        DeviceSample sample;
        sample.position = read_position() - zero_;
        sample.gripper = dhdGetButton(0) ? 1.0 : 0.0;
        sample.clutch = dhdGetButton(1) == 0;  // pressed: the handle moves freely
        return sample;
    }
    void render_force(const Vec3& force) override { dhdSetForce(force.x(), force.y(), force.z()); }

private:
    ForceDimensionDevice() = default;
    static Vec3 read_position() {
        double x = 0, y = 0, z = 0;
        dhdGetPosition(&x, &y, &z);
        return {x, y, z};
    }
    Vec3 zero_ = Vec3::Zero();
};
#endif

}  // namespace

Result<std::unique_ptr<TeleopDevice>> make_device(config::Device kind) {
    switch (kind) {
        case config::Device::keyboard: return std::unique_ptr<TeleopDevice>(new KeyboardDevice());
        case config::Device::simulated: return std::unique_ptr<TeleopDevice>(new SimulatedDevice());
        case config::Device::spacemouse: return SpaceMouseDevice::open();
        case config::Device::force_dimension:
#ifdef ARMADA_HAVE_DHD
            return ForceDimensionDevice::open();
#else
            return Error{
                "device force_dimension: this build has no Force Dimension SDK (install it and "
                "rebuild; CMake looks for dhdc.h and libdhd)"};
#endif
    }
    return Error{"device: unknown kind"};
}

bool device_available(config::Device kind) {
#ifdef ARMADA_HAVE_DHD
    return true;
#else
    return kind != config::Device::force_dimension;
#endif
}

}  // namespace armada::console
