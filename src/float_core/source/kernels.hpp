#pragma once

// The hot loops of the Sinkhorn solver, on a column-major kernel whose
// leading dimension is a multiple of kernel_alignment (padding rows are zero,
// rows stored at position()).
// Compiled for AVX-512, AVX2 and baseline x86-64; the loader picks one.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace armada::float_core::kernels {

// The fast path stores 2 bytes per entry, half the traffic of float: the
// kernel as bfloat16 (float's range, 8 significant bits; rounding it moves
// lambda by about 2e-7, docs/float.md) and the cost, which lies in [0, 2],
// as 16-bit fixed point (steps of 2 / 65535). The reference path stores double.
enum class bfloat16 : std::uint16_t {};
enum class cost16 : std::uint16_t {};

constexpr double cost16_step = 2.0 / 65535.0;

inline double to_double(double x) {
    return x;
}
inline double to_double(bfloat16 x) {
    const std::uint32_t bits = static_cast<std::uint32_t>(x) << 16;
    float value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
}
inline double to_double(cost16 x) {
    return static_cast<double>(static_cast<std::uint16_t>(x)) * cost16_step;
}

// Where row i of a column sits in storage. 16-bit columns hold each 32 rows
// as 16 pairs (i, i + 16) in one 32-bit word apiece, so that one load, a
// shift and a mask give two 16-lane float vectors in row order (widening
// 16-bit lanes costs several instructions per vector). Double is in order.
template <class Stored>
constexpr int position(int i) {
    if constexpr (sizeof(Stored) == 2) {
        return (i & ~31) | ((i & 15) << 1) | ((i >> 4) & 1);
    } else {
        return i;
    }
}

// Rounds to the nearest representable value (ties to even for bfloat16).
template <class Stored>
Stored store(double x);

template <>
inline double store<double>(double x) {
    return x;
}
template <>
inline bfloat16 store<bfloat16>(double x) {
    const float single = static_cast<float>(x);
    std::uint32_t bits;
    std::memcpy(&bits, &single, sizeof(bits));
    bits += 0x7FFFU + ((bits >> 16) & 1U);
    return static_cast<bfloat16>(bits >> 16);
}
template <>
inline cost16 store<cost16>(double x) {
    return static_cast<cost16>(static_cast<std::uint16_t>(std::lround(std::clamp(x, 0.0, 2.0) / cost16_step)));
}

// 64 rows: whole 32-row groups of 16-bit storage (position()), 128-byte columns.
constexpr int kernel_alignment = 64;

inline int padded_rows(int rows) {
    return (rows + kernel_alignment - 1) / kernel_alignment * kernel_alignment;
}

struct PassResult {
    double squared_error = 0.0;   // of the state before the pass, real columns only
    double absolute_error = 0.0;  // the same residuals' L1 norm
    double min_dot = 0.0;         // smallest (K^T u)_j: 0 means the kernel underflowed
};

// One Sinkhorn iteration over the real columns: for each column j,
// dot = K_j . u, the residual v_j dot - b goes into the errors,
// v_j = v_j (b / (v_j dot))^omega (omega = 1: plain Sinkhorn, b / dot),
// kv += K_j v_j. The caller adds the dummy column and then updates u from kv.
PassResult fused_pass(const bfloat16* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega);
PassResult fused_pass(const double* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
                      double omega);

// u_i = u_i (a_i / kv_i)^omega for i < rows (omega = 1: a_i / kv_i).
void update_rows(const double* a, const double* kv, double* u, int rows, double omega);

// v_j = v_j (b / (v_j dot_j))^omega for j < n.
void update_columns(double* v, const double* dots, int n, double b, double omega);

// A new column's kernel with the exact c-transform potential g of the row
// duals f + eps log u, so that the column's marginal is `mass` at once;
// returns g. scratch holds `rows` doubles.
double new_column(const double* f, const double* u, const cost16* cost, int rows, double epsilon, double mass,
                  double* scratch, bfloat16* column);
double new_column(const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                  double* scratch, double* column);

// K_ij = exp((f_i + g_j - C_ij) / eps) for i < rows, j < cols.
void recompute_kernel(const double* f, const double* g, const cost16* cost, int ld, int rows, int cols, double epsilon,
                      bfloat16* kernel);
void recompute_kernel(const double* f, const double* g, const double* cost, int ld, int rows, int cols, double epsilon,
                      double* kernel);

// sum_j v_j sum_i u_i K_ij C_ij over the real columns.
double transport_cost(const bfloat16* kernel, const cost16* cost, int ld, int cols, const double* u, const double* v);
double transport_cost(const double* kernel, const double* cost, int ld, int cols, const double* u, const double* v);

}  // namespace armada::float_core::kernels
