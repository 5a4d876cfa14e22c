#include "armada/float/float_detector.hpp"

namespace armada::float_core {

FloatDetector::FloatDetector(std::shared_ptr<const ExpertLibrary> library, FloatOptions options,
                             double rewind_ratio)
    : online_(std::move(library), options), tracker_(rewind_ratio) {}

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
    const int step = evaluation.step;
    const double index = evaluation.index;
    auto alert = tracker_.observe(step, index);
    return Decision{std::move(evaluation), tracker_.threshold(), alert};
}

}  // namespace armada::float_core
