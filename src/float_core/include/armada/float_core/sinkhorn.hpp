#pragma once

// Settings and outcome of FLOAT's entropic optimal transport solves:
// Sinkhorn-Knopp as POT's ot.sinkhorn (v = b / (K^T u), u = a / (K v) from
// u = 1/dim_a; the L2 norm of the column-marginal error checked every
// `check_every` iterations; stop below `tolerance` or after `max_iterations`),
// with potentials absorbed into the kernel when the scalings grow, so that a
// small epsilon never underflows the kernel into a division by zero.

namespace armada::float_core {

struct SinkhornOptions {
    double epsilon = 0.1;  // on the 1 - cos cost, which lies in [0, 2]
    int max_iterations = 1000;
    double tolerance = 1e-9;  // L2 norm of the column-marginal error
    int check_every = 10;     // POT checks every 10 iterations
};

struct SolveStats {
    int iterations = 0;
    double marginal_error = 0.0;  // the error at the last check
    bool converged = false;
    bool stabilized = false;   // potentials were absorbed at least once
    bool out_of_time = false;  // stopped by the time budget
};

}  // namespace armada::float_core
