#include "armada/messages/episodes.hpp"

namespace armada::messages {

bool verdict_ends_episode(msg::Verdict verdict) {
    return verdict == msg::VERDICT_SUCCESS || verdict == msg::VERDICT_FAILURE ||
           verdict == msg::VERDICT_MISSED_FAILURE || verdict == msg::VERDICT_DISCARDED;
}

const char* verdict_name(msg::Verdict verdict) {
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

std::optional<msg::Verdict> parse_verdict(std::string_view name) {
    for (auto v : {msg::VERDICT_NONE, msg::VERDICT_SUCCESS, msg::VERDICT_FAILURE, msg::VERDICT_FALSE_ALARM,
                   msg::VERDICT_MISSED_FAILURE, msg::VERDICT_DISCARDED}) {
        if (name == verdict_name(v)) return v;
    }
    return std::nullopt;
}

}  // namespace armada::messages
