#!/usr/bin/env python3
"""POT on the inputs float_bench wrote: time one FLOAT update (every expert solved
with ot.sinkhorn, cold, numItermax=1000, stopThr=1e-9) at the given prefix lengths.

usage: pot_reference.py DIR EPSILON partial|balanced T0 [T0 ...]
Prints JSON {"update_ms": [...], "index": [...]} (index = min over experts of the
partial cost; for the balanced form, the partial cost of the balanced argmin).
For large problems only a sample of experts is timed and the time scaled by N.
"""
import glob
import json
import sys
import time
import warnings

import numpy as np
import ot

warnings.filterwarnings("ignore")


def unit(x):
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def main():
    folder, eps, form = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    t0s = [int(x) for x in sys.argv[4:]]
    experts = [np.load(f).astype(np.float64) for f in sorted(glob.glob(folder + "/experts/*.npy"))]
    rollout = np.load(folder + "/rollout.npy").astype(np.float64)
    length = max(len(e) for e in experts)
    padded = [unit(np.vstack([e, np.repeat(e[-1:], length - len(e), axis=0)])) for e in experts]
    r = unit(rollout)
    update_ms, index = [], []
    for t0 in t0s:
        a = np.full(length, 1.0 / length)
        # Time a sample when one update would take too long, then scale to all experts.
        sample = len(padded) if length * t0 <= 250 * 250 else max(3, len(padded) // 10)
        partial, balanced, seconds = [], [], 0.0
        for n, e in enumerate(padded):
            c = np.clip(1.0 - e @ r[:t0].T, 0.0, 2.0)
            cost = np.zeros((length, length))
            cost[:, :t0] = c
            timed = n < sample
            start = time.perf_counter()
            if form == "balanced":
                plan = ot.sinkhorn(a, np.full(t0, 1.0 / t0), c, eps, numItermax=1000, stopThr=1e-9)
                balanced.append(float(np.sum(plan * c)))
            else:
                plan = ot.sinkhorn(a, a, cost, eps, numItermax=1000, stopThr=1e-9)
                partial.append(float(np.sum(plan[:, :t0] * c)))
            if timed:
                seconds += time.perf_counter() - start
            if not timed and form == "partial" and n >= sample:
                pass
        update_ms.append(seconds / sample * len(padded) * 1e3)
        if form == "balanced":
            best = int(np.argmin(balanced))
            e = padded[best]
            cost = np.zeros((length, length))
            cost[:, :t0] = np.clip(1.0 - e @ r[:t0].T, 0.0, 2.0)
            plan = ot.sinkhorn(a, a, cost, eps, numItermax=1000, stopThr=1e-9)
            index.append(float(np.sum(plan[:, :t0] * cost[:, :t0])))
        else:
            index.append(min(partial))
    print(json.dumps(dict(update_ms=update_ms, index=index, blas=loaded_blas())))


def loaded_blas():
    """The BLAS library numpy actually mapped (the bench selects it per run)."""
    with open("/proc/self/maps") as maps:
        paths = {line.split()[-1] for line in maps if "blas" in line and line.split()[-1].startswith("/")}
    return sorted(paths)


if __name__ == "__main__":
    main()
