#include "armada/recording/episode_trace.hpp"

#include <algorithm>

#include "armada/messages/episodes.hpp"

namespace armada::recording {

const char* outcome_name(Outcome outcome) {
    switch (outcome) {
        case Outcome::policy_success: return "policy_success";
        case Outcome::policy_failure: return "policy_failure";
        case Outcome::discarded: return "discarded";
        case Outcome::unfinished: return "unfinished";
        case Outcome::unlabelled: return "unlabelled";
    }
    return "unknown";
}

std::optional<std::uint32_t> EpisodeTrace::first_alert_step(const std::string& detector) const {
    for (const auto& a : alerts) {
        if (a.detector().to_string() == detector) {
            return a.step();
        }
    }
    const auto points = indices.find(detector);
    if (points == indices.end()) {
        return std::nullopt;
    }
    for (const auto& p : points->second) {
        if (!p.human && p.has_threshold && p.index > p.threshold) {
            return p.step;
        }
    }
    return std::nullopt;
}

std::uint32_t EpisodeTrace::human_steps() const {
    return static_cast<std::uint32_t>(std::count_if(steps.begin(), steps.end(), [](const auto& s) { return s.human; }));
}

namespace {

EpisodeId id_of(const std::string& robot, const msg::EpisodeRef& ref) {
    return {robot, ref.task().to_string(), ref.policy_version().to_string(), ref.episode()};
}

struct Builder {
    EpisodeTrace trace;
    std::map<std::pair<std::uint32_t, std::uint32_t>, bool> human;  // (segment, step) -> a human drove it
    bool stamped = false;

    void stamp(std::int64_t ns) {
        if (!stamped || ns < trace.start_ns) trace.start_ns = ns;
        trace.end_ns = stamped ? std::max(trace.end_ns, ns) : ns;
        stamped = true;
    }

    void add(const msg::PolicyEmbedding& e) {
        auto& steps = trace.steps;
        if (!steps.empty()) {
            const StepInfo& last = steps.back();
            if (e.segment() < last.segment || (e.segment() == last.segment && e.step() <= last.step)) {
                return;  // stale or repeated
            }
            if (e.segment() > last.segment) {
                const auto from =
                    std::find_if(steps.begin(), steps.end(), [&](const auto& s) { return s.step >= e.step(); });
                trace.rewound_steps += static_cast<std::uint32_t>(steps.end() - from);
                steps.erase(from, steps.end());
            }
        }
        steps.push_back({e.step(), e.segment(), e.human_control(), e.stamp_ns()});
        human[{e.segment(), e.step()}] = e.human_control();
        stamp(e.stamp_ns());
    }

    void add(const msg::FloatIndex& f) {
        IndexPoint p{f.step(),      f.segment(),    f.index(),    f.has_threshold(),
                     f.threshold(), f.latency_us(), f.stamp_ns(), false};
        const auto h = human.find({f.segment(), f.step()});
        p.human = h != human.end() && h->second;
        trace.indices[f.detector().to_string()].push_back(p);
    }

    void finish() {
        bool intervened = false;
        bool takeover_pending = false;
        bool failure_verdict = false;
        std::optional<msg::Verdict> closing;
        bool stopped = false;
        for (const auto& e : trace.events) {
            stamp(e.stamp_ns());
            switch (e.kind()) {
                case msg::EVENT_EPISODE_END:
                    trace.ended = true;
                    stopped = e.end_reason() == msg::END_STOPPED;
                    if (e.truth().known()) {
                        trace.truth = GroundTruth{e.truth().policy_would_succeed(), e.truth().task_done()};
                    }
                    break;
                case msg::EVENT_TAKEOVER_START:
                    ++trace.takeovers;
                    takeover_pending = true;
                    trace.operators.insert(e.source_id().to_string());
                    break;
                case msg::EVENT_VERDICT:
                    // A verdict after the end is a reviewer's, who took no part in the episode.
                    if (e.source_id().to_string() != trace.id.robot_id && !trace.ended) {
                        trace.operators.insert(e.source_id().to_string());
                    }
                    if (e.verdict() == msg::VERDICT_FALSE_ALARM) {
                        takeover_pending = false;
                    } else if (messages::verdict_ends_episode(e.verdict()) && !closing) {
                        closing = e.verdict();
                        trace.verdict_source = e.source_id().to_string();
                        failure_verdict =
                            e.verdict() == msg::VERDICT_FAILURE || e.verdict() == msg::VERDICT_MISSED_FAILURE;
                        intervened = intervened || takeover_pending;
                    }
                    break;
                case msg::EVENT_HAND_BACK:
                    intervened = intervened || takeover_pending;
                    takeover_pending = false;
                    break;
                default: break;
            }
        }
        intervened = intervened || takeover_pending;
        trace.verdict = closing.value_or(msg::VERDICT_NONE);
        if (closing && *closing == msg::VERDICT_DISCARDED) {
            trace.outcome = Outcome::discarded;
        } else if (!closing) {
            // Ran to its end without anybody's verdict (the step cap), or stopped, or no end seen.
            trace.outcome = trace.ended && !stopped ? Outcome::unlabelled : Outcome::unfinished;
        } else {
            trace.outcome = failure_verdict || intervened ? Outcome::policy_failure : Outcome::policy_success;
        }
    }
};

}  // namespace

std::vector<EpisodeTrace> episode_traces(const Recording& recording) {
    std::map<EpisodeId, Builder> builders;
    auto builder = [&](const std::string& robot, const msg::EpisodeRef& ref) -> Builder& {
        auto [it, inserted] = builders.try_emplace(id_of(robot, ref));
        if (inserted) {
            it->second.trace.id = it->first;
        }
        return it->second;
    };
    for (const auto& e : recording.embeddings) {
        builder(e.msg.robot_id().to_string(), e.msg.episode()).add(e.msg);
    }
    for (const auto& f : recording.indices) {
        builder(f.msg.robot_id().to_string(), f.msg.episode()).add(f.msg);
    }
    for (const auto& a : recording.alerts) {
        builder(a.msg.robot_id().to_string(), a.msg.episode()).trace.alerts.push_back(a.msg);
    }
    for (const auto& e : recording.events) {
        builder(e.msg.robot_id().to_string(), e.msg.episode()).trace.events.push_back(e.msg);
    }
    for (const auto& a : recording.assignments) {
        if (a.msg.state() == msg::ASSIGNMENT_ACTIVE) {
            builder(a.msg.robot_id().to_string(), a.msg.episode())
                .trace.operators.insert(a.msg.operator_id().to_string());
        }
    }
    std::vector<EpisodeTrace> traces;
    traces.reserve(builders.size());
    for (auto& [id, b] : builders) {
        b.finish();
        traces.push_back(std::move(b.trace));
    }
    return traces;
}

}  // namespace armada::recording
