#include "armada/float_service/robot_monitor.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "armada/common/clock.hpp"
#include "armada/dds/episodes.hpp"

namespace armada::float_service {

namespace fc = float_core;

namespace {

constexpr std::size_t ended_episodes_kept = 16;
constexpr std::size_t orphan_events_kept = 64;

std::string describe(const msg::EpisodeRef& ref) {
    return fmt::format("episode {} ({} {})", ref.episode(), ref.task(), ref.policy_version());
}

}  // namespace

std::string_view problem_name(InputProblem problem) {
    switch (problem) {
        case InputProblem::wrong_dimension: return "wrong_dimension";
        case InputProblem::invalid_values: return "invalid_values";
        case InputProblem::step_backwards: return "step_backwards";
        case InputProblem::step_repeated: return "step_repeated";
        case InputProblem::step_gap: return "step_gap";
        case InputProblem::too_long: return "too_long";
        case InputProblem::ended_episode: return "ended_episode";
        case InputProblem::stale_segment: return "stale_segment";
        case InputProblem::no_library: return "no_library";
        case InputProblem::queue_overflow: return "queue_overflow";
    }
    return "unknown";
}

// What verdicts need to know of an episode, kept after it ended.
struct Outcome {
    msg::EpisodeRef ref;
    std::vector<fc::CalibrationKey> keys;             // per detector
    std::vector<std::optional<double>> final_index;   // per detector, set when it ended
    std::vector<bool> alerted;                        // crossed its threshold in the episode
    std::vector<bool> false_alarm_counted;
    std::vector<bool> missed_failure_counted;
    bool policy_only = true;                          // no human step, takeover or rewind
    // Where the episode stood when it ended (for the status).
    std::uint32_t segment = 0;
    int last_step = 0;
    std::vector<int> evaluated_step;                  // per detector
};

struct RobotMonitor::EndedEpisode : Outcome {};

struct DetectorRun {
    std::unique_ptr<fc::Detector> detector;
    fc::AlertTracker tracker;
    std::optional<fc::Reading> last;
    bool unevaluated = false;  // a candidate step was skipped and nothing newer evaluated yet
    bool skipped_in_segment = false;  // a crossing then needs the skipped steps (backfill)
    std::uint64_t skipped_in_episode = 0;
};

namespace {

using fc::ActionSamples;

fc::StepInput step_input(const std::vector<float>& embedding, const std::optional<ActionSamples>& actions) {
    fc::StepInput input{embedding, std::nullopt};
    if (actions) input.actions = actions->batch();
    return input;
}

}  // namespace

struct RobotMonitor::Episode {
    msg::EpisodeRef ref;
    std::shared_ptr<const fc::ExpertLibrary> library;
    std::string inherit_from;
    std::uint32_t segment = 0;
    int last_step = 0;
    std::vector<std::vector<float>> embeddings;
    std::vector<std::optional<ActionSamples>> actions;  // per step, as the robot sent them
    std::vector<bool> human;
    std::int64_t last_stamp_ns = 0;
    bool last_historical = false;
    std::vector<DetectorRun> runs;
    bool alert_raised = false;     // a FailureAlert went out in this segment
    struct Vetted {
        int step = 0;
        double index = 0.0;
    };
    std::optional<Vetted> last_alert;  // the last FailureAlert that went out
    std::optional<Vetted> vetted;      // an alert an operator called a false alarm

    // The threshold this episode alerts above, and whether `step` may alert.
    std::optional<double> threshold(std::optional<double> calibrated, double margin) const {
        if (!calibrated || !vetted) return calibrated;
        return std::max(*calibrated, vetted->index * (1.0 + margin));
    }
    bool vetted_step(int step) const { return vetted && step <= vetted->step; }
    std::optional<int> end_step;   // the end is known: finalize when the prefix reaches it
    bool known_ended = false;      // ended before this service saw it (recovery): no alerts
    std::vector<msg::EpisodeEvent> pending_verdicts;
    EndedEpisode outcome;
};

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
    if (current_ && current_->last_step > 0) {
        // Whatever fell behind, the newest step is always evaluated.
        const bool human = current_->human.back();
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
        spdlog::warn("robot '{}': {}; further '{}' problems from this robot are counted in "
                     "armada/detector_status, not logged",
                     robot_id_, detail, problem_name(kind));
    }
}

bool RobotMonitor::start_episode(const msg::PolicyEmbedding& sample, MonitorOutputs& out) {
    if (current_) {
        spdlog::info("robot '{}': {} superseded by {} without an end event", robot_id_,
                     describe(current_->ref), describe(sample.episode()));
        finalize(out);
    }
    const auto& ref = sample.episode();
    LibraryLookup lookup = settings_.libraries->get(ref.task().to_string(), ref.policy_version().to_string());
    if (!lookup.library) {
        problem(InputProblem::no_library, fmt::format("{}: {}: samples ignored", describe(ref),
                                                      lookup.error));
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
    episode->outcome.ref = ref;
    for (const auto& spec : settings_.detectors) {
        episode->runs.push_back(
            {fc::make_detector(spec, lookup.library), fc::AlertTracker(spec.rewind_ratio), {}, false,
             false, 0});
        episode->outcome.keys.push_back(
            {ref.task().to_string(), ref.policy_version().to_string(), spec.name});
    }
    const std::size_t n = settings_.detectors.size();
    episode->outcome.final_index.assign(n, std::nullopt);
    episode->outcome.alerted.assign(n, false);
    episode->outcome.false_alarm_counted.assign(n, false);
    episode->outcome.missed_failure_counted.assign(n, false);
    episode->outcome.evaluated_step.assign(n, 0);
    // Events that came before the episode's samples (a restart replays both histories).
    for (auto it = orphan_events_.begin(); it != orphan_events_.end();) {
        if (!dds::same_episode(it->episode(), ref)) {
            ++it;
            continue;
        }
        if (it->kind() == msg::EVENT_EPISODE_END ||
            (it->kind() == msg::EVENT_VERDICT && dds::verdict_ends_episode(it->verdict()))) {
            episode->end_step = episode->end_step.value_or(static_cast<int>(it->step()));
            episode->known_ended = true;
        }
        if (it->kind() == msg::EVENT_TAKEOVER_START) {
            episode->outcome.policy_only = false;
        }
        if (it->kind() == msg::EVENT_VERDICT) {
            episode->pending_verdicts.push_back(*it);
        }
        it = orphan_events_.erase(it);
    }
    current_ = std::move(episode);
    return true;
}

void RobotMonitor::on_embedding(const EmbeddingWork& work, const std::vector<bool>& newer,
                                MonitorOutputs& out) {
    const msg::PolicyEmbedding& s = work.sample;
    const auto& ref = s.episode();
    for (const auto& ended : ended_) {
        if (dds::same_episode(ended.ref, ref)) {
            problem(InputProblem::ended_episode,
                    fmt::format("{} step {}: the episode already ended; sample ignored",
                                describe(ref), s.step()));
            return;
        }
    }
    if (!current_ || !dds::same_episode(current_->ref, ref)) {
        if (!start_episode(s, out)) {
            return;
        }
    }
    Episode& e = *current_;
    const auto where = [&] { return fmt::format("{} segment {} step {}", describe(ref), s.segment(), s.step()); };
    const auto dimension = static_cast<std::size_t>(e.library->dimension());
    if (s.embedding().size() != dimension) {
        problem(InputProblem::wrong_dimension,
                fmt::format("{}: embedding has {} values, the expert library {}; sample ignored",
                            where(), s.embedding().size(), dimension));
        return;
    }
    double norm = 0.0;
    for (float v : s.embedding()) {
        norm += static_cast<double>(v) * static_cast<double>(v);
    }
    if (!std::isfinite(norm) || norm == 0.0) {
        problem(InputProblem::invalid_values,
                fmt::format("{}: embedding {}; sample ignored", where(),
                            std::isfinite(norm) ? "is all zeros" : "holds NaN or Inf"));
        return;
    }
    const int step = static_cast<int>(s.step());
    if (step > e.library->max_length()) {
        problem(InputProblem::too_long,
                fmt::format("{}: beyond the expert library's length L = {}; sample ignored",
                            where(), e.library->max_length()));
        return;
    }
    if (step == 0) {
        problem(InputProblem::step_backwards, fmt::format("{}: steps start at 1; sample ignored", where()));
        return;
    }
    if (s.segment() < e.segment) {
        problem(InputProblem::stale_segment,
                fmt::format("{}: the episode is already in segment {}; sample ignored", where(),
                            e.segment));
        return;
    }
    if (s.segment() > e.segment) {
        truncate(std::min(step - 1, e.last_step));  // a rewind: the steps after t* leave the prefix
        e.segment = s.segment();
    } else if (step == e.last_step) {
        problem(InputProblem::step_repeated, fmt::format("{}: repeated; sample ignored", where()));
        return;
    } else if (step < e.last_step) {
        problem(InputProblem::step_backwards,
                fmt::format("{}: after step {} of the same segment; sample ignored", where(),
                            e.last_step));
        return;
    }
    if (step > e.last_step + 1) {
        problem(InputProblem::step_gap,
                fmt::format("{}: steps {}..{} missing, filled with the last embedding", where(),
                            e.last_step + 1, step - 1));
    }
    std::optional<ActionSamples> actions;
    if (!s.action_samples().empty()) {
        const fc::ActionBatch batch{s.action_samples(), s.action_sample_count(), s.action_horizon(), s.action_dim()};
        if (auto usable = fc::check_action_batch(batch); !usable) {
            problem(InputProblem::invalid_values,
                    fmt::format("{}: {}; the samples are ignored, the embedding used", where(), usable.error().message));
        } else {
            actions = ActionSamples{std::vector<float>(s.action_samples().begin(), s.action_samples().end()),
                                    s.action_sample_count(), s.action_horizon(), s.action_dim()};
        }
    }
    std::vector<float> embedding(s.embedding().begin(), s.embedding().end());
    while (e.last_step < step) {
        const bool this_step = e.last_step + 1 == step;
        const std::vector<float>& value =
            this_step || e.embeddings.empty() ? embedding : e.embeddings.back();
        const std::optional<ActionSamples> batch = this_step ? actions : std::nullopt;
        for (auto& run : e.runs) {
            (void)run.detector->append(step_input(value, batch));  // validated above; the library checks again
        }
        e.embeddings.push_back(value);
        e.actions.push_back(batch);
        e.human.push_back(this_step && s.human_control());
        ++e.last_step;
    }
    e.last_stamp_ns = s.stamp_ns();
    e.last_historical = work.historical;
    if (s.human_control()) {
        e.outcome.policy_only = false;
        for (auto& run : e.runs) {
            run.tracker.set_human_floor(step);
        }
    }
    for (std::size_t d = 0; d < e.runs.size(); ++d) {
        const auto stride = settings_.detectors[d].float_options.stride;
        if (step % stride != 0) {
            continue;
        }
        if (newer[d]) {
            ++e.runs[d].skipped_in_episode;
            ++skipped_[d];
            e.runs[d].unevaluated = true;
            e.runs[d].skipped_in_segment = true;
            continue;
        }
        evaluate(d, !s.human_control() && !e.known_ended, out);
    }
    // Verdicts wait until the prefix reaches the step they judge.
    for (auto it = e.pending_verdicts.begin(); it != e.pending_verdicts.end();) {
        if (!dds::verdict_ends_episode(it->verdict()) && static_cast<int>(it->step()) <= e.last_step) {
            apply_verdict(*it, e.outcome);
            it = e.pending_verdicts.erase(it);
        } else {
            ++it;
        }
    }
    if (e.end_step && e.last_step >= *e.end_step) {
        finalize(out);
    }
}

void RobotMonitor::evaluate(std::size_t d, bool may_alert, MonitorOutputs& out) {
    Episode& e = *current_;
    DetectorRun& run = e.runs[d];
    run.tracker.set_threshold(e.threshold(settings_.calibrations->threshold(e.outcome.keys[d], e.inherit_from),
                                          settings_.false_alarm_margin));
    auto reading = run.detector->evaluate();
    if (!reading) {
        problem(InputProblem::invalid_values,
                fmt::format("{}: evaluation failed: {}", describe(e.ref), reading.error().message));
        return;
    }
    may_alert = may_alert && !e.vetted_step(reading->step);
    run.last = reading.value();
    run.unevaluated = false;
    ++evaluations_[d];
    const std::int64_t now = now_ns();
    if (!e.last_historical && e.last_stamp_ns > 0 && now >= e.last_stamp_ns) {
        latencies_ms_.add(static_cast<double>(now - e.last_stamp_ns) / 1e6);
    }
    const auto& threshold = run.tracker.threshold();
    if (run.skipped_in_segment && may_alert && threshold && reading->index > *threshold &&
        !run.tracker.alert()) {
        // A skipped step may have crossed first: find the exact first crossing.
        backfill(d, out);
        return;
    }
    emit_index(d, reading.value(), out);
    if (auto alert = run.tracker.observe(reading->step, reading->index, may_alert)) {
        raise_alert(d, *alert, out);
    }
}

void RobotMonitor::backfill(std::size_t d, MonitorOutputs& out) {
    Episode& e = *current_;
    DetectorRun& run = e.runs[d];
    const auto& spec = settings_.detectors[d];
    std::set<int> published;
    for (const auto& point : run.tracker.history()) {
        published.insert(point.step);
    }
    auto fresh = fc::make_detector(spec, e.library);
    fc::AlertTracker tracker(spec.rewind_ratio);
    tracker.set_threshold(run.tracker.threshold());
    for (int t = 1; t <= e.last_step; ++t) {
        const auto i = static_cast<std::size_t>(t - 1);
        (void)fresh->append(step_input(e.embeddings[i], e.actions[i]));  // accepted before
        if (e.human[i]) {
            tracker.set_human_floor(t);
        }
        if (t % spec.float_options.stride != 0 && t != e.last_step) {
            continue;
        }
        auto reading = fresh->evaluate();
        if (!reading) {
            problem(InputProblem::invalid_values, fmt::format("{}: evaluation failed: {}",
                                                              describe(e.ref), reading.error().message));
            return;
        }
        if (!published.contains(t)) {
            emit_index(d, reading.value(), out);
        }
        if (auto alert = tracker.observe(t, reading->index, !e.human[i] && !e.known_ended && !e.vetted_step(t))) {
            raise_alert(d, *alert, out);
        }
        run.last = reading.value();
    }
    // The fresh state is exactly an uninterrupted run's: continue from it.
    run.detector = std::move(fresh);
    run.tracker = std::move(tracker);
    run.skipped_in_segment = false;
}

void RobotMonitor::emit_index(std::size_t d, const fc::Reading& reading, MonitorOutputs& out) {
    const Episode& e = *current_;
    const DetectorRun& run = e.runs[d];
    const std::int64_t now = now_ns();
    msg::FloatIndex index;
    index.robot_id(robot_id_);
    index.episode(e.ref);
    index.segment(e.segment);
    index.step(static_cast<std::uint32_t>(reading.step));
    index.detector(settings_.detectors[d].name);
    index.index(reading.index);
    index.has_threshold(run.tracker.threshold().has_value());
    index.threshold(run.tracker.threshold().value_or(0.0));
    index.best_expert(reading.best_expert);
    index.skipped_evaluations(run.skipped_in_episode);
    index.stamp_ns(now);
    index.latency_us(e.last_stamp_ns > 0 && now >= e.last_stamp_ns
                         ? static_cast<std::uint32_t>(std::min<std::int64_t>(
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
    ++alerts_;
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
    e.last_alert = Episode::Vetted{alert.step, alert.index};
    message.stamp_ns(now_ns());
    out.alerts.push_back(message);
    spdlog::info("robot '{}': ALERT {} step {}: {} {:.6f} > threshold {:.6f}; rewind to step {}",
                 robot_id_, describe(e.ref), alert.step, name, alert.index, alert.threshold,
                 alert.rewind_step);
}

void RobotMonitor::truncate(int steps) {
    Episode& e = *current_;
    e.embeddings.resize(static_cast<std::size_t>(steps));
    e.actions.resize(static_cast<std::size_t>(steps));
    e.human.resize(static_cast<std::size_t>(steps));
    int human_floor = 0;
    for (int t = steps; t >= 1; --t) {
        if (e.human[static_cast<std::size_t>(t - 1)]) {
            human_floor = t;
            break;
        }
    }
    if (e.vetted) human_floor = std::max(human_floor, e.vetted->step);  // alerts come after it (vetted_step)
    for (std::size_t d = 0; d < e.runs.size(); ++d) {
        DetectorRun& run = e.runs[d];
        run.detector = fc::make_detector(settings_.detectors[d], e.library);
        for (std::size_t i = 0; i < e.embeddings.size(); ++i) {
            (void)run.detector->append(step_input(e.embeddings[i], e.actions[i]));  // accepted before
        }
        run.tracker.truncate(steps);
        run.tracker.set_human_floor(human_floor);
        if (run.last && run.last->step > steps) {
            run.last.reset();
        }
        run.unevaluated = false;
        run.skipped_in_segment = false;
    }
    e.last_step = steps;
    e.alert_raised = false;
    e.outcome.policy_only = false;
}

void RobotMonitor::finalize(MonitorOutputs& out) {
    Episode& e = *current_;
    for (std::size_t d = 0; d < e.runs.size(); ++d) {
        if (e.last_step > 0 && (!e.runs[d].last || e.runs[d].last->step != e.last_step)) {
            evaluate(d, false, out);  // the final index is the last step's, whatever the stride
        }
        if (e.runs[d].last) {
            e.outcome.final_index[d] = e.runs[d].last->index;
            e.outcome.evaluated_step[d] = e.runs[d].last->step;
        }
    }
    e.outcome.segment = e.segment;
    e.outcome.last_step = e.last_step;
    ended_.push_back(std::move(e.outcome));
    while (ended_.size() > ended_episodes_kept) {
        ended_.pop_front();
    }
    for (const auto& verdict : e.pending_verdicts) {
        apply_verdict(verdict, ended_.back());
    }
    current_.reset();
}

void RobotMonitor::on_event(const msg::EpisodeEvent& event, MonitorOutputs& out) {
    const auto& ref = event.episode();
    const bool current = current_ && dds::same_episode(current_->ref, ref);
    EndedEpisode* ended = nullptr;
    for (auto& candidate : ended_) {
        if (dds::same_episode(candidate.ref, ref)) {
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
        case msg::EVENT_VERDICT:
            break;
        case msg::EVENT_TAKEOVER_END:
        case msg::EVENT_HAND_BACK:
        case msg::EVENT_REWIND_DONE:
            return;  // the embeddings' segments and human_control flags carry these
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
            for (auto& run : e.runs) run.tracker.set_human_floor(e.vetted->step);  // alerts come after it (vetted_step)
        }
        e.pending_verdicts.push_back(event);
        if (!dds::verdict_ends_episode(event.verdict())) {
            if (static_cast<int>(event.step()) <= e.last_step) {
                apply_verdict(event, e.outcome);
                e.pending_verdicts.pop_back();
            }
            return;
        }
    }
    e.end_step = e.end_step.value_or(static_cast<int>(event.step()));
    if (e.last_step >= *e.end_step) {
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
            case msg::VERDICT_DISCARDED:
                break;
        }
    }
    if (updates.empty()) {
        return;
    }
    const std::string key =
        event.event_id().size() == 0
            ? fmt::format("{}/{}/{}/{}/{}", robot_id_, o.ref.task(), o.ref.policy_version(),
                          o.ref.episode(), static_cast<int>(event.verdict()))
            : fmt::format("{}/{}", robot_id_, event.event_id());
    if (settings_.calibrations->apply(key, updates)) {
        spdlog::info("robot '{}': verdict '{}' on {}: {} calibration change(s)", robot_id_,
                     dds::verdict_name(event.verdict()), describe(o.ref), updates.size());
    }
}

std::vector<msg::DetectorStatus> RobotMonitor::status() const {
    std::vector<msg::DetectorStatus> statuses;
    msg::InputProblemCounts counts;
    counts.wrong_dimension(problems_[0]);
    counts.invalid_values(problems_[1]);
    counts.step_backwards(problems_[2]);
    counts.step_repeated(problems_[3]);
    counts.step_gap(problems_[4]);
    counts.too_long(problems_[5]);
    counts.ended_episode(problems_[6]);
    counts.stale_segment(problems_[7]);
    counts.no_library(problems_[8]);
    counts.queue_overflow(problems_[9]);
    const auto p50 = static_cast<float>(latencies_ms_.percentile(50.0));
    const auto p90 = static_cast<float>(latencies_ms_.percentile(90.0));
    const auto p99 = static_cast<float>(latencies_ms_.percentile(99.0));
    for (std::size_t d = 0; d < settings_.detectors.size(); ++d) {
        msg::DetectorStatus s;
        s.robot_id(robot_id_);
        s.detector(settings_.detectors[d].name);
        s.service_id(settings_.service_id);
        if (current_) {
            const DetectorRun& run = current_->runs[d];
            s.episode(current_->ref);
            s.segment(current_->segment);
            s.step(static_cast<std::uint32_t>(current_->last_step));
            if (run.last) {
                s.evaluated_step(static_cast<std::uint32_t>(run.last->step));
                s.index(run.last->index);
            }
            s.has_threshold(run.tracker.threshold().has_value());
            s.threshold(run.tracker.threshold().value_or(0.0));
            s.alerted(run.tracker.alert().has_value());
        } else if (!ended_.empty()) {
            const EndedEpisode& last = ended_.back();
            s.episode(last.ref);
            s.segment(last.segment);
            s.step(static_cast<std::uint32_t>(last.last_step));
            s.evaluated_step(static_cast<std::uint32_t>(last.evaluated_step[d]));
            s.index(last.final_index[d].value_or(0.0));
            s.alerted(last.alerted[d]);
        }
        s.evaluations(evaluations_[d]);
        s.skipped_evaluations(skipped_[d]);
        s.latency_p50_ms(p50);
        s.latency_p90_ms(p90);
        s.latency_p99_ms(p99);
        s.problems(counts);
        s.last_problem(last_problem_.substr(0, msg::TEXT_MAX));
        s.stamp_ns(now_ns());
        statuses.push_back(std::move(s));
    }
    return statuses;
}

RobotMonitor::Totals RobotMonitor::totals() const {
    Totals t;
    for (std::size_t d = 0; d < evaluations_.size(); ++d) {
        t.evaluations += evaluations_[d];
        t.skipped += skipped_[d];
    }
    t.alerts = alerts_;
    for (auto count : problems_) {
        t.problems += count;
    }
    return t;
}

}  // namespace armada::float_service
