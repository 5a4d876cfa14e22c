// The Sinkhorn steps that need exp and log on whole vectors, in their own
// translation unit: built with -ffast-math so that exp and log vectorise
// through glibc's libmvec, and dispatched by hand (GCC's target_clones would
// not use libmvec). Inputs are positive and finite here; callers check results.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "kernels.hpp"

namespace armada::float_core::kernels {

namespace {

[[gnu::always_inline]] inline void update_rows_body(const double* a, const double* kv, double* u, int rows,
                                                    double omega) {
    if (omega == 1.0) {
#pragma omp simd
        for (int i = 0; i < rows; ++i) {
            u[i] = a[i] / kv[i];
        }
        return;
    }
#pragma omp simd
    for (int i = 0; i < rows; ++i) {
        u[i] = u[i] * std::exp(omega * std::log(a[i] / (kv[i] * u[i])));
    }
}

[[gnu::always_inline]] inline void update_columns_body(double* v, const double* dots, int n, double b, double omega) {
    if (omega == 1.0) {
#pragma omp simd
        for (int j = 0; j < n; ++j) {
            v[j] = b / dots[j];
        }
        return;
    }
#pragma omp simd
    for (int j = 0; j < n; ++j) {
        v[j] = v[j] * std::exp(omega * std::log(b / (v[j] * dots[j])));
    }
}

template <class Cost, class Kernel>
[[gnu::always_inline]] inline double new_column_body(const double* f, const double* u, const Cost* cost, int rows,
                                                     double epsilon, double mass, double* scratch, Kernel* column) {
    double* values = scratch;  // f - C, then the kernel, in row order
    for (int i = 0; i < rows; ++i) {
        values[i] = f[i] - to_double(cost[position<Cost>(i)]);
    }
    double highest = -std::numeric_limits<double>::infinity();
#pragma omp simd reduction(max : highest)
    for (int i = 0; i < rows; ++i) {
        highest = std::max(highest, values[i] + epsilon * std::log(u[i]));
    }
    // exp((f - C + eps log u - highest) / eps), without a second log per row.
    double sum = 0.0;
#pragma omp simd reduction(+ : sum)
    for (int i = 0; i < rows; ++i) {
        sum += u[i] * std::exp((values[i] - highest) / epsilon);
    }
    const double g = epsilon * std::log(mass) - highest - epsilon * std::log(sum);
#pragma omp simd
    for (int i = 0; i < rows; ++i) {
        values[i] = std::exp((values[i] + g) / epsilon);
    }
    for (int i = 0; i < rows; ++i) {
        column[position<Kernel>(i)] = store<Kernel>(values[i]);
    }
    return g;
}

template <class Cost, class Kernel>
[[gnu::always_inline]] inline void recompute_kernel_body(const double* f, const double* g, const Cost* cost, int ld,
                                                         int rows, int cols, double epsilon, Kernel* kernel) {
    thread_local std::vector<double> values;
    values.resize(static_cast<std::size_t>(rows));
    for (int j = 0; j < cols; ++j) {
        const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(j) * ld;
        for (int i = 0; i < rows; ++i) {
            values[static_cast<std::size_t>(i)] = f[i] + g[j] - to_double(cost[offset + position<Cost>(i)]);
        }
#pragma omp simd
        for (int i = 0; i < rows; ++i) {
            values[static_cast<std::size_t>(i)] = std::exp(values[static_cast<std::size_t>(i)] / epsilon);
        }
        for (int i = 0; i < rows; ++i) {
            kernel[offset + position<Kernel>(i)] = store<Kernel>(values[static_cast<std::size_t>(i)]);
        }
    }
}

enum class Isa { avx512, avx2, baseline };

Isa detect() {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f")) {
        return Isa::avx512;
    }
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
        return Isa::avx2;
    }
    return Isa::baseline;
}

const Isa isa = detect();

// One function per instruction set, each compiling the same body (the bodies
// are always inlined, or each set would call one baseline copy).
#define ARMADA_DISPATCH(name, signature, call)                \
    [[gnu::target("avx512f")]] auto name##_avx512 signature { \
        return call;                                          \
    }                                                         \
    [[gnu::target("avx2,fma")]] auto name##_avx2 signature {  \
        return call;                                          \
    }                                                         \
    auto name##_baseline signature {                          \
        return call;                                          \
    }

ARMADA_DISPATCH(rows, (const double* a, const double* kv, double* u, int rows, double omega)->void,
                update_rows_body(a, kv, u, rows, omega))
ARMADA_DISPATCH(columns, (double* v, const double* dots, int n, double b, double omega)->void,
                update_columns_body(v, dots, n, b, omega))
ARMADA_DISPATCH(new_column_16,
                (const double* f, const double* u, const cost16* cost, int rows, double epsilon, double mass,
                 double* scratch, bfloat16* column)
                    ->double,
                new_column_body(f, u, cost, rows, epsilon, mass, scratch, column))
ARMADA_DISPATCH(new_column_d,
                (const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                 double* scratch, double* column)
                    ->double,
                new_column_body(f, u, cost, rows, epsilon, mass, scratch, column))
ARMADA_DISPATCH(kernel_16,
                (const double* f, const double* g, const cost16* cost, int ld, int rows, int cols, double epsilon,
                 bfloat16* kernel)
                    ->void,
                recompute_kernel_body(f, g, cost, ld, rows, cols, epsilon, kernel))
ARMADA_DISPATCH(kernel_d,
                (const double* f, const double* g, const double* cost, int ld, int rows, int cols, double epsilon,
                 double* kernel)
                    ->void,
                recompute_kernel_body(f, g, cost, ld, rows, cols, epsilon, kernel))

#undef ARMADA_DISPATCH

#define ARMADA_CALL(name, ...)                               \
    switch (isa) {                                           \
        case Isa::avx512: return name##_avx512(__VA_ARGS__); \
        case Isa::avx2: return name##_avx2(__VA_ARGS__);     \
        default: return name##_baseline(__VA_ARGS__);        \
    }

}  // namespace

void update_rows(const double* a, const double* kv, double* u, int rows, double omega) {
    ARMADA_CALL(rows, a, kv, u, rows, omega)
}

void update_columns(double* v, const double* dots, int n, double b, double omega) {
    ARMADA_CALL(columns, v, dots, n, b, omega)
}

double new_column(const double* f, const double* u, const cost16* cost, int rows, double epsilon, double mass,
                  double* scratch, bfloat16* column) {
    ARMADA_CALL(new_column_16, f, u, cost, rows, epsilon, mass, scratch, column)
}

double new_column(const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                  double* scratch, double* column) {
    ARMADA_CALL(new_column_d, f, u, cost, rows, epsilon, mass, scratch, column)
}

void recompute_kernel(const double* f, const double* g, const cost16* cost, int ld, int rows, int cols, double epsilon,
                      bfloat16* kernel) {
    ARMADA_CALL(kernel_16, f, g, cost, ld, rows, cols, epsilon, kernel)
}

void recompute_kernel(const double* f, const double* g, const double* cost, int ld, int rows, int cols, double epsilon,
                      double* kernel) {
    ARMADA_CALL(kernel_d, f, g, cost, ld, rows, cols, epsilon, kernel)
}

#undef ARMADA_CALL

}  // namespace armada::float_core::kernels
