// armada sim view under Xvfb: the window shows the episode's first scene as
// the library renders it, a key steps it on, q closes it; without a display
// the command says so.

#include <catch2/catch.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "armada/sim/episodes.hpp"
#include "domains.hpp"
#include "image_match.hpp"
#include "process.hpp"
#include "virtual_screen.hpp"

namespace {

using namespace std::chrono_literals;
namespace sim = armada::sim;

bool shows(const cv::Mat& screen, const cv::Mat& image) {
    return armada::test::find_image(screen, image).has_value();
}

}  // namespace

TEST_CASE("sim view replays an episode in a window, stepped with keys, and needs a display") {
    const std::string dir = armada::test::scratch_dir("sim-view");
    REQUIRE(
        armada::test::run_armada(
            {"sim", "demos", "--task", "pick_place", "--count", "1", "--seed", "4", "--output", dir + "/demos"}, 60s)
            .exit_code == 0);
    const std::string episode = dir + "/demos/episodes/episode_0000.json";
    auto record = sim::read_episode(episode);
    REQUIRE(record.ok());
    REQUIRE(record->engine == sim::Engine::mujoco);
    const auto states = sim::replay(record.value());
    // The wrist camera: it moves with the arm, so its frames tell the steps apart.
    const cv::Mat first = sim::render(states[0], 128, 128).wrist;
    const cv::Mat later = sim::render(states[10], 128, 128).wrist;
    REQUIRE(!shows(first, later));

    const auto headless = armada::test::run_armada({"sim", "view", episode}, 30s, {"DISPLAY=", "WAYLAND_DISPLAY="});
    CHECK(headless.exit_code == 1);
    CHECK_THAT(headless.err, Catch::Contains("no display"));

    armada::test::VirtualScreen screen(100 + armada::test::domain::sim_view);
    armada::test::Process view(armada::test::armada_binary(), {"sim", "view", episode, "--paused", "--size", "128"},
                               {"DISPLAY=" + screen.name()});
    const cv::Mat opened = armada::test::wait_for_screen(
        screen, [&](const cv::Mat& s) { return shows(s, first); }, 30s);
    cv::imwrite(dir + "/opened.png", opened);
    INFO("screenshots in " << dir);
    REQUIRE(shows(opened, first));
    const cv::Point in_window(64, 100);  // the window opens at the screen's corner (no window manager)
    for (int k = 0; k < 10; ++k) screen.press("period", in_window);
    const cv::Mat stepped = armada::test::wait_for_screen(
        screen, [&](const cv::Mat& s) { return shows(s, later); }, 30s);
    cv::imwrite(dir + "/stepped.png", stepped);
    CHECK(shows(stepped, later));
    screen.press("q", in_window);
    CHECK(view.wait(20s) == 0);
}
