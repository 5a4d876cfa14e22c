// The FLOAT service's per-robot logic without DDS: the same numbers as the
// offline detector, skipping when behind, every bad input counted, rewinds,
// verdicts and the ordering a restart produces.

#include <catch2/catch.hpp>

#include <map>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "armada/common/clock.hpp"
#include "armada/float_core/detector_run.hpp"
#include "armada/float_service/robot_monitor.hpp"
#include "process.hpp"
#include "synthetic_float.hpp"

namespace {

namespace fc = armada::float_core;
namespace fs = armada::float_service;
namespace msg = armada::msg;
using armada::test::SyntheticShape;

constexpr double calibrated_threshold = 0.12;

struct Fixture {
    explicit Fixture(const std::string& name, std::optional<double> threshold = calibrated_threshold)
        : dir(armada::test::scratch_dir("monitor-" + name)),
          experts(armada::test::write_synthetic_library(dir + "/experts", shape)),
          libraries({{"pick", "v1", experts, ""}}, "") {
        state_file = dir + "/calibration.yaml";
        if (threshold) {
            std::ofstream(state_file) << fmt::format(
                "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
                "  - {{task: pick, policy_version: v1, detector: float, delta: 0, successes: [{}]}}\n",
                *threshold);
        }
        reopen();
        settings.detectors = {fc::DetectorSpec{}};
        settings.libraries = &libraries;
        settings.on_service_problem = [this](const std::string& m) { service_problems.push_back(m); };
    }

    void reopen() {
        auto opened = fs::CalibrationBook::open(state_file, 10.0, 2.5);
        REQUIRE(opened.ok());
        book = std::move(opened).value();
        book->set_on_change([this](const fc::CalibrationKey&, const fc::Calibration& c) {
            threshold_changes.push_back(c.threshold());
        });
        settings.calibrations = book.get();
    }

    std::shared_ptr<const fc::ExpertLibrary> library() const {
        auto loaded = fc::ExpertLibrary::load(experts);
        REQUIRE(loaded.ok());
        return std::make_shared<const fc::ExpertLibrary>(std::move(loaded).value());
    }

    SyntheticShape shape;
    std::string dir;
    std::string experts;
    std::string state_file;
    fs::LibraryCache libraries;
    std::unique_ptr<fs::CalibrationBook> book;
    fs::MonitorSettings settings;
    std::vector<std::string> service_problems;
    std::vector<std::optional<double>> threshold_changes;
};

msg::EpisodeRef episode_ref(unsigned episode = 1, const std::string& task = "pick") {
    msg::EpisodeRef ref;
    ref.task(task);
    ref.policy_version("v1");
    ref.episode(episode);
    return ref;
}

fs::Work embedding(const fc::EmbeddingMatrix& rows, int step, unsigned segment = 0, bool historical = false,
                   int row = -1, bool human = false, const msg::EpisodeRef& ref = episode_ref()) {
    msg::PolicyEmbedding s;
    s.robot_id("r1");
    s.episode(ref);
    s.segment(segment);
    s.step(static_cast<std::uint32_t>(step));
    s.human_control(human);
    s.stamp_ns(armada::now_ns());
    const int r = row < 0 ? step - 1 : row;
    s.embedding(std::vector<float>(rows.row(r).data(), rows.row(r).data() + rows.cols()));
    return fs::EmbeddingWork{s, historical};
}

fs::Work event(msg::EpisodeEventKind kind, int step, msg::Verdict verdict = msg::VERDICT_NONE,
               const std::string& id = "", const msg::EpisodeRef& ref = episode_ref()) {
    msg::EpisodeEvent e;
    e.robot_id("r1");
    e.event_id(id.empty() ? fmt::format("e{}-{}", static_cast<int>(kind), step) : id);
    e.episode(ref);
    e.kind(kind);
    e.verdict(verdict);
    e.step(static_cast<std::uint32_t>(step));
    return fs::EventWork{e};
}

// One sample per batch: a service that keeps up.
fs::MonitorOutputs feed_one_by_one(fs::RobotMonitor& monitor, const std::vector<fs::Work>& works) {
    fs::MonitorOutputs all;
    for (const auto& work : works) {
        auto out = monitor.process({&work, 1});
        all.indices.insert(all.indices.end(), out.indices.begin(), out.indices.end());
        all.alerts.insert(all.alerts.end(), out.alerts.begin(), out.alerts.end());
    }
    return all;
}

struct Offline {
    std::vector<double> index;  // per step
    std::optional<fc::Alert> alert;
};

Offline offline(const Fixture& f, const fc::EmbeddingMatrix& rows, std::optional<double> threshold) {
    fc::DetectorRun detector({}, f.library());
    detector.set_threshold(threshold);
    Offline result;
    for (Eigen::Index t = 0; t < rows.rows(); ++t) {
        auto decision = detector.step({fc::embedding_row(rows, t), std::nullopt});
        REQUIRE(decision.ok());
        result.index.push_back((*decision)->reading.index);
    }
    result.alert = detector.alert();
    return result;
}

std::vector<fs::Work> steps(const fc::EmbeddingMatrix& rows, int first, int last, unsigned segment = 0,
                            bool historical = false) {
    std::vector<fs::Work> works;
    for (int t = first; t <= last; ++t) {
        works.push_back(embedding(rows, t, segment, historical));
    }
    return works;
}

}  // namespace

TEST_CASE("the service's indices and alert equal the offline detector's") {
    Fixture f("offline");
    const auto rows = armada::test::synthetic_rollout(f.shape, 50, 20, 7);
    const Offline expected = offline(f, rows, calibrated_threshold);
    REQUIRE(expected.alert.has_value());

    fs::RobotMonitor monitor("r1", f.settings);
    const auto out = feed_one_by_one(monitor, steps(rows, 1, 50));
    REQUIRE(out.indices.size() == 50);
    for (std::size_t t = 0; t < 50; ++t) {
        CHECK(out.indices[t].step() == t + 1);
        CHECK(out.indices[t].index() == expected.index[t]);
        CHECK(out.indices[t].has_threshold());
        CHECK(out.indices[t].detector() == "float");
    }
    REQUIRE(out.alerts.size() == 1);
    CHECK(static_cast<int>(out.alerts[0].step()) == expected.alert->step);
    CHECK(static_cast<int>(out.alerts[0].rewind_step()) == expected.alert->rewind_step);
    CHECK(out.alerts[0].threshold() == calibrated_threshold);
}

// A restarted service replays the same samples: the journal of the alerts
// its predecessor raised keeps it from raising one again, and only that one.
TEST_CASE("an alert in the journal is not raised again for a replayed episode, but is for another of that number") {
    Fixture f("journal");
    const auto journal = fs::AlertJournal::open(fs::AlertJournal::beside(f.state_file));
    REQUIRE(journal.ok());
    const auto rows = armada::test::synthetic_rollout(f.shape, 50, 20, 7);
    const auto works = steps(rows, 1, 50);
    fs::RobotMonitor before("r1", f.settings);
    const auto first = before.process(works);
    REQUIRE(first.alerts.size() == 1);
    REQUIRE(first.alert_stamps_ns.size() == 1);
    CHECK(first.alert_stamps_ns[0] >= std::get<fs::EmbeddingWork>(works[first.alerts[0].step() - 1]).sample.stamp_ns());
    REQUIRE(journal.value()->record(first.alerts[0], first.alert_stamps_ns[0]).ok());

    fs::MonitorSettings settings = f.settings;
    settings.raised_alerts = journal.value().get();
    fs::RobotMonitor restarted("r1", settings);
    const auto replayed = restarted.process(works);
    CHECK(replayed.alerts.empty());
    CHECK(replayed.indices.size() == first.indices.size());
    CHECK(restarted.status().front().alerted());

    fs::RobotMonitor again("r1", settings);  // the robot numbered its episodes from 1 again
    CHECK(again.process(steps(rows, 1, 50)).alerts.size() == 1);
}

TEST_CASE("a robot the service falls behind on gets its newest step evaluated, the rest counted") {
    Fixture f("behind");
    const auto rows = armada::test::synthetic_rollout(f.shape, 40, 0, 3);
    fs::RobotMonitor monitor("r1", f.settings);
    const auto batch = steps(rows, 1, 12);
    const auto out = monitor.process(batch);
    REQUIRE(out.indices.size() == 1);
    CHECK(out.indices[0].step() == 12);
    CHECK(out.indices[0].skipped_evaluations() == 11);
    const auto status = monitor.status();
    REQUIRE(status.size() == 1);
    CHECK(status[0].evaluations() == 1);
    CHECK(status[0].skipped_evaluations() == 11);
    CHECK(status[0].evaluated_step() == 12);
    // The prefix still holds every embedding: the index is the converged one.
    const Offline expected = offline(f, rows, std::nullopt);
    CHECK(out.indices[0].index() == Approx(expected.index[11]).margin(1e-4));
}

// Overload: nothing on the alert path recomputes the prefix. The crossing is
// raised at once at the step that saw it, with a rewind target from the
// evaluated steps only (never later than an uninterrupted run's).
TEST_CASE("an alert after skipped steps is raised at once where it was seen, without re-evaluating the prefix") {
    Fixture f("burst");
    const auto rows = armada::test::synthetic_rollout(f.shape, 50, 20, 7);
    const Offline expected = offline(f, rows, calibrated_threshold);
    REQUIRE(expected.alert.has_value());
    REQUIRE(expected.alert->step < 45);
    REQUIRE(expected.index[44] > calibrated_threshold);
    fs::RobotMonitor monitor("r1", f.settings);
    auto out = monitor.process(steps(rows, 1, 45));  // one burst: everything but step 45 skipped
    REQUIRE(out.indices.size() == 1);                // no backfill of the skipped steps
    CHECK(out.indices[0].step() == 45);
    CHECK(out.indices[0].skipped_evaluations() == 44);
    CHECK(out.indices[0].index() == Approx(expected.index[44]).margin(1e-4));
    REQUIRE(out.alerts.size() == 1);
    CHECK(out.alerts[0].step() == 45);
    CHECK(out.alerts[0].index() == out.indices[0].index());
    // No step before 45 was evaluated: t* falls back to the floor, the episode start.
    CHECK(out.alerts[0].rewind_step() == 0);
    CHECK(static_cast<int>(out.alerts[0].rewind_step()) <= expected.alert->rewind_step);
    CHECK(monitor.status()[0].evaluations() == 1);
}

TEST_CASE("history replayed after a restart is evaluated step by step") {
    Fixture f("history");
    const auto rows = armada::test::synthetic_rollout(f.shape, 50, 20, 7);
    const Offline expected = offline(f, rows, calibrated_threshold);
    fs::RobotMonitor monitor("r1", f.settings);
    const auto out = monitor.process(steps(rows, 1, 50, 0, true));
    REQUIRE(out.indices.size() == 50);
    for (std::size_t t = 0; t < 50; ++t) {
        CHECK(out.indices[t].index() == expected.index[t]);
    }
    REQUIRE(out.alerts.size() == 1);
    CHECK(static_cast<int>(out.alerts[0].step()) == expected.alert->step);
    CHECK(monitor.status()[0].skipped_evaluations() == 0);
}

TEST_CASE("bad samples are counted by cause, logged, and change nothing") {
    Fixture f("bad");
    const auto rows = armada::test::synthetic_rollout(f.shape, 30, 0, 5);
    const Offline expected = offline(f, rows, calibrated_threshold);
    fs::RobotMonitor monitor("r1", f.settings);

    std::vector<fs::Work> works = steps(rows, 1, 10);
    auto wrong_dimension = embedding(rows, 11);
    std::get<fs::EmbeddingWork>(wrong_dimension).sample.embedding(std::vector<float>(17, 1.0F));
    auto nan = embedding(rows, 11);
    std::get<fs::EmbeddingWork>(nan).sample.embedding()[3] = std::numeric_limits<float>::quiet_NaN();
    auto zeros = embedding(rows, 11);
    std::get<fs::EmbeddingWork>(zeros).sample.embedding(std::vector<float>(16, 0.0F));
    auto step_zero = embedding(rows, 1);
    std::get<fs::EmbeddingWork>(step_zero).sample.step(0);
    auto too_long = embedding(rows, 1);
    std::get<fs::EmbeddingWork>(too_long).sample.step(61);
    for (const auto& bad :
         {wrong_dimension, nan, zeros, embedding(rows, 10), embedding(rows, 4), step_zero, too_long}) {
        works.push_back(bad);
    }
    const auto rest = steps(rows, 11, 30);
    works.insert(works.end(), rest.begin(), rest.end());
    const auto out = feed_one_by_one(monitor, works);

    REQUIRE(out.indices.size() == 30);
    for (std::size_t t = 0; t < 30; ++t) {
        CHECK(out.indices[t].index() == expected.index[t]);
    }
    const auto problems = monitor.status()[0].problems();
    CHECK(problems.wrong_dimension() == 1);
    CHECK(problems.invalid_values() == 2);
    CHECK(problems.step_repeated() == 1);
    CHECK(problems.step_backwards() == 2);
    CHECK(problems.too_long() == 1);
    CHECK(problems.step_gap() == 0);
    CHECK(monitor.totals().problems == 7);
    CHECK_THAT(monitor.status()[0].last_problem().to_string(), Catch::Contains("step 61"));
}

TEST_CASE("a gap is filled with the last embedding and counted") {
    Fixture f("gap");
    const auto rows = armada::test::synthetic_rollout(f.shape, 20, 0, 5);
    fc::EmbeddingMatrix filled = rows;
    filled.row(5) = rows.row(4);  // step 6 missing: step 5's embedding stands in
    const Offline expected = offline(f, filled, std::nullopt);
    fs::RobotMonitor monitor("r1", f.settings);
    std::vector<fs::Work> works = steps(rows, 1, 5);
    const auto rest = steps(rows, 7, 20);
    works.insert(works.end(), rest.begin(), rest.end());
    const auto out = feed_one_by_one(monitor, works);
    REQUIRE(out.indices.size() == 19);  // step 6 was never evaluated on its own
    CHECK(out.indices[5].step() == 7);
    CHECK(out.indices[5].index() == Approx(expected.index[6]).margin(1e-4));
    CHECK(out.indices.back().index() == Approx(expected.index[19]).margin(1e-4));
    CHECK(monitor.status()[0].problems().step_gap() == 1);
}

TEST_CASE("a rewind starts a segment that continues from the rewind target") {
    Fixture f("rewind");
    const auto rows = armada::test::synthetic_rollout(f.shape, 45, 20, 9);
    fs::RobotMonitor monitor("r1", f.settings);
    auto first = feed_one_by_one(monitor, steps(rows, 1, 35));
    REQUIRE(first.alerts.size() == 1);
    const int target = static_cast<int>(first.alerts[0].rewind_step());
    REQUIRE(target < 20);

    // After the rewind the robot runs steps target+1.. again (here: the
    // unperturbed trajectory's rows, as after a human's scene reset).
    const auto clean = armada::test::synthetic_rollout(f.shape, 45, 0, 9);
    std::vector<fs::Work> second;
    for (int t = target + 1; t <= 45; ++t) {
        second.push_back(embedding(clean, t, 1));
    }
    const auto out = feed_one_by_one(monitor, second);
    fc::EmbeddingMatrix spliced(45, f.shape.dimension);
    spliced.topRows(target) = rows.topRows(target);
    spliced.bottomRows(45 - target) = clean.bottomRows(45 - target);
    const Offline expected = offline(f, spliced, calibrated_threshold);
    REQUIRE(out.indices.size() == static_cast<std::size_t>(45 - target));
    CHECK(out.indices[0].segment() == 1);
    CHECK(out.indices[0].step() == static_cast<std::uint32_t>(target + 1));
    CHECK(out.indices.back().index() == Approx(expected.index[44]).margin(1e-4));
    CHECK(out.alerts.size() == (expected.alert ? 1U : 0U));
    // A sample from the segment before the rewind is stale.
    feed_one_by_one(monitor, {embedding(rows, 36, 0)});
    CHECK(monitor.status()[0].problems().stale_segment() == 1);
}

TEST_CASE(
    "after a false alarm the episode alerts again only past that alert's step and index margin, rewinding no further "
    "back") {
    Fixture f("false-alarm");
    f.settings.false_alarm_margin = 0.1;
    const auto rows = armada::test::synthetic_rollout(f.shape, 60, 20, 9);
    fs::RobotMonitor monitor("r1", f.settings);
    auto first = feed_one_by_one(monitor, steps(rows, 1, 35));
    REQUIRE(first.alerts.size() == 1);
    const auto dismissed = first.alerts[0];
    const int target = static_cast<int>(dismissed.rewind_step());
    // The robot rewound; the operator calls it a false alarm; a deterministic policy replays the same path.
    feed_one_by_one(monitor, {event(msg::EVENT_VERDICT, target, msg::VERDICT_FALSE_ALARM)});
    std::vector<fs::Work> replay;
    for (int t = target + 1; t <= 60; ++t) replay.push_back(embedding(rows, t, 1));
    const auto out = feed_one_by_one(monitor, replay);
    const double bar = std::max(calibrated_threshold, dismissed.index() * 1.1);
    std::optional<int> expected;
    for (const auto& index : out.indices) {
        if (index.step() > dismissed.step() && index.index() > bar) {
            expected = static_cast<int>(index.step());
            break;
        }
    }
    REQUIRE(expected.has_value());  // the synthetic failure keeps diverging
    REQUIRE(out.alerts.size() == 1);
    CHECK(static_cast<int>(out.alerts[0].step()) == *expected);
    CHECK(out.alerts[0].rewind_step() >= dismissed.step());
    CHECK(out.alerts[0].threshold() == Approx(bar));
}

TEST_CASE("a false alarm raises each detector's threshold above its own index at the alert, not the alerting one's") {
    Fixture f("false-alarm-two-detectors");
    // A shadow FLOAT variant beside the alerting one, calibrated far below its indices.
    std::ofstream(f.state_file) << fmt::format(
        "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
        "  - {{task: pick, policy_version: v1, detector: float, delta: 0, successes: [{}]}}\n"
        "  - {{task: pick, policy_version: v1, detector: float_release, delta: 0, successes: [0.000001]}}\n",
        calibrated_threshold);
    f.reopen();
    fc::DetectorSpec release;
    release.name = "float_release";
    release.float_options.selection = fc::ExpertSelection::balanced_argmin;
    f.settings.detectors.push_back(release);
    f.settings.alert_detector = 0;
    f.settings.false_alarm_margin = 0.1;
    const auto rows = armada::test::synthetic_rollout(f.shape, 60, 20, 9);
    fs::RobotMonitor monitor("r1", f.settings);
    auto first = feed_one_by_one(monitor, steps(rows, 1, 35));
    REQUIRE(first.alerts.size() == 1);
    const auto dismissed = first.alerts[0];
    std::optional<double> shadow_at_alert;
    for (const auto& index : first.indices) {
        if (index.detector() == "float_release" && index.step() == dismissed.step()) shadow_at_alert = index.index();
    }
    REQUIRE(shadow_at_alert.has_value());
    REQUIRE(std::abs(*shadow_at_alert - dismissed.index()) > 1e-4);  // the two read differently
    const int target = static_cast<int>(dismissed.rewind_step());
    feed_one_by_one(monitor, {event(msg::EVENT_VERDICT, target, msg::VERDICT_FALSE_ALARM)});
    const auto out = feed_one_by_one(monitor, {embedding(rows, target + 1, 1)});
    std::map<std::string, double> thresholds;
    for (const auto& index : out.indices) thresholds[index.detector().to_string()] = index.threshold();
    CHECK(thresholds.at("float") == Approx(std::max(calibrated_threshold, dismissed.index() * 1.1)));
    CHECK(thresholds.at("float_release") == Approx(*shadow_at_alert * 1.1));
}

TEST_CASE("human-driven steps never alert, and rewinds stop at them") {
    Fixture f("human");
    const auto rows = armada::test::synthetic_rollout(f.shape, 40, 10, 4);
    fs::RobotMonitor monitor("r1", f.settings);
    std::vector<fs::Work> works;
    for (int t = 1; t <= 40; ++t) {
        works.push_back(embedding(rows, t, 0, false, -1, t <= 30));
    }
    const auto out = feed_one_by_one(monitor, works);
    REQUIRE(out.alerts.size() == 1);
    CHECK(out.alerts[0].step() == 31);
    CHECK(out.alerts[0].rewind_step() == 30);
}

TEST_CASE("verdicts move the calibration, once each, and it persists") {
    Fixture f("verdicts", std::nullopt);
    const auto rows = armada::test::synthetic_rollout(f.shape, 40, 0, 2);
    {
        fs::RobotMonitor monitor("r1", f.settings);
        auto works = steps(rows, 1, 40);
        works.push_back(event(msg::EVENT_EPISODE_END, 40));
        works.push_back(event(msg::EVENT_VERDICT, 40, msg::VERDICT_SUCCESS, "v-1"));
        const auto out = feed_one_by_one(monitor, works);
        CHECK(out.alerts.empty());  // no calibration yet: no threshold, no alert
        CHECK_FALSE(out.indices.front().has_threshold());
        const auto calibrations = f.book->snapshot();
        REQUIRE(calibrations.size() == 1);
        REQUIRE(calibrations[0].second.successes().size() == 1);
        CHECK(calibrations[0].second.successes()[0] == out.indices.back().index());
        REQUIRE_FALSE(f.threshold_changes.empty());
        CHECK(f.threshold_changes.back() == out.indices.back().index());
    }
    // A restarted service reads the file, and the replayed verdict changes nothing.
    f.reopen();
    fs::RobotMonitor restarted("r1", f.settings);
    auto works = steps(rows, 1, 40, 0, true);
    works.push_back(event(msg::EVENT_EPISODE_END, 40));
    works.push_back(event(msg::EVENT_VERDICT, 40, msg::VERDICT_SUCCESS, "v-1"));
    feed_one_by_one(restarted, works);
    CHECK(f.book->snapshot()[0].second.successes().size() == 1);

    // The next episode alerts (threshold = the first success's final index).
    const auto failing = armada::test::synthetic_rollout(f.shape, 40, 8, 3);
    std::vector<fs::Work> second;
    for (int t = 1; t <= 40; ++t) {
        second.push_back(embedding(failing, t, 0, false, -1, false, episode_ref(2)));
    }
    const auto out = feed_one_by_one(restarted, second);
    REQUIRE(out.alerts.size() == 1);
    const fs::Work false_alarm = event(msg::EVENT_VERDICT, static_cast<int>(out.alerts[0].step()),
                                       msg::VERDICT_FALSE_ALARM, "v-2", episode_ref(2));
    feed_one_by_one(restarted, {false_alarm, false_alarm});
    CHECK(f.book->snapshot()[0].second.delta() == 7.5);  // a false alarm raises the threshold

    // A missed failure in a third episode lowers it.
    std::vector<fs::Work> third = {embedding(rows, 1, 0, false, -1, false, episode_ref(3)),
                                   event(msg::EVENT_EPISODE_END, 1, msg::VERDICT_NONE, "", episode_ref(3)),
                                   event(msg::EVENT_VERDICT, 1, msg::VERDICT_MISSED_FAILURE, "v-3", episode_ref(3))};
    feed_one_by_one(restarted, third);
    CHECK(f.book->snapshot()[0].second.delta() == 10.0);

    // Alerted, taken over, finished by the operator (success): the alert was
    // right, so nothing changes; neither delta nor the calibration set.
    std::vector<fs::Work> fourth;
    for (int t = 1; t <= 40; ++t) {
        fourth.push_back(embedding(failing, t, 0, false, -1, false, episode_ref(4)));
    }
    const auto fourth_out = feed_one_by_one(restarted, fourth);
    REQUIRE(fourth_out.alerts.size() == 1);
    feed_one_by_one(restarted, {event(msg::EVENT_TAKEOVER_START, 40, msg::VERDICT_NONE, "t-4", episode_ref(4)),
                                event(msg::EVENT_VERDICT, 40, msg::VERDICT_SUCCESS, "v-4", episode_ref(4)),
                                event(msg::EVENT_EPISODE_END, 40, msg::VERDICT_NONE, "", episode_ref(4))});
    CHECK(f.book->snapshot()[0].second.delta() == 10.0);
    CHECK(f.book->snapshot()[0].second.successes().size() == 1);
    // Samples for an ended episode are refused.
    feed_one_by_one(restarted, {embedding(rows, 2, 0, false, -1, false, episode_ref(3))});
    CHECK(restarted.status()[0].problems().ended_episode() == 1);
}

TEST_CASE("events replayed before their episode's samples still apply") {
    Fixture f("orphans", std::nullopt);
    const auto rows = armada::test::synthetic_rollout(f.shape, 30, 0, 2);
    fs::RobotMonitor monitor("r1", f.settings);
    std::vector<fs::Work> works = {event(msg::EVENT_EPISODE_END, 30),
                                   event(msg::EVENT_VERDICT, 30, msg::VERDICT_SUCCESS, "late")};
    const auto history = steps(rows, 1, 30, 0, true);
    works.insert(works.end(), history.begin(), history.end());
    const auto out = monitor.process(works);
    REQUIRE(out.indices.size() == 30);
    const auto calibrations = f.book->snapshot();
    REQUIRE(calibrations.size() == 1);
    CHECK(calibrations[0].second.successes() == std::vector<double>{out.indices.back().index()});
}

TEST_CASE("an unusable library is reported once and its samples are ignored") {
    Fixture f("no-library");
    const auto rows = armada::test::synthetic_rollout(f.shape, 5, 0, 2);
    fs::RobotMonitor a("r1", f.settings);
    fs::RobotMonitor b("r2", f.settings);
    for (int t = 1; t <= 3; ++t) {
        const fs::Work work = embedding(rows, t, 0, false, -1, false, episode_ref(1, "unknown_task"));
        CHECK(a.process({&work, 1}).indices.empty());
        CHECK(b.process({&work, 1}).indices.empty());
    }
    CHECK(a.status()[0].problems().no_library() == 3);
    REQUIRE(f.service_problems.size() == 1);
    CHECK_THAT(f.service_problems[0], Catch::Contains("unknown_task"));
    // The robot's next episode on a known task runs normally.
    const fs::Work good = embedding(rows, 1);
    CHECK(a.process({&good, 1}).indices.size() == 1);
}

TEST_CASE("shadow detectors publish indices but only the named one alerts") {
    Fixture f("shadow");
    fc::DetectorSpec release;
    release.name = "float_release";
    release.float_options.selection = fc::ExpertSelection::balanced_argmin;
    f.settings.detectors.push_back(release);
    f.settings.alert_detector = 1;
    const auto rows = armada::test::synthetic_rollout(f.shape, 50, 15, 7);
    fs::RobotMonitor monitor("r1", f.settings);
    const auto out = feed_one_by_one(monitor, steps(rows, 1, 50));
    REQUIRE(out.indices.size() == 100);
    CHECK(out.indices[0].detector() == "float");
    CHECK(out.indices[1].detector() == "float_release");
    for (const auto& alert : out.alerts) {
        CHECK(alert.detector() == "float_release");
    }
    CHECK(monitor.status().size() == 2);
}

TEST_CASE("a frozen calibration applies no verdict") {
    const std::string path = armada::test::scratch_dir("monitor-frozen") + "/calibration.yaml";
    std::ofstream(path) << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
                           "  - {task: pick, policy_version: v1, detector: float, delta: 10, successes: [0.25]}\n";
    auto book = fs::CalibrationBook::open(path, 10.0, 2.5, true);
    REQUIRE(book.ok());
    const fc::CalibrationKey key{"pick", "v1", "float"};
    CHECK_FALSE(book.value()->apply(
        "e-1", {{key, fs::CalibrationChange::add_success, 0.5}, {key, fs::CalibrationChange::false_alarm, 0.0}}));
    const auto snapshot = book.value()->snapshot();
    REQUIRE(snapshot.size() == 1);
    CHECK(snapshot[0].second.successes() == std::vector<double>{0.25});
    CHECK(snapshot[0].second.delta() == 10.0);
}

TEST_CASE("a STAC detector reads the samples' action batches, also after a rewind, and refuses malformed ones") {
    Fixture f("stac");
    fc::DetectorSpec stac;
    stac.name = "stac";
    stac.kind = fc::DetectorKind::stac;
    f.settings.detectors.push_back(stac);
    f.settings.alert_detector = 0;
    const auto rows = armada::test::synthetic_rollout(f.shape, 12, 0, 3);
    // Batches of 3 chunks x 4 actions x 1 value every 2 steps; from step 7 on
    // the chunks disagree with the previous batch's prediction.
    const auto with_batch = [&](int step, unsigned segment, bool disagree) {
        auto work = std::get<fs::EmbeddingWork>(embedding(rows, step, segment));
        if ((step - 1) % 2 == 0) {
            std::vector<float> values;
            for (int n = 0; n < 3; ++n) {
                for (int k = 0; k < 4; ++k)
                    values.push_back(0.1F * static_cast<float>(step + k) +
                                     (disagree ? 0.3F * static_cast<float>(n) : 0.01F * static_cast<float>(n)));
            }
            work.sample.action_samples(values);
            work.sample.action_sample_count(3);
            work.sample.action_horizon(4);
            work.sample.action_dim(1);
        }
        return fs::Work{work};
    };
    std::vector<fs::Work> works;
    for (int t = 1; t <= 8; ++t) works.push_back(with_batch(t, 0, t >= 7));
    fs::RobotMonitor monitor("r1", f.settings);
    const auto out = feed_one_by_one(monitor, works);
    std::vector<double> stac_index;
    for (const auto& i : out.indices) {
        if (i.detector() == "stac") stac_index.push_back(i.index());
    }
    REQUIRE(stac_index.size() == 8);
    CHECK(stac_index[5] == Approx(0.0).margin(1e-12));  // consistent batches agree where they overlap
    CHECK(stac_index[6] > 0.05);                        // the batch of step 7 changed its mind

    // A malformed batch is counted and ignored; the embedding still counts.
    auto bad = std::get<fs::EmbeddingWork>(with_batch(9, 0, false));
    bad.sample.action_sample_count(5);
    const auto bad_out = feed_one_by_one(monitor, {fs::Work{bad}});
    CHECK(monitor.status()[1].problems().invalid_values() == 1);
    REQUIRE(bad_out.indices.size() == 2);
    CHECK(bad_out.indices[1].step() == 9);
    CHECK(bad_out.indices[1].index() == Approx(stac_index.back()));

    // A rewind to step 4 drops the later batches: the index is rebuilt from the kept ones.
    const auto rewound = feed_one_by_one(monitor, {with_batch(5, 1, false)});
    REQUIRE(rewound.indices.size() == 2);
    CHECK(rewound.indices[1].step() == 5);
    CHECK(rewound.indices[1].index() == Approx(0.0).margin(1e-12));
}
