#!/usr/bin/env python3
"""How long armada takes to start, and what loading each module costs.

Runs each command N times, round robin (fresh processes, outputs
discarded), and prints the median and p90 wall time. The baseline, measured in
the same run, is `armada --version`: a command that needs neither module. A
command that needs LibTorch (`policy info` of a missing file: the module
loads, then the file is refused) and one that needs the window apps
(`operator` without a display: the module loads, then the display check
fails) pay their module on top.

    python3 bench/startup_bench.py build/bin/armada [--runs 30] [--json]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def timed(command, env):
    started = time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=False)
    return time.perf_counter() - started


def summary(times):
    times = sorted(times)
    return {"median_ms": 1e3 * statistics.median(times), "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("armada", help="the executable, e.g. build/bin/armada")
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    env = dict(os.environ, DISPLAY="", WAYLAND_DISPLAY="")
    cases = {
        "armada --version (baseline)": [args.armada, "--version"],
        "armada policy info (loads armada-torch)": [args.armada, "policy", "info", "/nonexistent/policy.pt"],
        "armada operator (loads armada-console)": [args.armada, "operator", "--id", "bench"],
    }
    # Round robin, so that the machine's drift falls on every case alike.
    times = {name: [] for name in cases}
    for _ in range(args.runs):
        for name, command in cases.items():
            times[name].append(timed(command, env))
    results = {name: summary(t) for name, t in times.items()}
    baseline = results["armada --version (baseline)"]["median_ms"]
    for result in results.values():
        result["ratio_to_baseline"] = result["median_ms"] / baseline
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for name, result in results.items():
            print(f"{name:45s} {result['median_ms']:7.1f} ms  p90 {result['p90_ms']:7.1f} ms  "
                  f"x{result['ratio_to_baseline']:.2f}")


if __name__ == "__main__":
    main()
