#include "armada/dispatch/dispatcher.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armada/common/statistics.hpp"
#include "dispatcher_constants.hpp"

namespace armada::dispatch {

Dispatcher::Dispatcher(DispatcherOptions options)
    : options_(std::move(options)), policy_(make_policy(options_.policy, options_.ageing_per_s)) {}

bool Dispatcher::admissible(const msg::InterventionRequest& r, std::string& why) const {
    if (r.robot_id().size() == 0) {
        why = "empty robot_id";
    } else if (r.request_id().size() == 0) {
        why = "empty request_id";
    } else if (r.episode().task().size() == 0) {
        why = "empty task";
    } else if (!options_.robots.empty() && !options_.robots.contains(r.robot_id().to_string())) {
        why = "robot not served by this dispatcher ('robots')";
    } else if (!options_.tasks.empty() && !options_.tasks.contains(r.episode().task().to_string())) {
        why = fmt::format("task '{}' not served by this dispatcher ('tasks')", r.episode().task().to_string());
    } else if (r.enqueued_ns() <= 0) {
        why = "no enqueued_ns";
    } else if (!std::isfinite(r.index()) || !std::isfinite(r.threshold())) {
        why = "index or threshold not finite";
    } else {
        return true;
    }
    return false;
}

void Dispatcher::reject(const std::string& robot_id, const std::string& why) {
    ++rejected_;
    if (rejected_logged_.insert(robot_id + "|" + why).second) {
        spdlog::warn(
            "rejected an intervention request from robot '{}': {}; further such requests "
            "are counted (DispatchStatus.rejected_requests), not logged",
            robot_id, why);
    }
}

void Dispatcher::remember_served(const std::string& robot_id, const std::string& request_id) {
    auto& ids = served_[robot_id];
    if (std::find(ids.begin(), ids.end(), request_id) == ids.end()) {
        ids.push_back(request_id);
        while (ids.size() > served_ids_kept) {
            ids.pop_front();
        }
    }
}

bool Dispatcher::was_served(const std::string& robot_id, const std::string& request_id) const {
    const auto found = served_.find(robot_id);
    return found != served_.end() &&
           std::find(found->second.begin(), found->second.end(), request_id) != found->second.end();
}

void Dispatcher::on_request(const msg::InterventionRequest& r, std::int64_t now) {
    const std::string robot = r.robot_id().to_string();
    std::string why;
    if (!admissible(r, why)) {
        reject(robot, why);
        return;
    }
    const std::string id = r.request_id().to_string();
    if (was_served(robot, id)) {
        return;  // a replay of a request already served (durable history)
    }
    if (auto cur = current_.find(robot); cur != current_.end()) {
        if (cur->second.assignment.request_id() == id) {
            return;  // the request being served or offered, again
        }
        if (cur->second.assignment.state() == msg::ASSIGNMENT_ACTIVE) {
            spdlog::warn("robot '{}' asks again ({}) while assignment {} is active: revoking it", robot, id,
                         cur->second.assignment.assignment_id().to_string());
        }
        revoke(robot, fmt::format("robot '{}' replaced its request with {}", robot, id), now);
    }
    if (auto waiting = waiting_.find(robot); waiting != waiting_.end() && waiting->second.request.request_id() == id) {
        return;  // duplicate
    }
    Waiting entry;
    if (auto replaced = waiting_.find(robot); replaced != waiting_.end()) {
        entry.refused_by = std::move(replaced->second.refused_by);  // a refusal still counts for the new request
    }
    entry.request = r;
    entry.seen_ns = now;
    entry.front = r.reason() == msg::REASON_OPERATOR_LOST;
    waiting_[robot] = std::move(entry);
    spdlog::info("request {} from robot '{}' queued ({} waiting)", id, robot, queue_length());
}

void Dispatcher::on_request_withdrawn(const msg::InterventionRequest& r, std::int64_t now) {
    std::string why;
    if (admissible(r, why)) {
        withdrawn_[r.robot_id().to_string()] = r;
    }
    on_request_gone(r.robot_id().to_string(), now);
}

void Dispatcher::on_request_gone(const std::string& robot_id, std::int64_t now) {
    if (waiting_.erase(robot_id) == 0) {
        return;
    }
    if (auto cur = current_.find(robot_id);
        cur != current_.end() && cur->second.assignment.state() == msg::ASSIGNMENT_OFFERED) {
        revoke(robot_id, "the robot cancelled its request", now);
    }
}

void Dispatcher::on_operator_status(const msg::OperatorStatus& s, std::int64_t now) {
    const std::string id = s.operator_id().to_string();
    if (id.empty()) {
        return;
    }
    const auto [found, first_seen] = operators_.try_emplace(id);
    OperatorView& view = found->second;
    // A newcomer is idle from now, not since time 0: it does not go before operators waiting longer.
    const bool was_idle = !first_seen && view.alive && view.status.state() == msg::OPERATOR_IDLE;
    view.status = s;
    view.alive = true;
    if (s.state() == msg::OPERATOR_IDLE && !was_idle) {
        view.idle_since_ns = now;
    }
    for (auto it = current_.begin(); it != current_.end();) {
        const auto& a = it->second.assignment;
        const std::string robot = it->first;
        ++it;  // release/revoke erase the entry
        if (a.operator_id() != id) {
            continue;
        }
        // The operator names the session it ended in any state (it may be away or busy again already).
        if (a.state() == msg::ASSIGNMENT_ACTIVE && s.last_ended().assignment_id() == a.assignment_id()) {
            release(robot, s.last_ended().outcome(), now);
        } else if (s.last_dropped().assignment_id() == a.assignment_id()) {
            revoke(robot, fmt::format("operator '{}' dropped it before it started", id), now);
        } else if (s.state() == msg::OPERATOR_AWAY || s.state() == msg::OPERATOR_OFFLINE) {
            operator_unavailable(id, "went away", now);
            break;
        }
    }
}

void Dispatcher::on_operator_gone(const std::string& operator_id, std::int64_t now) {
    auto found = operators_.find(operator_id);
    if (found == operators_.end() || !found->second.alive) {
        return;
    }
    found->second.alive = false;
    spdlog::warn("operator '{}' lost (liveliness)", operator_id);
    operator_unavailable(operator_id, "lost", now);
}

void Dispatcher::on_operator_restarted(const std::string& operator_id, std::int64_t now) {
    spdlog::info("operator '{}' restarted: the sessions of its earlier process end", operator_id);
    operator_unavailable(operator_id, "restarted", now);
}

void Dispatcher::operator_unavailable(const std::string& operator_id, const std::string& why, std::int64_t now) {
    std::vector<std::string> robots;
    for (const auto& [robot, cur] : current_) {
        if (cur.assignment.operator_id() == operator_id) {
            robots.push_back(robot);
        }
    }
    for (const auto& robot : robots) {
        // An active session ends: the robot holds and asks again, at the front.
        revoke(robot, fmt::format("operator '{}' {}", operator_id, why), now);
    }
}

void Dispatcher::on_ack(const msg::AssignmentAck& ack, std::int64_t now) {
    const std::string robot = ack.robot_id().to_string();
    acks_[{robot, static_cast<int>(ack.party())}] = ack;
    auto cur = current_.find(robot);
    if (cur == current_.end() || cur->second.assignment.assignment_id() != ack.assignment_id() ||
        cur->second.assignment.state() != msg::ASSIGNMENT_OFFERED) {
        return;  // stale, or for an assignment this dispatcher does not hold
    }
    const bool from_robot = ack.party() == msg::ACK_FROM_ROBOT;
    if (!from_robot && ack.sender_id() != cur->second.assignment.operator_id()) {
        return;  // only the operator offered may accept
    }
    if (!ack.accepted()) {
        if (!from_robot) {
            if (auto w = waiting_.find(robot); w != waiting_.end()) {
                w->second.refused_by[ack.sender_id().to_string()] = now + options_.ack_timeout_ns;
            }
        }
        revoke(robot, fmt::format("refused by the {}", from_robot ? "robot" : "operator"), now);
        return;
    }
    (from_robot ? cur->second.robot_ack : cur->second.operator_ack) = true;
    if (cur->second.robot_ack && cur->second.operator_ack) {
        activate(robot, now);
    }
}

void Dispatcher::activate(const std::string& robot, std::int64_t now) {
    Current& cur = current_.at(robot);
    publish(cur, msg::ASSIGNMENT_ACTIVE, now);
    ++served_count_;
    if (auto w = waiting_.find(robot); w != waiting_.end()) {
        const auto wait_ms = static_cast<float>(std::max<std::int64_t>(0, now - w->second.request.enqueued_ns()) / 1e6);
        waits_ms_.add(wait_ms);
        waiting_.erase(w);
    }
    remember_served(robot, cur.assignment.request_id().to_string());
    spdlog::info("assignment {} active: robot '{}' with operator '{}'", cur.assignment.assignment_id().to_string(),
                 robot, cur.assignment.operator_id().to_string());
}

void Dispatcher::release(const std::string& robot, const msg::SessionOutcome& outcome, std::int64_t now) {
    Current& cur = current_.at(robot);
    cur.assignment.outcome(outcome);
    ended_ids_.insert(cur.assignment.assignment_id().to_string());
    publish(cur, msg::ASSIGNMENT_RELEASED, now);
    spdlog::info("assignment {} released by operator '{}'", cur.assignment.assignment_id().to_string(),
                 cur.assignment.operator_id().to_string());
    current_.erase(robot);
}

void Dispatcher::revoke(const std::string& robot, const std::string& why, std::int64_t now) {
    auto cur = current_.find(robot);
    if (cur == current_.end()) {
        return;
    }
    publish(cur->second, msg::ASSIGNMENT_REVOKED, now);
    ended_ids_.insert(cur->second.assignment.assignment_id().to_string());
    ++reassignments_;
    spdlog::info("assignment {} for robot '{}' revoked: {}", cur->second.assignment.assignment_id().to_string(), robot,
                 why);
    current_.erase(cur);
}

void Dispatcher::publish(Current& current, msg::AssignmentState state, std::int64_t now) {
    current.assignment.state(state);
    current.assignment.dispatcher_id(options_.dispatcher_id);
    current.assignment.stamp_ns(now);
    current.published_ns = now;
    outputs_.push_back(current.assignment);
    if (state == msg::ASSIGNMENT_RELEASED || state == msg::ASSIGNMENT_REVOKED) {
        // Repeated for a while: a reader still counting a dead dispatcher as
        // the owner (until its participant lease ends) drops the first copy.
        const auto repeats = (options_.ending_for_ns + options_.republish_ns - 1) / options_.republish_ns;
        ending_[current.assignment.robot_id().to_string()] = {current,
                                                              static_cast<int>(std::max<std::int64_t>(repeats, 1))};
    }
}

bool Dispatcher::serves(const OperatorView& op, const std::string& task) const {
    const auto count = std::min<std::size_t>(op.status.task_count(), msg::OPERATOR_TASKS_MAX);
    if (count == 0) {
        return true;
    }
    for (std::size_t i = 0; i < count; ++i) {
        if (op.status.tasks()[i].name() == task) {
            return true;
        }
    }
    return false;
}

bool Dispatcher::idle(const std::string& operator_id) const {
    const auto found = operators_.find(operator_id);
    if (found == operators_.end() || !found->second.alive || found->second.status.state() != msg::OPERATOR_IDLE) {
        return false;
    }
    return std::none_of(current_.begin(), current_.end(),
                        [&](const auto& entry) { return entry.second.assignment.operator_id() == operator_id; });
}

void Dispatcher::offer(Waiting& waiting, const std::string& operator_id, std::int64_t now) {
    const std::string robot = waiting.request.robot_id().to_string();
    Current cur;
    cur.assignment.robot_id(robot);
    cur.assignment.assignment_id(fmt::format("{}-{}", options_.instance, ++counter_));
    cur.assignment.request_id(waiting.request.request_id());
    cur.assignment.episode(waiting.request.episode());
    cur.assignment.operator_id(operator_id);
    cur.assignment.assigned_ns(now);
    cur.offered_ns = now;
    current_[robot] = cur;
    ending_.erase(robot);
    publish(current_.at(robot), msg::ASSIGNMENT_OFFERED, now);
}

void Dispatcher::tick(std::int64_t now) {
    // Offers nobody answered in time go back to the queue.
    std::vector<std::string> expired;
    for (const auto& [robot, cur] : current_) {
        if (deciding_ && cur.assignment.state() == msg::ASSIGNMENT_OFFERED &&
            now - cur.offered_ns > options_.ack_timeout_ns) {
            expired.push_back(robot);
        }
    }
    for (const auto& robot : expired) {
        const std::string op = current_.at(robot).assignment.operator_id().to_string();
        if (!current_.at(robot).operator_ack) {
            if (auto w = waiting_.find(robot); w != waiting_.end()) {
                w->second.refused_by[op] = now + options_.ack_timeout_ns;
            }
            // An operator that does not answer (offers not reaching it, its console hung) goes to the back of
            // the idle line, or every next request would wait out the timeout with it first.
            if (auto o = operators_.find(op); o != operators_.end()) {
                o->second.idle_since_ns = now;
            }
        }
        revoke(robot, "not acknowledged in time", now);
    }
    // Live assignments again, within the topic's deadline; a standby mirrors.
    for (auto& [robot, cur] : current_) {
        if (now - cur.published_ns >= options_.republish_ns) {
            publish(cur, cur.assignment.state(), now);
        }
    }
    // Durable statuses and acks replay in any order: look again every tick.
    for (const auto& [id, view] : operators_) {
        if (view.alive) {
            release_orphan(view.status, now);
        }
    }
    for (auto it = ending_.begin(); it != ending_.end();) {
        auto& [cur, repeats] = it->second;
        if (current_.contains(it->first) || repeats <= 0) {
            it = ending_.erase(it);
            continue;
        }
        if (now - cur.published_ns >= options_.republish_ns) {
            --repeats;
            cur.published_ns = now;
            cur.assignment.stamp_ns(now);
            outputs_.push_back(cur.assignment);
        }
        ++it;
    }
    if (!deciding_) {
        return;
    }
    recover(now);
    std::vector<Waiting*> queue;
    for (auto& [robot, w] : waiting_) {
        if (!current_.contains(robot)) {
            queue.push_back(&w);
        }
    }
    std::sort(queue.begin(), queue.end(), [&](const Waiting* a, const Waiting* b) {
        if (a->front != b->front) {
            return a->front;
        }
        return policy_->key(*a, now) < policy_->key(*b, now);
    });
    std::vector<std::string> free_ids;
    for (const auto& [id, view] : operators_) {
        if (idle(id)) {
            free_ids.push_back(id);
        }
    }
    // The operator idle longest first.
    std::sort(free_ids.begin(), free_ids.end(), [&](const std::string& a, const std::string& b) {
        return operators_.at(a).idle_since_ns < operators_.at(b).idle_since_ns;
    });
    for (Waiting* w : queue) {
        const std::string task = w->request.episode().task().to_string();
        for (auto it = free_ids.begin(); it != free_ids.end(); ++it) {
            const auto refused = w->refused_by.find(*it);
            if (refused != w->refused_by.end() && refused->second > now) {
                continue;
            }
            if (!serves(operators_.at(*it), task)) {
                continue;
            }
            offer(*w, *it, now);
            free_ids.erase(it);
            break;
        }
        if (free_ids.empty()) {
            break;
        }
    }
}

std::vector<msg::Assignment> Dispatcher::take_outputs() {
    std::vector<msg::Assignment> out;
    out.swap(outputs_);
    return out;
}

std::size_t Dispatcher::queue_length() const {
    return static_cast<std::size_t>(
        std::count_if(waiting_.begin(), waiting_.end(), [&](const auto& e) { return !current_.contains(e.first); }));
}

msg::DispatchStatus Dispatcher::status(std::int64_t now) const {
    msg::DispatchStatus s;
    s.dispatcher_id(options_.dispatcher_id);
    s.role(deciding_ ? msg::DISPATCHER_ACTIVE : msg::DISPATCHER_STANDBY);
    s.policy(std::string(policy_->name()));
    s.queue_length(static_cast<std::uint32_t>(queue_length()));
    std::uint32_t offered = 0;
    std::uint32_t active = 0;
    for (const auto& [robot, cur] : current_) {
        (cur.assignment.state() == msg::ASSIGNMENT_ACTIVE ? active : offered) += 1;
    }
    s.offered(offered);
    s.active(active);
    std::uint32_t idle_count = 0;
    std::uint32_t busy = 0;
    std::uint32_t offline = 0;
    for (const auto& [id, view] : operators_) {
        if (!view.alive || view.status.state() == msg::OPERATOR_OFFLINE || view.status.state() == msg::OPERATOR_AWAY) {
            ++offline;
        } else if (idle(id)) {
            ++idle_count;
        } else {
            ++busy;
        }
    }
    s.operators_idle(idle_count);
    s.operators_busy(busy);
    s.operators_offline(offline);
    s.served(served_count_);
    s.reassignments(reassignments_);
    s.rejected_requests(rejected_);
    s.wait_p50_ms(static_cast<float>(waits_ms_.percentile(50)));
    s.wait_p99_ms(static_cast<float>(waits_ms_.percentile(99)));
    s.occupancy(idle_count + busy > 0 ? static_cast<float>(busy) / static_cast<float>(idle_count + busy) : 0.0F);
    s.stamp_ns(now);
    return s;
}

}  // namespace armada::dispatch
