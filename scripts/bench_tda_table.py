#!/usr/bin/env python3
"""Markdown table of medians and ratios from a bench_tda JSON report.

  build/release/bench/bench_tda --benchmark_repetitions=5 \
      --benchmark_report_aggregates_only=true --benchmark_format=json > tda.json
  scripts/bench_tda_table.py tda.json [real_time|cpu_time]

Uses cpu_time by default: on a shared machine the wall-clock time also
counts the time the benchmark waited for a core.
"""
import json
import sys


def main(path, field):
    with open(path) as f:
        report = json.load(f)
    med = {}
    unit = {}
    for b in report["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        med[name] = b[field]
        unit[name] = b.get("time_unit", "ns")

    print(f"medians of {field}\n")
    print("| benchmark | median | unit |")
    print("|---|---:|---|")
    for name, t in med.items():
        print(f"| `{name}` | {t:.4g} | {unit[name]} |")

    def ratio(a, b):
        if a in med and b in med and med[b] > 0:
            return med[a] / med[b]
        return float("nan")

    print()
    print("| ratio (medians) | feasible | saturated | goal |")
    print("|---|---:|---:|---|")
    rows = [
        ("glpk / exact", "tda/glpk/{}", "tda/exact/{}", ">= 500"),
        ("glpk_dual / exact", "tda/glpk_dual/{}", "tda/exact/{}", ">= 500"),
        ("exact / floor", "tda/exact/{}", "tda/floor/{}", "<= 10"),
        ("simplex / paper", "tda/simplex/{}", "tda/paper/{}", ">= 6 (paper: ~4)"),
        ("paper / exact", "tda/paper/{}", "tda/exact/{}", ""),
        ("float exact / floor", "tda/float/exact/{}", "tda/float/floor/{}", ""),
    ]
    for label, a, b, goal in rows:
        r1 = ratio(a.format("feasible"), b.format("feasible"))
        r2 = ratio(a.format("saturated"), b.format("saturated"))
        print(f"| {label} | {r1:.1f} | {r2:.1f} | {goal} |")
    worst = [n for n in med if n.startswith("tda/exact/worst/")]
    for n in worst:
        print(f"\nslowest single input found for exact: `{n}` {med[n]:.4g} {unit[n]} "
              f"({ratio(n, 'tda/exact/saturated'):.1f}x the saturated pool's median)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/dev/stdin", sys.argv[2] if len(sys.argv) > 2 else "cpu_time")
