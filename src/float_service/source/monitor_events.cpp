// RobotMonitor: a robot's episode events (ends, takeovers, verdicts) and what
// the verdicts change in the calibration.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "armada/messages/episodes.hpp"
#include "monitor_episode.hpp"

namespace armada::float_service {

namespace {

constexpr std::size_t orphan_events_kept = 64;

bool ends_episode(const msg::EpisodeEvent& event) {
    return event.kind() == msg::EVENT_EPISODE_END ||
           (event.kind() == msg::EVENT_VERDICT && messages::verdict_ends_episode(event.verdict()));
}

}  // namespace

void RobotMonitor::adopt_orphan_events(Episode& episode) {
    // Events that came before the episode's samples (a restart replays both histories).
    for (auto it = orphan_events_.begin(); it != orphan_events_.end();) {
        if (!messages::same_episode(it->episode(), episode.ref)) {
            ++it;
            continue;
        }
        if (ends_episode(*it)) {
            episode.end_step = episode.end_step.value_or(static_cast<int>(it->step()));
            episode.known_ended = true;
        }
        if (it->kind() == msg::EVENT_TAKEOVER_START) {
            episode.outcome.policy_only = false;
        }
        if (it->kind() == msg::EVENT_VERDICT) {
            episode.pending_verdicts.push_back(*it);
        }
        it = orphan_events_.erase(it);
    }
}

void RobotMonitor::apply_reached_verdicts(Episode& e) {
    // Verdicts wait until the prefix reaches the step they judge.
    for (auto it = e.pending_verdicts.begin(); it != e.pending_verdicts.end();) {
        if (!messages::verdict_ends_episode(it->verdict()) && static_cast<int>(it->step()) <= e.last_step()) {
            apply_verdict(*it, e.outcome);
            it = e.pending_verdicts.erase(it);
        } else {
            ++it;
        }
    }
}

void RobotMonitor::on_event(const msg::EpisodeEvent& event, MonitorOutputs& out) {
    const auto& ref = event.episode();
    const bool current = current_ && messages::same_episode(current_->ref, ref);
    EndedEpisode* ended = nullptr;
    for (auto& candidate : ended_) {
        if (messages::same_episode(candidate.ref, ref)) {
            ended = &candidate;
        }
    }
    switch (event.kind()) {
        case msg::EVENT_EPISODE_START:
            if (current_ && !current) {
                finalize(out);  // the previous episode ended without saying so
            }
            return;
        case msg::EVENT_EPISODE_END:
        case msg::EVENT_TAKEOVER_START:
        case msg::EVENT_VERDICT: break;
        case msg::EVENT_TAKEOVER_END:
        case msg::EVENT_HAND_BACK:
        case msg::EVENT_REWIND_DONE: return;  // the embeddings' segments and human_control flags carry these
    }
    if (!current && ended == nullptr) {
        orphan_events_.push_back(event);
        while (orphan_events_.size() > orphan_events_kept) {
            orphan_events_.pop_front();
        }
        return;
    }
    if (ended != nullptr) {
        if (event.kind() == msg::EVENT_TAKEOVER_START) {
            ended->policy_only = false;
        } else if (event.kind() == msg::EVENT_VERDICT) {
            apply_verdict(event, *ended);
        }
        return;
    }
    Episode& e = *current_;
    if (event.kind() == msg::EVENT_TAKEOVER_START) {
        e.outcome.policy_only = false;
        return;
    }
    if (event.kind() == msg::EVENT_VERDICT) {
        if (event.verdict() == msg::VERDICT_FALSE_ALARM && e.last_alert) {
            e.vetted = e.last_alert;
            for (auto& monitored : e.runs) monitored.run.set_human_floor(e.vetted_floor());
        }
        e.pending_verdicts.push_back(event);
        if (!messages::verdict_ends_episode(event.verdict())) {
            apply_reached_verdicts(e);
            return;
        }
    }
    e.end_step = e.end_step.value_or(static_cast<int>(event.step()));
    if (e.last_step() >= *e.end_step) {
        finalize(out);
    }
}

void RobotMonitor::apply_verdict(const msg::EpisodeEvent& event, EndedEpisode& o) {
    std::vector<CalibrationUpdate> updates;
    const auto count = [&](std::vector<bool>& counted, std::size_t d, CalibrationChange change) {
        if (!counted[d]) {
            counted[d] = true;
            updates.push_back({o.keys[d], change, 0.0});
        }
    };
    for (std::size_t d = 0; d < o.keys.size(); ++d) {
        switch (event.verdict()) {
            case msg::VERDICT_SUCCESS:
                // A success a human helped to is no evidence about the alert that called them.
                if (!o.policy_only) {
                    break;
                }
                if (o.final_index[d]) {
                    updates.push_back({o.keys[d], CalibrationChange::add_success, *o.final_index[d]});
                }
                [[fallthrough]];
            case msg::VERDICT_FALSE_ALARM:
                if (o.alerted[d]) {
                    count(o.false_alarm_counted, d, CalibrationChange::false_alarm);
                }
                break;
            case msg::VERDICT_FAILURE:
            case msg::VERDICT_MISSED_FAILURE:
                if (!o.alerted[d]) {
                    count(o.missed_failure_counted, d, CalibrationChange::missed_failure);
                }
                break;
            case msg::VERDICT_NONE:
            case msg::VERDICT_DISCARDED: break;
        }
    }
    if (updates.empty()) {
        return;
    }
    const std::string key = event.event_id().size() == 0
                                ? fmt::format("{}/{}/{}/{}/{}", robot_id_, o.ref.task(), o.ref.policy_version(),
                                              o.ref.episode(), static_cast<int>(event.verdict()))
                                : fmt::format("{}/{}", robot_id_, event.event_id());
    if (settings_.calibrations->apply(key, updates)) {
        spdlog::info("robot '{}': verdict '{}' on {}: {} calibration change(s)", robot_id_,
                     messages::verdict_name(event.verdict()), describe(o.ref), updates.size());
    }
}

}  // namespace armada::float_service
