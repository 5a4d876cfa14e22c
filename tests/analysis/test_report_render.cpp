// The HTML report as Chromium renders it, for a recording of two rounds and
// one of a single round: a screenshot looked at pixel by pixel, and the
// figures in the page checked for what makes them readable (ticks on both
// axes, a legend, an interval beside every rate).

#include <catch2/catch.hpp>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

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

int count(const std::string& text, const std::string& what) {
    int n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

struct Rendered {
    std::string html;
    cv::Mat shot;
};

Rendered render(const std::string& name, bool second_round) {
    const std::string path = armada::test::known_recording(name, second_round);
    const std::string dir = std::filesystem::path(path).parent_path().string();
    REQUIRE(armada::test::run_armada({"analyze", path, "--html", dir + "/report.html"}, 60s).exit_code == 0);
    const std::string png = std::string(ARMADA_TEST_OUTPUT_DIR) + "/" + name + ".png";
    std::filesystem::remove(png);
    armada::test::Process chromium(
        ARMADA_CHROMIUM,
        {"--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--user-data-dir=" + dir + "/chromium",
         "--window-size=1280,2800", "--screenshot=" + png, "file://" + dir + "/report.html"});
    REQUIRE(chromium.wait(90s) == 0);
    Rendered r;
    std::ifstream in(dir + "/report.html");
    std::stringstream html;
    html << in.rdbuf();
    r.html = html.str();
    r.shot = cv::imread(png, cv::IMREAD_COLOR);
    REQUIRE_FALSE(r.shot.empty());
    CHECK(r.shot.cols == 1280);
    return r;
}

// Every plot (an SVG with a plot area) has round ticks labelled on both axes.
void check_axes(const std::string& html) {
    const std::regex svg(R"(<svg[^>]*>[\s\S]*?</svg>)");
    int plots = 0;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), svg); it != std::sregex_iterator(); ++it) {
        const std::string figure = it->str();
        if (figure.find("fill=\"#fafafa\"") == std::string::npos) continue;  // the legend strip
        INFO(figure.substr(0, 300));
        ++plots;
        CHECK(count(figure, "text-anchor=\"end\"") >= 2);     // y tick labels
        CHECK(count(figure, "text-anchor=\"middle\"") >= 3);  // x tick or category labels, and the x label
    }
    CHECK(plots >= 4);
}

// Each rate in the detection tables stands over its interval, or is undefined.
void check_intervals(const std::string& html) {
    const std::regex table(R"(<table><tr><th>task</th><th>round</th>[\s\S]*?</table>)");
    const std::regex row(R"(<tr><td class=l>[\s\S]*?</tr>)");
    int tables = 0, rows = 0;
    for (auto t = std::sregex_iterator(html.begin(), html.end(), table); t != std::sregex_iterator(); ++t) {
        ++tables;
        const std::string detection = t->str();
        for (auto it = std::sregex_iterator(detection.begin(), detection.end(), row); it != std::sregex_iterator();
             ++it) {
            const std::string r = it->str();
            INFO(r);
            ++rows;
            CHECK(count(r, "<small>[") + count(r, "&ndash;") == 8);
        }
    }
    CHECK(tables == 2);  // against the ground truth, and against the operators' labels
    CHECK(rows >= 2);
}

}  // namespace

TEST_CASE("the analysis report renders in Chromium with its plots, axes, legends and intervals") {
    const auto r = render("analyze-report", true);
    // The FLOAT curves (#1f77b4), the alert marks (#d62728), the grid lines (#e4e4e4) are drawn.
    CHECK(pixels_near(r.shot, {0xb4, 0x77, 0x1f}) > 400);
    CHECK(pixels_near(r.shot, {0x28, 0x27, 0xd6}) > 40);
    CHECK(pixels_near(r.shot, {0xe4, 0xe4, 0xe4}) > 2000);
    // The occupancy timeline's legend boxes: r1 (#9467bd) and r2 (#ff7f0e).
    CHECK_THAT(r.html, Catch::Contains(R"(fill="#9467bd"/><text)") && Catch::Contains(">r1</text>") &&
                           Catch::Contains(">r2</text>"));
    CHECK(pixels_near(r.shot, {0xbd, 0x67, 0x94}) > 200);
    // The text is there: a page of black glyphs on white, not an error page.
    CHECK(pixels_near(r.shot, {0x22, 0x22, 0x22}) > 2000);
    CHECK_THAT(r.html, Catch::Contains("across rounds") && Catch::Contains(">v1</text>") &&
                           Catch::Contains(">v2</text>") && Catch::Contains("95 % interval"));
    check_axes(r.html);
    check_intervals(r.html);
}

TEST_CASE("with one round the report puts the tasks side by side, each rate with its whisker") {
    const auto r = render("analyze-report-one-round", false);
    CHECK_THAT(r.html, Catch::Contains("one round") && Catch::Contains("pick_place (6 ep.)"));
    // The success rate (#1f77b4, filled) and the human intervention rate (#ff7f0e, hollow), whiskers in both.
    CHECK(count(r.html, R"(stroke="#1f77b4" fill="none"/>)") == 1);
    CHECK(count(r.html, R"(stroke="#ff7f0e" fill="none"/>)") == 1);
    CHECK(pixels_near(r.shot, {0x0e, 0x7f, 0xff}) > 30);
    check_axes(r.html);
    check_intervals(r.html);
}
