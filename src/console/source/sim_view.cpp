// `armada sim view`'s window: an episode replayed, both cameras at a
// readable size, stepped with the keyboard — MuJoCo's renderer (or the
// planar drawing).

#include <fmt/format.h>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <iostream>

#include "sim_view.hpp"

namespace armada::console {

namespace {

constexpr const char* window_title = "armada sim view";

// Side and wrist camera beside each other, under a line saying where the episode is.
cv::Mat view_frame(const sim::SceneState& state, int step, const sim::EpisodeRecord& record, int size, bool paused) {
    const auto images = sim::render(state, size, size);
    constexpr int caption = 40;
    cv::Mat frame(size + caption, 2 * size, CV_8UC3, cv::Scalar(30, 30, 30));
    images.side.copyTo(frame(cv::Rect(0, caption, size, size)));
    images.wrist.copyTo(frame(cv::Rect(size, caption, size, size)));
    std::string outcome =
        record.success ? "success" : fmt::format("{} at step {}", sim::outcome_name(record), record.failure_step);
    if (!record.success && step >= record.failure_step) outcome += " (failed)";
    const std::string text =
        fmt::format("{} {}  step {}/{}  {}{}", sim::task_name(record.task), sim::engine_name(record.engine), step,
                    record.steps(), outcome, paused ? "  [paused]" : "");
    const double scale = std::min(0.6, 0.6 * frame.cols / 560.0);  // the line fits narrow windows too
    cv::putText(frame, text, {10, 27}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    return frame;
}

}  // namespace

Result<void> run_sim_view(const sim::EpisodeRecord& record, const SimViewOptions& options, StopFunction stop) {
    const auto states = sim::replay(record);
    try {
        cv::namedWindow(window_title, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
    } catch (const cv::Exception& e) {
        return Error{fmt::format("cannot open a window: {}", e.what())};
    }
    std::cerr << "space: pause or play, right/left or . and ,: a step, q or Esc: quit\n";
    const int period_ms = std::max(1, static_cast<int>(1000.0 / options.rate_hz));
    const int last = static_cast<int>(states.size()) - 1;
    int step = 0;
    bool paused = options.paused;
    while (!stop()) {
        cv::imshow(window_title,
                   view_frame(states[static_cast<std::size_t>(step)], step, record, options.size, paused));
        const int key = cv::waitKeyEx(period_ms);
        if (key == 'q' || key == 27) break;
        if (key == ' ') paused = !paused;
        // Arrow keys as GTK reports them (Right 0xff53, Left 0xff51), and their plain stand-ins.
        if (key == 0xff53 || key == '.') {
            step = std::min(last, step + 1);
            paused = true;
        } else if (key == 0xff51 || key == ',') {
            step = std::max(0, step - 1);
            paused = true;
        } else if (!paused) {
            step = step < last ? step + 1 : 0;
        }
        if (cv::getWindowProperty(window_title, cv::WND_PROP_VISIBLE) < 1.0) break;  // closed by the window manager
    }
    cv::destroyAllWindows();
    return success();
}

}  // namespace armada::console
