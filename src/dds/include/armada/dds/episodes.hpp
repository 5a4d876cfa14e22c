#pragma once

// What every service says about episodes and verdicts the same way: which
// episode a sample is of, which verdicts end one, and the verdicts' names
// (in logs, the episode store and on the command line).

#include <optional>
#include <string_view>

#include <armada/msg/common.h>
#include <armada/msg/episode.h>

namespace armada::dds {

inline bool same_episode(const msg::EpisodeRef& a, const msg::EpisodeRef& b) {
    return a.episode() == b.episode() && a.task() == b.task() && a.policy_version() == b.policy_version();
}

// A verdict that closes the episode; a false alarm lets the policy continue.
inline bool verdict_ends_episode(msg::Verdict verdict) {
    return verdict == msg::VERDICT_SUCCESS || verdict == msg::VERDICT_FAILURE ||
           verdict == msg::VERDICT_MISSED_FAILURE || verdict == msg::VERDICT_DISCARDED;
}

inline const char* verdict_name(msg::Verdict verdict) {
    switch (verdict) {
        case msg::VERDICT_NONE: return "none";
        case msg::VERDICT_SUCCESS: return "success";
        case msg::VERDICT_FAILURE: return "failure";
        case msg::VERDICT_FALSE_ALARM: return "false_alarm";
        case msg::VERDICT_MISSED_FAILURE: return "missed_failure";
        case msg::VERDICT_DISCARDED: return "discarded";
    }
    return "unknown";
}

inline std::optional<msg::Verdict> parse_verdict(std::string_view name) {
    for (auto v : {msg::VERDICT_NONE, msg::VERDICT_SUCCESS, msg::VERDICT_FAILURE, msg::VERDICT_FALSE_ALARM,
                   msg::VERDICT_MISSED_FAILURE, msg::VERDICT_DISCARDED}) {
        if (name == verdict_name(v)) {
            return v;
        }
    }
    return std::nullopt;
}

}  // namespace armada::dds
