// The operator's side of the queue without DDS: offers it accepts, the
// session it serves and the three places its end is told.

#include <catch2/catch.hpp>

#include "armada/fleet/operator_session.hpp"

namespace {

namespace msg = armada::msg;
using armada::fleet::OperatorSession;
using Kind = armada::fleet::OperatorSessionEvent::Kind;

constexpr std::int64_t t0 = 1'000'000'000;

msg::Assignment assignment(const std::string& id, msg::AssignmentState state, const std::string& op = "op1",
                           const std::string& robot = "r1") {
    msg::Assignment a;
    a.robot_id(robot);
    a.assignment_id(id);
    a.operator_id(op);
    a.state(state);
    a.episode().task("pick_place");
    a.episode().episode(4);
    return a;
}

void serve(OperatorSession& s, const std::string& id, const std::string& robot = "r1") {
    s.on_assignment(assignment(id, msg::ASSIGNMENT_OFFERED, "op1", robot), t0);
    s.on_assignment(assignment(id, msg::ASSIGNMENT_ACTIVE, "op1", robot), t0);
    REQUIRE(s.session().has_value());
}

}  // namespace

TEST_CASE("an operator announces itself idle, turns busy before accepting an offer, and refuses a second one") {
    OperatorSession s("op1", {"pick_place"}, t0);
    auto out = s.take_outputs();
    REQUIRE(out.status.has_value());
    CHECK(out.status->state() == msg::OPERATOR_IDLE);
    CHECK(out.status->task_count() == 1);

    s.on_assignment(assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    out = s.take_outputs();
    REQUIRE(out.status.has_value());
    CHECK(out.status->state() == msg::OPERATOR_BUSY);
    CHECK(out.status->assignment_id() == "a1");
    REQUIRE(out.acks.size() == 1);
    CHECK(out.acks[0].accepted());
    CHECK(out.acks[0].party() == msg::ACK_FROM_OPERATOR);

    s.on_assignment(assignment("a2", msg::ASSIGNMENT_OFFERED, "op1", "r2"), t0);
    out = s.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK_FALSE(out.acks[0].accepted());
    CHECK_FALSE(s.session().has_value());  // offered, not active
    s.on_assignment(assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);
    CHECK(s.session()->assignment_id() == "a1");
    const auto events = s.take_events();
    REQUIRE(events.size() == 1);
    CHECK(events[0].kind == Kind::started);
}

TEST_CASE("ending a session tells its outcome in the closing event, naming the session, and in the status") {
    OperatorSession s("op1", {}, t0);
    serve(s, "a1");
    REQUIRE(s.take_over(t0).ok());
    CHECK(s.taken_over());
    REQUIRE(s.release(msg::VERDICT_FAILURE, t0).ok());
    const auto out = s.take_outputs();
    REQUIRE(out.events.size() == 3);  // takeover start, takeover end, verdict
    CHECK(out.events[0].kind() == msg::EVENT_TAKEOVER_START);
    CHECK(out.events[1].kind() == msg::EVENT_TAKEOVER_END);
    CHECK(out.events[2].kind() == msg::EVENT_VERDICT);
    CHECK(out.events[2].verdict() == msg::VERDICT_FAILURE);
    for (const auto& e : out.events) {
        CHECK(e.assignment_id() == "a1");
        CHECK(e.source_id() == "op1");
        CHECK(e.episode().episode() == 4);
    }
    REQUIRE(out.status.has_value());
    CHECK(out.status->state() == msg::OPERATOR_IDLE);
    CHECK(out.status->last_ended().assignment_id() == "a1");
    CHECK(out.status->last_ended().robot_id() == "r1");
    CHECK(out.status->last_ended().outcome().verdict() == msg::VERDICT_FAILURE);
    CHECK_FALSE(s.session().has_value());
    CHECK_FALSE(s.taken_over());
    CHECK(s.sessions_served() == 1);
    CHECK(s.offline(t0).last_ended().assignment_id() == "a1");
    (void)s.take_events();
    s.on_assignment(assignment("a1", msg::ASSIGNMENT_ACTIVE), t0);  // a republished copy of the ended session
    CHECK_FALSE(s.session().has_value());
    CHECK(s.take_events().empty());

    serve(s, "a2");
    REQUIRE(s.hand_back(t0).ok());
    const auto back = s.take_outputs();
    REQUIRE(back.status.has_value());
    CHECK(back.status->last_ended().outcome().handed_back());
    CHECK(back.status->last_ended().outcome().verdict() == msg::VERDICT_NONE);
    CHECK_FALSE(s.release(msg::VERDICT_SUCCESS, t0).ok());  // no session: an error, nothing sent
    CHECK(s.take_outputs().events.empty());
}

TEST_CASE("a session is taken away when the queue revokes it, the robot's assignment moves on or an offer lapses") {
    SECTION("revoked") {
        OperatorSession s("op1", {}, t0);
        serve(s, "a1");
        s.on_assignment(assignment("a1", msg::ASSIGNMENT_REVOKED), t0);
        const auto events = s.take_events();
        REQUIRE(events.size() == 2);
        CHECK(events[1].kind == Kind::ended);
        CHECK(events[1].how == msg::ASSIGNMENT_REVOKED);
        // Taken away, not ended by this operator: its status does not name it as ended.
        const auto out = s.take_outputs();
        REQUIRE(out.status.has_value());
        CHECK(out.status->state() == msg::OPERATOR_IDLE);
        CHECK(out.status->last_ended().assignment_id() == "");
    }
    SECTION("the robot's assignment moved on") {
        OperatorSession s("op1", {}, t0);
        serve(s, "a1");
        s.on_assignment(assignment("a7", msg::ASSIGNMENT_OFFERED, "op2"), t0);
        CHECK_FALSE(s.session().has_value());
        const auto events = s.take_events();
        REQUIRE_FALSE(events.empty());
        CHECK(events.back().how == msg::ASSIGNMENT_REVOKED);
    }
    SECTION("an offer neither republished nor activated lapses, a second after the participant lease") {
        const std::int64_t lapse = OperatorSession::offer_lapse_for(std::chrono::seconds(10));
        CHECK(lapse == 11'000'000'000);
        OperatorSession s("op1", {}, t0, lapse);
        s.on_assignment(assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
        s.tick(t0 + lapse / 2);
        s.on_assignment(assignment("a1", msg::ASSIGNMENT_OFFERED), t0 + lapse / 2);
        s.tick(t0 + lapse);
        CHECK(s.take_outputs().status->state() == msg::OPERATOR_BUSY);  // republished: still held
        s.tick(t0 + 2 * lapse);
        const auto out = s.take_outputs();
        REQUIRE(out.status.has_value());
        CHECK(out.status->state() == msg::OPERATOR_IDLE);
        // It says which offer it dropped, not as ended by it: the robot may
        // have been told the session started, and must ask again.
        CHECK(out.status->last_dropped().assignment_id() == "a1");
        CHECK(out.status->last_dropped().robot_id() == "r1");
        CHECK(out.status->last_ended().assignment_id() == "");
        // Its activation arriving late does not start what the robot was told
        // was dropped, and an offer of it again is refused.
        s.on_assignment(assignment("a1", msg::ASSIGNMENT_ACTIVE), t0 + 2 * lapse);
        CHECK_FALSE(s.session().has_value());
        s.on_assignment(assignment("a1", msg::ASSIGNMENT_OFFERED), t0 + 2 * lapse);
        const auto again = s.take_outputs();
        REQUIRE(again.acks.size() == 1);
        CHECK_FALSE(again.acks[0].accepted());
        CHECK_FALSE(again.status.has_value());  // still idle: nothing changed
        // The drop stays in every later status, whatever the operator does next.
        serve(s, "a2");
        CHECK(s.take_outputs().status->last_dropped().assignment_id() == "a1");
        CHECK(s.offline(t0).last_dropped().assignment_id() == "a1");
    }
}

TEST_CASE("an away operator refuses offers and says so in its status") {
    OperatorSession s("op1", {}, t0);
    s.set_away(true, t0);
    CHECK(s.take_outputs().status->state() == msg::OPERATOR_AWAY);
    s.on_assignment(assignment("a1", msg::ASSIGNMENT_OFFERED), t0);
    const auto out = s.take_outputs();
    REQUIRE(out.acks.size() == 1);
    CHECK_FALSE(out.acks[0].accepted());
}

TEST_CASE("a recovered session without an episode names the episode of the robot's request") {
    OperatorSession s("op1", {}, t0);
    msg::InterventionRequest r;
    r.robot_id("r1");
    r.episode().task("push");
    r.episode().episode(9);
    s.on_request(r);
    auto active = assignment("a1", msg::ASSIGNMENT_ACTIVE);
    active.episode(msg::EpisodeRef{});
    s.on_assignment(active, t0);
    REQUIRE(s.take_over(t0).ok());
    const auto out = s.take_outputs();
    REQUIRE(out.events.size() == 1);
    CHECK(out.events[0].episode().task() == "push");
    CHECK(out.events[0].episode().episode() == 9);
}
