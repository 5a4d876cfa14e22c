#pragma once

// The episodes a recording tells, one per (robot, task, policy version,
// episode): the steps as they stand after rewinds (a rewind to t* continues
// at t* + 1 of the next segment, so a later segment's step replaces the
// earlier segments' steps from there on), every detector evaluation, the
// alerts, the events, the final verdict and the operators who took part.
//
// Two kinds of label say whether the policy failed, and they are kept apart:
// - the operators' (`outcome`), from the verdicts as the FLOAT service reads
//   them: a failure or missed-failure verdict, or a takeover that no
//   false-alarm verdict retracted, means the policy failed; an episode closed
//   otherwise succeeded under the policy. Discarded, unlabelled (ran to the
//   step cap and nobody judged it) and unfinished (stopped, or no end
//   recorded) episodes carry none;
// - the ground truth (`truth`), where the robot's backend knew it (the
//   simulation) and carried it on its EPISODE_END event: whether the policy
//   alone would have finished the task.

#include <compare>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "armada/recording/recording.hpp"

namespace armada::recording {

struct EpisodeId {
    std::string robot_id;
    std::string task;
    std::string policy_version;
    std::uint32_t episode = 0;
    auto operator<=>(const EpisodeId&) const = default;
};

struct StepInfo {
    std::uint32_t step = 0;
    std::uint32_t segment = 0;
    bool human = false;
    std::int64_t stamp_ns = 0;
};

struct IndexPoint {
    std::uint32_t step = 0;
    std::uint32_t segment = 0;
    double index = 0.0;
    bool has_threshold = false;
    double threshold = 0.0;
    std::uint32_t latency_us = 0;
    std::int64_t stamp_ns = 0;
    bool human = false;  // evaluated on a step a human drove
};

enum class Outcome { policy_success, policy_failure, discarded, unfinished, unlabelled };
const char* outcome_name(Outcome outcome);

struct GroundTruth {
    bool policy_would_succeed = false;  // the policy alone, from the start, would have finished
    bool task_done = false;             // done at the end, with help or not
};

struct EpisodeTrace {
    EpisodeId id;
    std::vector<StepInfo> steps;                             // final: rewound steps removed
    std::uint32_t rewound_steps = 0;                         // steps rewinds took out
    std::map<std::string, std::vector<IndexPoint>> indices;  // per detector, as evaluated
    std::vector<msg::FailureAlert> alerts;
    std::vector<msg::EpisodeEvent> events;
    std::set<std::string> operators;  // took over or gave a verdict
    std::uint32_t takeovers = 0;
    bool ended = false;
    msg::Verdict verdict = msg::VERDICT_NONE;  // the verdict that closed it
    std::string verdict_source;
    Outcome outcome = Outcome::unfinished;  // the operators' label
    std::optional<GroundTruth> truth;       // none where the backend could not tell
    std::int64_t start_ns = 0;              // first and last sample stamp
    std::int64_t end_ns = 0;

    // The detector's first crossing on a policy step (its alert, also for a shadow detector).
    std::optional<std::uint32_t> first_alert_step(const std::string& detector) const;
    std::uint32_t human_steps() const;
};

// In EpisodeId order.
std::vector<EpisodeTrace> episode_traces(const Recording& recording);

}  // namespace armada::recording
