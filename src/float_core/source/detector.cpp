#include "armada/float_core/detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "armada/common/statistics.hpp"

namespace armada::float_core {

namespace {

class FloatOtDetector final : public Detector {
public:
    FloatOtDetector(std::shared_ptr<const ExpertLibrary> library, const FloatOptions& options)
        : online_(std::move(library), options) {}

    Result<void> append(const StepInput& input) override { return online_.append(input.embedding); }

    Result<Reading> evaluate() override { return reading(online_.evaluate()); }
    Result<Reading> finish() override { return reading(online_.evaluate(Budget::unlimited)); }

    int steps() const override { return online_.steps(); }

private:
    static Result<Reading> reading(const Result<Evaluation>& evaluation) {
        if (!evaluation) {
            return evaluation.error();
        }
        const Evaluation& e = evaluation.value();
        return Reading{e.step,    e.index,      e.expert,         e.converged,     e.out_of_time,
                       e.seconds, e.iterations, e.marginal_error, e.experts_pruned};
    }

    OnlineFloat online_;
};

class StacDetector final : public Detector {
public:
    Result<void> append(const StepInput& input) override {
        if (input.actions) {
            const ActionBatch& b = *input.actions;
            if (auto usable = check_action_batch(b); !usable) return usable;
            if (previous_ && previous_->horizon == b.horizon && previous_->dim == b.dim) {
                // The steps both batches predict: the previous one's tail, this one's head.
                const int shift = steps_ + 1 - previous_step_;
                const int overlap = b.horizon - shift;
                if (overlap > 0) {
                    score_ += mmd2_rbf_median(window(*previous_, shift, overlap), window(b, 0, overlap));
                }
            }
            previous_ = Batch{std::vector<float>(b.values.begin(), b.values.end()), b.count, b.horizon, b.dim};
            previous_step_ = steps_ + 1;
        }
        ++steps_;
        return success();
    }

    Result<Reading> evaluate() override {
        if (steps_ == 0) {
            return Error{"stac: no step to evaluate"};
        }
        return Reading{steps_, score_, -1, true, false, 0.0};
    }

    int steps() const override { return steps_; }

private:
    struct Batch {
        std::vector<float> values;
        int count = 0;
        int horizon = 0;
        int dim = 0;
    };

    // Each chunk's actions [first, first + length) as one row.
    template <class B>
    static Eigen::MatrixXd window(const B& b, int first, int length) {
        Eigen::MatrixXd rows(b.count, length * b.dim);
        for (int n = 0; n < b.count; ++n) {
            for (int k = 0; k < length * b.dim; ++k) {
                rows(n, k) = b.values[static_cast<std::size_t>(n * b.horizon * b.dim + first * b.dim + k)];
            }
        }
        return rows;
    }

    int steps_ = 0;
    double score_ = 0.0;
    std::optional<Batch> previous_;
    int previous_step_ = 0;
};

class NearestNeighbourDetector final : public Detector {
public:
    explicit NearestNeighbourDetector(std::shared_ptr<const ExpertLibrary> library) : library_(std::move(library)) {}

    Result<void> append(const StepInput& input) override {
        const auto& rows = library_->rows<float>();
        if (static_cast<Eigen::Index>(input.embedding.size()) != rows.cols()) {
            return Error{
                fmt::format("embedding has {} values, the expert library {}", input.embedding.size(), rows.cols())};
        }
        Eigen::VectorXf x = Eigen::Map<const Eigen::VectorXf>(input.embedding.data(), rows.cols());
        const float norm = x.norm();
        if (!std::isfinite(norm) || norm == 0.0F) {
            return Error{"embedding is zero or not finite"};
        }
        x /= norm;
        const double closest = 1.0 - static_cast<double>((rows * x).maxCoeff());
        score_ += closest / library_->max_length();
        ++steps_;
        return success();
    }

    Result<Reading> evaluate() override {
        if (steps_ == 0) {
            return Error{"nearest_neighbour: no step to evaluate"};
        }
        return Reading{steps_, score_, -1, true, false, 0.0};
    }

    int steps() const override { return steps_; }

private:
    std::shared_ptr<const ExpertLibrary> library_;
    int steps_ = 0;
    double score_ = 0.0;
};

}  // namespace

const char* detector_kind_name(DetectorKind kind) {
    switch (kind) {
        case DetectorKind::float_ot: return "float";
        case DetectorKind::stac: return "stac";
        case DetectorKind::nearest_neighbour: return "nearest_neighbour";
    }
    return "?";
}

bool needs_action_samples(DetectorKind kind) {
    return kind == DetectorKind::stac;
}

Result<void> check_action_batch(const ActionBatch& b) {
    if (b.count < 2 || b.horizon < 1 || b.dim < 1 ||
        b.values.size() != static_cast<std::size_t>(b.count) * static_cast<std::size_t>(b.horizon * b.dim)) {
        return Error{fmt::format("action samples: {} values do not make {} chunks of {} x {} (at least 2 chunks)",
                                 b.values.size(), b.count, b.horizon, b.dim)};
    }
    if (!std::all_of(b.values.begin(), b.values.end(), [](float v) { return std::isfinite(v); })) {
        return Error{"action samples: a value is not finite"};
    }
    return success();
}

double mmd2_rbf_median(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    Eigen::MatrixXd pooled(a.rows() + b.rows(), a.cols());
    pooled << a, b;
    const Eigen::Index n = pooled.rows();
    Eigen::MatrixXd squared(n, n);
    std::vector<double> distances;
    for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index j = 0; j < n; ++j) {
            squared(i, j) = (pooled.row(i) - pooled.row(j)).squaredNorm();
            if (j > i) distances.push_back(std::sqrt(squared(i, j)));
        }
    }
    const double bandwidth = armada::percentile(distances, 50.0);
    if (!(bandwidth > 0.0)) {
        return 0.0;  // every sample identical: the two sets are the same distribution
    }
    const Eigen::MatrixXd kernel = (-squared / (2.0 * bandwidth * bandwidth)).array().exp().matrix();
    const Eigen::Index m = a.rows();
    const Eigen::Index k = b.rows();
    return kernel.topLeftCorner(m, m).mean() + kernel.bottomRightCorner(k, k).mean() -
           2.0 * kernel.topRightCorner(m, k).mean();
}

std::unique_ptr<Detector> make_detector(const DetectorSpec& spec, std::shared_ptr<const ExpertLibrary> library) {
    switch (spec.kind) {
        case DetectorKind::stac: return std::make_unique<StacDetector>();
        case DetectorKind::nearest_neighbour: return std::make_unique<NearestNeighbourDetector>(std::move(library));
        case DetectorKind::float_ot: break;
    }
    return std::make_unique<FloatOtDetector>(std::move(library), spec.float_options);
}

}  // namespace armada::float_core
