#pragma once

// The operator console's pictures, drawn with OpenCV into an image (the
// window shows it; tests and docs can render it without a display): the fleet
// view, and the session view with the robot's cameras, the reference of the
// rewind step blended over the live view, and the FLOAT curve.

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "armada/operator_app/fleet_model.hpp"

namespace armada::operator_app {

struct ConsoleStatus {
    std::string operator_id;
    std::string state = "idle";  // idle, away, busy
    std::string device;
    std::string device_problem;  // the device's last error, empty when none
    std::optional<msg::Assignment> session;
    bool taking_over = false;
    std::uint64_t commands_sent = 0;
    bool clutch = true;
    double gripper = 0.0;
    std::string notice;  // the last thing the operator did, or an error
    std::int64_t now_ns = 0;
};

inline const cv::Size console_size{1280, 800};
inline const cv::Scalar console_background{32, 32, 32};

cv::Mat render_console(const FleetSnapshot& fleet, const ConsoleStatus& status);

// The console's one way of writing text: tests find labels in screenshots by
// rendering them the same way (label_image) and matching.
void draw_text(cv::Mat& canvas, const std::string& text, cv::Point origin, double scale, const cv::Scalar& color);
cv::Mat label_image(const std::string& text, double scale, const cv::Scalar& color, const cv::Scalar& background);
inline constexpr double row_text_scale = 0.6;
inline const cv::Scalar row_text_color{230, 230, 230};

const char* mode_label(msg::RobotMode mode);

}  // namespace armada::operator_app
