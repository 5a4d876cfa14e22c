#include "armada/analysis/metrics.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "armada/common/statistics.hpp"

namespace armada::analysis {

using recording::EpisodeTrace;
using recording::Outcome;

Distribution distribution(const std::vector<double>& values) {
    Distribution d;
    d.count = values.size();
    if (values.empty()) {
        return d;
    }
    d.p50 = percentile(values, 50);
    d.p90 = percentile(values, 90);
    d.p99 = percentile(values, 99);
    d.max = *std::max_element(values.begin(), values.end());
    d.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
    return d;
}

const char* labels_name(Labels labels) {
    return labels == Labels::ground_truth ? "ground_truth" : "operators";
}

namespace {

// Whether the policy failed, by the group's kind of label; none without one.
std::optional<bool> policy_failed(const EpisodeTrace& e, Labels labels) {
    if (labels == Labels::ground_truth) {
        return e.truth ? std::optional<bool>(!e.truth->policy_would_succeed) : std::nullopt;
    }
    switch (e.outcome) {
        case Outcome::policy_failure: return true;
        case Outcome::policy_success: return false;
        default: return std::nullopt;
    }
}

bool done_in_the_end(const EpisodeTrace& e, Labels labels) {
    return labels == Labels::ground_truth ? e.truth && e.truth->task_done : e.verdict == msg::VERDICT_SUCCESS;
}

std::optional<double> ratio(std::uint64_t part, std::uint64_t whole) {
    if (whole == 0) {
        return std::nullopt;
    }
    return static_cast<double>(part) / static_cast<double>(whole);
}

// The fleet's work in an episode, added to a group's or the whole fleet's counts.
template <class Counts>
void add_work(Counts& c, const EpisodeTrace& e) {
    c.steps += e.steps.size();
    c.human_steps += e.human_steps();
    c.rewinds += static_cast<std::uint32_t>(std::count_if(
        e.events.begin(), e.events.end(), [](const auto& ev) { return ev.kind() == msg::EVENT_REWIND_DONE; }));
    c.rewound_steps += e.rewound_steps;
    c.takeovers += e.takeovers;
}

void count(DetectionMetrics& m, const EpisodeTrace& e) {
    if (m.first_start_ns == 0 || e.start_ns < m.first_start_ns) m.first_start_ns = e.start_ns;
    const auto failed = policy_failed(e, m.labels);
    if (!failed) {
        ++(e.outcome == Outcome::discarded    ? m.discarded
           : e.outcome == Outcome::unfinished ? m.unfinished
                                              : m.unlabelled);
        return;
    }
    ++m.episodes;
    DetectionMetrics::EpisodePart part;
    part.failed = *failed;
    part.alerted = m.detector != "none" && e.first_alert_step(m.detector).has_value();
    if (part.failed) {
        ++m.failures;
        ++(part.alerted ? m.true_positives : m.false_negatives);
    } else {
        ++m.successes;
        ++(part.alerted ? m.false_positives : m.true_negatives);
        if (const auto points = e.indices.find(m.detector); points != e.indices.end()) {
            for (const auto& p : points->second) {
                if (!p.human && p.has_threshold) {
                    ++part.negative_steps;
                    part.true_negative_steps += p.index <= p.threshold ? 1 : 0;
                }
            }
        }
    }
    m.negative_steps += part.negative_steps;
    m.true_negative_steps += part.true_negative_steps;
    m.final_successes += done_in_the_end(e, m.labels) ? 1 : 0;
    part.steps = e.steps.size();
    part.human_steps = e.human_steps();
    m.parts.push_back(part);
    add_work(m, e);
}

// The rates that are no single proportion of episodes, over resampled episodes.
void bootstrap_intervals(DetectionMetrics& m) {
    const auto& parts = m.parts;
    const auto counts = [&](const std::vector<std::size_t>& sample) {
        DetectionCounts c;
        for (const auto i : sample) c.add(parts[i].failed, parts[i].alerted);
        return c;
    };
    const auto step_rate = [&](auto part_of, auto whole_of) {
        return [&, part_of, whole_of](const std::vector<std::size_t>& sample) {
            std::uint64_t part = 0, whole = 0;
            for (const auto i : sample) {
                part += part_of(parts[i]);
                whole += whole_of(parts[i]);
            }
            return ratio(part, whole);
        };
    };
    m.accuracy_interval = bootstrap(parts.size(), [&](const auto& s) { return counts(s).accuracy(); });
    m.weighted_accuracy_interval =
        bootstrap(parts.size(), [&](const auto& s) { return counts(s).weighted_accuracy(); });
    m.sample_tnr_interval = bootstrap(parts.size(), step_rate([](const auto& p) { return p.true_negative_steps; },
                                                              [](const auto& p) { return p.negative_steps; }));
    m.human_intervention_interval = bootstrap(
        parts.size(), step_rate([](const auto& p) { return p.human_steps; }, [](const auto& p) { return p.steps; }));
}

void finish(DetectionMetrics& m) {
    const DetectionCounts c = m.counts();
    m.tpr = c.tpr();
    m.tnr = c.tnr();
    m.success_rate = c.success_rate();
    m.accuracy = c.accuracy();
    m.weighted_accuracy = c.weighted_accuracy();
    // Recordings know no failure step: the steps of successful episodes whose index stayed at or below Λ.
    m.sample_tnr = ratio(m.true_negative_steps, m.negative_steps);
    m.final_success_rate = ratio(m.final_successes, m.episodes);
    m.human_intervention_rate = ratio(m.human_steps, m.steps);
    bootstrap_intervals(m);
}

std::vector<DetectionMetrics> detection_metrics(const std::vector<EpisodeTrace>& episodes, Labels labels) {
    if (labels == Labels::ground_truth &&
        std::none_of(episodes.begin(), episodes.end(), [](const auto& e) { return e.truth.has_value(); })) {
        return {};
    }
    // The detectors that ran for each (task, round).
    std::map<std::pair<std::string, std::string>, std::set<std::string>> detectors;
    for (const auto& e : episodes) {
        auto& names = detectors[{e.id.task, e.id.policy_version}];
        for (const auto& [name, points] : e.indices) names.insert(name);
        for (const auto& a : e.alerts) names.insert(a.detector().to_string());
    }
    std::vector<DetectionMetrics> groups;
    for (auto& [key, names] : detectors) {
        if (names.empty()) names.insert("none");
        for (const auto& name : names) {
            DetectionMetrics m;
            m.task = key.first;
            m.policy_version = key.second;
            m.detector = name;
            m.labels = labels;
            for (const auto& e : episodes) {
                if (e.id.task == m.task && e.id.policy_version == m.policy_version) count(m, e);
            }
            finish(m);
            groups.push_back(std::move(m));
        }
    }
    std::stable_sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) {
        return std::tie(a.task, a.first_start_ns, a.detector) < std::tie(b.task, b.first_start_ns, b.detector);
    });
    return groups;
}

void queue_metrics(const recording::Recording& r, FleetMetrics& f) {
    std::map<std::string, std::int64_t> enqueued;
    for (const auto& s : r.requests) {
        // A withdrawal is the same request leaving the queue (or, first in a file, one served before it began).
        if (!s.msg.withdrawn()) enqueued.try_emplace(s.msg.request_id().to_string(), s.msg.enqueued_ns());
    }
    std::map<std::string, std::int64_t> activated;
    for (const auto& s : r.assignments) {
        if (s.msg.state() == msg::ASSIGNMENT_ACTIVE)
            activated.try_emplace(s.msg.request_id().to_string(), s.msg.stamp_ns());
    }
    std::vector<double> waits;
    for (const auto& [id, at] : enqueued) {
        const auto active = activated.find(id);
        if (active == activated.end()) {
            ++f.unserved;
            continue;
        }
        ++f.served;
        waits.push_back(static_cast<double>(active->second - at) / 1e6);
    }
    f.requests = enqueued.size();
    f.queue_wait_ms = distribution(waits);
}

void latency_metrics(const recording::Recording& r, FleetMetrics& f) {
    using StepKey = std::tuple<std::string, std::string, std::string, std::uint32_t, std::uint32_t, std::uint32_t>;
    auto key = [](const auto& m) {
        return StepKey{m.robot_id().to_string(),
                       m.episode().task().to_string(),
                       m.episode().policy_version().to_string(),
                       m.episode().episode(),
                       m.segment(),
                       m.step()};
    };
    std::map<StepKey, std::int64_t> stamped;
    for (const auto& e : r.embeddings) stamped.try_emplace(key(e.msg), e.msg.stamp_ns());
    std::vector<double> alert_ms;
    for (const auto& a : r.alerts) {
        if (const auto e = stamped.find(key(a.msg)); e != stamped.end()) {
            alert_ms.push_back(static_cast<double>(a.msg.stamp_ns() - e->second) / 1e6);
        }
    }
    std::vector<double> index_ms;
    index_ms.reserve(r.indices.size());
    for (const auto& i : r.indices) index_ms.push_back(i.msg.latency_us() / 1e3);
    f.alert_latency_ms = distribution(alert_ms);
    f.index_latency_ms = distribution(index_ms);
}

void operator_metrics(const recording::Recording& r, FleetMetrics& f) {
    std::map<std::string, std::vector<const msg::OperatorStatus*>> by_operator;
    for (const auto& s : r.operators) by_operator[s.msg.operator_id().to_string()].push_back(&s.msg);
    double busy_total = 0, observed_total = 0;
    for (auto& [id, statuses] : by_operator) {
        std::stable_sort(statuses.begin(), statuses.end(),
                         [](auto* a, auto* b) { return a->stamp_ns() < b->stamp_ns(); });
        OperatorTimeline t;
        t.operator_id = id;
        t.first_seen_ns = statuses.front()->stamp_ns();
        std::optional<BusyInterval> open;
        for (const auto* s : statuses) {
            const bool busy = s->state() == msg::OPERATOR_BUSY;
            if (open && (!busy || s->robot_id().to_string() != open->robot_id)) {
                open->end_ns = s->stamp_ns();
                t.busy.push_back(*open);
                open.reset();
            }
            if (busy && !open) open = BusyInterval{s->stamp_ns(), 0, s->robot_id().to_string()};
        }
        const std::int64_t end = std::max<std::int64_t>(f.end_ns, statuses.back()->stamp_ns());
        if (open) {
            open->end_ns = end;
            t.busy.push_back(*open);
        }
        for (const auto& b : t.busy) t.busy_s += static_cast<double>(b.end_ns - b.start_ns) / 1e9;
        t.observed_s = static_cast<double>(end - t.first_seen_ns) / 1e9;
        if (t.observed_s > 0) t.occupancy = t.busy_s / t.observed_s;
        busy_total += t.busy_s;
        observed_total += t.observed_s;
        f.operators.push_back(std::move(t));
    }
    if (observed_total > 0) f.occupancy = busy_total / observed_total;
}

}  // namespace

DetectionMetrics combine(const std::vector<DetectionMetrics>& groups, const std::string& detector) {
    DetectionMetrics m;  // task and policy version empty: all of them
    m.detector = detector;
    for (const auto& g : groups) {
        if (g.detector != detector) continue;
        m.labels = g.labels;
        m.episodes += g.episodes;
        m.successes += g.successes;
        m.failures += g.failures;
        m.true_positives += g.true_positives;
        m.false_negatives += g.false_negatives;
        m.false_positives += g.false_positives;
        m.true_negatives += g.true_negatives;
        m.discarded += g.discarded;
        m.unfinished += g.unfinished;
        m.unlabelled += g.unlabelled;
        m.negative_steps += g.negative_steps;
        m.true_negative_steps += g.true_negative_steps;
        m.final_successes += g.final_successes;
        m.steps += g.steps;
        m.human_steps += g.human_steps;
        m.rewinds += g.rewinds;
        m.rewound_steps += g.rewound_steps;
        m.takeovers += g.takeovers;
        m.parts.insert(m.parts.end(), g.parts.begin(), g.parts.end());
    }
    finish(m);
    return m;
}

Analysis analyze(const recording::Recording& recording) {
    Analysis a;
    a.files = recording.files;
    a.warnings = recording.warnings;
    a.undecodable = recording.undecodable;
    a.episodes = recording::episode_traces(recording);
    a.truth_groups = detection_metrics(a.episodes, Labels::ground_truth);
    a.operator_groups = detection_metrics(a.episodes, Labels::operators);
    for (const auto& t : recording.thresholds) {
        const auto& s = t.msg;
        a.thresholds.push_back({s.task().to_string(), s.policy_version().to_string(), s.detector().to_string(),
                                s.stamp_ns(), s.delta(), s.has_threshold(), s.threshold(), s.calibration_count()});
    }
    std::stable_sort(a.thresholds.begin(), a.thresholds.end(),
                     [](const auto& x, const auto& y) { return x.stamp_ns < y.stamp_ns; });
    a.fleet.start_ns = static_cast<std::int64_t>(recording.start_time);
    a.fleet.end_ns = static_cast<std::int64_t>(recording.end_time);
    for (const auto& e : a.episodes) {
        if (e.start_ns != 0 && (a.fleet.start_ns == 0 || e.start_ns < a.fleet.start_ns)) a.fleet.start_ns = e.start_ns;
        a.fleet.end_ns = std::max(a.fleet.end_ns, e.end_ns);
        ++a.fleet.episodes;
        add_work(a.fleet, e);
    }
    a.fleet.human_intervention_rate = ratio(a.fleet.human_steps, a.fleet.steps);
    std::vector<std::pair<std::uint64_t, std::uint64_t>> work;  // per episode: human steps, steps
    for (const auto& e : a.episodes) work.emplace_back(e.human_steps(), e.steps.size());
    a.fleet.human_intervention_interval = bootstrap(work.size(), [&](const std::vector<std::size_t>& sample) {
        std::uint64_t human = 0, steps = 0;
        for (const auto i : sample) {
            human += work[i].first;
            steps += work[i].second;
        }
        return ratio(human, steps);
    });
    queue_metrics(recording, a.fleet);
    latency_metrics(recording, a.fleet);
    operator_metrics(recording, a.fleet);
    return a;
}

}  // namespace armada::analysis
