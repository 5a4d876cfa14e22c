#include "armada/float/detector.hpp"

namespace armada::float_core {

namespace {

class FloatOtDetector final : public Detector {
public:
    FloatOtDetector(std::shared_ptr<const ExpertLibrary> library, const FloatOptions& options)
        : online_(std::move(library), options) {}

    Result<void> append(std::span<const float> embedding) override {
        return online_.append(embedding);
    }

    Result<Reading> evaluate() override {
        auto evaluation = online_.evaluate();
        if (!evaluation) {
            return evaluation.error();
        }
        const Evaluation& e = evaluation.value();
        return Reading{e.step, e.index, e.expert, e.converged, e.out_of_time, e.seconds};
    }

    int steps() const override { return online_.steps(); }

private:
    OnlineFloat online_;
};

}  // namespace

std::unique_ptr<Detector> make_detector(const DetectorSpec& spec,
                                        std::shared_ptr<const ExpertLibrary> library) {
    switch (spec.kind) {
        case DetectorKind::float_ot:
            break;
    }
    return std::make_unique<FloatOtDetector>(std::move(library), spec.float_options);
}

}  // namespace armada::float_core
