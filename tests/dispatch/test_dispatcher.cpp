// The dispatcher's decisions without DDS: each priority policy's order, an
// operator only gets tasks it serves, and a refused offer goes elsewhere.

#include <catch2/catch.hpp>

#include <fmt/format.h>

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

TEST_CASE("an operator is offered only tasks it serves, and a refusal goes to another operator") {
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
    d.on_operator_status(idle("other"), now);
    d.tick(now);
    out = d.take_outputs();
    REQUIRE(out.size() == 1);
    CHECK(out[0].operator_id() == "other");  // not the one who refused
    CHECK(d.status(now).reassignments() == 1);
}
