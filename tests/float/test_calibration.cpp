// The calibrator: numpy's percentile, adaptive delta with the brief's signs,
// persistence across restarts, and file errors that name the problem.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

#include "armada/float_core/calibration.hpp"
#include "armada/float_core/rewind.hpp"
#include "process.hpp"

namespace {

namespace fc = armada::float_core;

}  // namespace

TEST_CASE("percentile equals numpy.percentile with linear interpolation") {
    std::ifstream in(std::string(ARMADA_FLOAT_REFERENCE_DIR) + "/cases.json");
    REQUIRE(in.good());
    const auto all = nlohmann::json::parse(in);
    REQUIRE(all["percentiles"].size() >= 20);
    for (const auto& item : all["percentiles"]) {
        const auto values = item["values"].get<std::vector<double>>();
        const double q = item["q"].get<double>();
        INFO("n " << values.size() << " q " << q);
        CHECK(fc::percentile(values, q) == Approx(item["expected"].get<double>()).epsilon(1e-12));
    }
}

TEST_CASE("no threshold without a successful episode") {
    fc::Calibration calibration(10.0);
    CHECK_FALSE(calibration.threshold().has_value());
    calibration.add_success(0.3);
    REQUIRE(calibration.threshold().has_value());
    CHECK(*calibration.threshold() == 0.3);
}

TEST_CASE("a false alarm raises the threshold, a missed failure lowers it, delta stays in [0, 100]") {
    fc::Calibration calibration(10.0);
    for (double value : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0}) {
        calibration.add_success(value);
    }
    const double start = *calibration.threshold();
    calibration.false_alarm(2.5);
    CHECK(calibration.delta() == 7.5);
    CHECK(*calibration.threshold() > start);
    calibration.missed_failure(2.5);
    calibration.missed_failure(2.5);
    CHECK(calibration.delta() == 12.5);
    CHECK(*calibration.threshold() < start);
    for (int i = 0; i < 100; ++i) {
        calibration.missed_failure(2.5);
    }
    CHECK(calibration.delta() == 100.0);
    CHECK(*calibration.threshold() == 0.1);  // the 0th percentile: the minimum
    for (int i = 0; i < 100; ++i) {
        calibration.false_alarm(2.5);
    }
    CHECK(calibration.delta() == 0.0);
    CHECK(*calibration.threshold() == 1.0);
}

TEST_CASE("calibration survives a save and a load, and a new version inherits flagged") {
    const std::string path = armada::test::scratch_dir("calibration") + "/calibration.yaml";
    {
        fc::CalibrationStore store;
        auto& v1 = store.get({"pick_place", "v1"}, 10.0);
        v1.add_success(0.125);
        v1.add_success(0.3333333333333333);
        v1.false_alarm(2.5);
        auto& v2 = store.get({"pick_place", "v2"}, 10.0, "v1");
        CHECK(v2.inherited_from() == "v1");
        CHECK(v2.successes().size() == 2);
        store.get({"push", "v1"}, 10.0, "v0");  // nothing to inherit: fresh
        REQUIRE(store.save(path).ok());
    }
    auto loaded = fc::CalibrationStore::load(path);
    REQUIRE(loaded.ok());
    REQUIRE(loaded->all().size() == 3);
    const auto* v1 = loaded->find({"pick_place", "v1"});
    REQUIRE(v1 != nullptr);
    CHECK(v1->delta() == 7.5);
    CHECK(v1->successes() == std::vector<double>{0.125, 0.3333333333333333});
    CHECK(loaded->find({"pick_place", "v2"})->inherited_from() == "v1");
    CHECK(loaded->find({"push", "v1"})->inherited_from().empty());
    CHECK(loaded->find({"push", "v1"})->successes().empty());
}

TEST_CASE("a missing calibration file is an empty store and a malformed one names file, line and key") {
    auto missing = fc::CalibrationStore::load("/nonexistent/calibration.yaml");
    REQUIRE(missing.ok());
    CHECK(missing->all().empty());

    const std::string path = armada::test::scratch_dir("calibration-bad") + "/calibration.yaml";
    std::ofstream(path) << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
                           "  - task: pick_place\n    policy_version: v1\n    delta: 140\n";
    auto bad = fc::CalibrationStore::load(path);
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().message == path + ":6:12: calibrations[0].delta: must be between 0 and 100, got 140");

    std::ofstream(path) << "format: armada-float-calibration\nversion: 7\ncalibrations: []\n";
    auto future = fc::CalibrationStore::load(path);
    REQUIRE_FALSE(future.ok());
    CHECK(future.error().message ==
          path + ":2:10: version: unsupported calibration format version 7 (this armada reads version 1)");
}

TEST_CASE("rewind goes to the latest step with lambda <= ratio * lambda(t0)") {
    const std::vector<fc::IndexPoint> history{{1, 0.01}, {2, 0.02}, {3, 0.05}, {4, 0.03}, {5, 0.2}, {6, 0.4}, {7, 0.6}};
    // 0.2 * 0.6 = 0.12: steps 1..4 qualify, the latest is 4.
    CHECK(fc::rewind_step(history, 7, 0.6, 0.2) == 4);
    // A tighter ratio: 0.05 * 0.6 = 0.03 -> step 4 (0.03 <= 0.03).
    CHECK(fc::rewind_step(history, 7, 0.6, 0.05) == 4);
    // None qualifies: the episode start.
    CHECK(fc::rewind_step(history, 7, 0.6, 0.01) == 0);
}

TEST_CASE("rewind never reaches back through human-controlled steps") {
    const std::vector<fc::IndexPoint> history{{1, 0.01}, {2, 0.02}, {5, 0.03}, {6, 0.3}, {7, 0.6}};
    // A human controlled steps up to 4: step 2 qualifies but lies behind the floor.
    CHECK(fc::rewind_step(history, 7, 0.6, 0.04, 4) == 4);
    CHECK(fc::rewind_step(history, 7, 0.6, 0.2, 4) == 5);
}
