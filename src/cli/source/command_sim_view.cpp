// armada sim view: an episode replayed in a window, both cameras at a
// readable size, stepped with the keyboard — MuJoCo's renderer (or the
// planar drawing) where a display exists.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "armada/common/shutdown.hpp"
#include "armada/sim/episodes.hpp"
#include "command_sim.hpp"

namespace armada::cli {

namespace {

struct ViewArgs {
    std::string episode;
    int size = 256;  // MuJoCo's offscreen frames go up to 256
    double rate_hz = 10.0;
    bool paused = false;
};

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

int run_view(const ViewArgs& args) {
    auto record = sim::read_episode(args.episode);
    if (!record) {
        spdlog::error("{}", record.error().message);
        return exit_usage_error;
    }
    const auto set = [](const char* name) {
        const char* value = std::getenv(name);
        return value != nullptr && *value != '\0';
    };
    if (!set("DISPLAY") && !set("WAYLAND_DISPLAY")) {
        spdlog::error("no display (DISPLAY is not set): `armada sim render` draws a contact sheet instead");
        return exit_runtime_failure;
    }
    const auto states = sim::replay(record.value());
    try {
        cv::namedWindow(window_title, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
    } catch (const cv::Exception& e) {
        spdlog::error("cannot open a window: {}", e.what());
        return exit_runtime_failure;
    }
    std::cerr << "space: pause or play, right/left or . and ,: a step, q or Esc: quit\n";
    Shutdown::install();
    const int period_ms = std::max(1, static_cast<int>(1000.0 / args.rate_hz));
    const int last = static_cast<int>(states.size()) - 1;
    int step = 0;
    bool paused = args.paused;
    while (!Shutdown::requested()) {
        cv::imshow(window_title, view_frame(states[static_cast<std::size_t>(step)], step, *record, args.size, paused));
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
    return exit_success;
}

}  // namespace

void add_sim_view_command(CLI::App& sim, Run& run) {
    auto args = std::make_shared<ViewArgs>();
    auto* view = sim.add_subcommand("view", "Replay an episode in a window: both cameras, stepped with the keyboard");
    view->add_option("episode", args->episode, "An episode_XXXX.json")->required();
    view->add_option("--size", args->size, "Pixels a side of each camera's image")
        ->check(CLI::Range(64, 256))
        ->capture_default_str();
    view->add_option("--rate", args->rate_hz, "Steps a second while playing")
        ->check(CLI::Range(0.5, 100.0))
        ->capture_default_str();
    view->add_flag("--paused", args->paused, "Start paused at the first step");
    view->callback([&run, args] { run = [args] { return run_view(*args); }; });
}

}  // namespace armada::cli
