"""The Python package's speed beside the C++ one, measured in one run:

  - a batch of 100,000 R2 torques through TensionDistribution.solve, per
    torque, against bench_tda's tda/exact/saturated (the same solver on the
    same distribution of torques, uniform over section 5.2's [-50, 100]
    in-lb per joint), and the ratio of the two;
  - one solve(tau) call from Python, and its overhead over the C++ solve;
  - the batch on two threads against one.

Rounds alternate the C++ benchmark and the Python measurements so that both
see the same machine; the figures are medians over the rounds.

    PYTHONPATH=build/release/python /usr/bin/python3 python/bench/batch.py \\
        --bench-tda build/release/bench/bench_tda [--rounds 5] [--json OUT.json]
"""
import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np

import tendon

IN_LB = 0.1129848  # [N*m]


def cpp_exact_ns(bench_tda):
    """bench_tda's median time of one exact solve [ns] (3 repetitions)."""
    out = subprocess.run([bench_tda, "--benchmark_filter=^tda/exact/saturated$", "--benchmark_repetitions=3",
                          "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                         check=True, capture_output=True, text=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ns": 1.0, "us": 1e3, "ms": 1e6}[b["time_unit"]]
            return b["real_time"] * scale
    raise RuntimeError("bench_tda gave no median")


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bench-tda", required=True, help="the bench_tda program of the same build")
    ap.add_argument("--rounds", type=int, default=5, help="rounds of C++ and Python measurements (default 5)")
    ap.add_argument("--json", help="write the figures here as well")
    args = ap.parse_args()

    finger = tendon.Finger.load("r2-index")
    tda = tendon.TensionDistribution(finger.map(), finger.f_min, finger.f_max)
    rng = np.random.default_rng(12)
    batch = rng.uniform(-50 * IN_LB, 100 * IN_LB, size=(100_000, 3))
    single = batch[:2000].copy()

    rows = {"cpp_exact_ns": [], "batch_1_thread_ns": [], "batch_2_threads_ns": [], "single_call_ns": []}
    for r in range(args.rounds):
        rows["cpp_exact_ns"].append(cpp_exact_ns(args.bench_tda))
        rows["batch_1_thread_ns"].append(best_of(lambda: tda.solve(batch, threads=1), 5) / len(batch) * 1e9)
        rows["batch_2_threads_ns"].append(best_of(lambda: tda.solve(batch, threads=2), 5) / len(batch) * 1e9)

        def singles():
            for tau in single:
                tda.solve(tau)
        rows["single_call_ns"].append(best_of(singles, 3) / len(single) * 1e9)
        print("round %d/%d" % (r + 1, args.rounds), file=sys.stderr)

    med = {k: statistics.median(v) for k, v in rows.items()}
    fig = {
        "cpp_exact_ns": med["cpp_exact_ns"],
        "batch_per_torque_ns": med["batch_1_thread_ns"],
        "batch_vs_cpp": med["batch_1_thread_ns"] / med["cpp_exact_ns"],
        "single_call_ns": med["single_call_ns"],
        "single_call_overhead_ns": med["single_call_ns"] - med["cpp_exact_ns"],
        "two_threads_speedup": med["batch_1_thread_ns"] / med["batch_2_threads_ns"],
        "rounds": args.rounds,
        "per_round": rows,
    }
    print("C++ exact solve (bench_tda, median)        %8.1f ns" % fig["cpp_exact_ns"])
    print("Python batch of 100,000, per torque        %8.1f ns  (%.2fx the C++ solve; goal <= 2x)"
          % (fig["batch_per_torque_ns"], fig["batch_vs_cpp"]))
    print("Python single solve(tau) call              %8.1f ns  (overhead %.2f us; goal < 2 us)"
          % (fig["single_call_ns"], fig["single_call_overhead_ns"] / 1e3))
    print("batch on 2 threads against 1               %8.2fx     (goal >= 1.7x)" % fig["two_threads_speedup"])
    if args.json:
        with open(args.json, "w") as f:
            json.dump(fig, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
