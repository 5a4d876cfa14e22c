// RobotMonitor: a robot's embeddings in order, its detectors run on them,
// indices and alerts out.

#include "armada/float_service/robot_monitor.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "armada/common/clock.hpp"
#include "armada/messages/episodes.hpp"
#include "monitor_episode.hpp"

namespace armada::float_service {

namespace fc = float_core;

namespace {

constexpr std::size_t ended_episodes_kept = 16;

}  // namespace

RobotMonitor::RobotMonitor(std::string robot_id, const MonitorSettings& settings)
    : robot_id_(std::move(robot_id)),
      settings_(settings),
      evaluations_(settings.detectors.size(), 0),
      skipped_(settings.detectors.size(), 0) {}

RobotMonitor::~RobotMonitor() = default;

MonitorOutputs RobotMonitor::process(std::span<const Work> batch) {
    MonitorOutputs out;
    // Per detector, the last batch position holding one of its candidate
    // steps: a live candidate before it is skipped (counted), not evaluated.
    std::vector<std::size_t> last_candidate(settings_.detectors.size(), 0);
    for (std::size_t i = 0; i < batch.size(); ++i) {
        if (const auto* work = std::get_if<EmbeddingWork>(&batch[i])) {
            for (std::size_t d = 0; d < settings_.detectors.size(); ++d) {
                const auto stride = static_cast<std::uint32_t>(settings_.detectors[d].float_options.stride);
                if (work->sample.step() % stride == 0) {
                    last_candidate[d] = i;
                }
            }
        }
    }
    for (std::size_t i = 0; i < batch.size(); ++i) {
        if (const auto* work = std::get_if<EmbeddingWork>(&batch[i])) {
            std::vector<bool> newer(settings_.detectors.size());
            for (std::size_t d = 0; d < newer.size(); ++d) {
                newer[d] = !work->historical && i < last_candidate[d];
            }
            on_embedding(*work, newer, out);
        } else {
            on_event(std::get<EventWork>(batch[i]).event, out);
        }
    }
    if (current_ && current_->last_step() > 0) {
        // Whatever fell behind, the newest step is always evaluated.
        const bool human = current_->prefix.human(current_->last_step());
        for (std::size_t d = 0; d < current_->runs.size(); ++d) {
            if (current_->runs[d].unevaluated) {
                evaluate(d, !human && !current_->known_ended, out);
            }
        }
    }
    return out;
}

void RobotMonitor::count_problem(InputProblem kind, const std::string& detail) {
    problem(kind, detail);
}

void RobotMonitor::problem(InputProblem kind, const std::string& detail) {
    const auto k = static_cast<std::size_t>(kind);
    ++problems_[k];
    last_problem_ = detail;
    if (!logged_[k]) {
        logged_[k] = true;
        spdlog::warn(
            "robot '{}': {}; further '{}' problems from this robot are counted in "
            "armada/detector_status, not logged",
            robot_id_, detail, problem_name(kind));
    }
}

bool RobotMonitor::start_episode(const msg::PolicyEmbedding& sample, MonitorOutputs& out) {
    if (current_) {
        spdlog::info("robot '{}': {} superseded by {} without an end event", robot_id_, describe(current_->ref),
                     describe(sample.episode()));
        finalize(out);
    }
    const auto& ref = sample.episode();
    LibraryLookup lookup = settings_.libraries->get(ref.task().to_string(), ref.policy_version().to_string());
    if (!lookup.library) {
        problem(InputProblem::no_library, fmt::format("{}: {}: samples ignored", describe(ref), lookup.error));
        if (lookup.first_failure && settings_.on_service_problem) {
            settings_.on_service_problem(lookup.error);
        }
        return false;
    }
    auto episode = std::make_unique<Episode>();
    episode->ref = ref;
    episode->library = lookup.library;
    episode->inherit_from = lookup.inherit_from;
    episode->segment = sample.segment();
    episode->first_stamp_ns = sample.stamp_ns();
    episode->outcome.ref = ref;
    for (const auto& spec : settings_.detectors) {
        episode->runs.push_back({fc::DetectorRun(spec, lookup.library)});
        episode->outcome.keys.push_back({ref.task().to_string(), ref.policy_version().to_string(), spec.name});
    }
    const std::size_t n = settings_.detectors.size();
    episode->outcome.final_index.assign(n, std::nullopt);
    episode->outcome.alerted.assign(n, false);
    episode->outcome.false_alarm_counted.assign(n, false);
    episode->outcome.missed_failure_counted.assign(n, false);
    episode->outcome.evaluated_step.assign(n, 0);
    adopt_orphan_events(*episode);
    current_ = std::move(episode);
    return true;
}

void RobotMonitor::on_embedding(const EmbeddingWork& work, const std::vector<bool>& newer, MonitorOutputs& out) {
    const msg::PolicyEmbedding& s = work.sample;
    const auto& ref = s.episode();
    for (const auto& ended : ended_) {
        if (messages::same_episode(ended.ref, ref)) {
            problem(InputProblem::ended_episode,
                    fmt::format("{} step {}: the episode already ended; sample ignored", describe(ref), s.step()));
            return;
        }
    }
    if (!current_ || !messages::same_episode(current_->ref, ref)) {
        if (!start_episode(s, out)) {
            return;
        }
    }
    Episode& e = *current_;
    if (auto refusal = check_embedding(s, e)) {
        problem(refusal->problem, refusal->detail);
        return;
    }
    const auto where = [&] { return describe(s); };
    const int step = static_cast<int>(s.step());
    if (s.segment() > e.segment) {
        rewind(std::min(step - 1, e.last_step()));  // the steps after t* leave the prefix
        e.segment = s.segment();
    }
    if (step > e.last_step() + 1) {
        problem(InputProblem::step_gap, fmt::format("{}: steps {}..{} missing, filled with the last embedding", where(),
                                                    e.last_step() + 1, step - 1));
    }
    auto actions = action_samples(s);
    if (!actions) {
        problem(InputProblem::invalid_values,
                fmt::format("{}: {}; the samples are ignored, the embedding used", where(), actions.error().message));
    }
    std::vector<float> embedding(s.embedding().begin(), s.embedding().end());
    while (e.last_step() < step) {
        const bool this_step = e.last_step() + 1 == step;
        if (this_step) {
            e.prefix.append(embedding, actions ? actions.value() : std::nullopt, s.human_control());
        } else {
            e.prefix.append(e.last_step() == 0 ? embedding : e.prefix.embedding(e.last_step()), std::nullopt, false);
        }
        for (auto& monitored : e.runs) {
            // Validated above; the library checks again.
            (void)monitored.run.append(e.prefix.input(e.last_step()), e.prefix.human(e.last_step()));
        }
    }
    e.last_stamp_ns = s.stamp_ns();
    e.last_historical = work.historical;
    if (s.human_control()) {
        e.outcome.policy_only = false;
    }
    for (std::size_t d = 0; d < e.runs.size(); ++d) {
        MonitoredRun& monitored = e.runs[d];
        if (!monitored.run.on_stride(step)) {
            continue;
        }
        if (newer[d]) {
            ++monitored.skipped_in_episode;
            ++skipped_[d];
            monitored.unevaluated = true;
            continue;
        }
        evaluate(d, !s.human_control() && !e.known_ended, out);
    }
    apply_reached_verdicts(e);
    if (e.end_step && e.last_step() >= *e.end_step) {
        finalize(out);
    }
}

void RobotMonitor::evaluate(std::size_t d, bool may_alert, MonitorOutputs& out) {
    Episode& e = *current_;
    MonitoredRun& monitored = e.runs[d];
    monitored.run.set_threshold(e.threshold(d, settings_.calibrations->threshold(e.outcome.keys[d], e.inherit_from),
                                            settings_.false_alarm_margin));
    auto decision = monitored.run.evaluate(may_alert && !e.vetted_step(e.last_step()));
    if (!decision) {
        problem(InputProblem::invalid_values,
                fmt::format("{}: evaluation failed: {}", describe(e.ref), decision.error().message));
        return;
    }
    monitored.unevaluated = false;
    if (e.last_alert && decision->reading.step == e.last_alert->step && !e.last_alert->index[d]) {
        e.last_alert->index[d] = decision->reading.index;  // a detector after the alerting one, at the same step
    }
    ++evaluations_[d];
    const std::int64_t now = now_ns();
    if (!e.last_historical && e.last_stamp_ns > 0 && now >= e.last_stamp_ns) {
        latencies_ms_.add(static_cast<double>(now - e.last_stamp_ns) / 1e6);
    }
    publish(d, decision.value(), out);
}

void RobotMonitor::publish(std::size_t d, const fc::Decision& decision, MonitorOutputs& out) {
    emit_index(d, decision, out);
    if (decision.alert) {
        raise_alert(d, *decision.alert, out);
    }
}

void RobotMonitor::emit_index(std::size_t d, const fc::Decision& decision, MonitorOutputs& out) {
    const Episode& e = *current_;
    const fc::Reading& reading = decision.reading;
    const std::int64_t now = now_ns();
    msg::FloatIndex index;
    index.robot_id(robot_id_);
    index.episode(e.ref);
    index.segment(e.segment);
    index.step(static_cast<std::uint32_t>(reading.step));
    index.detector(settings_.detectors[d].name);
    index.index(reading.index);
    index.has_threshold(decision.threshold.has_value());
    index.threshold(decision.threshold.value_or(0.0));
    index.best_expert(reading.best_expert);
    index.converged(reading.converged);
    index.out_of_time(reading.out_of_time);
    index.skipped_evaluations(e.runs[d].skipped_in_episode);
    index.stamp_ns(now);
    index.latency_us(e.last_stamp_ns > 0 && now >= e.last_stamp_ns ? static_cast<std::uint32_t>(std::min<std::int64_t>(
                                                                         (now - e.last_stamp_ns) / 1000, UINT32_MAX))
                                                                   : 0);
    out.indices.push_back(index);
}

void RobotMonitor::raise_alert(std::size_t d, const fc::Alert& alert, MonitorOutputs& out) {
    Episode& e = *current_;
    e.outcome.alerted[d] = true;
    const bool raises = settings_.alert_detector < 0 || settings_.alert_detector == static_cast<int>(d);
    if (!raises || e.alert_raised) {
        return;
    }
    e.alert_raised = true;
    const auto& name = settings_.detectors[d].name;
    msg::FailureAlert message;
    message.robot_id(robot_id_);
    message.episode(e.ref);
    message.segment(e.segment);
    message.step(static_cast<std::uint32_t>(alert.step));
    message.detector(name);
    message.index(alert.index);
    message.threshold(alert.threshold);
    message.rewind_step(static_cast<std::uint32_t>(alert.rewind_step));
    e.last_alert = Episode::Vetted{alert.step, std::vector<std::optional<double>>(e.runs.size())};
    for (std::size_t other = 0; other < e.runs.size(); ++other) {
        const auto& read = e.runs[other].run.last();
        if (read && read->step == alert.step) e.last_alert->index[other] = read->index;
    }
    e.last_alert->index[d] = alert.index;
    if (settings_.raised_alerts != nullptr && settings_.raised_alerts->raised(message, e.first_stamp_ns)) {
        spdlog::info("robot '{}': {} segment {} was alerted before this service restarted; not again", robot_id_,
                     describe(e.ref), e.segment);
        return;
    }
    ++alerts_;
    message.stamp_ns(now_ns());
    out.alerts.push_back(message);
    out.alert_stamps_ns.push_back(e.last_stamp_ns);
    spdlog::info("robot '{}': ALERT {} step {}: {} {:.6f} > threshold {:.6f}; rewind to step {}", robot_id_,
                 describe(e.ref), alert.step, name, alert.index, alert.threshold, alert.rewind_step);
}

void RobotMonitor::rewind(int steps) {
    Episode& e = *current_;
    e.prefix.truncate(steps);
    for (auto& monitored : e.runs) {
        monitored.run.rewind(e.prefix, e.vetted_floor());
        monitored.unevaluated = false;
    }
    e.alert_raised = false;
    e.outcome.policy_only = false;
}

void RobotMonitor::finalize(MonitorOutputs& out) {
    Episode& e = *current_;
    for (std::size_t d = 0; d < e.runs.size(); ++d) {
        const auto& last = e.runs[d].run.last();
        if (e.last_step() > 0 && (!last || last->step != e.last_step())) {
            evaluate(d, false, out);  // the final index is the last step's, whatever the stride
        }
        if (last) {
            e.outcome.final_index[d] = last->index;
            e.outcome.evaluated_step[d] = last->step;
        }
    }
    e.outcome.segment = e.segment;
    e.outcome.last_step = e.last_step();
    ended_.push_back(std::move(e.outcome));
    while (ended_.size() > ended_episodes_kept) {
        ended_.pop_front();
    }
    for (const auto& verdict : e.pending_verdicts) {
        apply_verdict(verdict, ended_.back());
    }
    current_.reset();
}

}  // namespace armada::float_service
