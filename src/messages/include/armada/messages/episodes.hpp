#pragma once

// What every service says about episodes and verdicts the same way: which
// episode a sample is of, which verdicts end one, and the verdicts' names
// (in logs, the episode store and on the command line).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>

#include <armada/msg/common.h>
#include <armada/msg/episode.h>

namespace armada::messages {

inline bool same_episode(const msg::EpisodeRef& a, const msg::EpisodeRef& b) {
    return a.episode() == b.episode() && a.task() == b.task() && a.policy_version() == b.policy_version();
}

// One control step of one episode (task, policy version, number, segment,
// step): what an Observation and the PolicyAction answering it share.
using StepKey = std::tuple<std::string, std::string, std::uint32_t, std::uint32_t, std::uint32_t>;

inline StepKey step_key(const msg::EpisodeRef& e, std::uint32_t segment, std::uint32_t step) {
    return {e.task().to_string(), e.policy_version().to_string(), e.episode(), segment, step};
}

// A verdict that closes the episode; a false alarm lets the policy continue.
bool verdict_ends_episode(msg::Verdict verdict);
const char* verdict_name(msg::Verdict verdict);
std::optional<msg::Verdict> parse_verdict(std::string_view name);

}  // namespace armada::messages
