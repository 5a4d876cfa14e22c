#include "kernels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace armada::float_core::kernels {

namespace {

#define ARMADA_KERNEL_CLONES [[gnu::target_clones("avx512f", "avx2", "default")]]

template <class Scalar>
inline PassResult fused_pass_impl(const Scalar* kernel, int ld, int cols,
                                  const double* u, double* v, double b, double* kv, double omega) {
    PassResult result;
    result.min_dot = std::numeric_limits<double>::infinity();
    std::fill(kv, kv + ld, 0.0);
    for (int j = 0; j < cols; ++j) {
        const Scalar* column = kernel + static_cast<std::ptrdiff_t>(j) * ld;
        double dot = 0.0;
#pragma omp simd reduction(+ : dot)
        for (int i = 0; i < ld; ++i) {
            dot += static_cast<double>(column[i]) * u[i];
        }
        const double residual = v[j] * dot - b;
        result.squared_error += residual * residual;
        result.absolute_error += std::abs(residual);
        result.min_dot = std::min(result.min_dot, dot);
        const double vj = omega == 1.0 ? b / dot : v[j] * std::exp(omega * std::log(b / (v[j] * dot)));
        v[j] = vj;
#pragma omp simd
        for (int i = 0; i < ld; ++i) {
            kv[i] += static_cast<double>(column[i]) * vj;
        }
    }
    return result;
}

template <class Scalar>
inline double transport_cost_impl(const Scalar* kernel, const Scalar* cost, int ld, int cols,
                                  const double* u, const double* v) {
    double total = 0.0;
    for (int j = 0; j < cols; ++j) {
        const Scalar* k = kernel + static_cast<std::ptrdiff_t>(j) * ld;
        const Scalar* c = cost + static_cast<std::ptrdiff_t>(j) * ld;
        double column = 0.0;
#pragma omp simd reduction(+ : column)
        for (int i = 0; i < ld; ++i) {
            column += u[i] * static_cast<double>(k[i]) * static_cast<double>(c[i]);
        }
        total += v[j] * column;
    }
    return total;
}

template <class Scalar>
inline void scale_kernel_impl(Scalar* kernel, int ld, int cols, const double* u, const double* v) {
    for (int j = 0; j < cols; ++j) {
        Scalar* k = kernel + static_cast<std::ptrdiff_t>(j) * ld;
        const double vj = v[j];
#pragma omp simd
        for (int i = 0; i < ld; ++i) {
            k[i] = static_cast<Scalar>(static_cast<double>(k[i]) * u[i] * vj);
        }
    }
}

}  // namespace

// The float kernel runs its inner loops in float (16 lanes with AVX-512, no
// conversions): the fast path's stop rule sits far above float's rounding.
// Columns go in blocks: the dots of a block, one vectorised scaling update,
// then the block's contributions to K v, while the block is still in L1.
ARMADA_KERNEL_CLONES
PassResult fused_pass(const float* kernel, int ld, int cols, const double* u, double* v,
                      double b, double* kv, double omega) {
    constexpr int block = 16;
    thread_local std::vector<float> u_single;
    thread_local std::vector<float> kv_single;
    u_single.resize(static_cast<std::size_t>(ld));
    kv_single.assign(static_cast<std::size_t>(ld), 0.0F);
    float* uf = u_single.data();
    float* kvf = kv_single.data();
#pragma omp simd
    for (int i = 0; i < ld; ++i) {
        uf[i] = static_cast<float>(u[i]);
    }
    PassResult result;
    result.min_dot = std::numeric_limits<double>::infinity();
    double dots[block];
    for (int j0 = 0; j0 < cols; j0 += block) {
        const int count = std::min(block, cols - j0);
        for (int k = 0; k < count; ++k) {
            const float* column = kernel + static_cast<std::ptrdiff_t>(j0 + k) * ld;
            float dot = 0.0F;
#pragma omp simd reduction(+ : dot)
            for (int i = 0; i < ld; ++i) {
                dot += column[i] * uf[i];
            }
            dots[k] = static_cast<double>(dot);
            const double residual = v[j0 + k] * dots[k] - b;
            result.squared_error += residual * residual;
            result.absolute_error += std::abs(residual);
            result.min_dot = std::min(result.min_dot, dots[k]);
        }
        if (!(result.min_dot > 0.0)) {
            return result;  // underflow: the caller restores and stabilises
        }
        update_columns(v + j0, dots, count, b, omega);
        for (int k = 0; k < count; ++k) {
            const float* column = kernel + static_cast<std::ptrdiff_t>(j0 + k) * ld;
            const auto vk = static_cast<float>(v[j0 + k]);
#pragma omp simd
            for (int i = 0; i < ld; ++i) {
                kvf[i] += column[i] * vk;
            }
        }
    }
#pragma omp simd
    for (int i = 0; i < ld; ++i) {
        kv[i] = static_cast<double>(kvf[i]);
    }
    return result;
}

ARMADA_KERNEL_CLONES
PassResult fused_pass(const double* kernel, int ld, int cols, const double* u, double* v,
                      double b, double* kv, double omega) {
    return fused_pass_impl(kernel, ld, cols, u, v, b, kv, omega);
}

ARMADA_KERNEL_CLONES
double transport_cost(const float* kernel, const float* cost, int ld, int cols,
                      const double* u, const double* v) {
    return transport_cost_impl(kernel, cost, ld, cols, u, v);
}

ARMADA_KERNEL_CLONES
double transport_cost(const double* kernel, const double* cost, int ld, int cols,
                      const double* u, const double* v) {
    return transport_cost_impl(kernel, cost, ld, cols, u, v);
}

ARMADA_KERNEL_CLONES
void scale_kernel(float* kernel, int ld, int cols, const double* u, const double* v) {
    scale_kernel_impl(kernel, ld, cols, u, v);
}

ARMADA_KERNEL_CLONES
void scale_kernel(double* kernel, int ld, int cols, const double* u, const double* v) {
    scale_kernel_impl(kernel, ld, cols, u, v);
}

}  // namespace armada::float_core::kernels
