#include "armada/float_core/online_float.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "transport_state.hpp"

namespace armada::float_core {

namespace {

constexpr double not_solved = std::numeric_limits<double>::quiet_NaN();

// The number types of each path: the similarities' arithmetic and the
// stored kernel and cost entries.
struct FastNumbers {
    using Compute = float;
    using Kernel = kernels::bfloat16;
    using Cost = kernels::cost16;
};

struct ReferenceNumbers {
    using Compute = double;
    using Kernel = double;
    using Cost = double;
};

// One expert's share of a rollout: its cost columns and transport states.
template <class Numbers>
struct ExpertTrack {
    using Cost = typename Numbers::Cost;
    using State = TransportState<typename Numbers::Kernel, Cost>;

    int rows = 0;
    int ld = 0;
    std::vector<double> row_weights;  // 1/L, the last row (L - length + 1)/L
    std::vector<Cost> cost;           // column-major, ld x steps, padding rows 0
    double min_cost_sum = 0.0;        // sum_j min_i C_ij: the pruning bound
    std::optional<State> partial;
    std::optional<State> balanced;
    double last_index = 0.0;  // order of evaluation: likely minima first
    double last_balanced = 0.0;

    const Cost* cost_data() const { return cost.data(); }
};

}  // namespace

class OnlineFloat::Impl {
public:
    virtual ~Impl() = default;
    virtual Result<void> append(std::span<const float> embedding) = 0;
    virtual Result<Evaluation> evaluate(Budget budget) = 0;
    virtual int steps() const = 0;
    virtual const FloatOptions& options() const = 0;
    virtual const ExpertLibrary& library() const = 0;
};

namespace {

template <class Numbers>
class OnlineFloatImpl final : public OnlineFloat::Impl {
    using Scalar = typename Numbers::Compute;
    using Cost = typename Numbers::Cost;
    using Track = ExpertTrack<Numbers>;
    using State = typename Track::State;

public:
    OnlineFloatImpl(std::shared_ptr<const ExpertLibrary> library, FloatOptions options)
        : library_(std::move(library)), options_(options), length_(library_->max_length()) {
        const double row_mass = 1.0 / length_;
        for (std::size_t n = 0; n < library_->size(); ++n) {
            Track track;
            const int length = library_->expert(n).length;
            track.rows = length;
            track.ld = kernels::padded_rows(length);
            track.row_weights.assign(static_cast<std::size_t>(length), row_mass);
            track.row_weights[static_cast<std::size_t>(length - 1)] = (length_ - length + 1) * row_mass;
            track.cost.reserve(static_cast<std::size_t>(track.ld) * static_cast<std::size_t>(length_));
            tracks_.push_back(std::move(track));
        }
        unit_.resize(library_->dimension());
    }

    Result<void> append(std::span<const float> embedding) override {
        const int step = steps_ + 1;
        if (static_cast<int>(embedding.size()) != library_->dimension()) {
            return Error{fmt::format("step {}: embedding has dimension {}, the expert library {}", step,
                                     embedding.size(), library_->dimension())};
        }
        if (step > length_) {
            return Error{fmt::format("step {}: the rollout is longer than the expert library's L = {}", step, length_)};
        }
        double norm_squared = 0.0;
        for (float x : embedding) {
            if (!std::isfinite(x)) {
                return Error{fmt::format("step {}: embedding holds a non-finite value", step)};
            }
            norm_squared += static_cast<double>(x) * static_cast<double>(x);
        }
        if (!(norm_squared > 0.0)) {
            return Error{fmt::format("step {}: embedding is a zero vector (cosine undefined)", step)};
        }
        const double inverse_norm = 1.0 / std::sqrt(norm_squared);
        for (std::size_t k = 0; k < embedding.size(); ++k) {
            unit_(static_cast<Eigen::Index>(k)) = static_cast<Scalar>(static_cast<double>(embedding[k]) * inverse_norm);
        }
        similarities_.noalias() = library_->template rows<Scalar>() * unit_;
        for (std::size_t n = 0; n < tracks_.size(); ++n) {
            auto& track = tracks_[n];
            const int first = library_->expert(n).first_row;
            const std::size_t offset = track.cost.size();
            track.cost.resize(offset + static_cast<std::size_t>(track.ld), Cost{});
            double min_cost = std::numeric_limits<double>::infinity();
            for (int i = 0; i < track.rows; ++i) {
                // 1 - cos, clamped: rounding can leave the unit sphere by an ulp.
                const Cost c =
                    kernels::store<Cost>(std::clamp(1.0 - static_cast<double>(similarities_(first + i)), 0.0, 2.0));
                track.cost[offset + static_cast<std::size_t>(kernels::position<Cost>(i))] = c;
                min_cost = std::min(min_cost, kernels::to_double(c));
            }
            track.min_cost_sum += min_cost;
        }
        steps_ = step;
        if (options_.precision == Precision::fast) {
            for (auto& track : tracks_) {
                extend(track);
            }
        }
        return success();
    }

    Result<Evaluation> evaluate(Budget budget) override {
        if (steps_ == 0) {
            return Error{"no step to evaluate: append an embedding first"};
        }
        const auto start = SteadyClock::now();
        SolveControl control;
        control.max_iterations = options_.sinkhorn.max_iterations;
        if (options_.precision == Precision::reference) {
            control.tolerance = options_.sinkhorn.tolerance;
            control.check_every = options_.sinkhorn.check_every;
        } else {
            control.tolerance = options_.fast_tolerance;
            control.norm = ErrorNorm::l1;
            control.omega = options_.over_relaxation;
        }
        if (budget == Budget::configured && options_.budget.count() > 0) {
            control.deadline = start + options_.budget;
        }

        Evaluation evaluation;
        evaluation.step = steps_;
        evaluation.expert_indices.assign(tracks_.size(), not_solved);
        const bool balanced_selection = options_.selection == ExpertSelection::balanced_argmin;
        const double column_mass = balanced_selection ? 1.0 / steps_ : 1.0 / length_;
        // An iterate's cost can undercut the exact bound only through its column
        // error (moving mass delta costs at most 2 delta), and the best value
        // found so far can sit below its own converged value by as much:
        // 2 x 2 sqrt(columns) x tolerance covers both norms.
        const double margin = 4.0 * std::sqrt(steps_ + 1.0) * control.tolerance + 1e-12;

        std::vector<std::size_t> order(tracks_.size());
        std::iota(order.begin(), order.end(), 0);
        std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
            return balanced_selection ? tracks_[x].last_balanced < tracks_[y].last_balanced
                                      : tracks_[x].last_index < tracks_[y].last_index;
        });

        double best = std::numeric_limits<double>::infinity();
        int best_expert = -1;
        for (std::size_t n : order) {
            auto& track = tracks_[n];
            if (options_.prune && track.min_cost_sum * column_mass - margin > best) {
                ++evaluation.experts_pruned;
                continue;
            }
            // The likeliest minimum is always solved: a late result beats none.
            if (best_expert >= 0 && control.deadline && SteadyClock::now() >= *control.deadline) {
                evaluation.out_of_time = true;
                break;
            }
            auto& state = balanced_selection ? balanced_state(track) : partial_state(track);
            const double value = solve(track, state, control, evaluation);
            if (balanced_selection) {
                track.last_balanced = value;
            } else {
                track.last_index = value;
                evaluation.expert_indices[n] = value;
            }
            if (value < best) {
                best = value;
                best_expert = static_cast<int>(n);
            }
        }
        evaluation.expert = best_expert;
        if (balanced_selection) {
            auto& track = tracks_[static_cast<std::size_t>(best_expert)];
            evaluation.index = solve(track, partial_state(track), control, evaluation);
            track.last_index = evaluation.index;
            evaluation.expert_indices[static_cast<std::size_t>(best_expert)] = evaluation.index;
        } else {
            evaluation.index = best;
        }
        evaluation.seconds = std::chrono::duration<double>(SteadyClock::now() - start).count();
        return evaluation;
    }

    int steps() const override { return steps_; }
    const FloatOptions& options() const override { return options_; }
    const ExpertLibrary& library() const override { return *library_; }

private:
    double solve(Track& track, State& state, const SolveControl& control, Evaluation& evaluation) {
        if (options_.precision == Precision::reference) {
            state.cold_start(track.cost_data(), steps_);
        }
        const SolveStats stats = state.solve(track.cost_data(), control);
        ++evaluation.experts_solved;
        evaluation.iterations += stats.iterations;
        evaluation.marginal_error = std::max(evaluation.marginal_error, stats.marginal_error);
        evaluation.converged = evaluation.converged && stats.converged;
        evaluation.out_of_time = evaluation.out_of_time || stats.out_of_time;
        return state.transport_cost(track.cost_data());
    }

    // The partial problem: columns of mass 1/L, the rest of the mass in the dummy.
    State& partial_state(Track& track) {
        if (!track.partial) {
            track.partial.emplace(track.row_weights, length_, options_.sinkhorn.epsilon);
            track.partial->set_column_mass(1.0 / length_);
            catch_up(track, *track.partial, false);
        }
        if (options_.precision == Precision::reference) {
            track.partial->set_dummy(static_cast<double>(length_ - steps_) / length_, length_ - steps_);
        }
        return *track.partial;
    }

    // The balanced problem: columns of mass 1/t0, no dummy.
    State& balanced_state(Track& track) {
        if (!track.balanced) {
            track.balanced.emplace(track.row_weights, length_, options_.sinkhorn.epsilon);
            catch_up(track, *track.balanced, true);
        }
        if (options_.precision == Precision::reference) {
            track.balanced->set_column_mass(1.0 / steps_);
        }
        return *track.balanced;
    }

    // Brings a state created late up to the current step, column by column.
    void catch_up(Track& track, State& state, bool balanced) {
        if (options_.precision == Precision::reference) {
            return;  // rebuilt from scratch at every evaluation
        }
        for (int t = state.cols() + 1; t <= steps_; ++t) {
            add_column(track, state, balanced, t);
        }
    }

    void add_column(Track& track, State& state, bool balanced, int t) {
        if (balanced) {
            state.set_column_mass(1.0 / t);
        } else {
            state.set_dummy(static_cast<double>(length_ - t) / length_, length_ - t);
        }
        state.append_column(track.cost_data() + static_cast<std::size_t>(t - 1) * static_cast<std::size_t>(track.ld));
    }

    // Fast path: every existing state takes the new column at once.
    void extend(Track& track) {
        if (track.partial) {
            add_column(track, *track.partial, false, steps_);
        }
        if (track.balanced) {
            add_column(track, *track.balanced, true, steps_);
        }
    }

    std::shared_ptr<const ExpertLibrary> library_;
    FloatOptions options_;
    int length_;
    int steps_ = 0;
    std::vector<Track> tracks_;
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> unit_;
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> similarities_;
};

}  // namespace

OnlineFloat::OnlineFloat(std::shared_ptr<const ExpertLibrary> library, FloatOptions options) {
    if (options.precision == Precision::reference) {
        impl_ = std::make_unique<OnlineFloatImpl<ReferenceNumbers>>(std::move(library), options);
    } else {
        impl_ = std::make_unique<OnlineFloatImpl<FastNumbers>>(std::move(library), options);
    }
}

OnlineFloat::~OnlineFloat() = default;
OnlineFloat::OnlineFloat(OnlineFloat&&) noexcept = default;
OnlineFloat& OnlineFloat::operator=(OnlineFloat&&) noexcept = default;

Result<void> OnlineFloat::append(std::span<const float> embedding) {
    return impl_->append(embedding);
}
Result<Evaluation> OnlineFloat::evaluate(Budget budget) {
    return impl_->evaluate(budget);
}

Result<std::optional<Evaluation>> OnlineFloat::step(std::span<const float> embedding) {
    if (auto appended = impl_->append(embedding); !appended) {
        return appended.error();
    }
    if (impl_->steps() % std::max(1, impl_->options().stride) != 0) {
        return std::optional<Evaluation>();
    }
    auto evaluation = impl_->evaluate(Budget::configured);
    if (!evaluation) {
        return evaluation.error();
    }
    return std::optional<Evaluation>(std::move(evaluation).value());
}

int OnlineFloat::steps() const {
    return impl_->steps();
}
const FloatOptions& OnlineFloat::options() const {
    return impl_->options();
}
const ExpertLibrary& OnlineFloat::library() const {
    return impl_->library();
}

}  // namespace armada::float_core
