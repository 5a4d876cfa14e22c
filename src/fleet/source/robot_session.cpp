#include "armada/fleet/robot_session.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

namespace armada::fleet {

namespace {

constexpr std::size_t ended_remembered = 64;

// An outcome that says the operator dealt with the robot: a verdict or a hand-back.
bool says_how(const msg::SessionOutcome& outcome) {
    return outcome.verdict() != msg::VERDICT_NONE || outcome.handed_back();
}

}  // namespace

RobotSession::RobotSession(std::string robot_id, std::string request_prefix, std::int64_t stuck_after_ns)
    : robot_id_(std::move(robot_id)), prefix_(std::move(request_prefix)), stuck_after_ns_(stuck_after_ns) {}

void RobotSession::tick(std::int64_t now) {
    if (phase_ != Phase::waiting || !request_ || now - asked_ns_ < stuck_after_ns_) {
        return;
    }
    asked_ns_ = now;
    ++re_asked_;
    out_.requests.push_back(*request_);
    events_.push_back({RobotSessionEvent::Kind::re_asked,
                       {},
                       {},
                       false,
                       request_->request_id().to_string(),
                       fmt::format("request {} waited {:.0f} s without an offer: asked again",
                                   request_->request_id().to_string(), static_cast<double>(stuck_after_ns_) / 1e9)});
}

const char* RobotSession::phase_name(Phase phase) {
    switch (phase) {
        case Phase::idle: return "idle";
        case Phase::waiting: return "waiting";
        case Phase::offered: return "offered";
        case Phase::served: return "served";
    }
    return "unknown";
}

std::string RobotSession::next_request_id() {
    return fmt::format("{}-{}", prefix_, ++counter_);
}

std::string RobotSession::held_id() const {
    if (serving_) return serving_->assignment_id().to_string();
    if (offered_) return offered_->assignment_id().to_string();
    return {};
}

bool RobotSession::is_over(const std::string& assignment_id) const {
    return std::find(ended_.begin(), ended_.end(), assignment_id) != ended_.end();
}

void RobotSession::remember_over(const std::string& assignment_id) {
    ended_.push_back(assignment_id);
    if (ended_.size() > ended_remembered) {
        ended_.pop_front();
    }
}

std::string RobotSession::request(const RequestSpec& spec, std::int64_t now) {
    msg::InterventionRequest r;
    r.robot_id(robot_id_);
    r.request_id(next_request_id());
    r.episode(spec.episode);
    r.step(spec.step);
    r.reason(spec.reason);
    r.index(spec.index);
    r.threshold(spec.threshold);
    r.rewind_step(spec.rewind_step);
    r.enqueued_ns(now);
    request_ = r;
    asked_ns_ = now;
    phase_ = Phase::waiting;
    offered_.reset();
    out_.requests.push_back(r);
    return r.request_id().to_string();
}

void RobotSession::withdraw(std::int64_t now) {
    if (phase_ != Phase::waiting && phase_ != Phase::offered) {
        return;
    }
    out_.requests.clear();  // not written yet: withdrawn before it went out (the link writes withdrawals first)
    out_.withdrawals.push_back(*request_);
    if (offered_) {
        ack(*offered_, false, now);
    }
    phase_ = Phase::idle;
    offered_.reset();
}

bool RobotSession::give_up(std::int64_t now) {
    if (!serving_) {
        return false;
    }
    const msg::Assignment session = *serving_;
    ask_again(RobotSessionEvent::Kind::operator_lost, session,
              fmt::format("no commands from operator '{}'", session.operator_id().to_string()), now);
    return true;
}

std::string RobotSession::commanding_operator() const {
    if (serving_) {
        return serving_->operator_id().to_string();
    }
    return offered_ ? offered_->operator_id().to_string() : std::string();
}

bool RobotSession::commands_from(const std::string& operator_id, const std::string& assignment_id) const {
    return serving_ && serving_->operator_id() == operator_id && serving_->assignment_id() == assignment_id;
}

void RobotSession::ack(const msg::Assignment& assignment, bool accepted, std::int64_t now) {
    msg::AssignmentAck a;
    a.robot_id(robot_id_);
    a.party(msg::ACK_FROM_ROBOT);
    a.assignment_id(assignment.assignment_id());
    a.sender_id(robot_id_);
    a.accepted(accepted);
    a.stamp_ns(now);
    out_.acks.push_back(a);
}

void RobotSession::start(const msg::Assignment& assignment) {
    const bool taken_over_early = taken_over_ && offered_ && offered_->assignment_id() == assignment.assignment_id();
    phase_ = Phase::served;
    serving_ = assignment;
    offered_.reset();
    operator_id_ = assignment.operator_id().to_string();
    taken_over_ = taken_over_early;
    out_.withdrawals.push_back(*request_);  // served: out of the queue
    events_.push_back({RobotSessionEvent::Kind::started, assignment, {}, false, {}, "assignment active"});
}

void RobotSession::end(const std::string& assignment_id, const std::optional<msg::SessionOutcome>& outcome,
                       std::string why, std::int64_t now) {
    if (offered_ && offered_->assignment_id() == assignment_id) {
        // The accepted offer was served and ended before its start reached
        // this robot: with a verdict or a hand-back it was a session like any
        // other; without, nobody helped, so the robot asks again.
        if (!outcome || !says_how(*outcome)) {
            const msg::Assignment offer = *offered_;
            ask_again(RobotSessionEvent::Kind::requeued, offer,
                      fmt::format("assignment {} ended before its start reached this robot ({})", assignment_id, why),
                      now);
            return;
        }
        start(*offered_);
    }
    if (!serving_ || serving_->assignment_id() != assignment_id) {
        return;
    }
    RobotSessionEvent ended{RobotSessionEvent::Kind::ended,
                            *serving_,
                            outcome.value_or(msg::SessionOutcome{}),
                            outcome.has_value(),
                            {},
                            std::move(why)};
    remember_over(assignment_id);
    serving_.reset();
    phase_ = Phase::idle;
    taken_over_ = false;
    events_.push_back(std::move(ended));
}

// A fresh copy of the live request under a new id, at the front (the reason
// every policy serves first) or in its own place. The robot's durable acknowledgement now refuses the
// old assignment, so no restarted dispatcher recovers it as accepted and
// spends the new request on it.
void RobotSession::ask_again(RobotSessionEvent::Kind kind, const msg::Assignment& assignment, std::string why,
                             std::int64_t now, Place place) {
    remember_over(assignment.assignment_id().to_string());
    ack(assignment, false, now);
    serving_.reset();
    offered_.reset();
    taken_over_ = false;
    msg::InterventionRequest again = *request_;
    again.request_id(next_request_id());
    if (place == Place::front) {
        again.reason(msg::REASON_OPERATOR_LOST);
    }
    request_ = again;
    phase_ = Phase::waiting;
    asked_ns_ = now;
    out_.requests.push_back(again);
    events_.push_back({kind, assignment, {}, false, again.request_id().to_string(), std::move(why)});
}

void RobotSession::on_assignment(const msg::Assignment& a, std::int64_t now) {
    if (a.robot_id() != robot_id_) {
        return;
    }
    const std::string id = a.assignment_id().to_string();
    const bool for_request = request_ && a.request_id() == request_->request_id();
    switch (a.state()) {
        case msg::ASSIGNMENT_OFFERED: {
            if (serving_ && serving_->assignment_id() == a.assignment_id()) {
                ack(a, true, now);  // a restarted dispatcher recovering this session asks again
                return;
            }
            // The offer it holds, again: a copy without its request id (an older dispatcher's recovery) counts.
            const bool offered_again = offered_ && offered_->assignment_id() == a.assignment_id();
            const bool accept = (for_request || offered_again) && !is_over(id) &&
                                (phase_ == Phase::waiting || phase_ == Phase::offered);
            if (accept) {
                asked_ns_ = now;
                phase_ = Phase::offered;
                if (!offered_ || offered_->assignment_id() != a.assignment_id()) {
                    taken_over_ = false;
                }
                offered_ = a;
            }
            ack(a, accept, now);  // a republished offer is answered again: the last answer may be lost
            return;
        }
        case msg::ASSIGNMENT_ACTIVE: {
            if (is_over(id) || (serving_ && serving_->assignment_id() == a.assignment_id())) {
                return;  // a late copy, or republished
            }
            const bool ours = (phase_ == Phase::waiting || phase_ == Phase::offered) &&
                              ((offered_ && offered_->assignment_id() == a.assignment_id()) || for_request);
            if (ours) {
                start(a);
            }
            return;
        }
        case msg::ASSIGNMENT_RELEASED:
            if (!is_over(id) && held_id() == id) {
                end(id, a.outcome(), "released by the dispatcher", now);
            }
            return;
        case msg::ASSIGNMENT_REVOKED:
            if (offered_ && offered_->assignment_id() == a.assignment_id()) {
                // The dispatcher may have made it active first, in a copy that
                // never reached this robot (a dead dispatcher still owned the
                // instance here), and so spent the request: ask again, in the
                // place the request had (a refusal does not move it up).
                ask_again(RobotSessionEvent::Kind::requeued, *offered_,
                          fmt::format("accepted offer {} revoked before its start reached this robot", id), now,
                          Place::kept);
            } else if (serving_ && serving_->assignment_id() == a.assignment_id()) {
                ask_again(RobotSessionEvent::Kind::operator_lost, *serving_,
                          fmt::format("assignment {} revoked mid-session", id), now);
            }
            return;
    }
}

void RobotSession::on_operator_status(const msg::OperatorStatus& s, std::int64_t now) {
    const std::optional<msg::Assignment>& held = serving_ ? serving_ : offered_;
    if (!held || s.operator_id() != held->operator_id()) {
        return;
    }
    const std::string id = held->assignment_id().to_string();
    if (s.last_ended().assignment_id() == id) {
        end(id, s.last_ended().outcome(), "operator status", now);
        return;
    }
    if (!serving_) {
        return;  // an offer: the dispatcher revokes it when the operator does not take it
    }
    if (s.last_dropped().assignment_id() == id) {
        // Active here, never started there: nobody serves this robot.
        ask_again(RobotSessionEvent::Kind::operator_lost, *serving_,
                  fmt::format("operator '{}' dropped assignment {} before its start reached it",
                              s.operator_id().to_string(), id),
                  now);
        return;
    }
    // Busy with another session without naming this one as ended: the
    // operator ended another since, and this one's outcome is on its way
    // (RELEASED, the closing event); until then the robot holds.
    if (s.state() == msg::OPERATOR_OFFLINE || s.state() == msg::OPERATOR_AWAY) {
        ask_again(RobotSessionEvent::Kind::operator_lost, *serving_,
                  fmt::format("operator '{}' lost mid-session", s.operator_id().to_string()), now);
    }
}

void RobotSession::on_operator_event(const msg::EpisodeEvent& e, std::int64_t now) {
    const std::optional<msg::Assignment>& held = serving_ ? serving_ : offered_;
    if (!held || e.assignment_id().size() == 0 || e.assignment_id() != held->assignment_id() ||
        e.source_id() != held->operator_id()) {
        return;
    }
    const std::string id = held->assignment_id().to_string();
    switch (e.kind()) {
        case msg::EVENT_TAKEOVER_START:
            if (!taken_over_) {
                taken_over_ = true;
                if (serving_) {
                    events_.push_back(
                        {RobotSessionEvent::Kind::taken_over, *serving_, {}, false, {}, "operator event"});
                }
            }
            return;
        case msg::EVENT_VERDICT: {
            msg::SessionOutcome outcome;
            outcome.verdict(e.verdict());
            end(id, outcome, "operator verdict", now);
            return;
        }
        case msg::EVENT_HAND_BACK: {
            msg::SessionOutcome outcome;
            outcome.handed_back(true);
            end(id, outcome, "operator hand-back", now);
            return;
        }
        default: return;
    }
}

std::vector<RobotSessionEvent> RobotSession::take_events() {
    return std::exchange(events_, {});
}

QueueOutputs RobotSession::take_outputs() {
    return std::exchange(out_, {});
}

}  // namespace armada::fleet
