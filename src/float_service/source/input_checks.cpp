// What the FLOAT service refuses of a robot's embeddings, and why.

#include <fmt/format.h>

#include <cmath>

#include "monitor_episode.hpp"

namespace armada::float_service {

std::string describe(const msg::EpisodeRef& ref) {
    return fmt::format("episode {} ({} {})", ref.episode(), ref.task(), ref.policy_version());
}

std::string describe(const msg::PolicyEmbedding& sample) {
    return fmt::format("{} segment {} step {}", describe(sample.episode()), sample.segment(), sample.step());
}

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

std::optional<Refusal> check_embedding(const msg::PolicyEmbedding& s, const RobotMonitor::Episode& e) {
    const auto where = [&] { return describe(s); };
    const auto dimension = static_cast<std::size_t>(e.library->dimension());
    if (s.embedding().size() != dimension) {
        return Refusal{InputProblem::wrong_dimension,
                       fmt::format("{}: embedding has {} values, the expert library {}; sample ignored", where(),
                                   s.embedding().size(), dimension)};
    }
    double norm = 0.0;
    for (float v : s.embedding()) {
        norm += static_cast<double>(v) * static_cast<double>(v);
    }
    if (!std::isfinite(norm) || norm == 0.0) {
        return Refusal{InputProblem::invalid_values,
                       fmt::format("{}: embedding {}; sample ignored", where(),
                                   std::isfinite(norm) ? "is all zeros" : "holds NaN or Inf")};
    }
    const int step = static_cast<int>(s.step());
    if (step > e.library->max_length()) {
        return Refusal{InputProblem::too_long,
                       fmt::format("{}: beyond the expert library's length L = {}; sample ignored", where(),
                                   e.library->max_length())};
    }
    if (step == 0) {
        return Refusal{InputProblem::step_backwards, fmt::format("{}: steps start at 1; sample ignored", where())};
    }
    if (s.segment() < e.segment) {
        return Refusal{InputProblem::stale_segment,
                       fmt::format("{}: the episode is already in segment {}; sample ignored", where(), e.segment)};
    }
    if (s.segment() == e.segment && step == e.last_step()) {
        return Refusal{InputProblem::step_repeated, fmt::format("{}: repeated; sample ignored", where())};
    }
    if (s.segment() == e.segment && step < e.last_step()) {
        return Refusal{InputProblem::step_backwards,
                       fmt::format("{}: after step {} of the same segment; sample ignored", where(), e.last_step())};
    }
    return std::nullopt;
}

Result<std::optional<float_core::ActionSamples>> action_samples(const msg::PolicyEmbedding& s) {
    if (s.action_samples().empty()) {
        return std::optional<float_core::ActionSamples>();
    }
    const float_core::ActionBatch batch{s.action_samples(), s.action_sample_count(), s.action_horizon(),
                                        s.action_dim()};
    if (auto usable = float_core::check_action_batch(batch); !usable) {
        return usable.error();
    }
    return std::optional<float_core::ActionSamples>(
        float_core::ActionSamples{std::vector<float>(s.action_samples().begin(), s.action_samples().end()),
                                  s.action_sample_count(), s.action_horizon(), s.action_dim()});
}

}  // namespace armada::float_service
