#pragma once

// The episodes a recording tells, one per (robot, task, policy version,
// episode): the steps as they stand after rewinds (a rewind to t* continues
// at t* + 1 of the next segment, so a later segment's step replaces the
// earlier segments' steps from there on), every detector evaluation, the
// alerts, the events, the final verdict and the operators who took part.
//
// The label the paper's metrics need, whether the policy failed, comes from
// the humans' and robots' verdicts as the FLOAT service reads them:
// a failure or missed-failure verdict, or a takeover that no false-alarm
// verdict retracted, means the policy failed; an episode that ended otherwise
// succeeded under the policy. Discarded and unfinished episodes carry no label.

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

enum class Outcome { policy_success, policy_failure, discarded, unfinished };
const char* outcome_name(Outcome outcome);

struct EpisodeTrace {
    EpisodeId id;
    std::vector<StepInfo> steps;                           // final: rewound steps removed
    std::uint32_t rewound_steps = 0;                       // steps rewinds took out
    std::map<std::string, std::vector<IndexPoint>> indices;  // per detector, as evaluated
    std::vector<msg::FailureAlert> alerts;
    std::vector<msg::EpisodeEvent> events;
    std::set<std::string> operators;                       // took over or gave a verdict
    std::uint32_t takeovers = 0;
    bool ended = false;
    msg::Verdict verdict = msg::VERDICT_NONE;              // the verdict that closed it
    std::string verdict_source;
    Outcome outcome = Outcome::unfinished;
    std::int64_t start_ns = 0;                             // first and last sample stamp
    std::int64_t end_ns = 0;

    // The detector's first crossing on a policy step (its alert, also for a shadow detector).
    std::optional<std::uint32_t> first_alert_step(const std::string& detector) const;
    std::uint32_t human_steps() const;
};

// In EpisodeId order.
std::vector<EpisodeTrace> episode_traces(const Recording& recording);

}  // namespace armada::recording
