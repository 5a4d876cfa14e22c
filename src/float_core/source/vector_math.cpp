// The Sinkhorn steps that need exp and log on whole vectors, in their own
// translation unit: built with -ffast-math so that exp and log vectorise
// through glibc's libmvec, and dispatched by hand (GCC's target_clones would
// not use libmvec). Inputs are positive and finite here; callers check results.

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels.hpp"

namespace armada::float_core::kernels {

namespace {

template <class Scalar>
struct Bodies {
    static void update_rows(const double* a, const double* kv, double* u, int rows, double omega) {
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

    static void update_columns(double* v, const double* dots, int n, double b, double omega) {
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

    static double new_column(const double* f, const double* u, const Scalar* cost, int rows, double epsilon,
                             double mass, double* scratch, Scalar* column) {
        double highest = -std::numeric_limits<double>::infinity();
#pragma omp simd reduction(max : highest)
        for (int i = 0; i < rows; ++i) {
            scratch[i] = f[i] + epsilon * std::log(u[i]) - static_cast<double>(cost[i]);
            highest = std::max(highest, scratch[i]);
        }
        double sum = 0.0;
#pragma omp simd reduction(+ : sum)
        for (int i = 0; i < rows; ++i) {
            sum += std::exp((scratch[i] - highest) / epsilon);
        }
        const double g = epsilon * std::log(mass) - highest - epsilon * std::log(sum);
#pragma omp simd
        for (int i = 0; i < rows; ++i) {
            column[i] = static_cast<Scalar>(std::exp((f[i] + g - static_cast<double>(cost[i])) / epsilon));
        }
        return g;
    }
};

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

// One function per instruction set, each compiling the same body.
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

ARMADA_DISPATCH(rows_f, (const double* a, const double* kv, double* u, int rows, double omega)->void,
                Bodies<float>::update_rows(a, kv, u, rows, omega))
ARMADA_DISPATCH(columns_f, (double* v, const double* dots, int n, double b, double omega)->void,
                Bodies<float>::update_columns(v, dots, n, b, omega))
ARMADA_DISPATCH(new_column_f,
                (const double* f, const double* u, const float* cost, int rows, double epsilon, double mass,
                 double* scratch, float* column)
                    ->double,
                Bodies<float>::new_column(f, u, cost, rows, epsilon, mass, scratch, column))
ARMADA_DISPATCH(new_column_d,
                (const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                 double* scratch, double* column)
                    ->double,
                Bodies<double>::new_column(f, u, cost, rows, epsilon, mass, scratch, column))

#undef ARMADA_DISPATCH

#define ARMADA_CALL(name, ...)                               \
    switch (isa) {                                           \
        case Isa::avx512: return name##_avx512(__VA_ARGS__); \
        case Isa::avx2: return name##_avx2(__VA_ARGS__);     \
        default: return name##_baseline(__VA_ARGS__);        \
    }

}  // namespace

void update_rows(const double* a, const double* kv, double* u, int rows, double omega) {
    ARMADA_CALL(rows_f, a, kv, u, rows, omega)
}

void update_columns(double* v, const double* dots, int n, double b, double omega) {
    ARMADA_CALL(columns_f, v, dots, n, b, omega)
}

double new_column(const double* f, const double* u, const float* cost, int rows, double epsilon, double mass,
                  double* scratch, float* column) {
    ARMADA_CALL(new_column_f, f, u, cost, rows, epsilon, mass, scratch, column)
}

double new_column(const double* f, const double* u, const double* cost, int rows, double epsilon, double mass,
                  double* scratch, double* column) {
    ARMADA_CALL(new_column_d, f, u, cost, rows, epsilon, mass, scratch, column)
}

#undef ARMADA_CALL

}  // namespace armada::float_core::kernels
