// The operator console's window under Xvfb against a live simulated fleet
// (FLOAT service, dispatcher, robot nodes: separate processes): screenshots
// of the X screen at the fleet view, at the scene reset and during a
// takeover driven by key presses through the X server, checked for what
// they should show. Screenshots go to the build tree (test-output/operator-console).

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/operator_app/console_render.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "image_match.hpp"
#include "process.hpp"
#include "virtual_screen.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
namespace op = armada::operator_app;
using armada::test::Collector;
using armada::test::Process;
using armada::test::run_armada;
using armada::test::VirtualScreen;
using armada::test::wait_for_screen;

// Where `label`, drawn the console's way, appears on the screen; nullopt if nowhere.
std::optional<cv::Point> find_label(const cv::Mat& screen, const std::string& text, double scale,
                                    const cv::Scalar& color, const cv::Scalar& background) {
    return armada::test::find_image(screen, op::label_image(text, scale, color, background));
}

// The console window's top-left corner on the screen, from its title text (drawn at (20, 36)).
std::optional<cv::Point> window_origin(const cv::Mat& screen) {
    const std::string title = "armada operator op1";
    const auto found = find_label(screen, title, 0.8, op::row_text_color, {48, 48, 48});
    if (!found) {
        return std::nullopt;
    }
    int baseline = 0;
    const cv::Size size = cv::getTextSize(title, cv::FONT_HERSHEY_SIMPLEX, 0.8, 1, &baseline);
    return cv::Point(found->x + 2 - 20, found->y + size.height + 2 - 36);
}

// A picture, not a flat fill: the cameras show a scene.
double spread(const cv::Mat& region) {
    cv::Scalar mean, deviation;
    cv::meanStdDev(region, mean, deviation);
    return (deviation[0] + deviation[1] + deviation[2]) / 3.0;
}

// Pixels of the curve's colour (amber) in the plot.
int curve_pixels(const cv::Mat& region) {
    cv::Mat mask;
    cv::inRange(region, cv::Scalar(40, 160, 215), cv::Scalar(120, 240, 255), mask);
    return cv::countNonZero(mask);
}

bool robot_in(const std::vector<msg::RobotState>& states, const std::string& robot, msg::RobotMode mode) {
    return std::any_of(states.begin(), states.end(),
                       [&](const msg::RobotState& s) { return s.robot_id() == robot && s.mode() == mode; });
}

}  // namespace

TEST_CASE("the operator console shows the fleet, the scene reset and a takeover, driven by keys") {
    const int domain = armada::test::domain::operator_console;
    const std::string dir = armada::test::scratch_dir("operator-console");
    const auto demos = run_armada(
        {"sim", "demos", "--task", "pick_place", "--count", "12", "--seed", "1", "--output", dir + "/demos"}, 60s);
    REQUIRE(demos.exit_code == 0);
    // v1 alerts on a forced failure (threshold 0.05), v2 never (5.0): the failing robot runs v1.
    std::ofstream(dir + "/calibration.yaml")
        << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
           "  - {task: pick_place, policy_version: v1, detector: float, delta: 0, successes: [0.05]}\n"
           "  - {task: pick_place, policy_version: v2, detector: float, delta: 0, successes: [5.0]}\n";
    std::ofstream(dir + "/float.yaml") << fmt::format(
        "dds: {{domain_id: {}, profile: loopback-udp}}\ncalibration: {{state_file: {}/calibration.yaml}}\n"
        "libraries:\n  - {{task: pick_place, policy_version: v1, path: {}/demos/experts}}\n"
        "  - {{task: pick_place, policy_version: v2, path: {}/demos/experts}}\n",
        domain, dir, dir, dir);
    std::ofstream(dir + "/dispatch.yaml") << fmt::format("dds: {{domain_id: {}, profile: loopback-udp}}\n", domain);
    const auto robot = [&](const std::string& id, std::vector<std::string> extra) {
        std::vector<std::string> args{"robot",        "--id",         id,
                                      "--task",       "pick_place",   "--demos",
                                      dir + "/demos", "--domain",     std::to_string(domain),
                                      "--profile",    "loopback-udp", "--rate",
                                      "10",           "--max-steps",  "160",
                                      "--data-dir",   dir + "/store"};
        args.insert(args.end(), extra.begin(), extra.end());
        return std::make_unique<Process>(armada::test::armada_binary(), args);
    };

    auto participant = armada::dds::Participant::create({domain, "loopback-udp", "test observer"});
    REQUIRE(participant.ok());
    Collector<msg::RobotState> states(*participant.value());
    Collector<msg::SimState> scenes(*participant.value());
    Collector<msg::ThresholdState> thresholds(*participant.value());
    VirtualScreen screen(100 + domain);
    auto service = std::make_unique<Process>(
        armada::test::armada_binary(), std::vector<std::string>{"float", "serve", "--config", dir + "/float.yaml"});
    auto dispatcher = std::make_unique<Process>(
        armada::test::armada_binary(), std::vector<std::string>{"dispatch", "--config", dir + "/dispatch.yaml"});
    auto console = std::make_unique<Process>(
        armada::test::armada_binary(),
        std::vector<std::string>{"operator", "--id", "op1", "--device", "simulated", "--domain", std::to_string(domain),
                                 "--profile", "loopback-udp"},
        std::vector<std::string>{"DISPLAY=" + screen.name(), "XDG_RUNTIME_DIR=" + dir});
    REQUIRE(thresholds.wait_until([](const auto& t) { return t.size() >= 2; }, 30s));
    auto clean_a = robot("r2", {"--policy-version", "v2", "--seed", "1"});
    auto clean_b = robot("r3", {"--policy-version", "v2", "--seed", "2"});

    // The fleet view: both robots listed, drawn by the console.
    const auto fleet_shows = [](const cv::Mat& shot) {
        return window_origin(shot) &&
               find_label(shot, "r2", op::row_text_scale, op::row_text_color, op::console_background) &&
               find_label(shot, "r3", op::row_text_scale, op::row_text_color, op::console_background);
    };
    const cv::Mat fleet = wait_for_screen(screen, fleet_shows, 30s);
    cv::imwrite(dir + "/fleet.png", fleet);
    INFO("screenshots in " << dir);
    REQUIRE(fleet_shows(fleet));
    const cv::Point origin = *window_origin(fleet);
    CHECK(find_label(fleet, "idle", 0.8, {90, 200, 90}, {48, 48, 48}).has_value());
    CHECK(find_label(fleet, "POLICY", 0.55, {90, 200, 90}, op::console_background).has_value());

    // A failing robot: alert, rewind, assigned to op1, the scene reset view.
    auto failing = robot("r1", {"--seed", "100", "--force-failure", "knock_over", "--episodes", "1"});
    REQUIRE(states.wait_until([](const auto& s) { return robot_in(s, "r1", msg::MODE_SCENE_RESET); }, 90s));
    const cv::Rect side = cv::Rect(20, 76, 400, 400) + origin;
    const cv::Rect wrist = cv::Rect(440, 76, 400, 400) + origin;
    const cv::Rect plot = cv::Rect(20, 510, 820, 250) + origin;
    const auto session_shows = [&](const std::string& label) {
        return [&, label](const cv::Mat& shot) {
            return find_label(shot, label, 0.7, {230, 160, 60}, {48, 48, 48}).has_value() && spread(shot(side)) > 5.0 &&
                   spread(shot(wrist)) > 5.0 && curve_pixels(shot(plot)) > 100;
        };
    };
    const cv::Mat reset = wait_for_screen(screen, session_shows("SCENE RESET"), 20s);
    cv::imwrite(dir + "/scene_reset.png", reset);
    CHECK(session_shows("SCENE RESET")(reset));
    CHECK(find_label(reset, "r1", 1.0, op::row_text_color, {48, 48, 48}).has_value());

    // 't' takes over; the simulated device steers; the takeover view.
    screen.press("t");
    REQUIRE(states.wait_until([](const auto& s) { return robot_in(s, "r1", msg::MODE_TELEOP); }, 20s));
    const cv::Mat takeover = wait_for_screen(screen, session_shows("TELEOP"), 20s);
    cv::imwrite(dir + "/takeover.png", takeover);
    CHECK(session_shows("TELEOP")(takeover));
    CHECK(find_label(takeover, "TAKING OVER", 0.5, {230, 160, 60}, {48, 48, 48}).has_value());

    // Done under teleoperation: Enter accepts, the robot ends the episode with op1's success.
    REQUIRE(scenes.wait_until(
        [](const auto& s) {
            return std::any_of(s.begin(), s.end(),
                               [](const msg::SimState& x) { return x.robot_id() == "r1" && x.task_done(); });
        },
        60s));
    screen.press("Return");
    const auto code = failing->wait(30s);
    INFO(failing->stderr_text());
    REQUIRE(code.has_value());
    CHECK(*code == 0);
    const auto episodes = armada::episode_store::list_episodes(dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    const auto log = armada::episode_store::read_episode(episodes[0]);
    REQUIRE(log.ok());
    REQUIRE(log->summary.has_value());
    CHECK(log->summary->at("verdict") == "success");
    CHECK(log->summary->at("verdict_source") == "op1");
    CHECK(log->summary->at("intervention_steps").get<int>() > 0);

    screen.press("q");
    const auto console_code = console->wait(20s);
    INFO(console->stderr_text());
    REQUIRE(console_code.has_value());
    CHECK(*console_code == 0);
    for (auto* process : {clean_a.get(), clean_b.get(), dispatcher.get(), service.get()}) {
        process->interrupt();
        CHECK(process->wait(30s).has_value());
    }
}
