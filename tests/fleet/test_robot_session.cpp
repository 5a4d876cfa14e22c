// The robot's side of the queue without DDS: its request, the offers it
// accepts, the session and how it ends, whatever order the topics' samples
// arrive in.

#include <catch2/catch.hpp>

#include "armada/fleet/robot_session.hpp"

namespace {

namespace msg = armada::msg;
using armada::fleet::RobotSession;
using Kind = armada::fleet::RobotSessionEvent::Kind;
using Phase = RobotSession::Phase;

constexpr std::int64_t t0 = 1'000'000'000;

struct Robot {
    RobotSession session{"r1", "r1-test"};
    std::string request_id;

    Robot() {
        armada::fleet::RequestSpec spec;
        spec.episode.task("pick_place");
        spec.episode.episode(3);
        spec.step = 40;
        spec.rewind_step = 30;
        request_id = session.request(spec, t0);
    }

    msg::Assignment assignment(const std::string& id, msg::AssignmentState state, const std::string& op = "op1") const {
        msg::Assignment a;
        a.robot_id("r1");
        a.assignment_id(id);
        a.request_id(request_id);
        a.operator_id(op);
        a.state(state);
        return a;
    }

    void serve(const std::string& id, const std::string& op = "op1") {
        session.on_assignment(assignment(id, msg::ASSIGNMENT_OFFERED, op), t0);
        session.on_assignment(assignment(id, msg::ASSIGNMENT_ACTIVE, op), t0);
        REQUIRE(session.phase() == Phase::served);
    }

    std::vector<Kind> kinds() {
        std::vector<Kind> out;
        for (const auto& e : session.take_events()) out.push_back(e.kind);
        return out;
    }
};

msg::OperatorStatus status(const std::string& op, msg::OperatorState state, const std::string& ended = "",
                           msg::Verdict verdict = msg::VERDICT_NONE) {
    msg::OperatorStatus s;
    s.operator_id(op);
    s.state(state);
    s.last_ended().robot_id("r1");
    s.last_ended().assignment_id(ended);
    s.last_ended().outcome().verdict(verdict);
    return s;
}

msg::EpisodeEvent event(const std::string& op, const std::string& session, msg::EpisodeEventKind kind,
                        msg::Verdict verdict = msg::VERDICT_NONE) {
    msg::EpisodeEvent e;
    e.robot_id("r1");
    e.source_id(op);
    e.assignment_id(session);
    e.kind(kind);
    e.verdict(verdict);
    return e;
}

}  // namespace

TEST_CASE("a robot accepts offers for its live request only, answers every copy, and leaves the queue once served") {
    Robot robot;
    auto out = robot.session.take_outputs();
    REQUIRE(out.requests.size() == 1);
    CHECK(out.requests[0].request_id() == robot.request_id);
    CHECK(out.requests[0].enqueued_ns() == t0);

    auto stale = robot.assignment("a0", msg::ASSIGNMENT_OFFERED);
    stale.request_id("r1-test-0");
    robot.session.on_assignment(stale, t0);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);  // republished
    out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 3);
    CHECK_FALSE(out.acks[0].accepted());
    CHECK(out.acks[1].accepted());
    CHECK(out.acks[2].accepted());
    CHECK(out.acks[1].party() == msg::ACK_FROM_ROBOT);
    CHECK(robot.session.phase() == Phase::offered);

    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);  // republished
    CHECK(robot.kinds() == std::vector<Kind>{Kind::started});
    out = robot.session.take_outputs();
    REQUIRE(out.withdrawals.size() == 1);  // served: out of the queue
    CHECK(robot.session.commands_from("op1", "a1"));
    CHECK_FALSE(robot.session.commands_from("op1", "a0"));
    CHECK_FALSE(robot.session.commands_from("op2", "a1"));
}

// A restarted dispatcher recovers an offer from the durable acknowledgements
// before the robot's request reached it, so its copy names no request.
TEST_CASE("a robot accepts again the offer it holds when a restarted dispatcher sends it without its request") {
    Robot robot;
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    (void)robot.session.take_outputs();
    auto recovered = robot.assignment("a1", msg::ASSIGNMENT_OFFERED);
    recovered.request_id("");
    robot.session.on_assignment(recovered, t0);
    auto other = robot.assignment("a2", msg::ASSIGNMENT_OFFERED);
    other.request_id("");
    robot.session.on_assignment(other, t0);  // not the offer it holds: refused
    const auto out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 2);
    CHECK(out.acks[0].accepted());
    CHECK_FALSE(out.acks[1].accepted());
    CHECK(robot.session.phase() == Phase::offered);
}

TEST_CASE("a session ends once, at whichever of the three messages carrying its end arrives first") {
    const auto ended_once = [](Robot& robot, msg::Verdict expected) {
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 2);  // started, ended
        CHECK(events[1].kind == Kind::ended);
        CHECK(events[1].outcome_known);
        CHECK(events[1].outcome.verdict() == expected);
        CHECK(robot.session.phase() == Phase::idle);
        CHECK_FALSE(robot.session.session().has_value());
    };
    auto released = [](Robot& robot, msg::Verdict verdict) {
        auto a = robot.assignment("a1", msg::ASSIGNMENT_RELEASED);
        a.outcome().verdict(verdict);
        return a;
    };
    SECTION("RELEASED, then the status, then the event") {
        Robot robot;
        robot.serve("a1");
        robot.session.on_assignment(released(robot, msg::VERDICT_FAILURE), t0);
        robot.session.on_operator_status(status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_FAILURE), t0);
        robot.session.on_operator_event(event("op1", "a1", msg::EVENT_VERDICT, msg::VERDICT_FAILURE), t0);
        ended_once(robot, msg::VERDICT_FAILURE);
    }
    SECTION("the event, then RELEASED, then the status") {
        Robot robot;
        robot.serve("a1");
        robot.session.on_operator_event(event("op1", "a1", msg::EVENT_VERDICT, msg::VERDICT_SUCCESS), t0);
        robot.session.on_assignment(released(robot, msg::VERDICT_SUCCESS), t0);
        robot.session.on_operator_status(status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_SUCCESS), t0);
        ended_once(robot, msg::VERDICT_SUCCESS);
    }
    SECTION("the status first, even when the operator is already away") {
        Robot robot;
        robot.serve("a1");
        robot.session.on_operator_status(status("op1", msg::OPERATOR_AWAY, "a1", msg::VERDICT_FALSE_ALARM), t0);
        robot.session.on_operator_event(event("op1", "a1", msg::EVENT_VERDICT, msg::VERDICT_FALSE_ALARM), t0);
        ended_once(robot, msg::VERDICT_FALSE_ALARM);
        CHECK(robot.session.take_outputs().requests.size() == 1);  // the first request only: not lost, ended
    }
    SECTION("a hand-back event") {
        Robot robot;
        robot.serve("a1");
        robot.session.on_operator_event(event("op1", "a1", msg::EVENT_HAND_BACK), t0);
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 2);
        CHECK(events[1].outcome.handed_back());
    }
}

TEST_CASE("messages about another session, another operator or another robot do not end this one") {
    Robot robot;
    robot.serve("a2");
    robot.session.on_operator_event(event("op1", "a1", msg::EVENT_VERDICT, msg::VERDICT_FAILURE),
                                    t0);  // an older session
    robot.session.on_operator_event(event("op2", "a2", msg::EVENT_VERDICT, msg::VERDICT_FAILURE),
                                    t0);  // not its operator
    robot.session.on_operator_event(event("op1", "", msg::EVENT_VERDICT, msg::VERDICT_FAILURE), t0);  // a reviewer's
    robot.session.on_operator_status(status("op2", msg::OPERATOR_OFFLINE), t0);
    robot.session.on_operator_status(status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_FAILURE), t0);
    auto other = robot.assignment("a2", msg::ASSIGNMENT_RELEASED);
    other.robot_id("r2");
    robot.session.on_assignment(other, t0);
    CHECK(robot.kinds() == std::vector<Kind>{Kind::started});
    CHECK(robot.session.phase() == Phase::served);
}

TEST_CASE("a lost operator or a revoked session asks again at the front under a new id, once") {
    SECTION("the operator goes offline") {
        Robot robot;
        robot.serve("a1");
        (void)robot.session.take_outputs();
        robot.session.on_operator_status(status("op1", msg::OPERATOR_OFFLINE), t0);
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_REVOKED), t0);  // the dispatcher agrees
        CHECK(robot.kinds() == std::vector<Kind>{Kind::started, Kind::operator_lost});
        const auto out = robot.session.take_outputs();
        REQUIRE(out.requests.size() == 1);
        CHECK(out.requests[0].reason() == msg::REASON_OPERATOR_LOST);
        CHECK(out.requests[0].request_id() != robot.request_id);
        CHECK(out.requests[0].enqueued_ns() == t0);  // its place in the queue: first asked
        CHECK(robot.session.phase() == Phase::waiting);
        // A late ACTIVE copy of the lost session is not a new one.
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);
        CHECK(robot.session.phase() == Phase::waiting);
    }
    SECTION("the robot gives up a silent operator") {
        Robot robot;
        CHECK_FALSE(robot.session.give_up(t0));
        robot.serve("a1");
        CHECK(robot.session.give_up(t0));
        CHECK(robot.kinds() == std::vector<Kind>{Kind::started, Kind::operator_lost});
        CHECK(robot.session.phase() == Phase::waiting);
    }
}

// A dispatcher activated the session and died before its operator heard of
// it; the operator's offer lapsed. The robot, told the session is active,
// learns from the operator's status that nobody serves it, whatever the
// operator is doing now.
TEST_CASE("a session its operator dropped before it started is asked for again at the front") {
    Robot robot;
    robot.serve("a1");
    (void)robot.session.take_outputs();
    msg::OperatorStatus busy_elsewhere = status("op1", msg::OPERATOR_BUSY);
    busy_elsewhere.robot_id("r2");
    busy_elsewhere.assignment_id("a9");
    robot.session.on_operator_status(busy_elsewhere, t0);
    CHECK(robot.session.phase() == Phase::served);  // could be an ended session's outcome on its way: hold
    busy_elsewhere.last_dropped().robot_id("r1");
    busy_elsewhere.last_dropped().assignment_id("a1");
    robot.session.on_operator_status(busy_elsewhere, t0);
    CHECK(robot.kinds() == std::vector<Kind>{Kind::started, Kind::operator_lost});
    const auto out = robot.session.take_outputs();
    REQUIRE(out.requests.size() == 1);
    CHECK(out.requests[0].reason() == msg::REASON_OPERATOR_LOST);
    CHECK(robot.session.phase() == Phase::waiting);
    robot.session.on_operator_status(busy_elsewhere, t0);  // repeated in every status: asked once
    CHECK(robot.session.take_outputs().requests.empty());
}

// What the robot's durable acknowledgement says is what a restarted
// dispatcher recovers from: the session it is served in is accepted again,
// one it gave up is refused, so the new request is not spent on it.
TEST_CASE("a restarted dispatcher's offer of the session being served is accepted, of one given up refused") {
    Robot robot;
    robot.serve("a1");
    (void)robot.session.take_outputs();
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    auto out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK(out.acks[0].accepted());
    CHECK(robot.session.phase() == Phase::served);

    REQUIRE(robot.session.give_up(t0));
    out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK(out.acks[0].assignment_id() == "a1");
    CHECK_FALSE(out.acks[0].accepted());
    REQUIRE(out.requests.size() == 1);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK_FALSE(out.acks[0].accepted());
    CHECK(robot.session.phase() == Phase::waiting);
}

TEST_CASE("an offer that ends before its start reached the robot is asked for again, unless it ended with a verdict") {
    SECTION("without a verdict: not served") {
        Robot robot;
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_RELEASED), t0);
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 1);
        CHECK(events[0].kind == Kind::requeued);
        CHECK(events[0].request_id != robot.request_id);
        CHECK(robot.session.phase() == Phase::waiting);
    }
    SECTION("with a verdict: served and ended") {
        Robot robot;
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
        robot.session.on_operator_status(status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_SUCCESS), t0);
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);  // late
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 2);  // it was served: started and ended
        CHECK(events[0].kind == Kind::started);
        CHECK(events[1].kind == Kind::ended);
        CHECK(events[1].outcome.verdict() == msg::VERDICT_SUCCESS);
        CHECK(robot.session.phase() == Phase::idle);
        CHECK(robot.session.take_outputs().withdrawals.size() == 1);  // out of the queue
    }
    SECTION("revoked: the dispatcher may have spent the request on it, so asked for again") {
        Robot robot;
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
        robot.session.take_outputs();
        robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_REVOKED), t0);
        CHECK(robot.session.phase() == Phase::waiting);
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 1);
        CHECK(events[0].kind == Kind::requeued);
        CHECK(events[0].request_id != robot.request_id);
        const auto outputs = robot.session.take_outputs();
        REQUIRE(outputs.requests.size() == 1);
        CHECK(outputs.requests[0].reason() == msg::REASON_FLOAT_ALERT);  // its place, not the front
        robot.request_id = events[0].request_id;
        robot.serve("a2", "op2");
        CHECK(robot.session.operator_id() == "op2");
    }
}

TEST_CASE("a takeover that arrives before the session's start is kept for it") {
    Robot robot;
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    robot.session.on_operator_event(event("op1", "a1", msg::EVENT_TAKEOVER_START), t0);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);
    CHECK(robot.session.taken_over());
    CHECK(robot.kinds() == std::vector<Kind>{Kind::started});
    robot.session.on_operator_event(event("op1", "a1", msg::EVENT_TAKEOVER_START), t0);  // a copy
    CHECK(robot.kinds().empty());
}

TEST_CASE("an operator busy with another session ends this one only with its outcome, from whichever message has it") {
    SECTION("the status names this session as the last one ended") {
        Robot robot;
        robot.serve("a1");
        auto busy = status("op1", msg::OPERATOR_BUSY, "a1", msg::VERDICT_FAILURE);
        busy.assignment_id("a9");
        robot.session.on_operator_status(busy, t0);
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 2);
        CHECK(events[1].kind == Kind::ended);
        CHECK(events[1].outcome.verdict() == msg::VERDICT_FAILURE);
    }
    SECTION("it names a later one: the robot holds until RELEASED brings the verdict") {
        Robot robot;
        robot.serve("a1");
        auto busy = status("op1", msg::OPERATOR_BUSY, "a5");
        busy.assignment_id("a9");
        robot.session.on_operator_status(busy, t0);
        CHECK(robot.session.phase() == Phase::served);
        auto released = robot.assignment("a1", msg::ASSIGNMENT_RELEASED);
        released.outcome().verdict(msg::VERDICT_DISCARDED);
        robot.session.on_assignment(released, t0);
        const auto events = robot.session.take_events();
        REQUIRE(events.size() == 2);
        CHECK(events[1].outcome.verdict() == msg::VERDICT_DISCARDED);
    }
}

TEST_CASE("a request withdrawn in the same batch it was made in is only ever written withdrawn") {
    Robot robot;  // its request is not taken yet
    robot.session.withdraw(t0);
    const auto out = robot.session.take_outputs();
    CHECK(out.requests.empty());
    CHECK(out.withdrawals.size() == 1);
}

TEST_CASE("withdrawing takes a waiting or offered request out of the queue and nothing else") {
    Robot robot;
    (void)robot.session.take_outputs();
    robot.session.withdraw(t0);
    CHECK(robot.session.take_outputs().withdrawals.size() == 1);
    CHECK(robot.session.phase() == Phase::idle);
    robot.session.withdraw(t0);
    CHECK(robot.session.take_outputs().withdrawals.empty());
    // An offer for the withdrawn request is refused.
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    const auto out = robot.session.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK_FALSE(out.acks[0].accepted());

    // Withdrawn while it held an accepted offer: the robot's durable answer
    // refuses it now, so no restarted dispatcher recovers it as accepted.
    Robot offered;
    offered.session.on_assignment(offered.assignment("a2", msg::ASSIGNMENT_OFFERED), t0);
    REQUIRE(offered.session.take_outputs().acks.back().accepted());
    offered.session.withdraw(t0);
    const auto withdrawn = offered.session.take_outputs();
    REQUIRE(withdrawn.acks.size() == 1);
    CHECK(withdrawn.acks[0].assignment_id() == "a2");
    CHECK_FALSE(withdrawn.acks[0].accepted());
}

TEST_CASE("a request that waits without an offer is written again every stuck_after, the same request, until offered") {
    Robot robot;
    (void)robot.session.take_outputs();
    const auto stuck = RobotSession::default_stuck_after_ns;
    robot.session.tick(t0 + stuck - 1);
    CHECK(robot.session.take_outputs().requests.empty());
    robot.session.tick(t0 + stuck);
    auto out = robot.session.take_outputs();
    REQUIRE(out.requests.size() == 1);
    CHECK(out.requests[0].request_id() == robot.request_id);  // a duplicate of the live request, not a new one
    CHECK(out.requests[0].enqueued_ns() == t0);               // its place in the queue kept
    CHECK(robot.kinds() == std::vector<Kind>{Kind::re_asked});
    CHECK(robot.session.re_asked() == 1);
    robot.session.tick(t0 + 2 * stuck - 1);
    CHECK(robot.session.take_outputs().requests.empty());
    // An offer is progress; once served nothing is asked again.
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_OFFERED), t0 + 2 * stuck);
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_ACTIVE), t0 + 2 * stuck);
    (void)robot.session.take_outputs();
    robot.session.tick(t0 + 10 * stuck);
    CHECK(robot.session.take_outputs().requests.empty());
    CHECK(robot.session.re_asked() == 1);
    // Asked again under a new id after a long session: its wait starts then.
    robot.session.on_assignment(robot.assignment("a1", msg::ASSIGNMENT_REVOKED), t0 + 10 * stuck);
    REQUIRE(robot.session.phase() == Phase::waiting);
    (void)robot.session.take_outputs();
    robot.session.tick(t0 + 10 * stuck + 1);
    CHECK(robot.session.take_outputs().requests.empty());
    CHECK(robot.session.re_asked() == 1);
}
