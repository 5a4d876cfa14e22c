#include "armada/float/float_detector.hpp"

namespace armada::float_core {

FloatDetector::FloatDetector(std::shared_ptr<const ExpertLibrary> library, FloatOptions options,
                             double rewind_ratio)
    : online_(std::move(library), options), rewind_ratio_(rewind_ratio) {}

Result<Decision> FloatDetector::evaluate() {
    auto evaluation = online_.evaluate();
    if (!evaluation) {
        return evaluation.error();
    }
    return decide(std::move(evaluation).value());
}

Result<std::optional<Decision>> FloatDetector::step(std::span<const float> embedding) {
    auto evaluation = online_.step(embedding);
    if (!evaluation) {
        return evaluation.error();
    }
    if (!evaluation->has_value()) {
        return std::optional<Decision>();
    }
    return std::optional<Decision>(decide(std::move(**evaluation)));
}

Decision FloatDetector::decide(Evaluation evaluation) {
    Decision decision{std::move(evaluation), threshold_, std::nullopt};
    const auto& e = decision.evaluation;
    if (!history_.empty() && history_.back().step == e.step) {
        history_.back().index = e.index;  // the same step evaluated again
    } else {
        history_.push_back({e.step, e.index});
    }
    if (!alert_ && threshold_ && e.index > *threshold_) {
        alert_ = Alert{e.step, e.index, *threshold_,
                       rewind_step(history_, e.step, e.index, rewind_ratio_, human_floor_)};
        decision.alert = alert_;
    }
    return decision;
}

}  // namespace armada::float_core
