#!/usr/bin/env python3
"""Reference FLOAT problems solved by POT, for tests/float/test_float_reference.cpp.

Writes each case's expert demonstrations and rollout as .npy files (numpy's own
writer, float32 and float64 mixed) and, in cases.json, POT's answers for every
rollout prefix t0 = 1..T:
  partial[t0-1][n]            ot.sinkhorn on the partial problem (FLOAT's lambda_n(t0)),
                              numItermax=1000, stopThr=1e-9, as the C++ reference path
  partial_converged[t0-1][n]  the same run to stopThr=1e-13 (the converged value), or null
  balanced[t0-1][n]           ot.sinkhorn on the balanced problem (prefix 1/t0, expert 1/L)
  exact[t0-1][n]              ot.emd2 on the partial problem (small cases), or null
Nothing here is pasted: every number comes from POT in this run.
"""
import json
import os
import sys
import warnings

import numpy as np
import ot

warnings.filterwarnings("ignore")  # POT warns when the tight runs hit the cap


def unit_rows(x):
    x = np.asarray(x, dtype=np.float64)
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def pad(expert, length):
    if len(expert) == length:
        return expert
    return np.vstack([expert, np.repeat(expert[-1:], length - len(expert), axis=0)])


def partial_problem(expert, rollout, t0, length):
    """L x L: t0 rollout columns, L - t0 zero-cost dummy columns, uniform 1/L marginals."""
    e = unit_rows(pad(expert, length))
    r = unit_rows(rollout[:t0])
    cost = np.zeros((length, length))
    cost[:, :t0] = np.clip(1.0 - e @ r.T, 0.0, 2.0)
    a = np.full(length, 1.0 / length)
    return a, a.copy(), cost


def balanced_problem(expert, rollout, t0, length):
    e = unit_rows(pad(expert, length))
    r = unit_rows(rollout[:t0])
    cost = np.clip(1.0 - e @ r.T, 0.0, 2.0)
    return np.full(length, 1.0 / length), np.full(t0, 1.0 / t0), cost


def real_cost(plan, cost, t0):
    return float(np.sum(plan[:, :t0] * cost[:, :t0]))


def sinkhorn_cost(a, b, cost, eps, stop, iterations, t0):
    plan, log = ot.sinkhorn(a, b, cost, eps, method="sinkhorn", numItermax=iterations,
                            stopThr=stop, log=True)
    converged = bool(log["err"] and log["err"][-1] < stop)
    return real_cost(plan, cost, t0), converged


def random_walk(rng, steps, dim, scale):
    start = rng.normal(size=dim)
    return start + np.cumsum(rng.normal(scale=scale, size=(steps, dim)), axis=0)


def make_case(rng, name, kind, n_experts, length, dim, eps, steps, exact):
    if kind == "random":
        experts = [rng.normal(size=(rng.integers(length // 2, length + 1), dim)) for _ in range(n_experts)]
        experts[0] = rng.normal(size=(length, dim))  # the longest sets L
        rollout = rng.normal(size=(steps, dim))
    else:  # trajectory-like: smooth demonstrations, a rollout that follows one and drifts away
        base = random_walk(rng, length, dim, 0.3)
        experts = []
        for n in range(n_experts):
            demo_length = length if n == 0 else int(rng.integers(length * 2 // 3, length + 1))
            experts.append(base[:demo_length] + rng.normal(scale=0.2, size=(demo_length, dim)))
        drift = np.linspace(0.0, 1.5, steps)[:, None] * rng.normal(size=dim)
        rollout = base[:steps] + rng.normal(scale=0.2, size=(steps, dim)) + drift
    return dict(name=name, kind=kind, experts=experts, rollout=rollout, eps=eps, length=length,
                steps=steps, exact=exact)


def solve_case(case, out_dir):
    case_dir = os.path.join(out_dir, case["name"])
    expert_dir = os.path.join(case_dir, "experts")
    os.makedirs(expert_dir, exist_ok=True)
    for n, expert in enumerate(case["experts"]):
        dtype = np.float32 if n % 2 == 0 else np.float64
        np.save(os.path.join(expert_dir, f"demo_{n:02d}.npy"), expert.astype(dtype))
    rollout = case["rollout"].astype(np.float32)
    np.save(os.path.join(case_dir, "rollout.npy"), rollout)
    # POT sees exactly the values the files hold.
    experts = [np.load(os.path.join(expert_dir, f"demo_{n:02d}.npy")).astype(np.float64)
               for n in range(len(case["experts"]))]
    rollout = rollout.astype(np.float64)
    length, eps = case["length"], case["eps"]
    result = dict(name=case["name"], kind=case["kind"], dir=case_dir, epsilon=eps, length=length,
                  steps=case["steps"], experts=len(experts), partial=[], partial_converged=[],
                  balanced=[], exact=[])
    for t0 in range(1, case["steps"] + 1):
        partial, converged_values, balanced, exact = [], [], [], []
        for expert in experts:
            a, b, cost = partial_problem(expert, rollout, t0, length)
            value, _ = sinkhorn_cost(a, b, cost, eps, 1e-9, 1000, t0)
            partial.append(value)
            tight, converged = sinkhorn_cost(a, b, cost, eps, 1e-13, 20000, t0)
            converged_values.append(tight if converged else None)
            a2, b2, cost2 = balanced_problem(expert, rollout, t0, length)
            balanced.append(sinkhorn_cost(a2, b2, cost2, eps, 1e-9, 1000, t0)[0])
            exact.append(float(ot.emd2(a, b, cost)) if case["exact"] else None)
        result["partial"].append(partial)
        result["partial_converged"].append(converged_values)
        result["balanced"].append(balanced)
        result["exact"].append(exact)
    return result


def main():
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(20261213)
    cases = [
        make_case(rng, "random_small_eps0.1", "random", 3, 8, 8, 0.1, 8, True),
        make_case(rng, "random_small_eps0.05", "random", 3, 12, 16, 0.05, 10, True),
        make_case(rng, "random_mid_eps0.1", "random", 4, 30, 32, 0.1, 30, False),
        make_case(rng, "trajectory_eps0.1", "trajectory", 4, 40, 16, 0.1, 40, True),
        make_case(rng, "trajectory_eps0.05", "trajectory", 3, 60, 32, 0.05, 45, False),
        make_case(rng, "trajectory_eps0.02", "trajectory", 3, 40, 16, 0.02, 40, False),
        make_case(rng, "trajectory_eps0.01", "trajectory", 3, 30, 8, 0.01, 30, False),
    ]
    results = [solve_case(case, out_dir) for case in cases]
    # numpy.percentile (linear interpolation) for the calibrator's threshold.
    percentiles = []
    for size in (1, 2, 5, 17, 100):
        values = rng.gamma(2.0, 0.3, size=size)
        for q in (0.0, 2.5, 50.0, 90.0, 97.5, 100.0):
            percentiles.append(dict(values=values.tolist(), q=q, expected=float(np.percentile(values, q))))
    with open(os.path.join(out_dir, "cases.json"), "w") as f:
        json.dump(dict(pot_version=ot.__version__, cases=results, percentiles=percentiles), f)
    print(f"wrote {len(results)} reference cases to {out_dir} (POT {ot.__version__})")


if __name__ == "__main__":
    main()
