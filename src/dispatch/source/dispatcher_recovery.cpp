// The dispatcher after a restart or a takeover, and beside another one: what
// the durable acknowledgements, operator statuses and other dispatchers'
// assignments say about sessions it does not hold.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "armada/dispatch/dispatcher.hpp"
#include "dispatcher_constants.hpp"

namespace armada::dispatch {

// An operator released a session this dispatcher does not hold (its
// predecessor died before publishing the release): the robot still waits
// for it, so release it here, once.
void Dispatcher::release_orphan(const msg::OperatorStatus& s, std::int64_t now) {
    const std::string robot = s.last_ended().robot_id().to_string();
    const std::string assignment_id = s.last_ended().assignment_id().to_string();
    if (robot.empty() || assignment_id.empty() || current_.contains(robot) || ended_ids_.contains(assignment_id)) {
        return;
    }
    const auto robot_ack = acks_.find({robot, robot_party});
    if (robot_ack == acks_.end() || !robot_ack->second.accepted() ||
        robot_ack->second.assignment_id() != assignment_id) {
        return;
    }
    ended_ids_.insert(assignment_id);
    Current cur;
    cur.assignment.robot_id(robot);
    cur.assignment.assignment_id(assignment_id);
    cur.assignment.operator_id(s.operator_id());
    cur.assignment.outcome(s.last_ended().outcome());
    publish(cur, msg::ASSIGNMENT_RELEASED, now);
    spdlog::info("assignment {} (robot '{}') released by operator '{}' while no dispatcher held it", assignment_id,
                 robot, s.operator_id().to_string());
}

void Dispatcher::on_assignment(const msg::Assignment& a, std::int64_t now) {
    if (a.dispatcher_id() == options_.dispatcher_id) {
        return;  // our own, echoed
    }
    const std::string robot = a.robot_id().to_string();
    auto cur = current_.find(robot);
    switch (a.state()) {
        case msg::ASSIGNMENT_OFFERED:
        case msg::ASSIGNMENT_ACTIVE: {
            Current adopted;
            adopted.assignment = a;
            adopted.offered_ns = now;
            adopted.published_ns = now;
            const auto robot_ack = acks_.find({robot, robot_party});
            const auto operator_ack = acks_.find({robot, operator_party});
            adopted.robot_ack = robot_ack != acks_.end() && robot_ack->second.assignment_id() == a.assignment_id() &&
                                robot_ack->second.accepted();
            adopted.operator_ack = operator_ack != acks_.end() &&
                                   operator_ack->second.assignment_id() == a.assignment_id() &&
                                   operator_ack->second.accepted();
            if (cur != current_.end() && cur->second.assignment.assignment_id() != a.assignment_id()) {
                ended_ids_.insert(cur->second.assignment.assignment_id().to_string());  // superseded
            }
            current_[robot] = adopted;
            if (a.state() == msg::ASSIGNMENT_ACTIVE) {
                waiting_.erase(robot);
                remember_served(robot, a.request_id().to_string());
            }
            break;
        }
        case msg::ASSIGNMENT_RELEASED: remember_served(robot, a.request_id().to_string()); [[fallthrough]];
        case msg::ASSIGNMENT_REVOKED:
            ended_ids_.insert(a.assignment_id().to_string());  // another dispatcher ended it: never recovered
            if (cur != current_.end() && cur->second.assignment.assignment_id() == a.assignment_id()) {
                current_.erase(cur);
            }
            break;
    }
}

void Dispatcher::set_deciding(bool deciding, std::int64_t now) {
    deciding_ = deciding;
    if (deciding_) {
        recover(now);
    }
}

// After a restart (or a takeover): what the durable acknowledgements and
// operator statuses say about assignments this dispatcher does not hold.
// Both sides accepted: active (activated now if the robot still waits).
// Only the operator accepted: offered again. Anything else an operator is
// busy with lapses on the operator's side. Recovered only once the robot's
// request (live or withdrawn) is known: the assignment names it. Durable samples arrive in any
// order and discovery may take longer than the collection time, so this runs
// on every tick while deciding, not once: an operator's status that arrives
// late still recovers its session before the operator's offer lapses.
void Dispatcher::recover(std::int64_t now) {
    for (const auto& [id, view] : operators_) {
        const msg::OperatorStatus& s = view.status;
        const std::string assignment_id = s.assignment_id().to_string();
        const std::string robot = s.robot_id().to_string();
        if (!view.alive || s.state() != msg::OPERATOR_BUSY || assignment_id.empty() || current_.contains(robot) ||
            ended_ids_.contains(assignment_id)) {
            continue;
        }
        const auto accepted = [&](int party, const std::string& sender) {
            const auto found = acks_.find({robot, party});
            return found != acks_.end() && found->second.accepted() && found->second.assignment_id() == assignment_id &&
                   (sender.empty() || found->second.sender_id() == sender);
        };
        // The robot's request names the session; it may arrive after the
        // operator's side (discovery slower than the collection time).
        const msg::InterventionRequest* request = nullptr;
        if (auto live = waiting_.find(robot); live != waiting_.end()) {
            request = &live->second.request;
        } else if (auto served = withdrawn_.find(robot); served != withdrawn_.end()) {
            request = &served->second;
        }
        if (!accepted(operator_party, id) || request == nullptr) {
            continue;
        }
        Current cur;
        cur.assignment.robot_id(robot);
        cur.assignment.assignment_id(assignment_id);
        cur.assignment.operator_id(id);
        cur.assignment.assigned_ns(now);
        cur.robot_ack = accepted(robot_party, "");
        cur.operator_ack = true;
        cur.offered_ns = now;
        cur.assignment.request_id(request->request_id());
        cur.assignment.episode(request->episode());
        current_[robot] = cur;
        spdlog::info("recovered assignment {}: robot '{}' with operator '{}' ({})", assignment_id, robot, id,
                     cur.robot_ack ? "both accepted" : "the robot's answer is due");
        if (!cur.robot_ack) {
            publish(current_.at(robot), msg::ASSIGNMENT_OFFERED, now);
        } else if (waiting_.contains(robot)) {
            activate(robot, now);  // the activation was lost with the last dispatcher
        } else {
            publish(current_.at(robot), msg::ASSIGNMENT_ACTIVE, now);
        }
    }
}

}  // namespace armada::dispatch
