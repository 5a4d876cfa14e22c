#pragma once

// The hot loops of the Sinkhorn solver, on a column-major kernel whose
// leading dimension is a multiple of kernel_alignment (padding rows are zero).
// Compiled for AVX-512, AVX2 and baseline x86-64; the loader picks one.

#include <cstddef>

namespace armada::float_core::kernels {

// 64 floats: the float pass runs four 16-lane accumulators side by side.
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
PassResult fused_pass(const float* kernel, int ld, int cols, const double* u, double* v, double b, double* kv,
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
double new_column(const double* f, const double* u, const float* cost, int rows, double epsilon, double mass,
                  double* scratch, float* column);
double new_column(const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                  double* scratch, double* column);

// sum_j v_j sum_i u_i K_ij C_ij over the real columns.
double transport_cost(const float* kernel, const float* cost, int ld, int cols, const double* u, const double* v);
double transport_cost(const double* kernel, const double* cost, int ld, int cols, const double* u, const double* v);

}  // namespace armada::float_core::kernels
