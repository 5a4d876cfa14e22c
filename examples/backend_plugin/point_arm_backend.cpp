// An example robot backend plugin (robot.yaml `backend: plugin`): a point arm
// that moves towards each command at its speed limit, seen by two drawn
// cameras. A real plugin talks to its arm's SDK in the same functions:
// state() reads the pose, move() sends one control period's target,
// capture() grabs both cameras.
//
//   plugin:
//     path: /usr/lib/x86_64-linux-gnu/armada/plugins/libpoint_arm_backend.so
//     config: {start: [0.0, 0.0, 0.3], goal: [0.2, 0.1, 0.1], max_speed_mps: 0.25, image_size: 96}

#include <armada/robot/backend_plugin.hpp>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <string>

namespace {

using armada::Error;
using armada::Result;
using armada::robot::ArmLimits;
using armada::robot::ArmState;
using armada::robot::CameraFrames;
using armada::robot::MotionCommand;
using armada::robot::Vec3;

Result<Vec3> read_point(const YAML::Node& config, const char* key, Vec3 fallback) {
    const YAML::Node node = config[key];
    if (!node) return fallback;
    if (!node.IsSequence() || node.size() != 3) {
        return Error{std::string("plugin.config.") + key + ": expected [x, y, z]"};
    }
    return Vec3(node[0].as<double>(), node[1].as<double>(), node[2].as<double>());
}

class PointArmBackend final : public armada::robot::RobotBackend {
public:
    static Result<std::unique_ptr<PointArmBackend>> create(const armada::robot::PluginContext& context) {
        YAML::Node config;
        try {
            config = context.config_yaml.empty() ? YAML::Node() : YAML::Load(context.config_yaml);
        } catch (const YAML::Exception& e) {
            return Error{std::string("plugin.config: ") + e.what()};
        }
        auto start = read_point(config, "start", Vec3(0.0, 0.0, 0.3));
        if (!start) return start.error();
        auto goal = read_point(config, "goal", Vec3(0.2, 0.1, 0.1));
        if (!goal) return goal.error();
        auto arm = std::unique_ptr<PointArmBackend>(new PointArmBackend(*start, *goal, context.control_period_s));
        arm->max_speed_mps_ = config["max_speed_mps"] ? config["max_speed_mps"].as<double>() : 0.25;
        arm->image_size_ = config["image_size"] ? config["image_size"].as<int>() : 96;
        if (arm->max_speed_mps_ <= 0.0 || arm->image_size_ < 16) {
            return Error{"plugin.config: max_speed_mps must be positive and image_size at least 16"};
        }
        return arm;
    }

    std::string name() const override { return "point_arm"; }
    ArmState state() const override {
        ArmState s;
        s.position = position_;
        s.gripper = gripper_;
        return s;
    }
    ArmLimits limits() const override {
        ArmLimits limits;
        limits.max_speed_mps = max_speed_mps_;
        return limits;
    }
    Result<void> move(const MotionCommand& command) override {
        const Vec3 step = command.position - position_;
        const double reach = max_speed_mps_ * period_s_;
        position_ += step.norm() <= reach ? step : step * (reach / step.norm());
        gripper_ = std::clamp(command.gripper, 0.0, 1.0);
        return armada::success();
    }
    Result<CameraFrames> capture() override {
        const int n = image_size_;
        const auto pixel = [n](double u, double v, double lo_u, double hi_u, double lo_v, double hi_v) {
            return cv::Point(static_cast<int>((u - lo_u) / (hi_u - lo_u) * (n - 1)),
                             static_cast<int>((1.0 - (v - lo_v) / (hi_v - lo_v)) * (n - 1)));
        };
        CameraFrames frames{cv::Mat(n, n, CV_8UC3, cv::Scalar(60, 60, 60)),
                            cv::Mat(n, n, CV_8UC3, cv::Scalar(90, 90, 90))};
        cv::circle(frames.side, pixel(goal_.x(), goal_.z(), -0.5, 0.5, 0.0, 0.6), 4, {40, 200, 40}, cv::FILLED);
        cv::circle(frames.side, pixel(position_.x(), position_.z(), -0.5, 0.5, 0.0, 0.6), 3,
                   gripper_ >= 0.5 ? cv::Scalar(200, 60, 40) : cv::Scalar(40, 60, 220), cv::FILLED);
        const Vec3 offset = goal_ - position_;
        cv::circle(frames.wrist, pixel(offset.x(), offset.y(), -0.3, 0.3, -0.3, 0.3), 5, {40, 200, 40}, cv::FILLED);
        return frames;
    }
    // The cell is set up by hand; the plugin puts the arm back at its start.
    Result<void> start_episode(std::uint32_t /*episode*/) override {
        position_ = start_;
        gripper_ = 0.0;
        return armada::success();
    }
    // Reached the goal: this arm can tell (a real cell often cannot: nullopt).
    std::optional<bool> task_done() const override { return (position_ - goal_).norm() < 0.01; }

private:
    PointArmBackend(Vec3 start, Vec3 goal, double period_s)
        : start_(start), goal_(goal), position_(start), period_s_(period_s) {}

    Vec3 start_, goal_, position_;
    double gripper_ = 0.0;
    double period_s_;
    double max_speed_mps_ = 0.25;
    int image_size_ = 96;
};

}  // namespace

ARMADA_BACKEND_PLUGIN(PointArmBackend)
