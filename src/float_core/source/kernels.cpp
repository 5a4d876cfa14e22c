#include "kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace armada::float_core::kernels {

namespace {

#define ARMADA_KERNEL_CLONES [[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]

// 16-float vectors (GCC vector extensions: zmm with AVX-512, pairs of ymm
// with AVX2). Row counts are multiples of kernel_alignment (64).
using Float16 = float __attribute__((vector_size(64)));
using Bits16 = std::uint32_t __attribute__((vector_size(64)));
using Int16 = std::int32_t __attribute__((vector_size(64)));
// The helpers are always inlined into each target clone, so the ABI of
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

// 32 rows of a 16-bit column (position()): rows 0-15 and 16-31 of the group.
[[gnu::always_inline]] inline void load32(const bfloat16* p, Float16& low, Float16& high) {
    Bits16 words;
    std::memcpy(&words, p, sizeof(words));
    const Bits16 low_bits = words << 16;  // bfloat16 is float's upper half
    const Bits16 high_bits = words & 0xFFFF0000U;
    std::memcpy(&low, &low_bits, sizeof(low));
    std::memcpy(&high, &high_bits, sizeof(high));
}

[[gnu::always_inline]] inline Int16 as_signed(Bits16 bits) {
    Int16 value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
}

// The fixed-point cost in units of cost16_step.
[[gnu::always_inline]] inline void load32(const cost16* p, Float16& low, Float16& high) {
    Bits16 words;
    std::memcpy(&words, p, sizeof(words));
    // Signed conversion (the values are below 2^16): AVX2 has no unsigned one.
    low = __builtin_convertvector(as_signed(words & 0xFFFFU), Float16);
    high = __builtin_convertvector(as_signed(words >> 16), Float16);
}

using Float8 = float __attribute__((vector_size(32)));
using Float4 = float __attribute__((vector_size(16)));

[[gnu::always_inline]] inline float sum_lanes(Float16 s) {
    const Float8 eight = __builtin_shufflevector(s, s, 0, 1, 2, 3, 4, 5, 6, 7) +
                         __builtin_shufflevector(s, s, 8, 9, 10, 11, 12, 13, 14, 15);
    const Float4 four =
        __builtin_shufflevector(eight, eight, 0, 1, 2, 3) + __builtin_shufflevector(eight, eight, 4, 5, 6, 7);
    return (four[0] + four[1]) + (four[2] + four[3]);
}

// The dots K_k . u of B adjacent columns, one pass over the rows: u is
// loaded once for all B, and the B accumulators are independent.
template <int B>
[[gnu::always_inline]] inline void block_dots(const bfloat16* first, int ld, const float* u, double* dots) {
    Float16 acc[B] = {};
    for (int i = 0; i < ld; i += 32) {
        const Float16 u_low = load16(u + i);
        const Float16 u_high = load16(u + i + 16);
        for (int k = 0; k < B; ++k) {
            Float16 low;
            Float16 high;
            load32(first + static_cast<std::ptrdiff_t>(k) * ld + i, low, high);
            acc[k] += low * u_low + high * u_high;
        }
    }
    for (int k = 0; k < B; ++k) {
        dots[k] = static_cast<double>(sum_lanes(acc[k]));
    }
}

// kv += sum_k K_k v_k over B adjacent columns: kv is read and written once
// for all B (one column at a time would be bound by those stores).
template <int B>
[[gnu::always_inline]] inline void block_axpy(const bfloat16* first, int ld, const double* v, float* kv) {
    Float16 scale[B];
    for (int k = 0; k < B; ++k) {
        scale[k] = static_cast<float>(v[k]) - Float16{};
    }
    for (int i = 0; i < ld; i += 32) {
        Float16 sum_low = load16(kv + i);
        Float16 sum_high = load16(kv + i + 16);
        for (int k = 0; k < B; ++k) {
            Float16 low;
            Float16 high;
            load32(first + static_cast<std::ptrdiff_t>(k) * ld + i, low, high);
            sum_low += low * scale[k];
            sum_high += high * scale[k];
        }
        store16(kv + i, sum_low);
        store16(kv + i + 16, sum_high);
    }
}

// sum_i w_i K_i C_i, C in units of cost16_step.
[[gnu::always_inline]] inline float weighted_cost(const bfloat16* k, const cost16* c, const float* w, int n) {
    Float16 s0 = {};
    Float16 s1 = {};
    for (int i = 0; i < n; i += 32) {
        Float16 k_low;
        Float16 k_high;
        Float16 c_low;
        Float16 c_high;
        load32(k + i, k_low, k_high);
        load32(c + i, c_low, c_high);
        s0 += load16(w + i) * k_low * c_low;
        s1 += load16(w + i + 16) * k_high * c_high;
    }
    return sum_lanes(s0 + s1);
}

// u in float for the float loops, in a per-thread buffer.
[[gnu::always_inline]] inline const float* single_copy(const double* u, int ld) {
    thread_local std::vector<float> copy;
    copy.resize(static_cast<std::size_t>(ld));
#pragma omp simd
    for (int i = 0; i < ld; ++i) {
        copy[static_cast<std::size_t>(i)] = static_cast<float>(u[i]);
    }
    return copy.data();
}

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

inline double transport_cost_double(const double* kernel, const double* cost, int ld, int cols, const double* u,
                                    const double* v) {
    double total = 0.0;
    for (int j = 0; j < cols; ++j) {
        const double* k = kernel + static_cast<std::ptrdiff_t>(j) * ld;
        const double* c = cost + static_cast<std::ptrdiff_t>(j) * ld;
        double column = 0.0;
#pragma omp simd reduction(+ : column)
        for (int i = 0; i < ld; ++i) {
            column += u[i] * k[i] * c[i];
        }
        total += v[j] * column;
    }
    return total;
}

}  // namespace

// The bfloat16 kernel runs its inner loops in float (16 lanes with AVX-512):
// the fast path's stop rule sits far above float's rounding. Columns go in
// blocks of 8: the block's dots in one pass over the rows, one vectorised
// scaling update, then the block's contributions to K v while it is in L1.
ARMADA_KERNEL_CLONES
PassResult fused_pass(const bfloat16* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega) {
    constexpr int block = 8;
    thread_local std::vector<float> kv_single;
    kv_single.assign(static_cast<std::size_t>(ld), 0.0F);
    const float* uf = single_copy(u, ld);
    float* kvf = kv_single.data();
    PassResult result;
    result.min_dot = std::numeric_limits<double>::infinity();
    double dots[block];
    for (int j0 = 0; j0 < cols; j0 += block) {
        const int count = std::min(block, cols - j0);
        const bfloat16* first = kernel + static_cast<std::ptrdiff_t>(j0) * ld;
        if (count == block) {
            block_dots<block>(first, ld, uf, dots);
        } else {
            for (int k = 0; k < count; ++k) {
                block_dots<1>(first + static_cast<std::ptrdiff_t>(k) * ld, ld, uf, dots + k);
            }
        }
        for (int k = 0; k < count; ++k) {
            const double residual = v[j0 + k] * dots[k] - b;
            result.squared_error += residual * residual;
            result.absolute_error += std::abs(residual);
            result.min_dot = std::min(result.min_dot, dots[k]);
        }
        if (!(result.min_dot > 0.0)) {
            return result;  // underflow: the caller restores and stabilises
        }
        update_columns(v + j0, dots, count, b, omega);
        if (count == block) {
            block_axpy<block>(first, ld, v + j0, kvf);
        } else {
            for (int k = 0; k < count; ++k) {
                block_axpy<1>(first + static_cast<std::ptrdiff_t>(k) * ld, ld, v + j0 + k, kvf);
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
PassResult fused_pass(const double* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega) {
    return fused_pass_double(kernel, ld, cols, u, v, b, kv, omega);
}

ARMADA_KERNEL_CLONES
double transport_cost(const bfloat16* kernel, const cost16* cost, int ld, int cols, const double* u, const double* v) {
    const float* uf = single_copy(u, ld);
    double total = 0.0;
    for (int j = 0; j < cols; ++j) {
        const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(j) * ld;
        total += v[j] * static_cast<double>(weighted_cost(kernel + offset, cost + offset, uf, ld));
    }
    return total * cost16_step;
}

ARMADA_KERNEL_CLONES
double transport_cost(const double* kernel, const double* cost, int ld, int cols, const double* u, const double* v) {
    return transport_cost_double(kernel, cost, ld, cols, u, v);
}

}  // namespace armada::float_core::kernels

#pragma GCC diagnostic pop
