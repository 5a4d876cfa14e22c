// The HTML report as Chromium renders it: a screenshot, looked at pixel by pixel.

#include <catch2/catch.hpp>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "known_session.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;

// Pixels within a few levels of a BGR colour.
int pixels_near(const cv::Mat& image, cv::Vec3b bgr) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y) {
        for (int x = 0; x < image.cols; ++x) {
            const auto p = image.at<cv::Vec3b>(y, x);
            if (std::abs(p[0] - bgr[0]) < 12 && std::abs(p[1] - bgr[1]) < 12 && std::abs(p[2] - bgr[2]) < 12) ++n;
        }
    }
    return n;
}

}  // namespace

TEST_CASE("the analysis report renders in Chromium with its plots and text") {
    const std::string path = armada::test::known_recording("analyze-report-render");
    const std::string dir = std::filesystem::path(path).parent_path().string();
    REQUIRE(armada::test::run_armada({"analyze", path, "--html", dir + "/report.html"}, 60s).exit_code == 0);
    const std::string png = std::string(ARMADA_TEST_OUTPUT_DIR) + "/analyze-report.png";
    std::filesystem::remove(png);
    armada::test::Process chromium(
        ARMADA_CHROMIUM,
        {"--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--user-data-dir=" + dir + "/chromium",
         "--window-size=1280,2600", "--screenshot=" + png, "file://" + dir + "/report.html"});
    REQUIRE(chromium.wait(90s) == 0);
    const cv::Mat shot = cv::imread(png, cv::IMREAD_COLOR);
    REQUIRE_FALSE(shot.empty());
    CHECK(shot.cols == 1280);
    // The FLOAT curves (#1f77b4), the alert marks (#d62728) and the success-rate lines are drawn.
    CHECK(pixels_near(shot, {0xb4, 0x77, 0x1f}) > 400);
    CHECK(pixels_near(shot, {0x28, 0x27, 0xd6}) > 40);
    // The text is there: a page of black glyphs on white, not an error page.
    CHECK(pixels_near(shot, {0x22, 0x22, 0x22}) > 2000);
}
