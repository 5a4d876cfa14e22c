#include "armada/fleet/operator_session.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

namespace armada::fleet {

OperatorSession::OperatorSession(std::string operator_id, std::vector<std::string> tasks, std::int64_t now,
                                 std::int64_t offer_lapse_ns)
    : operator_id_(std::move(operator_id)), tasks_(std::move(tasks)), offer_lapse_ns_(offer_lapse_ns) {
    publish_status(now);
}

std::optional<msg::Assignment> OperatorSession::session() const {
    return active_ ? held_ : std::nullopt;
}

void OperatorSession::publish_status(std::int64_t now) {
    msg::OperatorStatus s;
    s.operator_id(operator_id_);
    if (held_) {
        s.state(msg::OPERATOR_BUSY);
        s.robot_id(held_->robot_id());
        s.assignment_id(held_->assignment_id());
    } else {
        s.state(away_ ? msg::OPERATOR_AWAY : msg::OPERATOR_IDLE);
        s.robot_id(last_ended_.robot_id());
        s.assignment_id(last_ended_.assignment_id());
    }
    s.last_ended(last_ended_);
    s.last_dropped(last_dropped_);
    const auto count = std::min<std::size_t>(tasks_.size(), msg::OPERATOR_TASKS_MAX);
    s.task_count(static_cast<std::uint16_t>(count));
    for (std::size_t i = 0; i < count; ++i) {
        s.tasks()[i].name(tasks_[i]);
    }
    s.stamp_ns(now);
    out_.status = s;
}

msg::OperatorStatus OperatorSession::offline(std::int64_t now) const {
    msg::OperatorStatus s;
    s.operator_id(operator_id_);
    s.state(msg::OPERATOR_OFFLINE);
    s.last_ended(last_ended_);
    s.last_dropped(last_dropped_);
    s.stamp_ns(now);
    return s;
}

void OperatorSession::ack(const msg::Assignment& a, bool accepted, std::int64_t now) {
    msg::AssignmentAck ack;
    ack.robot_id(a.robot_id());
    ack.party(msg::ACK_FROM_OPERATOR);
    ack.assignment_id(a.assignment_id());
    ack.sender_id(operator_id_);
    ack.accepted(accepted);
    ack.stamp_ns(now);
    out_.acks.push_back(ack);
}

void OperatorSession::on_request(const msg::InterventionRequest& r) {
    requested_[r.robot_id().to_string()] = r.episode();
}

void OperatorSession::on_assignment(const msg::Assignment& a, std::int64_t now) {
    const bool live = a.state() == msg::ASSIGNMENT_OFFERED || a.state() == msg::ASSIGNMENT_ACTIVE;
    if (held_ && held_->assignment_id() != a.assignment_id() && live && held_->robot_id() == a.robot_id()) {
        // The robot's assignment moved on (a restarted or standby dispatcher decided anew).
        end(*held_, msg::ASSIGNMENT_REVOKED, {}, now);
    }
    if (a.operator_id() != operator_id_) {
        return;
    }
    const bool same = held_ && held_->assignment_id() == a.assignment_id();
    switch (a.state()) {
        case msg::ASSIGNMENT_OFFERED:
            if (a.assignment_id() == last_ended_.assignment_id() ||
                a.assignment_id() == last_dropped_.assignment_id()) {
                ack(a, false, now);  // over here: a restarted dispatcher offers it again
            } else if (same) {
                offer_seen_ns_ = now;
                ack(a, true, now);  // republished: answer again, the last answer may be lost
            } else if (!held_ && !away_) {
                held_ = a;
                active_ = false;
                taken_over_ = false;
                offer_seen_ns_ = now;
                publish_status(now);  // busy first, so no second offer arrives
                ack(a, true, now);
            } else {
                ack(a, false, now);
            }
            return;
        case msg::ASSIGNMENT_ACTIVE:
            if (a.assignment_id() == last_ended_.assignment_id() ||
                a.assignment_id() == last_dropped_.assignment_id()) {
                return;  // a republished copy of a session this operator ended, or one it dropped unstarted
            }
            if ((same || !held_) && !active_) {
                held_ = a;  // also a session recovered by a restarted dispatcher
                active_ = true;
                if (!same) {
                    publish_status(now);
                }
                spdlog::info("operator '{}': session with robot '{}' ({})", operator_id_, a.robot_id().to_string(),
                             a.assignment_id().to_string());
                events_.push_back({OperatorSessionEvent::Kind::started, a});
            }
            return;
        case msg::ASSIGNMENT_RELEASED:
        case msg::ASSIGNMENT_REVOKED:
            if (same) {
                end(*held_, msg::ASSIGNMENT_REVOKED, {}, now);  // taken away: this operator gave no outcome
            }
            return;
    }
}

void OperatorSession::tick(std::int64_t now) {
    if (held_ && !active_ && now - offer_seen_ns_ > offer_lapse_ns_) {
        spdlog::warn("operator '{}': offer {} lapsed (its dispatcher is gone); idle again", operator_id_,
                     held_->assignment_id().to_string());
        last_dropped_.robot_id(held_->robot_id());
        last_dropped_.assignment_id(held_->assignment_id());
        end(*held_, msg::ASSIGNMENT_REVOKED, {}, now);
    }
}

void OperatorSession::end(const msg::Assignment& assignment, msg::AssignmentState how,
                          const msg::SessionOutcome& outcome, std::int64_t now) {
    const msg::Assignment ended = assignment;  // may refer to held_
    held_.reset();
    active_ = false;
    taken_over_ = false;
    if (how == msg::ASSIGNMENT_RELEASED) {
        // Only a session this operator ended is named as ended: a revoked or
        // lapsed one is the queue's to tell, and its robot still waits.
        last_ended_.robot_id(ended.robot_id());
        last_ended_.assignment_id(ended.assignment_id());
        last_ended_.outcome(outcome);
    }
    publish_status(now);
    events_.push_back({OperatorSessionEvent::Kind::ended, ended, how});
}

void OperatorSession::event(msg::EpisodeEventKind kind, msg::Verdict verdict, std::int64_t now) {
    // The assignment names the episode; one recovered by a restarted dispatcher
    // may not, and then the robot's request (seen before it was served) does.
    msg::EpisodeRef episode = held_->episode();
    if (episode.task().size() == 0) {
        if (auto found = requested_.find(held_->robot_id().to_string()); found != requested_.end()) {
            episode = found->second;
        }
    }
    msg::EpisodeEvent e;
    e.robot_id(held_->robot_id());
    e.event_id(fmt::format("{}-{}-{}", operator_id_, now, ++event_counter_));
    e.episode(episode);
    e.kind(kind);
    e.verdict(verdict);
    e.source_id(operator_id_);
    e.assignment_id(held_->assignment_id());
    e.stamp_ns(now);
    out_.events.push_back(e);
}

Result<void> OperatorSession::take_over(std::int64_t now) {
    if (!active_) {
        return Error{fmt::format("operator '{}' has no active session", operator_id_)};
    }
    taken_over_ = true;
    event(msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, now);
    return success();
}

Result<void> OperatorSession::finish(msg::EpisodeEventKind kind, const msg::SessionOutcome& outcome, std::int64_t now) {
    if (!active_) {
        return Error{fmt::format("operator '{}' has no active session", operator_id_)};
    }
    if (taken_over_) {
        event(msg::EVENT_TAKEOVER_END, msg::VERDICT_NONE, now);
    }
    event(kind, outcome.verdict(), now);
    ++served_;
    // Idle, naming the session ended and how: the dispatcher releases it, the robot may learn it here first.
    end(*held_, msg::ASSIGNMENT_RELEASED, outcome, now);
    return success();
}

Result<void> OperatorSession::release(msg::Verdict verdict, std::int64_t now) {
    msg::SessionOutcome outcome;
    outcome.verdict(verdict);
    return finish(msg::EVENT_VERDICT, outcome, now);
}

Result<void> OperatorSession::hand_back(std::int64_t now) {
    msg::SessionOutcome outcome;
    outcome.handed_back(true);
    return finish(msg::EVENT_HAND_BACK, outcome, now);
}

void OperatorSession::set_away(bool away, std::int64_t now) {
    if (away_ != away) {
        away_ = away;
        publish_status(now);
    }
}

std::vector<OperatorSessionEvent> OperatorSession::take_events() {
    return std::exchange(events_, {});
}

OperatorOutputs OperatorSession::take_outputs() {
    return std::exchange(out_, {});
}

}  // namespace armada::fleet
