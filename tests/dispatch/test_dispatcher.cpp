// The dispatcher's decisions without DDS: each priority policy's order, an
// operator only gets tasks it serves, and a refused offer goes elsewhere.

#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "armada/common/recent_set.hpp"
#include "armada/dispatch/dispatcher.hpp"

namespace {

namespace ad = armada::dispatch;
namespace msg = armada::msg;

constexpr std::int64_t second = 1'000'000'000;

msg::InterventionRequest request(const std::string& robot, std::int64_t enqueued, double index,
                                 msg::RequestReason reason = msg::REASON_FLOAT_ALERT,
                                 const std::string& task = "pick") {
    msg::InterventionRequest r;
    r.robot_id(robot);
    r.request_id(fmt::format("{}-1", robot));
    r.episode().task(task);
    r.reason(reason);
    r.index(index);
    r.threshold(1.0);
    r.enqueued_ns(enqueued);
    return r;
}

msg::OperatorStatus idle(const std::string& id, const std::vector<std::string>& tasks = {}) {
    msg::OperatorStatus s;
    s.operator_id(id);
    s.state(msg::OPERATOR_IDLE);
    s.task_count(static_cast<std::uint16_t>(tasks.size()));
    for (std::size_t i = 0; i < tasks.size(); ++i) {
        s.tasks()[i].name(tasks[i]);
    }
    return s;
}

// The robot offered first when one operator is free.
std::string first_offer(const std::string& policy, const std::vector<msg::InterventionRequest>& requests,
                        std::int64_t now) {
    ad::DispatcherOptions options;
    options.policy = armada::config::parse_choice(armada::config::dispatch_policies, policy).value();
    options.instance = "test";
    options.ageing_per_s = 1.0;
    ad::Dispatcher d(options);
    for (const auto& r : requests) {
        d.on_request(r, now);
    }
    d.on_operator_status(idle("op"), now);
    d.set_deciding(true, now);
    d.tick(now);
    const auto out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].state() == msg::ASSIGNMENT_OFFERED);
    return out[0].robot_id().to_string();
}

}  // namespace

TEST_CASE("each priority policy serves the request it should first") {
    const std::int64_t now = 100 * second;
    const std::vector<msg::InterventionRequest> requests{
        request("old_low", 10 * second, 1.1), request("new_high", 90 * second, 3.0),
        request("help", 95 * second, 0.0, msg::REASON_MANUAL_HELP),
        request("stuck", 99 * second, 0.0, msg::REASON_EPISODE_TIMEOUT)};
    CHECK(first_offer("fifo", requests, now) == "old_low");
    CHECK(first_offer("margin", requests, now) == "new_high");
    // Ageing at 1 per second: 90 s of waiting outweighs a margin of 1.9.
    CHECK(first_offer("ageing", requests, now) == "old_low");
    CHECK(first_offer("fleet_dagger", requests, now) == "stuck");
    // A robot whose operator was lost goes first in every policy.
    auto lost = requests;
    lost.push_back(request("lost", 99 * second, 0.0, msg::REASON_OPERATOR_LOST));
    for (const char* policy : {"fifo", "margin", "ageing", "fleet_dagger"}) {
        INFO(policy);
        CHECK(first_offer(policy, lost, now) == "lost");
    }
}

TEST_CASE("an operator is offered only tasks it serves, and a refusal holds when the robot asks again") {
    ad::DispatcherOptions options;
    options.instance = "test";
    ad::Dispatcher d(options);
    const std::int64_t now = 10 * second;
    d.on_request(request("r1", now, 1.5, msg::REASON_FLOAT_ALERT, "push"), now);
    d.on_operator_status(idle("pick_only", {"pick"}), now);
    d.set_deciding(true, now);
    d.tick(now);
    CHECK(d.take_outputs().empty());
    d.on_operator_status(idle("anyone"), now);
    d.tick(now);
    auto out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].operator_id() == "anyone");
    msg::AssignmentAck refusal;
    refusal.robot_id("r1");
    refusal.party(msg::ACK_FROM_OPERATOR);
    refusal.assignment_id(out[0].assignment_id());
    refusal.sender_id("anyone");
    refusal.accepted(false);
    d.on_ack(refusal, now);
    out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].state() == msg::ASSIGNMENT_REVOKED);
    // The robot asks again under a new id (it cannot know whether the offer
    // was spent); the refusal still counts for the new request.
    auto again = request("r1", now, 1.5, msg::REASON_OPERATOR_LOST, "push");
    again.request_id("r1-2");
    d.on_request(again, now);
    d.tick(now);
    CHECK(d.take_outputs().empty());
    d.on_operator_status(idle("other"), now);
    d.tick(now);
    out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].operator_id() == "other");  // not the one who refused
    CHECK(d.status(now).reassignments() == 1);
}

namespace {

msg::AssignmentAck accepted(const std::string& robot, msg::AckParty party, const std::string& sender,
                            const std::string& assignment_id) {
    msg::AssignmentAck a;
    a.robot_id(robot);
    a.party(party);
    a.assignment_id(assignment_id);
    a.sender_id(sender);
    a.accepted(true);
    return a;
}

msg::OperatorStatus busy(const std::string& id, const std::string& robot, const std::string& assignment_id) {
    msg::OperatorStatus s = idle(id);
    s.state(msg::OPERATOR_BUSY);
    s.robot_id(robot);
    s.assignment_id(assignment_id);
    return s;
}

}  // namespace

// A session made active by a dispatcher that died before the operator heard
// of it: the robot is served, the operator still holds the offer. The
// restarted dispatcher must recover it even when the operator's durable
// status arrives after it has started deciding (slow discovery on a loaded
// host), or the robot waits for ever.
TEST_CASE(
    "a restarted dispatcher recovers a session from a late operator status, and revokes it once the operator dropped "
    "it") {
    ad::DispatcherOptions options;
    options.instance = "restarted";
    ad::Dispatcher d(options);
    const std::int64_t now = 10 * second;
    d.on_ack(accepted("r1", msg::ACK_FROM_ROBOT, "r1", "dead-3"), now);
    d.on_ack(accepted("r1", msg::ACK_FROM_OPERATOR, "op", "dead-3"), now);
    auto served = request("r1", now - second, 2.0);
    served.withdrawn(true);
    d.on_request_withdrawn(served, now);
    d.set_deciding(true, now);
    d.tick(now);
    CHECK(d.take_outputs().empty());  // nobody has said yet that the session exists

    d.on_operator_status(busy("op", "r1", "dead-3"), now + second);
    d.tick(now + second);
    auto out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].assignment_id() == "dead-3");
    CHECK(out[0].state() == msg::ASSIGNMENT_ACTIVE);  // the robot is not waiting: its session goes on
    CHECK(out[0].operator_id() == "op");
    CHECK(out[0].request_id() == "r1-1");

    // The operator's offer lapsed before this activation reached it (the dead
    // dispatcher still owned the instance): it says so, and the session is revoked.
    msg::OperatorStatus dropped = idle("op");
    dropped.last_dropped().robot_id("r1");
    dropped.last_dropped().assignment_id("dead-3");
    d.on_operator_status(dropped, now + 2 * second);
    out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].state() == msg::ASSIGNMENT_REVOKED);
    // Revoked here once, it is never recovered again from a late status.
    d.on_operator_status(busy("op", "r1", "dead-3"), now + 3 * second);
    d.tick(now + 3 * second);
    for (const auto& a : d.take_outputs()) {
        CHECK_FALSE((a.assignment_id() == "dead-3" && a.state() != msg::ASSIGNMENT_REVOKED));
    }
}

// The robots' process is discovered after the collection time: the
// operator's side of a session arrives first, the robot's durable answer and
// its request (not yet withdrawn: the robot held only the offer) after, in
// either order. The session is recovered once the request is known, and
// names it: that request is served, not queued again or taken for a new one.
TEST_CASE("a session whose robot's request arrives late is recovered naming that request, which leaves the queue") {
    ad::DispatcherOptions options;
    options.instance = "restarted";
    ad::Dispatcher d(options);
    const std::int64_t now = 10 * second;
    d.on_ack(accepted("r1", msg::ACK_FROM_OPERATOR, "op", "dead-3"), now);
    d.on_operator_status(busy("op", "r1", "dead-3"), now);
    d.set_deciding(true, now);
    d.tick(now);
    CHECK(d.take_outputs().empty());  // which request it serves is not known yet

    SECTION("the robot's answer first, then its request") {
        d.on_ack(accepted("r1", msg::ACK_FROM_ROBOT, "r1", "dead-3"), now + second);
        d.on_request(request("r1", now - second, 2.0), now + second);
    }
    SECTION("its request first, then its answer") {
        d.on_request(request("r1", now - second, 2.0), now + second);
        d.tick(now + second);
        const auto out = d.take_outputs();
        REQUIRE(out.size() == 1);
        CHECK(out[0].state() == msg::ASSIGNMENT_OFFERED);
        CHECK(out[0].request_id() == "r1-1");
        d.on_ack(accepted("r1", msg::ACK_FROM_ROBOT, "r1", "dead-3"), now + second);
    }
    d.tick(now + second);
    auto out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].assignment_id() == "dead-3");
    CHECK(out[0].state() == msg::ASSIGNMENT_ACTIVE);
    CHECK(out[0].request_id() == "r1-1");
    d.on_request(request("r1", now - second, 2.0), now + 2 * second);  // replayed again
    d.tick(now + 2 * second);
    for (const auto& a : d.take_outputs()) {
        CHECK(a.state() != msg::ASSIGNMENT_REVOKED);
    }
    const auto status = d.status(now + 2 * second);
    CHECK(status.queue_length() == 0);
    CHECK(status.reassignments() == 0);
    CHECK(status.active() == 1);
}

// A standby (or a dispatcher beside another) mirrors the other's
// assignments: one the other ended is never brought back from an operator
// status still naming it as busy.
TEST_CASE("an assignment another dispatcher released is never recovered from a stale busy status") {
    ad::DispatcherOptions options;
    options.instance = "standby";
    options.dispatcher_id = "standby";
    ad::Dispatcher d(options);
    const std::int64_t now = 10 * second;
    d.on_ack(accepted("r1", msg::ACK_FROM_ROBOT, "r1", "primary-7"), now);
    d.on_ack(accepted("r1", msg::ACK_FROM_OPERATOR, "op", "primary-7"), now);
    msg::Assignment released;
    released.robot_id("r1");
    released.assignment_id("primary-7");
    released.operator_id("op");
    released.dispatcher_id("primary");
    released.state(msg::ASSIGNMENT_RELEASED);
    d.on_assignment(released, now);
    d.on_operator_status(busy("op", "r1", "primary-7"), now);  // sent before the operator ended it
    d.set_deciding(true, now + second);                        // the primary is gone
    d.tick(now + second);
    for (const auto& a : d.take_outputs()) {
        CHECK(a.assignment_id() != "primary-7");
    }
    CHECK(d.status(now + second).queue_length() == 0);
}

namespace {

std::string offered_to(const std::vector<msg::Assignment>& out, const std::string& robot) {
    for (const auto& a : out) {
        if (a.robot_id() == robot && a.state() == msg::ASSIGNMENT_OFFERED) return a.operator_id().to_string();
    }
    return "";
}

}  // namespace

TEST_CASE("the operator idle longest is offered first: not a newcomer, nor one that let an offer time out") {
    ad::DispatcherOptions options;
    options.instance = "test";
    ad::Dispatcher d(options);
    d.set_deciding(true, 0);
    SECTION("a newcomer goes after an operator idle since before it came") {
        d.on_operator_status(idle("z_veteran"), 10 * second);
        d.on_operator_status(idle("a_newcomer"), 20 * second);
        d.on_request(request("r1", 30 * second, 1.5), 30 * second);
        d.tick(30 * second);
        CHECK(offered_to(d.take_outputs(), "r1") == "z_veteran");
    }
    SECTION("an operator that does not answer goes to the back of the line") {
        d.on_operator_status(idle("a_silent"), 10 * second);
        d.on_operator_status(idle("b"), 11 * second);
        d.on_operator_status(idle("c"), 12 * second);
        d.on_request(request("r1", 13 * second, 1.5), 13 * second);
        d.tick(13 * second);
        REQUIRE(offered_to(d.take_outputs(), "r1") == "a_silent");
        const std::int64_t expired = 13 * second + options.ack_timeout_ns + 1;
        d.tick(expired);
        CHECK(offered_to(d.take_outputs(), "r1") == "b");  // the request goes on to the next
        d.on_request(request("r2", expired, 1.5), expired);
        d.tick(expired + second);
        CHECK(offered_to(d.take_outputs(), "r2") == "c");  // idle since 12 s; the silent one only since the timeout
    }
}

TEST_CASE("the set of ended sessions keeps the newest ones only, so a dispatcher running for months stays small") {
    armada::RecentSet ended(3);
    for (const char* id : {"a", "b", "c", "b", "d"}) ended.insert(id);
    CHECK(ended.size() == 3);
    CHECK_FALSE(ended.contains("a"));  // the oldest went first; "b" again changed nothing
    for (const char* id : {"b", "c", "d"}) CHECK(ended.contains(id));
}
