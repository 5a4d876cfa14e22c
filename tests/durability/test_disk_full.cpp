// A full disk, for real: a tmpfs of a few hundred KiB that the test mounts in
// its own mount namespace. What was written before stays whole and readable,
// nothing after the failure lands at a wrong offset, the error names the file
// and the cause, and the services keep running.

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "armada/episode_store/episode_store.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/float_service/alert_journal.hpp"
#include "armada/mcap/mcap.hpp"
#include "domains.hpp"
#include "process.hpp"
#include "small_filesystem.hpp"

using namespace std::chrono_literals;

namespace {

namespace fs = std::filesystem;
namespace store = armada::episode_store;
using armada::test::SmallFilesystem;

#define REQUIRE_SMALL_FILESYSTEM(small)                                                                           \
    if (!(small).usable()) {                                                                                      \
        WARN("SKIPPED: this machine lets no test mount a small filesystem of its own (" << (small).why() << ")"); \
        return;                                                                                                   \
    }

std::vector<std::uint8_t> frame(int step, std::size_t size) {
    std::vector<std::uint8_t> bytes(size);
    for (std::size_t i = 0; i < size; ++i) bytes[i] = static_cast<std::uint8_t>((i * 31 + step * 7) & 0xff);
    return bytes;
}

store::StepRecord step_record(int step) {
    store::StepRecord s;
    s.step = step;
    s.stamp_ns = 1000 + step;
    s.embedding = {static_cast<float>(step), 1.0F};
    return s;
}

// Fills what is left of the filesystem with one file; its path, to free it again.
std::string fill(const std::string& folder) {
    const std::string path = folder + "/ballast";
    std::FILE* file = std::fopen(path.c_str(), "wb");
    REQUIRE(file != nullptr);
    const std::vector<char> block(4096, 'b');
    while (std::fwrite(block.data(), 1, block.size(), file) == block.size() && std::fflush(file) == 0) {
    }
    std::fclose(file);
    return path;
}

void check_episode(const std::string& directory, int steps, std::size_t side_size, std::size_t wrist_size) {
    auto log = store::read_episode(directory);
    REQUIRE(log.ok());
    CHECK_FALSE(log->torn_tail);
    REQUIRE(log->steps.size() == static_cast<std::size_t>(steps));
    for (const auto& s : log->steps) {
        CHECK(store::read_image(directory, "side", s.side).value() == frame(s.step, side_size));
        CHECK(store::read_image(directory, "wrist", s.wrist).value() == frame(-s.step, wrist_size));
    }
    CHECK(fs::file_size(directory + "/side.jpg.bin") == steps * side_size);
    CHECK(fs::file_size(directory + "/wrist.jpg.bin") == steps * wrist_size);
}

}  // namespace

TEST_CASE(
    "the episode store on a full disk ends at its last whole step, names the cause, and goes on once there is room") {
    SmallFilesystem small(armada::test::scratch_dir("disk-full-store"), 512 * 1024);
    REQUIRE_SMALL_FILESYSTEM(small);
    const std::string ballast = small.path() + "/ballast";
    std::ofstream(ballast) << std::string(96 * 1024, 'b');  // freed later, to make room again
    auto writer = store::EpisodeWriter::create(small.path(), "r1", 0, {{"task", "pick_place"}});
    REQUIRE(writer.ok());
    constexpr std::size_t side = 20000, wrist = 13000;
    int stored = 0;
    std::string failure;
    for (int step = 1; step <= 100 && failure.empty(); ++step) {
        auto appended = writer->append_step(step_record(step), frame(step, side), frame(-step, wrist));
        if (appended) {
            ++stored;
        } else {
            failure = appended.error().message;
        }
    }
    REQUIRE_FALSE(failure.empty());
    CHECK_THAT(failure, Catch::Contains("No space left on device"));
    CHECK_THAT(failure, Catch::Contains(writer->directory()));
    CHECK(stored > 5);
    check_episode(writer->directory(), stored, side, wrist);

    fs::remove(ballast);
    REQUIRE(writer->append_step(step_record(stored + 1), frame(stored + 1, side), frame(-(stored + 1), wrist)).ok());
    check_episode(writer->directory(), stored + 1, side, wrist);
}

TEST_CASE("an MCAP file on a full disk is cut back to its last whole chunk and reads without error") {
    SmallFilesystem small(armada::test::scratch_dir("disk-full-mcap"), 384 * 1024);
    REQUIRE_SMALL_FILESYSTEM(small);
    const std::string path = small.path() + "/armada_full.mcap";
    armada::mcap::WriterOptions options;
    options.compression = armada::mcap::Compression::none;
    options.chunk_size = 16 * 1024;
    auto writer = armada::mcap::Writer::open(path, options);
    REQUIRE(writer.ok());
    const auto schema = writer->add_schema("armada::msg::Observation", "omgidl", "struct Observation { long step; };");
    const auto channel = writer->add_channel("armada/observation", schema.value(), "cdr");
    REQUIRE(channel.ok());
    std::size_t on_disk = 0;  // messages in chunks written whole
    std::string failure;
    for (std::uint32_t n = 0; n < 1000 && failure.empty(); ++n) {
        const auto data = frame(static_cast<int>(n), 3000);
        const auto chunks_before = writer->statistics().chunk_count;
        auto written = writer->write(channel.value(), n, 1000 + n, 1000 + n, data.data(), data.size());
        if (!written) {
            failure = written.error().message;
        } else if (writer->statistics().chunk_count > chunks_before) {
            on_disk = n + 1;
        }
    }
    REQUIRE_FALSE(failure.empty());
    CHECK_THAT(failure, Catch::Contains(path + ": write failed at offset"));
    CHECK_THAT(failure, Catch::Contains("No space left on device"));
    const auto later = frame(0, 10);
    CHECK_FALSE(writer->write(channel.value(), 9999, 9999, 9999, later.data(), later.size()).ok());
    const auto closed = writer->close();
    REQUIRE_FALSE(closed.ok());
    CHECK_THAT(closed.error().message, Catch::Contains("an earlier write failed"));

    auto read = armada::mcap::read_file(path);
    REQUIRE(read.ok());
    CHECK_FALSE(read->complete);
    CHECK_THAT(read->truncation, Catch::Contains("no record header"));  // ends exactly after a whole record
    REQUIRE(read->messages.size() == on_disk);
    CHECK(on_disk > 10);
    for (std::size_t n = 0; n < on_disk; ++n) {
        CHECK(read->messages[n].data == frame(static_cast<int>(n), 3000));
    }
}

TEST_CASE("a calibration save on a full disk fails with the cause and leaves the saved calibration as it was") {
    SmallFilesystem small(armada::test::scratch_dir("disk-full-calibration"), 256 * 1024);
    REQUIRE_SMALL_FILESYSTEM(small);
    const std::string path = small.path() + "/calibration.yaml";
    armada::float_core::CalibrationStore saved;
    saved.get({"pick_place", "v1", "float"}, 5.0).add_success(0.02);
    REQUIRE(saved.save(path).ok());
    const auto before = fs::file_size(path);
    fill(small.path());
    armada::float_core::CalibrationStore bigger = saved;
    for (int i = 0; i < 2000; ++i) bigger.get({"pick_place", "v1", "float"}, 5.0).add_success(0.01 + i * 1e-6);
    const auto refused = bigger.save(path);
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message, Catch::Contains("cannot save the calibration"));
    CHECK_THAT(refused.error().message, Catch::Contains("No space left on device"));
    CHECK_FALSE(fs::exists(path + ".tmp"));
    CHECK(fs::file_size(path) == before);
    const auto loaded = armada::float_core::CalibrationStore::load(path);
    REQUIRE(loaded.ok());
    CHECK(loaded->find({"pick_place", "v1", "float"})->successes().size() == 1);
}

TEST_CASE("an alert journal on a full disk names the cause and keeps what it recorded before") {
    SmallFilesystem small(armada::test::scratch_dir("disk-full-alert-journal"), 128 * 1024);
    REQUIRE_SMALL_FILESYSTEM(small);
    using armada::float_service::AlertJournal;
    const std::string path = AlertJournal::beside(small.path() + "/calibration.yaml");
    armada::msg::FailureAlert alert;
    alert.robot_id("r1");
    alert.episode().task("pick_place");
    alert.episode().policy_version("v1");
    alert.episode().episode(1);
    auto journal = AlertJournal::open(path);
    REQUIRE(journal.ok());
    REQUIRE(journal.value()->record(alert, 5).ok());
    const auto ballast = fill(small.path());
    std::optional<armada::Error> refused;
    for (std::uint32_t episode = 2; episode < 100000 && !refused; ++episode) {
        alert.episode().episode(episode);
        if (auto recorded = journal.value()->record(alert, 5); !recorded) refused = recorded.error();
    }
    REQUIRE(refused);
    CHECK_THAT(refused->message, Catch::Contains(path));
    CHECK_THAT(refused->message, Catch::Contains("No space left on device"));
    fs::remove(ballast);
    alert.episode().episode(100001);  // appended after the failure: no half line before it
    REQUIRE(journal.value()->record(alert, 5).ok());
    auto reopened = AlertJournal::open(path);
    REQUIRE(reopened.ok());
    CHECK(reopened.value()->skipped_lines() == 0);
    CHECK(reopened.value()->raised(alert, 5));
    alert.episode().episode(1);
    CHECK(reopened.value()->raised(alert, 5));
}

TEST_CASE("a robot and a recorder on a full disk keep running and leave whole, readable files") {
    using armada::test::run_armada;
    SmallFilesystem small(armada::test::scratch_dir("disk-full-processes"), 192 * 1024);
    REQUIRE_SMALL_FILESYSTEM(small);
    const std::string dir = fs::path(small.path()).parent_path().string();
    const int domain = armada::test::domain::disk_full;
    const std::string profile = "loopback-udp";
    REQUIRE(run_armada({"sim", "demos", "--task", "pick_place", "--engine", "planar", "--count", "3", "--output",
                        dir + "/demos"},
                       60s)
                .exit_code == 0);
    std::ofstream(dir + "/record.yaml") << fmt::format(
        "output_dir: {}/recordings\nchunk_size_kb: 16\nretention: {{max_total_mb: 0, min_free_mb: 0}}\n"
        "dds: {{domain_id: {}, profile: {}}}\n",
        small.path(), domain, profile);
    armada::test::Process recorder(armada::test::armada_binary(),
                                   {"record", "--config", dir + "/record.yaml", "--json"});
    armada::test::Process robot(armada::test::armada_binary(), {"robot",
                                                                "--id",
                                                                "r1",
                                                                "--task",
                                                                "pick_place",
                                                                "--engine",
                                                                "planar",
                                                                "--demos",
                                                                dir + "/demos",
                                                                "--domain",
                                                                std::to_string(domain),
                                                                "--profile",
                                                                profile,
                                                                "--data-dir",
                                                                small.path() + "/store",
                                                                "--episodes",
                                                                "2",
                                                                "--max-steps",
                                                                "80",
                                                                "--rate",
                                                                "100",
                                                                "--wait-for-observers",
                                                                "1",
                                                                "--json"});
    const auto robot_exit = robot.wait(120s);
    INFO(robot.stderr_text());
    REQUIRE(robot_exit.has_value());
    CHECK(*robot_exit == 0);
    const auto summary = nlohmann::json::parse(robot.stdout_text());
    CHECK(summary["episodes"] == 2);
    CHECK(summary["store_errors"].get<int>() > 0);
    CHECK_THAT(robot.stderr_text(), Catch::Contains("No space left on device"));
    CHECK_THAT(robot.stderr_text(), Catch::Contains("the store of episode folder"));
    const auto folders = store::list_episodes(small.path() + "/store", "r1");
    REQUIRE_FALSE(folders.empty());
    auto first = store::read_episode(folders.front());
    REQUIRE(first.ok());
    CHECK_FALSE(first->torn_tail);
    CHECK_FALSE(first->steps.empty());
    for (const auto& s : first->steps) {
        CHECK(store::read_image(folders.front(), "side", s.side).ok());
    }

    CHECK(recorder.running());
    recorder.interrupt();
    const auto recorder_exit = recorder.wait(30s);
    INFO(recorder.stderr_text());
    REQUIRE(recorder_exit.has_value());
    CHECK(*recorder_exit == 0);
    const auto recorded = nlohmann::json::parse(recorder.stdout_text());
    CHECK(recorded["dropped_write_failed"].get<int>() > 0);
    CHECK_THAT(recorded["last_error"].get<std::string>(), Catch::Contains("No space left on device"));
    REQUIRE_FALSE(recorded["files"].empty());
    for (const auto& file : recorded["files"]) {
        if (!fs::exists(file.get<std::string>())) continue;  // a retry that could not even be created
        auto read = armada::mcap::read_file(file.get<std::string>());
        CHECK(read.ok());
    }
}
