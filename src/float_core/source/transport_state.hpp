#pragma once

// The Sinkhorn state of one transport problem between an expert's rows and a
// growing rollout prefix, kept between steps so that each step only adds one
// cost column and resumes from the previous scalings.
//
// Stabilised form: K_ij = exp((f_i + g_j - C_ij) / eps) with scalings u, v;
// the plan is P_ij = u_i K_ij v_j. When the scalings drift far from 1 they are
// absorbed into the potentials f, g and K is recomputed, so a bfloat16 kernel
// stays well inside its range for any epsilon.
//
// The zero-cost dummy columns of the partial problem are identical, and so
// are their scalings: they are one column of mass (L - t0) / L.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "armada/float_core/sinkhorn.hpp"
#include "kernels.hpp"

namespace armada::float_core {

using SteadyClock = std::chrono::steady_clock;

enum class ErrorNorm { l2, l1 };

struct SolveControl {
    int max_iterations = 1000;
    double tolerance = 1e-9;
    ErrorNorm norm = ErrorNorm::l2;  // POT's is L2; L1 bounds the change of the index
    int check_every = 1;
    double omega = 1.0;  // over-relaxation; 1 is plain Sinkhorn
    std::optional<SteadyClock::time_point> deadline;
};

// Kernel and Cost: the stored entry types (bfloat16 and cost16 on the fast
// path, double on the reference path).
template <class Kernel, class Cost>
class TransportState {
public:
    // row_weights: the row marginal a (collapsed rows), summing to 1.
    TransportState(const std::vector<double>& row_weights, int capacity, double epsilon)
        : epsilon_(epsilon),
          rows_(static_cast<int>(row_weights.size())),
          ld_(kernels::padded_rows(rows_)),
          a_(static_cast<std::size_t>(ld_), 0.0),
          f_(static_cast<std::size_t>(ld_), 0.0),
          u_(static_cast<std::size_t>(ld_), 0.0),
          kv_(static_cast<std::size_t>(ld_), 0.0),
          dummy_kernel_(static_cast<std::size_t>(ld_), 0.0) {
        std::copy(row_weights.begin(), row_weights.end(), a_.begin());
        std::copy(row_weights.begin(), row_weights.end(), u_.begin());  // POT: u = 1 / dim_a
        kernel_.reserve(static_cast<std::size_t>(ld_) * static_cast<std::size_t>(capacity));
        g_.reserve(static_cast<std::size_t>(capacity));
        v_.reserve(static_cast<std::size_t>(capacity));
        refresh_dummy_kernel();
    }

    int ld() const { return ld_; }
    int cols() const { return cols_; }

    // The dummy column's mass (0: no dummy) and how many columns it stands for
    // (for the error norm, which POT takes over every column).
    void set_dummy(double mass, double multiplicity) {
        if (dummy_mass_ > 0.0 && mass > 0.0) {
            dummy_v_ *= mass / dummy_mass_;  // keeps the column marginal where it was
        } else if (mass > 0.0) {
            dummy_v_ = mass;
        }
        dummy_mass_ = mass;
        dummy_multiplicity_ = multiplicity;
    }

    // The mass of every real column (1/L partial, 1/t0 balanced).
    void set_column_mass(double mass) {
        if (column_mass_ > 0.0) {
            const double ratio = mass / column_mass_;
            for (double& v : v_) {
                v *= ratio;
            }
        }
        column_mass_ = mass;
    }

    // Appends a column of cost C (ld entries, padding zero). Its potential is
    // the exact c-transform of the current row duals, so the new column's
    // marginal holds at once and nothing under- or overflows.
    void append_column(const Cost* cost) {
        kernel_.resize(kernel_.size() + static_cast<std::size_t>(ld_), Kernel{});
        Kernel* column = kernel_.data() + static_cast<std::size_t>(cols_) * static_cast<std::size_t>(ld_);
        g_.push_back(
            kernels::new_column(f_.data(), u_.data(), cost, rows_, epsilon_, column_mass_, kv_.data(), column));
        v_.push_back(1.0);
        ++cols_;
    }

    // POT's starting point for the problem with `cols` columns of `cost`:
    // K = exp(-C / eps), u = a, potentials zero.
    void cold_start(const Cost* cost, int cols) {
        cols_ = cols;
        kernel_.assign(static_cast<std::size_t>(ld_) * static_cast<std::size_t>(cols), Kernel{});
        g_.assign(static_cast<std::size_t>(cols), 0.0);
        v_.assign(static_cast<std::size_t>(cols), column_mass_);
        std::fill(f_.begin(), f_.end(), 0.0);
        std::copy(a_.begin(), a_.end(), u_.begin());
        dummy_g_ = 0.0;
        dummy_v_ = dummy_mass_;
        refresh_dummy_kernel();
        recompute_kernel(cost);
    }

    SolveStats solve(const Cost* cost, const SolveControl& control) {
        SolveStats stats;
        std::vector<double>& u_prev = u_previous_;
        std::vector<double>& v_prev = v_previous_;
        u_prev.resize(u_.size());
        v_prev.resize(v_.size());
        double dummy_prev = 0.0;
        int failures = 0;
        // Over-relaxation learnt across steps: each state keeps the factor that
        // worked last time, nudged up after a clean solve and down after a
        // safeguard trip, so every expert finds its own.
        if (omega_ <= 0.0) {
            omega_ = control.omega;
        }
        double omega = control.omega == 1.0 ? 1.0 : omega_;
        bool tripped = false;
        double best_error = std::numeric_limits<double>::infinity();
        std::vector<double>& errors_seen = errors_seen_;  // for the rate estimate in adapt_omega
        errors_seen.clear();
        for (int p = 0; p < control.max_iterations; ++p) {
            const bool check_previous = p >= 1 && (p - 1) % control.check_every == 0;
            std::copy(u_.begin(), u_.end(), u_prev.begin());
            std::copy(v_.begin(), v_.end(), v_prev.begin());
            dummy_prev = dummy_v_;
            const ErrorPair errors = iterate(omega);
            const double squared_error = errors.squared;
            if (!std::isfinite(squared_error) || last_min_dot_ <= 0.0 || !scalings_finite()) {
                // The kernel underflowed: go back, absorb the scalings, retry.
                restore(u_prev, v_prev, dummy_prev);
                if (++failures > 2) {
                    stats.iterations = p;
                    stats.marginal_error = std::numeric_limits<double>::infinity();
                    return stats;
                }
                absorb(cost);
                stats.stabilized = true;
                --p;
                continue;
            }
            failures = 0;
            if (check_previous) {
                stats.marginal_error = control.norm == ErrorNorm::l2 ? std::sqrt(squared_error) : errors.absolute;
                // Safeguard: relaxed errors may oscillate, but one that doubles
                // its best means divergence; plain Sinkhorn always contracts.
                if (omega != 1.0 && stats.marginal_error > 2.0 * best_error) {
                    omega = 1.0;
                    tripped = true;
                }
                best_error = std::min(best_error, stats.marginal_error);
                if (!tripped) {
                    errors_seen.push_back(stats.marginal_error);
                }
                if (stats.marginal_error < control.tolerance) {
                    restore(u_prev, v_prev, dummy_prev);
                    stats.iterations = p;
                    stats.converged = true;
                    adapt_omega(control, tripped, errors_seen);
                    return stats;
                }
            }
            if (needs_absorption()) {
                absorb(cost);
                stats.stabilized = true;
            }
            if (control.deadline && SteadyClock::now() >= *control.deadline) {
                stats.iterations = p + 1;
                stats.out_of_time = true;
                stats.marginal_error = marginal_error(control.norm);
                stats.converged = stats.marginal_error < control.tolerance;
                adapt_omega(control, tripped, errors_seen);
                return stats;
            }
        }
        stats.iterations = control.max_iterations;
        if ((control.max_iterations - 1) % control.check_every == 0) {
            stats.marginal_error = marginal_error(control.norm);
        }
        stats.converged = stats.marginal_error < control.tolerance;
        adapt_omega(control, tripped, errors_seen);
        return stats;
    }

    // sum over the real columns of P_ij C_ij.
    double transport_cost(const Cost* cost) const {
        return kernels::transport_cost(kernel_.data(), cost, ld_, cols_, u_.data(), v_.data());
    }

private:
    // Picks the next solve's over-relaxation from this one's contraction rate
    // rho: below the optimum, SOR theory (Young) gives the plain iteration's
    // rate kappa = (rho + omega - 1)^2 / (rho omega^2) and the optimum
    // 2 / (1 + sqrt(1 - kappa)); at or above it, rho ~ omega - 1 and omega
    // steps down. A safeguard trip steps down too.
    void adapt_omega(const SolveControl& control, bool tripped, const std::vector<double>& errors) {
        if (control.omega == 1.0) {
            return;
        }
        constexpr double highest = 1.95;
        const double current = omega_;
        if (tripped) {
            omega_ = std::max(1.0, current - 0.1);
            return;
        }
        const std::size_t n = errors.size();
        if (n < 6) {
            return;  // too few iterations to learn from; keep what works
        }
        const std::size_t first = n / 2;
        const double ratio = errors[n - 1] / errors[first];
        if (!(ratio > 0.0) || !std::isfinite(ratio)) {
            return;
        }
        const double rho = std::pow(ratio, 1.0 / static_cast<double>(n - 1 - first));
        if (rho <= current - 1.0 + 0.02) {
            omega_ = std::max(1.0, current - 0.05);
            return;
        }
        const double kappa =
            std::min(0.9999, (rho + current - 1.0) * (rho + current - 1.0) / (rho * current * current));
        omega_ = std::clamp(2.0 / (1.0 + std::sqrt(1.0 - kappa)), 1.0, highest);
    }

    struct ErrorPair {
        double squared = 0.0;   // L2 squared, with POT's weighting of the dummy columns
        double absolute = 0.0;  // L1 over every column
    };

    // (K^T u) of the dummy column.
    double dummy_dot() const {
        double dot = 0.0;
        for (int i = 0; i < rows_; ++i) {
            dot += dummy_kernel_[static_cast<std::size_t>(i)] * u_[static_cast<std::size_t>(i)];
        }
        return dot;
    }

    static double relaxed(double old_value, double target, double omega) {
        return omega == 1.0 ? target : old_value * std::exp(omega * std::log(target / old_value));
    }

    // One Sinkhorn iteration; returns the marginal errors of the state before it.
    ErrorPair iterate(double omega) {
        const kernels::PassResult pass =
            kernels::fused_pass(kernel_.data(), ld_, cols_, u_.data(), v_.data(), column_mass_, kv_.data(), omega);
        ErrorPair errors{pass.squared_error, pass.absolute_error};
        last_min_dot_ = pass.min_dot;
        if (dummy_mass_ > 0.0) {
            const double dot = dummy_dot();
            const double residual = dummy_v_ * dot - dummy_mass_;
            errors.squared += residual * residual / dummy_multiplicity_;
            errors.absolute += std::abs(residual);
            last_min_dot_ = std::min(last_min_dot_, dot);
            dummy_v_ = relaxed(dummy_v_, dummy_mass_ / dot, omega);
            for (int i = 0; i < rows_; ++i) {
                kv_[static_cast<std::size_t>(i)] += dummy_kernel_[static_cast<std::size_t>(i)] * dummy_v_;
            }
        }
        kernels::update_rows(a_.data(), kv_.data(), u_.data(), rows_, omega);
        return errors;
    }

    // The error of the current state without changing it.
    double marginal_error(ErrorNorm norm) const {
        double squared_error = 0.0;
        double absolute_error = 0.0;
        for (int j = 0; j < cols_; ++j) {
            const Kernel* column = kernel_.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(ld_);
            double dot = 0.0;
            for (int i = 0; i < rows_; ++i) {
                dot += kernels::to_double(column[kernels::position<Kernel>(i)]) * u_[static_cast<std::size_t>(i)];
            }
            const double residual = v_[static_cast<std::size_t>(j)] * dot - column_mass_;
            squared_error += residual * residual;
            absolute_error += std::abs(residual);
        }
        if (dummy_mass_ > 0.0) {
            const double residual = dummy_v_ * dummy_dot() - dummy_mass_;
            squared_error += residual * residual / dummy_multiplicity_;
            absolute_error += std::abs(residual);
        }
        return norm == ErrorNorm::l2 ? std::sqrt(squared_error) : absolute_error;
    }

    bool scalings_finite() const {
        for (int i = 0; i < rows_; ++i) {
            if (!std::isfinite(u_[static_cast<std::size_t>(i)])) return false;
        }
        for (double v : v_) {
            if (!std::isfinite(v)) return false;
        }
        return std::isfinite(dummy_v_);
    }

    // 16-bit kernels (float's exponent) absorb early, to stay far from float's range limits.
    static constexpr double absorb_log_threshold = std::is_same_v<Kernel, double> ? 200.0 : 20.0;

    bool needs_absorption() const {
        static const double high = std::exp(absorb_log_threshold);
        static const double low = std::exp(-absorb_log_threshold);
        const auto far = [](double s) { return s > high || s < low; };
        for (int i = 0; i < rows_; ++i) {
            if (far(u_[static_cast<std::size_t>(i)])) return true;
        }
        return std::any_of(v_.begin(), v_.end(), far);
    }

    void absorb(const Cost* cost) {
        for (int i = 0; i < rows_; ++i) {
            f_[static_cast<std::size_t>(i)] += epsilon_ * std::log(u_[static_cast<std::size_t>(i)]);
            u_[static_cast<std::size_t>(i)] = 1.0;
        }
        for (std::size_t j = 0; j < v_.size(); ++j) {
            g_[j] += epsilon_ * std::log(v_[j]);
            v_[j] = 1.0;
        }
        if (dummy_mass_ > 0.0) {
            dummy_g_ += epsilon_ * std::log(dummy_v_ / dummy_mass_);
            dummy_v_ = dummy_mass_;
        }
        refresh_dummy_kernel();
        recompute_kernel(cost);
    }

    void recompute_kernel(const Cost* cost) {
        kernels::recompute_kernel(f_.data(), g_.data(), cost, ld_, rows_, cols_, epsilon_, kernel_.data());
    }

    // The dummy column's kernel, exp((f_i + g_d) / eps), with its mass kept in v.
    void refresh_dummy_kernel() {
        for (int i = 0; i < rows_; ++i) {
            dummy_kernel_[static_cast<std::size_t>(i)] =
                std::exp((f_[static_cast<std::size_t>(i)] + dummy_g_) / epsilon_);
        }
    }

    void restore(const std::vector<double>& u, const std::vector<double>& v, double dummy) {
        std::copy(u.begin(), u.end(), u_.begin());
        std::copy(v.begin(), v.end(), v_.begin());
        dummy_v_ = dummy;
    }

    double epsilon_;
    int rows_;
    int ld_;
    int cols_ = 0;
    double column_mass_ = 0.0;
    double dummy_mass_ = 0.0;
    double dummy_multiplicity_ = 1.0;
    double dummy_g_ = 0.0;
    double dummy_v_ = 0.0;
    double last_min_dot_ = 0.0;
    double omega_ = 0.0;  // learnt over-relaxation; 0 until the first solve
    std::vector<double> a_;
    std::vector<double> f_;
    std::vector<double> u_;
    std::vector<double> kv_;
    std::vector<double> dummy_kernel_;
    std::vector<double> g_;
    std::vector<double> v_;
    std::vector<Kernel> kernel_;
    // solve()'s scratch, kept to spare an allocation per solve
    std::vector<double> u_previous_;
    std::vector<double> v_previous_;
    std::vector<double> errors_seen_;
};

}  // namespace armada::float_core
