// How the simulated people judge: the operator's call on an alert and the
// reviewer's on an episode nobody judged, from the ground truth with a chosen
// error rate; and `armada sim review` as a process answering robots'
// EPISODE_END events over DDS.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/operator_app/judgement.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::operator_app::Judgement;

}  // namespace

TEST_CASE("without judgement error the simulated people say what the ground truth says") {
    Judgement exact(0.0, 1);
    CHECK(exact.robot_was_failing(false));
    CHECK_FALSE(exact.robot_was_failing(true));
    CHECK(exact.review(true, false) == msg::VERDICT_SUCCESS);
    CHECK(exact.review(false, true) == msg::VERDICT_FAILURE);
    CHECK(exact.review(false, false) == msg::VERDICT_MISSED_FAILURE);
}

TEST_CASE("a judgement error rate gets that share of calls wrong, the same for the same seed") {
    Judgement noisy(0.2, 7);
    Judgement again(0.2, 7);
    int wrong = 0;
    constexpr int calls = 20000;
    for (int k = 0; k < calls; ++k) {
        const bool call = noisy.robot_was_failing(true);
        CHECK(call == again.robot_was_failing(true));
        wrong += call ? 1 : 0;
    }
    // 0.2 ± 5 standard deviations of a binomial share over 20000 calls.
    CHECK(wrong / double(calls) == Approx(0.2).margin(5 * std::sqrt(0.2 * 0.8 / calls)));
    Judgement always(1.0, 3);
    CHECK(always.robot_was_failing(true));
    CHECK(always.review(false, false) == msg::VERDICT_SUCCESS);
}

TEST_CASE("armada sim review judges the robots' episodes that ended without a verdict, and only those") {
    const int domain = armada::test::domain::reviewer_process;
    auto participant = armada::dds::Participant::create({domain, "loopback", "test robots"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::EpisodeEvent> events(*participant.value());
    auto event_writer = participant.value()->create_writer<msg::EpisodeEvent>();
    auto alert_writer = participant.value()->create_writer<msg::FailureAlert>();
    REQUIRE(event_writer.ok());
    REQUIRE(alert_writer.ok());
    armada::test::Process reviewer(
        armada::test::armada_binary(),
        {"sim", "review", "--id", "rev", "--domain", std::to_string(domain), "--profile", "loopback", "--json"});
    REQUIRE(event_writer->wait_for_matched(1, 30s));
    REQUIRE(alert_writer->wait_for_matched(1, 30s));

    const auto end_of = [](const std::string& robot, std::uint32_t episode, msg::EndReason reason, msg::Verdict verdict,
                           bool known, bool done) {
        msg::EpisodeEvent e;
        e.robot_id(robot);
        e.event_id(robot + "-end-" + std::to_string(episode));
        e.episode().task("pick_place");
        e.episode().policy_version("v1");
        e.episode().episode(episode);
        e.kind(msg::EVENT_EPISODE_END);
        e.end_reason(reason);
        e.verdict(verdict);
        e.step(160);
        e.source_id(robot);
        e.stamp_ns(armada::now_ns());
        e.truth().known(known);
        e.truth().policy_would_succeed(done);
        e.truth().task_done(done);
        return e;
    };
    msg::FailureAlert alert;
    alert.robot_id("r2");
    alert.episode().task("pick_place");
    alert.episode().policy_version("v1");
    alert.episode().episode(0);
    alert.detector("float");
    REQUIRE(alert_writer->write(alert).ok());
    REQUIRE(alert_writer->wait_for_acknowledgments(10s).ok());  // seen before r2's episode ends
    // Judged by nobody: r1's failure no alert was raised for, r2's alerted one.
    REQUIRE(event_writer->write(end_of("r1", 0, msg::END_STEP_CAP, msg::VERDICT_NONE, true, false)).ok());
    REQUIRE(event_writer->write(end_of("r2", 0, msg::END_STEP_CAP, msg::VERDICT_NONE, true, false)).ok());
    // Not for the reviewer: already judged, no ground truth, stopped, the same end again.
    REQUIRE(event_writer->write(end_of("r3", 0, msg::END_TASK_DONE, msg::VERDICT_SUCCESS, true, true)).ok());
    REQUIRE(event_writer->write(end_of("r4", 0, msg::END_STEP_CAP, msg::VERDICT_NONE, false, false)).ok());
    REQUIRE(event_writer->write(end_of("r5", 0, msg::END_STOPPED, msg::VERDICT_NONE, true, false)).ok());
    REQUIRE(event_writer->write(end_of("r1", 0, msg::END_STEP_CAP, msg::VERDICT_NONE, true, false)).ok());

    const auto verdict_in = [](const std::vector<msg::EpisodeEvent>& all, const std::string& robot) {
        std::optional<msg::EpisodeEvent> found;
        for (const auto& e : all) {
            if (e.kind() == msg::EVENT_VERDICT && e.robot_id() == robot) found = e;
        }
        return found;
    };
    const auto verdict_for = [&](const std::string& robot) { return verdict_in(events.samples(), robot); };
    REQUIRE(events.wait_until([&](const auto& all) { return verdict_in(all, "r1") && verdict_in(all, "r2"); }, 20s));
    CHECK(verdict_for("r1")->verdict() == msg::VERDICT_MISSED_FAILURE);
    CHECK(verdict_for("r1")->source_id() == "rev");
    CHECK(verdict_for("r1")->episode().episode() == 0);
    CHECK(verdict_for("r2")->verdict() == msg::VERDICT_FAILURE);

    reviewer.interrupt();
    REQUIRE(reviewer.wait(30s) == 0);
    const auto counters = nlohmann::json::parse(reviewer.stdout_text());
    CHECK(counters["reviewed"] == 2);
    CHECK(counters["missed_failures"] == 1);
    CHECK(counters["failures"] == 1);
    CHECK(counters["without_truth"] == 1);
    CHECK_FALSE(verdict_for("r3"));
    CHECK_FALSE(verdict_for("r4"));
    CHECK_FALSE(verdict_for("r5"));
    const auto all = events.samples();
    CHECK(std::count_if(all.begin(), all.end(),
                        [](const auto& e) { return e.kind() == msg::EVENT_VERDICT && e.robot_id() == "r1"; }) == 1);
}
