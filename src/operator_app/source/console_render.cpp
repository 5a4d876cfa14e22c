#include "armada/operator_app/console_render.hpp"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "armada/messages/images.hpp"

namespace armada::operator_app {

namespace {

constexpr int font = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar dim{150, 150, 150};
const cv::Scalar accent{80, 200, 255};  // amber (BGR)
const cv::Scalar alert_red{60, 60, 230};
const cv::Scalar rewind_blue{230, 160, 60};
const cv::Scalar good_green{90, 200, 90};
const cv::Scalar panel{48, 48, 48};

cv::Scalar mode_color(msg::RobotMode mode) {
    switch (mode) {
        case msg::MODE_POLICY: return good_green;
        case msg::MODE_REWINDING:
        case msg::MODE_WAITING_FOR_OPERATOR: return accent;
        case msg::MODE_SCENE_RESET:
        case msg::MODE_TELEOP: return rewind_blue;
        case msg::MODE_HOLDING:
        case msg::MODE_FAULT: return alert_red;
        default: return dim;
    }
}

// An empty or broken frame draws as "no image", never as an error.
std::optional<cv::Mat> decode(const msg::CompressedImage& image) {
    auto decoded = messages::decode_image(image, "frame");
    return decoded ? std::optional<cv::Mat>(std::move(decoded).value()) : std::nullopt;
}

void draw_header(cv::Mat& canvas, const ConsoleStatus& status, const std::string& keys) {
    cv::rectangle(canvas, {0, 0, canvas.cols, 56}, panel, cv::FILLED);
    draw_text(canvas, fmt::format("armada operator {}", status.operator_id), {20, 36}, 0.8, row_text_color);
    const cv::Scalar state_color = status.state == "idle" ? good_green : (status.state == "away" ? dim : accent);
    draw_text(canvas, status.state, {420, 36}, 0.8, state_color);
    draw_text(canvas, "device: " + status.device + (status.device_problem.empty() ? "" : " (absent)"), {620, 24}, 0.5,
              status.device_problem.empty() ? dim : alert_red);
    draw_text(canvas, keys, {620, 46}, 0.5, dim);
    if (!status.notice.empty()) {
        draw_text(canvas, status.notice, {20, canvas.rows - 12}, 0.5, accent);
    }
}

// λ against Λ: the bar fills with λ, the tick is Λ; red past it.
void draw_index_bar(cv::Mat& canvas, cv::Rect area, const RobotView& robot) {
    cv::rectangle(canvas, area, panel, cv::FILLED);
    if (robot.curve.empty()) {
        return;
    }
    const double index = robot.curve.back().index;
    const double scale = robot.threshold ? 1.5 * *robot.threshold : std::max(index, 1e-6) * 1.2;
    const double fill = std::clamp(index / scale, 0.0, 1.0);
    const bool over = robot.threshold && index > *robot.threshold;
    cv::rectangle(canvas, {area.x, area.y, static_cast<int>(fill * area.width), area.height},
                  over ? alert_red : good_green, cv::FILLED);
    if (robot.threshold) {
        const int x = area.x + static_cast<int>(area.width / 1.5);
        cv::line(canvas, {x, area.y - 3}, {x, area.y + area.height + 3}, row_text_color, 2);
    }
}

void draw_sparkline(cv::Mat& canvas, cv::Rect area, const RobotView& robot) {
    if (robot.curve.size() < 2) {
        return;
    }
    double top = robot.threshold.value_or(0.0) * 1.2;
    for (const auto& p : robot.curve) top = std::max(top, p.index);
    const double last_step = std::max<double>(robot.curve.back().step, 1.0);
    std::vector<cv::Point> points;
    for (const auto& p : robot.curve) {
        points.emplace_back(area.x + static_cast<int>(p.step / last_step * area.width),
                            area.y + area.height - static_cast<int>(p.index / std::max(top, 1e-9) * area.height));
    }
    cv::polylines(canvas, points, false, accent, 1, cv::LINE_AA);
    if (robot.threshold) {
        const int y = area.y + area.height - static_cast<int>(*robot.threshold / std::max(top, 1e-9) * area.height);
        cv::line(canvas, {area.x, y}, {area.x + area.width, y}, alert_red, 1);
    }
}

void draw_fleet(cv::Mat& canvas, const FleetSnapshot& fleet, const ConsoleStatus& status) {
    const int top = 90;
    const int row = 44;
    for (const auto& [label, x] : std::vector<std::pair<const char*, int>>{{"robot", 20},
                                                                           {"mode", 170},
                                                                           {"task", 360},
                                                                           {"ep", 480},
                                                                           {"step", 530},
                                                                           {"lambda / Lambda", 600},
                                                                           {"episode", 760}}) {
        draw_text(canvas, label, {x, top - 14}, 0.5, dim);
    }
    int y = top;
    for (const auto& robot : fleet.robots) {
        if (y + row > canvas.rows - 40) {
            draw_text(canvas,
                      fmt::format("... {} more", fleet.robots.size() - static_cast<std::size_t>((y - top) / row)),
                      {20, y + 24}, 0.5, dim);
            break;
        }
        draw_text(canvas, robot.robot_id, {20, y + 26}, row_text_scale, row_text_color);
        if (robot.state) {
            const auto& s = *robot.state;
            draw_text(canvas, mode_label(s.mode()), {170, y + 26}, 0.55, mode_color(s.mode()));
            draw_text(canvas, s.episode().task().to_string(), {360, y + 26}, 0.5, row_text_color);
            draw_text(canvas, std::to_string(s.episode().episode()), {480, y + 26}, 0.5, row_text_color);
            draw_text(canvas, std::to_string(s.step()), {530, y + 26}, 0.5, row_text_color);
        }
        draw_index_bar(canvas, {600, y + 12, 140, 18}, robot);
        draw_sparkline(canvas, {760, y + 4, 110, 34}, robot);
        y += row;
    }
    // The queue, oldest first, and the dispatcher.
    cv::rectangle(canvas, {900, 70, 360, canvas.rows - 110}, panel, cv::FILLED);
    draw_text(canvas, fmt::format("queue ({})", fleet.queue.size()), {915, 100}, 0.6, row_text_color);
    int qy = 130;
    for (const auto& entry : fleet.queue) {
        const double waited = std::max<std::int64_t>(0, status.now_ns - entry.enqueued_ns) / 1e9;
        const char* reason = entry.reason == msg::REASON_FLOAT_ALERT       ? "alert"
                             : entry.reason == msg::REASON_OPERATOR_LOST   ? "operator lost"
                             : entry.reason == msg::REASON_EPISODE_TIMEOUT ? "timeout"
                                                                           : "help";
        draw_text(canvas, fmt::format("{}  {}  {:.1f} s", entry.robot_id, reason, waited), {915, qy}, 0.5,
                  row_text_color);
        qy += 26;
        if (qy > canvas.rows - 120) break;
    }
    if (fleet.dispatcher) {
        const auto& d = *fleet.dispatcher;
        draw_text(canvas,
                  fmt::format("dispatcher {}: {} idle, {} busy", d.dispatcher_id().to_string(), d.operators_idle(),
                              d.operators_busy()),
                  {915, canvas.rows - 80}, 0.45, dim);
        draw_text(canvas,
                  fmt::format("wait p50 {:.1f} s, p99 {:.1f} s", static_cast<double>(d.wait_p50_ms()) / 1000.0,
                              static_cast<double>(d.wait_p99_ms()) / 1000.0),
                  {915, canvas.rows - 58}, 0.45, dim);
    }
}

void draw_camera(cv::Mat& canvas, cv::Rect area, const std::optional<cv::Mat>& live,
                 const std::optional<cv::Mat>& reference, const std::string& title) {
    cv::rectangle(canvas, area, panel, cv::FILLED);
    if (live) {
        cv::Mat shown;
        cv::resize(*live, shown, area.size(), 0, 0, cv::INTER_NEAREST);
        if (reference) {
            cv::Mat ref;
            cv::resize(*reference, ref, area.size(), 0, 0, cv::INTER_NEAREST);
            cv::addWeighted(shown, 0.5, ref, 0.5, 0.0, shown);  // ARMADA's overlay for the scene reset
        }
        shown.copyTo(canvas(area));
    }
    draw_text(canvas, title, {area.x, area.y + area.height + 22}, 0.5, dim);
}

void draw_curve(cv::Mat& canvas, cv::Rect area, const RobotView& robot, std::uint32_t now_step) {
    cv::rectangle(canvas, area, panel, cv::FILLED);
    draw_text(canvas, "FLOAT index lambda(t), threshold Lambda (red), alert (red line), rewind t* (blue)",
              {area.x + 8, area.y + 18}, 0.45, dim);
    const cv::Rect plot{area.x + 40, area.y + 30, area.width - 60, area.height - 50};
    double top = robot.threshold.value_or(0.0) * 1.25;
    std::uint32_t last_step = std::max<std::uint32_t>(now_step, 1);
    for (const auto& p : robot.curve) {
        top = std::max(top, p.index * 1.1);
        last_step = std::max(last_step, p.step);
    }
    if (robot.alert) {
        last_step = std::max(last_step, robot.alert->step());
    }
    top = std::max(top, 1e-6);
    const auto x_of = [&](double step) { return plot.x + static_cast<int>(step / last_step * plot.width); };
    const auto y_of = [&](double value) { return plot.y + plot.height - static_cast<int>(value / top * plot.height); };
    cv::line(canvas, {plot.x, plot.y + plot.height}, {plot.x + plot.width, plot.y + plot.height}, dim, 1);
    cv::line(canvas, {plot.x, plot.y}, {plot.x, plot.y + plot.height}, dim, 1);
    if (robot.threshold) {
        cv::line(canvas, {plot.x, y_of(*robot.threshold)}, {plot.x + plot.width, y_of(*robot.threshold)}, alert_red, 2);
    }
    if (robot.alert) {
        cv::line(canvas, {x_of(robot.alert->step()), plot.y}, {x_of(robot.alert->step()), plot.y + plot.height},
                 alert_red, 2);
        cv::line(canvas, {x_of(robot.alert->rewind_step()), plot.y},
                 {x_of(robot.alert->rewind_step()), plot.y + plot.height}, rewind_blue, 2);
    }
    std::vector<cv::Point> points;
    for (const auto& p : robot.curve) {
        points.emplace_back(x_of(p.step), y_of(p.index));
    }
    if (points.size() >= 2) {
        cv::polylines(canvas, points, false, accent, 2, cv::LINE_AA);
    }
    draw_text(canvas, fmt::format("step {}", last_step), {plot.x + plot.width - 70, plot.y + plot.height + 16}, 0.45,
              dim);
    draw_text(canvas, fmt::format("{:.3f}", top), {area.x + 4, plot.y + 10}, 0.4, dim);
}

void draw_session(cv::Mat& canvas, const FleetSnapshot& fleet, const ConsoleStatus& status) {
    const auto& session = *status.session;
    const std::string robot_id = session.robot_id().to_string();
    RobotView robot;
    for (const auto& r : fleet.robots) {
        if (r.robot_id == robot_id) robot = r;
    }
    const msg::RobotMode mode = robot.state ? robot.state->mode() : msg::MODE_IDLE;
    const bool resetting = mode == msg::MODE_SCENE_RESET;
    std::optional<cv::Mat> side, wrist, ref_side, ref_wrist;
    if (fleet.session_view) {
        side = decode(fleet.session_view->side_cam());
        wrist = decode(fleet.session_view->wrist_cam());
    }
    if (resetting && fleet.session_reference) {
        ref_side = decode(fleet.session_reference->side_cam());
        ref_wrist = decode(fleet.session_reference->wrist_cam());
    }
    const std::string blend =
        ref_side ? fmt::format(", blended 50/50 with step {}", fleet.session_reference->rewind_step()) : std::string();
    draw_camera(canvas, {20, 76, 400, 400}, side, ref_side, "side camera" + blend);
    draw_camera(canvas, {440, 76, 400, 400}, wrist, ref_wrist, "wrist camera" + blend);
    draw_curve(canvas, {20, 510, 820, 250}, robot, robot.state ? robot.state->step() : 0);

    cv::rectangle(canvas, {860, 70, 400, canvas.rows - 110}, panel, cv::FILLED);
    draw_text(canvas, robot_id, {880, 110}, 1.0, row_text_color);
    draw_text(canvas, mode_label(mode), {880, 145}, 0.7, mode_color(mode));
    int y = 180;
    const auto line = [&](const std::string& text, const cv::Scalar& color = row_text_color) {
        draw_text(canvas, text, {880, y}, 0.5, color);
        y += 24;
    };
    if (robot.state) {
        line(fmt::format("{} {} episode {}, step {}", robot.state->episode().task().to_string(),
                         robot.state->episode().policy_version().to_string(), robot.state->episode().episode(),
                         robot.state->step()));
    }
    if (!robot.curve.empty()) {
        line(fmt::format("lambda {:.4f}  Lambda {}", robot.curve.back().index,
                         robot.threshold ? fmt::format("{:.4f}", *robot.threshold) : std::string("none yet")));
    }
    if (robot.alert) {
        line(fmt::format("alert at step {}, rewound to {}", robot.alert->step(), robot.alert->rewind_step()), accent);
    }
    draw_text(canvas, fmt::format("assignment {}", session.assignment_id().to_string()), {880, y}, 0.4, dim);
    y += 24;
    y += 16;
    if (status.taking_over) {
        line("TAKING OVER", rewind_blue);
        line(fmt::format("{}: clutch {}, gripper {}", status.device, status.clutch ? "on" : "off",
                         status.gripper >= 0.5 ? "closed" : "open"));
        line(fmt::format("{} commands sent", status.commands_sent), dim);
        y += 12;
        line("Enter  accept (save)");
        line("x      cancel (discard)");
        line("h      hand back to the policy");
        if (status.device == "keyboard") {
            line("w/s a/d r/f  move 1 cm   g gripper   c clutch", dim);
        }
    } else {
        line(resetting ? "reset the scene to the blended reference" : "waiting for the robot", dim);
        y += 12;
        line("t  take over");
        line("1  success (episode done)");
        line("2  failure");
        line("3  false alarm (policy continues)");
    }
}

}  // namespace

const char* mode_label(msg::RobotMode mode) {
    switch (mode) {
        case msg::MODE_IDLE: return "IDLE";
        case msg::MODE_POLICY: return "POLICY";
        case msg::MODE_REWINDING: return "REWINDING";
        case msg::MODE_WAITING_FOR_OPERATOR: return "WAITING";
        case msg::MODE_SCENE_RESET: return "SCENE RESET";
        case msg::MODE_TELEOP: return "TELEOP";
        case msg::MODE_HOLDING: return "HOLDING";
        case msg::MODE_EPISODE_DONE: return "DONE";
        case msg::MODE_FAULT: return "FAULT";
    }
    return "?";
}

void draw_text(cv::Mat& canvas, const std::string& text, cv::Point origin, double scale, const cv::Scalar& color) {
    cv::putText(canvas, text, origin, font, scale, color, 1, cv::LINE_AA);
}

cv::Mat label_image(const std::string& text, double scale, const cv::Scalar& color, const cv::Scalar& background) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, font, scale, 1, &baseline);
    cv::Mat image(size.height + baseline + 4, size.width + 4, CV_8UC3, background);
    draw_text(image, text, {2, size.height + 2}, scale, color);
    return image;
}

cv::Mat render_console(const FleetSnapshot& fleet, const ConsoleStatus& status) {
    cv::Mat canvas(console_size, CV_8UC3, console_background);
    if (status.session) {
        draw_header(canvas, status, "q quit");
        draw_session(canvas, fleet, status);
    } else {
        draw_header(canvas, status, "i idle   p away   q quit");
        draw_fleet(canvas, fleet, status);
    }
    return canvas;
}

}  // namespace armada::operator_app
