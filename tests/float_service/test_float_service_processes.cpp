// `armada float serve` as a process, fed by other processes over the
// loopback profile: the numbers of `armada float eval`, calibration from
// verdicts, recovery after SIGKILL, bad input from misbehaving robots, and
// falling behind without losing count.

#include <catch2/catch.hpp>

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "armada/dds/participant.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "float_service_files.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Collector;
using armada::test::offline_eval;
using armada::test::Process;
using armada::test::run_armada;
using armada::test::ServiceFiles;

std::shared_ptr<armada::dds::Participant> observer(int domain) {
    auto participant = armada::dds::Participant::create({domain, "loopback", "test observer"});
    REQUIRE(participant.ok());
    return participant.value();
}

bool has_step(const std::vector<msg::FloatIndex>& indices, const std::string& robot, unsigned step) {
    return std::any_of(indices.begin(), indices.end(),
                       [&](const msg::FloatIndex& i) { return i.robot_id() == robot && i.step() == step; });
}

std::optional<msg::DetectorStatus> latest_status(const std::vector<msg::DetectorStatus>& all,
                                                 const std::string& robot) {
    std::optional<msg::DetectorStatus> latest;
    for (const auto& s : all) {
        if (s.robot_id() == robot) {
            latest = s;
        }
    }
    return latest;
}

void stop_cleanly(Process& service) {
    service.interrupt();
    const auto code = service.wait(30s);
    INFO(service.stderr_text());
    REQUIRE(code.has_value());
    CHECK(*code == 0);
}

// Exactly float eval's alert while the service kept up. After skipped
// evaluations (a loaded machine) the warm starts differ within the fast
// precision, so the index may cross a step earlier or later: the alert is then
// at the service's own first crossing among the steps it evaluated, and its t*
// comes from those steps.
void check_alert_against_offline(const msg::FailureAlert& alert, const std::vector<msg::FloatIndex>& indices,
                                 const nlohmann::json& expected) {
    std::uint64_t skipped_before_alert = 0;
    for (const auto& index : indices) {
        if (index.robot_id() == alert.robot_id() && index.step() <= alert.step()) {
            skipped_before_alert = std::max(skipped_before_alert, index.skipped_evaluations());
        }
    }
    INFO("skipped before the alert: " << skipped_before_alert);
    if (skipped_before_alert == 0) {
        CHECK(alert.step() == expected["alert"]["step"].get<unsigned>());
        CHECK(alert.rewind_step() == expected["alert"]["rewind_step"].get<unsigned>());
        return;
    }
    for (const auto& index : indices) {
        if (index.robot_id() != alert.robot_id()) {
            continue;
        }
        INFO("step " << index.step() << ": index " << index.index() << ", threshold " << index.threshold());
        if (index.step() < alert.step()) {
            CHECK_FALSE(index.index() > index.threshold());
        } else if (index.step() == alert.step()) {
            CHECK(index.index() > index.threshold());
        }
    }
    CHECK(alert.rewind_step() <= alert.step());
}

}  // namespace

TEST_CASE("armada float serve publishes armada float eval's indices and alert, and learns from a verdict") {
    // The threshold: the offline index at step 30 of a rollout that drifts from step 20.
    ServiceFiles probe("end-to-end", armada::test::domain::float_service_end_to_end, std::nullopt);
    const std::string failing = probe.rollout("failing", 50, 20, 7);
    const double threshold = offline_eval(probe, failing, std::nullopt)["evaluations"][29]["index"];
    ServiceFiles files("end-to-end", armada::test::domain::float_service_end_to_end, threshold);
    const std::string rollout = files.rollout("failing", 50, 20, 7);
    const auto expected = offline_eval(files, rollout, threshold);
    REQUIRE(expected["alert"].is_object());

    auto participant = observer(files.domain);
    Collector<msg::FloatIndex> indices(*participant);
    Collector<msg::FailureAlert> alerts(*participant);
    Collector<msg::ThresholdState> thresholds(*participant);
    auto service = files.serve();
    REQUIRE(indices.wait_for_matched(1, 30s));
    REQUIRE(thresholds.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    CHECK(thresholds.samples().back().threshold() == threshold);

    auto feed = files.feed("r1", rollout, 200, {"--verdict", "success"});
    REQUIRE(feed->wait(60s) == 0);
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "r1", 50); }, 30s));
    std::map<unsigned, msg::FloatIndex> by_step;
    for (const auto& index : indices.samples()) {
        by_step[index.step()] = index;
    }
    // Bit for bit while the service kept up; after a skipped evaluation (a
    // loaded machine) the warm start differs, within the fast precision.
    const auto matches = [](const msg::FloatIndex& got, double offline) {
        return got.skipped_evaluations() == 0 ? got.index() == offline : std::abs(got.index() - offline) < 1e-4;
    };
    for (const auto& evaluation : expected["evaluations"]) {
        const unsigned step = evaluation["step"];
        if (by_step.contains(step)) {  // a burst may outrun the reader's history of 16
            INFO("step " << step << ": " << by_step[step].index() << " against " << evaluation["index"].get<double>());
            CHECK(matches(by_step[step], evaluation["index"].get<double>()));
        }
    }
    CHECK(matches(by_step[50], expected["evaluations"][49]["index"].get<double>()));
    REQUIRE(alerts.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    const auto alert = alerts.samples().front();
    CHECK(alert.robot_id() == "r1");
    check_alert_against_offline(alert, indices.samples(), expected);

    // The operator says the robot was fine after all: the final index joins the
    // calibration set and the false alarm lowers delta (the threshold rises).
    REQUIRE(thresholds.wait_until([](const auto& s) { return s.back().calibration_count() == 2; }, 30s));
    CHECK(thresholds.samples().back().delta() == 0.0);  // clamped at 0
    stop_cleanly(*service);
    const auto summary = nlohmann::json::parse(service->stdout_text());
    CHECK(summary["alerts"] == 1);
    CHECK(summary["robots"] == 1);
    std::ifstream saved(files.state_file);
    std::stringstream contents;
    contents << saved.rdbuf();
    const std::string text = contents.str();
    CHECK_THAT(text, Catch::Contains("applied_events"));
    CHECK_THAT(text, Catch::Contains(fmt::format("{:.17g}", by_step[50].index()).substr(0, 10)));
}

// An operator identity judges only its own sessions (as the dispatcher
// published them); a reviewer may judge any ended episode; no one judges in
// another's name (the sender's partition is its id).
TEST_CASE("the calibration takes a person's verdict only on a session the dispatcher gave them, or a reviewer's") {
    ServiceFiles files("verdicts", armada::test::domain::float_service_verdicts, 1e6);  // never alerts
    auto participant = observer(files.domain);
    Collector<msg::ThresholdState> thresholds(*participant);
    Collector<msg::DetectorStatus> statuses(*participant);
    auto service = files.serve();
    REQUIRE(thresholds.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    REQUIRE(thresholds.samples().back().delta() == 0.0);
    auto feed = files.feed("r1", files.rollout("clean", 30, 0, 5), 200);
    REQUIRE(feed->wait(60s) == 0);
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto latest = latest_status(s, "r1");
            return latest && latest->evaluated_step() == 30;
        },
        30s));

    const auto person = [&](const std::string& partition) {
        auto p = armada::dds::Participant::create(
            {.domain_id = files.domain, .profile = "loopback", .name = "test " + partition, .writes_in = partition});
        REQUIRE(p.ok());
        return p.value();
    };
    auto op9 = person("operator/op9");
    auto verdicts = op9->create_writer<msg::EpisodeEvent>();
    REQUIRE(verdicts.ok());
    REQUIRE(verdicts->wait_for_matched(1, 30s));
    int written = 0;
    const auto missed_failure = [&](const std::string& source, const std::string& assignment) {
        msg::EpisodeEvent e;
        e.robot_id("r1");
        e.event_id(fmt::format("{}-{}", source, ++written));
        e.episode().task("pick");
        e.episode().policy_version("v1");
        e.episode().episode(1);
        e.kind(msg::EVENT_VERDICT);
        e.verdict(msg::VERDICT_MISSED_FAILURE);
        e.step(30);
        e.source_id(source);
        e.assignment_id(assignment);
        return e;
    };
    // Outside any session, and in a session the dispatcher never gave op9.
    REQUIRE(verdicts->write(missed_failure("op9", "")).ok());
    REQUIRE(verdicts->write(missed_failure("op9", "dispatch.x-7")).ok());
    REQUIRE(verdicts->wait_for_acknowledgments(10s).ok());

    // Its own session's verdict counts, even when it arrives before the
    // session does (after a restart the operators may be discovered first):
    // the threshold falls (delta rises) once the dispatcher's assignment is in.
    REQUIRE(verdicts->write(missed_failure("op9", "dispatch.x-8")).ok());
    REQUIRE(verdicts->wait_for_acknowledgments(10s).ok());
    auto dispatcher = person("dispatch");
    auto assignments = dispatcher->create_writer<msg::Assignment>();
    REQUIRE(assignments.ok());
    REQUIRE(assignments->wait_for_matched(1, 30s));
    CHECK(thresholds.samples().back().delta() == 0.0);
    msg::Assignment session;
    session.robot_id("r1");
    session.assignment_id("dispatch.x-8");
    session.operator_id("op9");
    session.dispatcher_id("dispatch");
    session.state(msg::ASSIGNMENT_ACTIVE);
    REQUIRE(assignments->write(session).ok());
    REQUIRE(thresholds.wait_until([](const auto& s) { return s.back().delta() > 0.0; }, 30s));

    auto reviewer = person("operator/reviewer");
    auto reviews = reviewer->create_writer<msg::EpisodeEvent>();
    REQUIRE(reviews.ok());
    REQUIRE(reviews->wait_for_matched(1, 30s));
    REQUIRE(reviews->write(missed_failure("reviewer", "")).ok());
    REQUIRE(reviews->wait_for_acknowledgments(10s).ok());
    stop_cleanly(*service);
    const auto summary = nlohmann::json::parse(service->stdout_text());
    CHECK(summary["refused_verdicts"] == 2);  // op9's first two (never entitled); the reviewer's was taken
    CHECK_THAT(service->stderr_text(), Catch::Contains("refused a verdict from 'op9' on robot 'r1'"));
}

TEST_CASE("a FLOAT service killed mid-episode recovers the prefix and raises the same alert") {
    ServiceFiles probe("restart", armada::test::domain::float_service_restart, std::nullopt);
    const std::string failing = probe.rollout("failing", 60, 25, 11);
    const double threshold = offline_eval(probe, failing, std::nullopt)["evaluations"][39]["index"];
    ServiceFiles files("restart", armada::test::domain::float_service_restart, threshold);
    const std::string rollout = files.rollout("failing", 60, 25, 11);
    const auto expected = offline_eval(files, rollout, threshold);
    const unsigned alert_step = expected["alert"]["step"];
    REQUIRE(alert_step > 30);

    auto participant = observer(files.domain);
    Collector<msg::FloatIndex> indices(*participant);
    Collector<msg::FailureAlert> alerts(*participant);
    Collector<msg::DetectorStatus> statuses(*participant);
    auto service = files.serve();
    REQUIRE(indices.wait_for_matched(1, 30s));
    auto feed = files.feed("r1", rollout, 20, {"--linger"});
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "r1", 15); }, 60s));
    service->kill();
    CHECK(alerts.samples().empty());
    indices.clear();
    statuses.clear();

    auto restarted = files.serve();
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "r1", 60); }, 60s));
    REQUIRE(alerts.wait_until([](const auto& s) { return !s.empty(); }, 30s));
    const auto all_alerts = alerts.samples();
    CHECK(all_alerts.size() == 1);
    check_alert_against_offline(all_alerts.front(), indices.samples(), expected);
    for (const auto& index : indices.samples()) {
        CHECK(index.index() == Approx(expected["evaluations"][index.step() - 1]["index"].get<double>()).margin(1e-4));
    }
    // Every step of the episode was evaluated by the restarted service: the
    // replayed prefix (history) and the live rest.
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto latest = latest_status(s, "r1");
            return latest && latest->evaluated_step() == 60;
        },
        30s));
    const auto status = latest_status(statuses.samples(), "r1");
    CHECK(status->evaluations() + status->skipped_evaluations() == 60);
    feed->interrupt();
    CHECK(feed->wait(20s) == 0);
    stop_cleanly(*restarted);
}

TEST_CASE("bad input from misbehaving robots is counted per cause and harms no other robot") {
    ServiceFiles files("bad-input", armada::test::domain::float_service_bad_input, 0.12,
                       "robots: [good, wrong_dimension, nan, backwards, repeat, gap, too_long, "
                       "stale_segment, ended_episode, oversize]\n");
    const std::string rollout = files.rollout("good", 40, 0, 3);
    const auto expected = offline_eval(files, rollout, 0.12);

    auto participant = observer(files.domain);
    Collector<msg::FloatIndex> indices(*participant);
    Collector<msg::DetectorStatus> statuses(*participant);
    Collector<msg::ServiceStatus> heartbeats(*participant);
    auto service = files.serve();
    REQUIRE(indices.wait_for_matched(1, 30s));
    auto good = files.feed("good", rollout, 20);

    const std::vector<std::string> cases{"wrong_dimension", "nan",           "backwards",     "repeat",   "gap",
                                         "too_long",        "stale_segment", "ended_episode", "oversize", "intruder"};
    std::vector<std::unique_ptr<Process>> peers;
    for (const auto& c : cases) {
        const std::string kind = c == "intruder" ? "good" : c;
        peers.push_back(std::make_unique<Process>(
            FLOAT_INPUT_PEER,
            std::vector<std::string>{std::to_string(files.domain), c, kind, std::to_string(files.shape.dimension),
                                     std::to_string(files.shape.length)}));
    }
    for (auto& peer : peers) {
        const auto peer_exit = peer->wait(60s);
        INFO(peer->stderr_text());
        CHECK(peer_exit == 0);
    }
    REQUIRE(good->wait(60s) == 0);

    const std::map<std::string, std::function<std::uint64_t(const msg::InputProblemCounts&)>> counter{
        {"wrong_dimension", [](const auto& p) { return p.wrong_dimension(); }},
        {"nan", [](const auto& p) { return p.invalid_values(); }},
        {"backwards", [](const auto& p) { return p.step_backwards(); }},
        {"repeat", [](const auto& p) { return p.step_repeated(); }},
        {"gap", [](const auto& p) { return p.step_gap(); }},
        {"too_long", [](const auto& p) { return p.too_long(); }},
        {"stale_segment", [](const auto& p) { return p.stale_segment(); }},
        {"ended_episode", [](const auto& p) { return p.ended_episode(); }},
    };
    for (const auto& [robot, count] : counter) {
        INFO("robot " << robot);
        CHECK(statuses.wait_until(
            [&, robot = robot, count = count](const auto& s) {
                auto latest = latest_status(s, robot);
                return latest && count(latest->problems()) == 1;
            },
            30s));
    }
    // The oversized sample never decoded and the intruder is not in 'robots':
    // both are counted by the service itself.
    CHECK(heartbeats.wait_until(
        [](const auto& s) {
            return !s.empty() && s.back().message().to_string().find("intruder") != std::string::npos;
        },
        30s));
    const auto oversize = latest_status(statuses.samples(), "oversize");
    CHECK_FALSE(oversize.has_value());

    // The good robot's indices are the offline ones (within the fast path's
    // accuracy: on a loaded machine the service may have skipped a step).
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "good", 40); }, 30s));
    for (const auto& index : indices.samples()) {
        if (index.robot_id() == "good") {
            CHECK(index.index() ==
                  Approx(expected["evaluations"][index.step() - 1]["index"].get<double>()).margin(1e-4));
        }
    }
    CHECK(latest_status(statuses.samples(), "good")->problems().wrong_dimension() == 0);
    REQUIRE(service->running());
    stop_cleanly(*service);
    const auto summary = nlohmann::json::parse(service->stdout_text());
    CHECK(summary["refused_samples"].get<int>() >= 2);  // the oversized one and the intruder's
}

TEST_CASE("a FLOAT service that falls behind evaluates the newest step and counts every skip") {
    // float64 cold-started evaluations (precision: reference) are slow enough
    // that a burst of samples queues up behind them.
    ServiceFiles files("behind", armada::test::domain::float_service_behind, std::nullopt,
                       "detectors:\n  - {name: float, precision: reference}\n");
    const std::string rollout = files.rollout("burst", 60, 0, 5);
    auto participant = observer(files.domain);
    Collector<msg::FloatIndex> indices(*participant);
    Collector<msg::DetectorStatus> statuses(*participant);
    auto service = files.serve();
    REQUIRE(indices.wait_for_matched(1, 30s));
    auto feed = files.feed("r1", rollout, 0);
    REQUIRE(feed->wait(60s) == 0);
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "r1", 60); }, 60s));
    REQUIRE(statuses.wait_until(
        [](const auto& s) {
            auto latest = latest_status(s, "r1");
            return latest && latest->evaluated_step() == 60;
        },
        30s));
    const auto status = *latest_status(statuses.samples(), "r1");
    CHECK(status.skipped_evaluations() > 0);
    CHECK(status.evaluations() + status.skipped_evaluations() == 60);
    CHECK(status.latency_p99_ms() >= status.latency_p50_ms());
    stop_cleanly(*service);
}

TEST_CASE("a task without an expert library is reported once and other robots keep running") {
    ServiceFiles files("no-library", armada::test::domain::float_service_no_library, 0.12);
    const std::string rollout = files.rollout("good", 20, 0, 3);
    auto participant = observer(files.domain);
    Collector<msg::FloatIndex> indices(*participant);
    Collector<msg::ServiceStatus> heartbeats(*participant);
    auto service = files.serve();
    REQUIRE(indices.wait_for_matched(1, 30s));
    auto lost = std::make_unique<Process>(
        armada::test::armada_binary(),
        std::vector<std::string>{"float", "feed", "--robot", "lost", "--task", "unknown_task", "--rollout", rollout,
                                 "--rate", "0", "--domain", std::to_string(files.domain)});
    auto good = files.feed("good", rollout, 50);
    REQUIRE(lost->wait(60s) == 0);
    REQUIRE(good->wait(60s) == 0);
    REQUIRE(heartbeats.wait_until(
        [](const auto& s) {
            return !s.empty() && s.back().state() == msg::SERVICE_DEGRADED &&
                   s.back().message().to_string().find("unknown_task") != std::string::npos;
        },
        30s));
    REQUIRE(indices.wait_until([](const auto& s) { return has_step(s, "good", 20); }, 30s));
    CHECK_FALSE(has_step(indices.samples(), "lost", 1));
    stop_cleanly(*service);
    const std::string log = service->stderr_text();
    const auto first = log.find("no expert library for task 'unknown_task'");
    REQUIRE(first != std::string::npos);
    // Logged once for the service and once for the robot, never per sample.
    CHECK(log.find("no expert library for task 'unknown_task'",
                   log.find("no expert library for task 'unknown_task'", first + 1) + 1) == std::string::npos);
}

TEST_CASE("armada float serve refuses a bad configuration with exit code 2, naming the key") {
    const std::string dir = armada::test::scratch_dir("float-service-bad-config");
    std::ofstream(dir + "/float.yaml") << "detectors:\n  - {name: float, epsilon: -1}\nalert_when: nobody\n";
    const auto result = run_armada({"float", "serve", "--config", dir + "/float.yaml"}, 30s);
    CHECK(result.exit_code == 2);
    CHECK_THAT(result.err, Catch::Contains("detectors[0].epsilon"));
    CHECK_THAT(result.err, Catch::Contains("alert_when"));
}

TEST_CASE("armada float bench measures a small fleet end to end against its offline baseline") {
    const auto result =
        run_armada({"float", "bench", "--robots", "2", "--rate", "100", "--experts", "3", "--length", "20",
                    "--dimension", "8", "--domain", std::to_string(armada::test::domain::float_bench), "--json"},
                   120s);
    INFO(result.err);
    REQUIRE(result.exit_code == 0);
    const auto report = nlohmann::json::parse(result.out);
    CHECK(report["complete"] == true);
    CHECK(report["steps_offered"] == 40);
    CHECK(report["end_to_end_ms"]["p50"].get<double>() > 0.0);
    CHECK(report["offline_compute_ms"]["p50"].get<double>() > 0.0);
}
