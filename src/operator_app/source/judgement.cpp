#include "armada/operator_app/judgement.hpp"

#include <algorithm>

namespace armada::operator_app {

Judgement::Judgement(double error, std::uint32_t seed) : error_(std::clamp(error, 0.0, 1.0)), rng_(seed) {}

bool Judgement::mistaken() {
    return error_ > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < error_;
}

bool Judgement::robot_was_failing(bool policy_would_succeed) {
    const bool failing = !policy_would_succeed;
    return mistaken() ? !failing : failing;
}

msg::Verdict Judgement::review(bool task_done, bool alerted) {
    const bool failed = mistaken() ? task_done : !task_done;
    if (!failed) {
        return msg::VERDICT_SUCCESS;
    }
    return alerted ? msg::VERDICT_FAILURE : msg::VERDICT_MISSED_FAILURE;
}

}  // namespace armada::operator_app
