// A backend plugin whose state() always throws (a driver whose connection
// broke): the node must never move it. Every move it gets is appended to the
// file plugin.config names, so a test can tell.

#include <armada/robot/backend_plugin.hpp>

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <stdexcept>

namespace {

class ThrowingBackend final : public armada::robot::RobotBackend {
public:
    static armada::Result<std::unique_ptr<ThrowingBackend>> create(const armada::robot::PluginContext& context) {
        return std::make_unique<ThrowingBackend>(YAML::Load(context.config_yaml)["moves"].as<std::string>());
    }
    explicit ThrowingBackend(std::string moves) : moves_(std::move(moves)) {}

    std::string name() const override { return "throwing"; }
    armada::robot::ArmState state() const override { throw std::runtime_error("the arm's connection is gone"); }
    armada::robot::ArmLimits limits() const override { return {}; }
    armada::Result<void> move(const armada::robot::MotionCommand& command) override {
        std::ofstream(moves_, std::ios::app) << command.position.transpose() << '\n';
        return armada::success();
    }
    armada::Result<armada::robot::CameraFrames> capture() override {
        return armada::robot::CameraFrames{cv::Mat(32, 32, CV_8UC3, cv::Scalar(0, 0, 0)),
                                           cv::Mat(32, 32, CV_8UC3, cv::Scalar(0, 0, 0))};
    }
    armada::Result<void> start_episode(std::uint32_t) override { return armada::success(); }

private:
    std::string moves_;
};

}  // namespace

ARMADA_BACKEND_PLUGIN(ThrowingBackend)
