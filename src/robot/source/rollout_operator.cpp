// Rollout: the operator's session (its RobotSession's events), the takeover
// and the teleoperation that follows, holds and hand-backs.

#include "armada/robot/rollout.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "armada/messages/episodes.hpp"
#include "rollout_messages.hpp"

namespace armada::robot {

bool Rollout::with_operator() const {
    return mode_ == Mode::scene_reset || mode_ == Mode::teleop || mode_ == Mode::holding;
}

void Rollout::on_assignment(const msg::Assignment& assignment, std::int64_t now) {
    session_.on_assignment(assignment, now);
    apply_session_events(now);
}

void Rollout::on_operator_status(const msg::OperatorStatus& status, std::int64_t now) {
    session_.on_operator_status(status, now);
    apply_session_events(now);
}

void Rollout::on_operator_event(const msg::EpisodeEvent& event, std::int64_t now) {
    if (event.robot_id() != settings_.robot_id) {
        return;
    }
    if (event.kind() == msg::EVENT_VERDICT && messages::verdict_ends_episode(event.verdict()) &&
        journal_.review(event)) {
        ++counters_.reviews;
        if (event.verdict() == msg::VERDICT_SUCCESS) {
            ++counters_.successes;
        }
        spdlog::info("robot '{}': episode {} reviewed by '{}': {}", settings_.robot_id, event.episode().episode(),
                     event.source_id().to_string(), messages::verdict_name(event.verdict()));
        return;
    }
    if (event.kind() == msg::EVENT_TAKEOVER_END && session_.session() &&
        event.assignment_id() == session_.session()->assignment_id()) {
        store_event({{"kind", "takeover_end"}, {"operator_id", event.source_id().to_string()}});
    }
    session_.on_operator_event(event, now);
    apply_session_events(now);
}

void Rollout::apply_session_events(std::int64_t now) {
    using Kind = fleet::RobotSessionEvent::Kind;
    for (const auto& e : session_.take_events()) {
        switch (e.kind) {
            case Kind::started: session_started(e.assignment, now); break;
            case Kind::taken_over:
                if (mode_ == Mode::scene_reset) {
                    start_teleop(now);
                }
                break;
            case Kind::ended: session_ended(e, now); break;
            case Kind::operator_lost:
                spdlog::warn("robot '{}': {}; holding, asking again", settings_.robot_id, e.why);
                if (with_operator()) {
                    hold(HoldReason::operator_lost, now);
                }
                break;
            case Kind::requeued:
                spdlog::warn("robot '{}': {}; asking again", settings_.robot_id, e.why);
                store_event({{"kind", "requeued"}, {"assignment_id", e.assignment.assignment_id().to_string()}});
                break;
            case Kind::re_asked: spdlog::warn("robot '{}': {}", settings_.robot_id, e.why); break;
        }
    }
}

void Rollout::session_started(const msg::Assignment& assignment, std::int64_t now) {
    const bool waiting =
        mode_ == Mode::waiting_for_operator || (mode_ == Mode::holding && hold_ == HoldReason::operator_lost);
    if (!waiting) {
        spdlog::warn("robot '{}': assignment {} became active while {}; ignored", settings_.robot_id,
                     assignment.assignment_id().to_string(), mode_name(mode_));
        return;
    }
    const std::string operator_id = assignment.operator_id().to_string();
    store_event({{"kind", "assigned"},
                 {"operator_id", operator_id},
                 {"assignment_id", assignment.assignment_id().to_string()},
                 {"since_alert_s", seconds(now - alert_received_ns_)}});
    if (!scene_reset_done_) {
        // The operator puts the scene back as it was at t* (the simulation restores it).
        backend_.scene_reset(step_);
        scene_reset_done_ = true;
    }
    hold_ = HoldReason::none;
    mode_ = Mode::scene_reset;
    spdlog::info("robot '{}': operator '{}' assigned ({}); scene reset to step {}", settings_.robot_id, operator_id,
                 assignment.assignment_id().to_string(), step_);
    if (session_.taken_over()) {
        start_teleop(now);  // the takeover came before the start
    }
}

void Rollout::session_ended(const fleet::RobotSessionEvent& ended, std::int64_t now) {
    if (!with_operator() && mode_ != Mode::waiting_for_operator) {
        return;
    }
    const msg::Verdict verdict = ended.outcome.verdict();
    const std::string operator_id = ended.assignment.operator_id().to_string();
    if (verdict != msg::VERDICT_NONE) {
        store_event({{"kind", "verdict"}, {"verdict", messages::verdict_name(verdict)}, {"source", operator_id}});
    }
    if (verdict == msg::VERDICT_FALSE_ALARM) {
        continue_policy(now, "false alarm");
    } else if (messages::verdict_ends_episode(verdict)) {
        end_episode(now, msg::END_VERDICT, verdict, operator_id);
    } else if (ended.outcome.handed_back()) {
        continue_policy(now, "handed back");
    } else {
        spdlog::warn("robot '{}': operator '{}' ended the session without a verdict ({}); the policy continues",
                     settings_.robot_id, operator_id, ended.why);
        continue_policy(now, "released without a verdict");
    }
}

void Rollout::start_teleop(std::int64_t now) {
    ++counters_.takeovers;
    policy_only_ = false;
    const ArmState takeover = backend_.state();
    teleop_.start(takeover.position, now);
    hold_ = HoldReason::none;
    mode_ = Mode::teleop;
    store_event({{"kind", "takeover_start"},
                 {"operator_id", session_.operator_id()},
                 {"step", step_},
                 {"since_alert_s", alert_ ? seconds(now - alert_received_ns_) : 0.0},
                 {"pose", pose_array(takeover)}});
    spdlog::info("robot '{}': operator '{}' took over at step {}", settings_.robot_id, session_.operator_id(), step_);
}

void Rollout::continue_policy(std::int64_t now, const char* why) {
    store_event({{"kind", "hand_back"}, {"operator_id", session_.operator_id()}, {"why", why}, {"step", step_}});
    emit_event(msg::EVENT_HAND_BACK, msg::VERDICT_NONE, now);
    hold_ = HoldReason::none;
    alert_.reset();
    mode_ = Mode::policy;
    spdlog::info("robot '{}': {}: the policy continues from step {}", settings_.robot_id, why, step_);
}

void Rollout::hold(HoldReason reason, std::int64_t now) {
    if (mode_ == Mode::holding && hold_ == reason) {
        return;
    }
    mode_ = Mode::holding;
    hold_ = reason;
    holding_since_ns_ = now;
    teleop_.drop();
    store_event({{"kind", "hold"}, {"reason", hold_reason_name(reason)}, {"step", step_}, {"at_ns", now}});
    spdlog::warn("robot '{}': holding still ({})", settings_.robot_id, hold_reason_name(reason));
}

void Rollout::on_teleop(const msg::TeleopCommand& command, std::int64_t now) {
    TeleopCounters& c = counters_.teleop;
    const bool taking_over = mode_ == Mode::teleop || (mode_ == Mode::holding && hold_ == HoldReason::command_deadline);
    if (!taking_over || !session_.session()) {
        ++c.no_takeover;
        return;
    }
    if (!session_.commands_from(command.operator_id().to_string(), command.assignment_id().to_string())) {
        ++c.wrong_sender;
        return;
    }
    if (teleop_.accept(command, now, c) && mode_ == Mode::holding) {
        // Commands are back: the follower continues from where the arm holds, no jump.
        hold_ = HoldReason::none;
        mode_ = Mode::teleop;
        store_event({{"kind", "commands_resumed"}, {"step", step_}});
    }
}

void Rollout::teleop_step(std::int64_t now) {
    if (teleop_.deadline_missed(now)) {
        hold(HoldReason::command_deadline, now);
        hold_still(now);
        return;
    }
    if (!teleop_.has_command()) {
        hold_still(now);  // the first command is on its way
        return;
    }
    if (step_ >= settings_.max_steps) {
        hold(HoldReason::step_cap, now);
        hold_still(now);
        return;
    }
    const ArmState before = backend_.state();
    const auto target = teleop_.target(before, settings_.workspace_min, settings_.workspace_max, motion_dt_);
    if (!target) {
        hold_still(now);  // the clutch is open
        return;
    }
    if (target->clamped) {
        ++counters_.teleop.clamped;
    }
    const auto moved = backend_.move({before.position + target->displacement, target->gripper});
    on_move(now, moved, "teleop");
    if (!moved) return;
    ++step_;
    ++intervention_steps_;
    ++counters_.intervention_steps;
    human_floor_ = step_;
    record_step(now, episode_store::ControlSource::intervention, target->displacement, target->gripper);
}

void Rollout::hold_still(std::int64_t now) {
    const ArmState arm = backend_.state();
    on_move(now, backend_.move({arm.position, arm.gripper >= 0.5 ? 1.0 : 0.0}), "holding still");
}

}  // namespace armada::robot
