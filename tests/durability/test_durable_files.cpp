// What armada keeps survives a crash or a bad file: durable replacement,
// the calibration's previous generation, FLOAT's alert journal, the episode
// counter, and the recorder's retention.

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armada/common/durable_file.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/float_core/calibration.hpp"
#include "armada/float_service/alert_journal.hpp"
#include "armada/float_service/calibration_book.hpp"
#include "armada/record/retention.hpp"
#include "process.hpp"

namespace {

namespace fs = std::filesystem;
namespace fc = armada::float_core;

std::string text_of(const std::string& path) {
    std::stringstream text;
    text << std::ifstream(path).rdbuf();
    return text.str();
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::trunc) << text;
}

fc::CalibrationKey key(const std::string& version) {
    return {"pick_place", version, "float"};
}

// A store with n successes for version v1 and one applied event.
fc::CalibrationStore store_with(int n) {
    fc::CalibrationStore store;
    auto& calibration = store.get(key("v1"), 5.0);
    for (int i = 0; i < n; ++i) calibration.add_success(0.01 * (i + 1));
    store.mark_applied("r1/pick_place/v1/" + std::to_string(n));
    return store;
}

armada::msg::FailureAlert alert(const std::string& robot, std::uint32_t episode, std::uint32_t segment) {
    armada::msg::FailureAlert a;
    a.robot_id(robot);
    a.episode().task("pick_place");
    a.episode().policy_version("v1");
    a.episode().episode(episode);
    a.segment(segment);
    return a;
}

std::size_t successes_in(const armada::float_service::CalibrationBook& book) {
    const auto all = book.snapshot();
    REQUIRE(all.size() == 1);
    return all.front().second.successes().size();
}

}  // namespace

TEST_CASE("a durable write replaces the file whole, leaves no temporary, and fails without touching the old one") {
    const std::string dir = armada::test::scratch_dir("durable-write");
    const std::string path = dir + "/state.txt";
    REQUIRE(armada::write_file_durably(path, "first\n").ok());
    REQUIRE(armada::write_file_durably(path, "second\n").ok());
    CHECK(text_of(path) == "second\n");
    CHECK_FALSE(fs::exists(path + ".tmp"));
    const auto refused = armada::write_file_durably(dir + "/no-such-folder/state.txt", "x");
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message, Catch::Contains(dir + "/no-such-folder/state.txt.tmp: cannot create"));
    CHECK(armada::sync_directory(dir).ok());
    CHECK_THAT(armada::sync_directory(dir + "/missing").error().message, Catch::Contains(dir + "/missing"));
}

TEST_CASE("the calibration keeps its previous generation, and a torn newest one is set aside for it") {
    const std::string dir = armada::test::scratch_dir("calibration-generations");
    const std::string path = dir + "/calibration.yaml";
    const std::string previous = fc::CalibrationStore::previous_path(path);
    REQUIRE(store_with(3).save(path).ok());
    CHECK_FALSE(fs::exists(previous));
    REQUIRE(store_with(4).save(path).ok());
    REQUIRE(fc::CalibrationStore::load(previous).ok());
    CHECK(fc::CalibrationStore::load(previous)->find(key("v1"))->successes().size() == 3);
    CHECK(fc::CalibrationStore::load(path)->find(key("v1"))->successes().size() == 4);

    SECTION("cut in the middle of a line: unreadable YAML") {
        const std::string whole = text_of(path);
        write_text(path, whole.substr(0, whole.find("successes") + 14));
    }
    SECTION("cut at a line's end: valid YAML, but fewer entries than it was saved with") {
        // Another calibration after v1's, then the file ends before it.
        auto store = store_with(4);
        store.get(key("v2"), 5.0).add_success(0.5);
        REQUIRE(store.save(path).ok());
        const std::string whole = text_of(path);
        const auto second = whole.find("  - task:", whole.find("  - task:") + 1);
        REQUIRE(second != std::string::npos);
        write_text(path, whole.substr(0, second));
        const auto strict = fc::CalibrationStore::load(path);
        REQUIRE_FALSE(strict.ok());
        CHECK_THAT(strict.error().message, Catch::Contains("it is cut short"));
    }
    const std::string torn_text = text_of(path);
    auto book = armada::float_service::CalibrationBook::open(path, 5.0, 1.0);
    REQUIRE(book.ok());
    CHECK(successes_in(*book.value()) >= 3);  // the previous generation's
    CHECK(text_of(path + ".torn") == torn_text);
    // Saved as the newest again: a restart before any verdict starts from it too.
    REQUIRE(fs::exists(path));
    const auto successes = successes_in(*book.value());
    book.value().reset();
    auto reopened = armada::float_service::CalibrationBook::open(path, 5.0, 1.0);
    REQUIRE(reopened.ok());
    CHECK(successes_in(*reopened.value()) == successes);
}

TEST_CASE("a frozen calibration book refuses a torn file and changes no file") {
    const std::string dir = armada::test::scratch_dir("calibration-frozen");
    const std::string path = dir + "/calibration.yaml";
    REQUIRE(store_with(3).save(path).ok());
    REQUIRE(store_with(4).save(path).ok());
    write_text(path, "format: armada-float-calibration\nversion: 1\ncalibrations: [\n");
    auto book = armada::float_service::CalibrationBook::open(path, 5.0, 1.0, true);
    REQUIRE_FALSE(book.ok());
    CHECK_THAT(book.error().message, Catch::Contains(path));
    CHECK_FALSE(fs::exists(path + ".torn"));
}

TEST_CASE("a calibration whose previous generation is unreadable too is refused, naming both files") {
    const std::string dir = armada::test::scratch_dir("calibration-both-torn");
    const std::string path = dir + "/calibration.yaml";
    write_text(path, "format: armada-float-calibration\nversion: 1\ncalibrations: [\n");
    write_text(fc::CalibrationStore::previous_path(path), "format: something-else\n");
    auto book = armada::float_service::CalibrationBook::open(path, 5.0, 1.0);
    REQUIRE_FALSE(book.ok());
    CHECK_THAT(book.error().message, Catch::Contains(path));
    CHECK_THAT(book.error().message, Catch::Contains(fc::CalibrationStore::previous_path(path)));
    CHECK(fs::exists(path));  // nothing moved when nothing can be started from
}

TEST_CASE("the alert journal remembers raised alerts across a restart, skips a torn line, and keeps the newest") {
    using armada::float_service::AlertJournal;
    const std::string dir = armada::test::scratch_dir("alert-journal");
    const std::string path = AlertJournal::beside(dir + "/calibration.yaml");
    const std::int64_t started = 1'700'000'000'000'000'000;
    {
        auto journal = AlertJournal::open(path);
        REQUIRE(journal.ok());
        CHECK(journal.value()->size() == 0);
        REQUIRE(journal.value()->record(alert("r1", 3, 0), started).ok());
        REQUIRE(journal.value()->record(alert("r2", 3, 1), started).ok());
        CHECK(journal.value()->raised(alert("r1", 3, 0), started));
    }
    // A crash mid-append: the last line has no newline.
    std::ofstream(path, std::ios::app) << "r3\tpick_place\tv1\t4\t0\t17";  // whole but for its newline
    auto reopened = AlertJournal::open(path);
    REQUIRE(reopened.ok());
    AlertJournal& journal = *reopened.value();
    CHECK(journal.skipped_lines() == 1);
    CHECK(journal.size() == 2);
    CHECK(journal.raised(alert("r1", 3, 0), started));
    CHECK(journal.raised(alert("r2", 3, 1), started));
    CHECK_FALSE(journal.raised(alert("r2", 3, 2), started));      // its next segment
    CHECK_FALSE(journal.raised(alert("r1", 4, 0), started));      // its next episode
    CHECK(journal.raised(alert("r1", 3, 0), started - 5));        // a restart that saw the episode from an earlier step
    CHECK_FALSE(journal.raised(alert("r1", 3, 0), started + 1));  // episode 3 of a robot that counts from 1 again
    CHECK(text_of(path).find("r3") == std::string::npos);         // the torn line is gone from the file
    REQUIRE(journal.record(alert("r3", 4, 0), started).ok());     // and appending goes on after the rewrite
    CHECK(AlertJournal::open(path).value()->raised(alert("r3", 4, 0), started));

    // Garbage is skipped line by line; more than `kept` entries keep the newest.
    std::string lines = "not\ta\tjournal\tline\nr9\tpick_place\tv1\t1\t0\t99999999999999999999\n";  // overflows
    for (std::size_t i = 0; i < AlertJournal::kept + 10; ++i)
        lines += fmt::format("r9\tpick_place\tv1\t{}\t0\t{}\n", i, started);
    write_text(path, lines);
    auto full = AlertJournal::open(path);
    REQUIRE(full.ok());
    CHECK(full.value()->skipped_lines() == 2);
    CHECK(full.value()->size() == AlertJournal::kept);
    CHECK_FALSE(full.value()->raised(alert("r9", 0, 0), started));
    CHECK(full.value()->raised(alert("r9", AlertJournal::kept + 9, 0), started));

    const auto unopenable = AlertJournal::open(dir + "/missing-folder/calibration.yaml.alerts");
    REQUIRE_FALSE(unopenable.ok());
    CHECK_THAT(unopenable.error().message, Catch::Contains("missing-folder/calibration.yaml.alerts"));
    CHECK_THAT(unopenable.error().message, Catch::Contains("No such file or directory"));
}

TEST_CASE("the episode counter reads what was written, 0 when missing, and names a file that is not a number") {
    const std::string dir = armada::test::scratch_dir("episode-counter");
    const std::string path = dir + "/robot-r1.next_episode";
    CHECK(armada::episode_store::read_episode_counter(path).value() == 0);
    REQUIRE(armada::episode_store::write_episode_counter(path, 41).ok());
    CHECK(armada::episode_store::read_episode_counter(path).value() == 41);
    write_text(path, "4x\n");
    const auto bad = armada::episode_store::read_episode_counter(path);
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().message == path + ": '4x' is not an episode number");
    write_text(path, "99999999999\n");
    CHECK_FALSE(armada::episode_store::read_episode_counter(path).ok());  // past 32 bits
    CHECK_THAT(armada::episode_store::read_episode_counter("/dev/zero").error().message,
               Catch::Contains("not a regular file"));
}

TEST_CASE("retention removes the oldest closed recordings past a limit and never the open one or foreign files") {
    const std::string dir = armada::test::scratch_dir("retention");
    const auto make = [&](const std::string& name, std::size_t kib, int hours_old) {
        const std::string path = dir + "/" + name;
        write_text(path, std::string(kib * 1024, 'x'));
        fs::last_write_time(path, fs::file_time_type::clock::now() - std::chrono::hours(hours_old));
        return path;
    };
    const auto oldest = make("armada_20261201T000000_0.mcap", 1024, 300);
    const auto older = make("armada_20261202T000000_1.mcap", 1024, 200);
    const auto newer = make("armada_20261203T000000_2.mcap", 1024, 100);
    const auto open = make("armada_20261101T000000_9.mcap", 1024, 400);  // oldest, but being written
    const auto foreign = make("notes.mcap", 4096, 500);
    const auto other = make("armada_keep.txt", 4096, 500);

    SECTION("by total size") {
        const auto pass = armada::record::apply_retention(dir, {std::uint64_t{2} << 20, 0, 0}, open);
        REQUIRE(pass.errors.empty());
        REQUIRE(pass.removed.size() == 2);
        CHECK(pass.removed[0].path == oldest);
        CHECK(pass.removed[1].path == older);
        CHECK_THAT(pass.removed[0].reason, Catch::Contains("retention.max_total_mb 2"));
        CHECK(fs::exists(newer));
    }
    SECTION("by age") {
        const auto pass = armada::record::apply_retention(dir, {0, 0, 10}, open);
        REQUIRE(pass.removed.size() == 1);
        CHECK(pass.removed[0].path == oldest);
        CHECK_THAT(pass.removed[0].reason, Catch::Contains("max_age_days 10"));
        CHECK(fs::exists(older));
    }
    SECTION("by free space: a floor no disk here reaches removes every closed recording") {
        const auto pass = armada::record::apply_retention(dir, {0, ~std::uint64_t{0} >> 1, 0}, open);
        CHECK(pass.removed.size() == 3);
        CHECK_FALSE(fs::exists(newer));
    }
    SECTION("no limit passed: nothing removed") {
        CHECK(armada::record::apply_retention(dir, {std::uint64_t{100} << 20, 0, 30}, open).removed.empty());
    }
    CHECK(fs::exists(open));
    CHECK(fs::exists(foreign));
    CHECK(fs::exists(other));
}
