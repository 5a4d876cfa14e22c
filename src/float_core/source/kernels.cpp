#include "kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace armada::float_core::kernels {

namespace {

#define ARMADA_KERNEL_CLONES [[gnu::target_clones("avx512f", "avx2", "default")]]

// Four independent 16-float accumulators (GCC vector extensions: zmm with
// AVX-512, pairs of ymm with AVX2): one accumulator would leave the loop
// waiting on FMA latency. n is a multiple of kernel_alignment (64).
using Float16 = float __attribute__((vector_size(64)));
// These helpers are always inlined into each target clone, so the ABI of
// passing a 64-byte vector (which differs without AVX-512) never applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

[[gnu::always_inline]] inline Float16 load16(const float* p) {
    Float16 v;
    std::memcpy(&v, p, sizeof(v));
    return v;
}

[[gnu::always_inline]] inline void store16(float* p, Float16 v) {
    std::memcpy(p, &v, sizeof(v));
}

// y += a x over n floats, n a multiple of 64.
[[gnu::always_inline]] inline void add_scaled(float* y, const float* x, float a, int n) {
    const Float16 scale = a - Float16{};
    for (int i = 0; i < n; i += 16) {
        store16(y + i, load16(y + i) + load16(x + i) * scale);
    }
}

[[gnu::always_inline]] inline float dot_product(const float* x, const float* y, int n) {
    Float16 s0 = {};
    Float16 s1 = {};
    Float16 s2 = {};
    Float16 s3 = {};
    for (int i = 0; i < n; i += 64) {
        s0 += load16(x + i) * load16(y + i);
        s1 += load16(x + i + 16) * load16(y + i + 16);
        s2 += load16(x + i + 32) * load16(y + i + 32);
        s3 += load16(x + i + 48) * load16(y + i + 48);
    }
    const Float16 s = (s0 + s1) + (s2 + s3);
    float total = 0.0F;
    for (int k = 0; k < 16; ++k) {
        total += s[k];
    }
    return total;
}
#pragma GCC diagnostic pop

inline PassResult fused_pass_double(const double* kernel, int ld, int cols, const double* u, double* v, double b,
                                    double* kv, double omega) {
    PassResult result;
    result.min_dot = std::numeric_limits<double>::infinity();
    std::fill(kv, kv + ld, 0.0);
    for (int j = 0; j < cols; ++j) {
        const double* column = kernel + static_cast<std::ptrdiff_t>(j) * ld;
        double dot = 0.0;
#pragma omp simd reduction(+ : dot)
        for (int i = 0; i < ld; ++i) {
            dot += column[i] * u[i];
        }
        const double residual = v[j] * dot - b;
        result.squared_error += residual * residual;
        result.absolute_error += std::abs(residual);
        result.min_dot = std::min(result.min_dot, dot);
        const double vj = omega == 1.0 ? b / dot : v[j] * std::exp(omega * std::log(b / (v[j] * dot)));
        v[j] = vj;
#pragma omp simd
        for (int i = 0; i < ld; ++i) {
            kv[i] += column[i] * vj;
        }
    }
    return result;
}

template <class Scalar>
inline double transport_cost_impl(const Scalar* kernel, const Scalar* cost, int ld, int cols, const double* u,
                                  const double* v) {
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

}  // namespace

// The float kernel runs its inner loops in float (16 lanes with AVX-512, no
// conversions): the fast path's stop rule sits far above float's rounding.
// Columns go in blocks: the dots of a block, one vectorised scaling update,
// then the block's contributions to K v, while the block is still in L1.
ARMADA_KERNEL_CLONES
PassResult fused_pass(const float* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega) {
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
            dots[k] = static_cast<double>(dot_product(column, uf, ld));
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
            add_scaled(kvf, column, static_cast<float>(v[j0 + k]), ld);
        }
    }
#pragma omp simd
    for (int i = 0; i < ld; ++i) {
        kv[i] = static_cast<double>(kvf[i]);
    }
    return result;
}

ARMADA_KERNEL_CLONES
PassResult fused_pass(const double* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega) {
    return fused_pass_double(kernel, ld, cols, u, v, b, kv, omega);
}

ARMADA_KERNEL_CLONES
double transport_cost(const float* kernel, const float* cost, int ld, int cols, const double* u, const double* v) {
    return transport_cost_impl(kernel, cost, ld, cols, u, v);
}

ARMADA_KERNEL_CLONES
double transport_cost(const double* kernel, const double* cost, int ld, int cols, const double* u, const double* v) {
    return transport_cost_impl(kernel, cost, ld, cols, u, v);
}

}  // namespace armada::float_core::kernels
