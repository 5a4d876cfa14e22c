// `armada analyze` as a process: JSON for scripts, the HTML report, and clear
// errors for recordings that are cut short, corrupted, not MCAP or missing.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "known_session.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using armada::test::known_recording;
using armada::test::run_armada;

}  // namespace

TEST_CASE("armada analyze prints the known metrics as JSON and writes the HTML report") {
    const std::string path = known_recording("analyze-cli-report");
    const std::string dir = std::filesystem::path(path).parent_path().string();
    const auto run = run_armada({"analyze", path, "--json", "--html", dir + "/report.html"}, 60s);
    REQUIRE(run.exit_code == 0);
    const auto json = nlohmann::json::parse(run.out);
    CHECK(json["operator_labels"][0]["tpr"] == 0.5);
    CHECK(json["operator_labels"][0]["weighted_accuracy"].get<double>() == Approx(17.0 / 30.0));
    CHECK(json["ground_truth"][0]["weighted_accuracy"].get<double>() == Approx(1.0 / 6.0));
    CHECK(json["fleet"]["queue_wait_ms"]["p50"].get<double>() == Approx(1750.0));
    CHECK(std::filesystem::file_size(dir + "/report.html") > 1000);
}

TEST_CASE("armada analyze reads a cut-short recording up to its last chunk and says so") {
    const std::string path = known_recording("analyze-cli-truncated");
    // Cut inside the data: the footer's summary_start is where it ends (the
    // summary repeats every schema, the IDL text, so it is most of the file).
    std::uint64_t data_end = 0;
    {
        std::ifstream in(path, std::ios::binary);
        in.seekg(-28, std::ios::end);
        in.read(reinterpret_cast<char*>(&data_end), sizeof data_end);
    }
    REQUIRE(data_end > 0);
    std::filesystem::resize_file(path, data_end * 6 / 10);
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
