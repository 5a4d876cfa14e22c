#include "armada/experiment/saved_rollouts.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "armada/float_core/detector_run.hpp"
#include "armada/float_core/npy.hpp"

namespace armada::experiment {

namespace fc = float_core;

Result<void> write_embeddings(const sim::EpisodeRecord& record, const std::string& path) {
    fc::EmbeddingMatrix matrix(static_cast<Eigen::Index>(record.embeddings.size()),
                               static_cast<Eigen::Index>(record.embeddings.front().size()));
    for (std::size_t t = 0; t < record.embeddings.size(); ++t) {
        for (std::size_t k = 0; k < record.embeddings[t].size(); ++k) {
            matrix(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(k)) = record.embeddings[t][k];
        }
    }
    return fc::write_npy(path, matrix);
}

Result<std::vector<ScoredRollout>> score_rollouts(const std::string& folder,
                                                  const std::shared_ptr<const fc::ExpertLibrary>& library,
                                                  std::optional<double> threshold) {
    auto records = sim::read_episodes(folder);
    if (!records) {
        return records.error();
    }
    std::vector<ScoredRollout> scored;
    for (auto& record : records.value()) {
        const std::string npy = std::filesystem::path(record.source).replace_extension(".npy").string();
        auto embeddings = fc::read_npy(npy);
        if (!embeddings) {
            return embeddings.error();
        }
        fc::DetectorRun run({}, library);
        run.set_threshold(threshold);
        const fc::EmbeddingMatrix steps = embeddings->cast<float>();
        ScoredRollout rollout;
        for (Eigen::Index t = 0; t < steps.rows(); ++t) {
            auto decision = run.step({fc::embedding_row(steps, t), std::nullopt});
            if (!decision) {
                return Error{fmt::format("{} step {}: {}", npy, t + 1, decision.error().message)};
            }
            if (decision->has_value()) {
                rollout.final_index = (*decision)->reading.index;
            }
        }
        if (run.alert()) {
            rollout.alert_step = run.alert()->step;
        }
        rollout.record = std::move(record);
        scored.push_back(std::move(rollout));
    }
    return scored;
}

std::vector<double> success_indices(const std::vector<ScoredRollout>& rollouts) {
    std::vector<double> indices;
    for (const auto& rollout : rollouts) {
        if (rollout.record.success) {
            indices.push_back(rollout.final_index);
        }
    }
    return indices;
}

RolloutEvaluation evaluate_rollouts(const std::vector<ScoredRollout>& test, double threshold, double delta,
                                    std::size_t calibration_successes) {
    RolloutEvaluation e;
    e.threshold = threshold;
    e.delta = delta;
    e.calibration_successes = calibration_successes;
    e.episodes = test.size();
    for (const auto& rollout : test) {
        const auto& r = rollout.record;
        ++e.outcomes[sim::outcome_name(r)];
        e.counts.add(!r.success, rollout.alert_step.has_value());
        e.safe.add(r.success, r.steps(), r.failure_step, rollout.alert_step.value_or(0));
    }
    return e;
}

nlohmann::json to_json(const RolloutEvaluation& e) {
    const auto number = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
    return {{"episodes", e.episodes},
            {"success_rate", number(e.counts.success_rate())},
            {"threshold", e.threshold},
            {"delta", e.delta},
            {"calibration_successes", e.calibration_successes},
            {"tpr", number(e.counts.tpr())},
            {"tnr", number(e.counts.tnr())},
            {"accuracy", number(e.counts.accuracy())},
            {"weighted_accuracy", number(e.counts.weighted_accuracy())},
            {"sample_tnr", number(e.safe.tnr())},
            {"outcomes", e.outcomes}};
}

}  // namespace armada::experiment
