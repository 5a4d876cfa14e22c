// `armada analyze` as a process: JSON for scripts, the HTML report as
// Chromium renders it (a screenshot, looked at pixel by pixel), and clear
// errors for recordings that are cut short, corrupted, not MCAP or missing.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

#include "known_session.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using armada::test::run_armada;

std::string known_recording(const std::string& name) {
    const std::string path = armada::test::scratch_dir(name) + "/known.mcap";
    armada::mcap::WriterOptions options;
    options.chunk_size = 2048;  // many chunks, so a cut file keeps some
    armada::test::KnownSession(path, options).write();
    return path;
}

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

TEST_CASE("armada analyze prints the known metrics as JSON and a report that Chromium renders with its plots") {
    const std::string path = known_recording("analyze-cli-report");
    const std::string dir = std::filesystem::path(path).parent_path().string();
    const auto run = run_armada({"analyze", path, "--json", "--html", dir + "/report.html"}, 60s);
    REQUIRE(run.exit_code == 0);
    const auto json = nlohmann::json::parse(run.out);
    CHECK(json["operator_labels"][0]["tpr"] == 0.5);
    CHECK(json["operator_labels"][0]["weighted_accuracy"].get<double>() == Approx(17.0 / 30.0));
    CHECK(json["ground_truth"][0]["weighted_accuracy"].get<double>() == Approx(1.0 / 6.0));
    CHECK(json["fleet"]["queue_wait_ms"]["p50"].get<double>() == Approx(1750.0));

    const std::string png = std::string(ARMADA_TEST_OUTPUT_DIR) + "/analyze-report.png";
    std::filesystem::remove(png);
    armada::test::Process chromium(ARMADA_CHROMIUM,
                                   {"--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                                    "--user-data-dir=" + dir + "/chromium", "--window-size=1280,2600",
                                    "--screenshot=" + png, "file://" + dir + "/report.html"});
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

TEST_CASE("armada analyze reads a cut-short recording up to its last chunk and says so") {
    const std::string path = known_recording("analyze-cli-truncated");
    const auto size = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, size * 6 / 10);
    const auto run = run_armada({"analyze", path, "--json"}, 60s);
    REQUIRE(run.exit_code == 0);
    CHECK_THAT(run.err, Catch::Contains("known.mcap: cut short at offset"));
    const auto json = nlohmann::json::parse(run.out);
    CHECK(json["warnings"].size() == 1);
    CHECK(json["episodes"].size() > 0);
    CHECK(json["episodes"].size() < 8);
}

TEST_CASE("a corrupted, a non-MCAP and a missing recording are clear errors") {
    const std::string path = known_recording("analyze-cli-corrupted");
    {
        // Two bytes in the middle of the second chunk's compressed records.
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        std::uint64_t at = 8;
        int chunks = 0;
        while (true) {
            f.seekg(static_cast<std::streamoff>(at));
            char opcode = 0;
            std::uint64_t length = 0;
            f.read(&opcode, 1);
            f.read(reinterpret_cast<char*>(&length), 8);
            REQUIRE(f);
            if (opcode == 0x06 && ++chunks == 2) {
                f.seekp(static_cast<std::streamoff>(at + 9 + length / 2));
                f.put('\x5a');
                f.put('\xa5');
                break;
            }
            at += 9 + length;
        }
    }
    const auto corrupted = run_armada({"analyze", path}, 60s);
    CHECK(corrupted.exit_code == 1);
    CHECK_THAT(corrupted.err, Catch::Contains(path + ": chunk at offset"));

    const std::string text = std::filesystem::path(path).parent_path().string() + "/notes.mcap";
    std::ofstream(text) << "not a recording\n";
    const auto not_mcap = run_armada({"analyze", text}, 60s);
    CHECK(not_mcap.exit_code == 1);
    CHECK_THAT(not_mcap.err, Catch::Contains(text + ": not an MCAP file"));

    const auto missing = run_armada({"analyze", "/nonexistent/day1.mcap"}, 60s);
    CHECK(missing.exit_code == 2);
    CHECK_THAT(missing.err, Catch::Contains("/nonexistent/day1.mcap: no such file or folder"));
}
