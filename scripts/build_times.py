#!/usr/bin/env python3
"""Where the test command's build time went: for each build tree under
build/ (or the ones named), the wall time of its builds, the sum of its
compile and link times, and its slowest steps, read from .ninja_log."""
import argparse
import pathlib
import sys


def read_log(path):
    """(steps, wall) of a .ninja_log (v5): the latest (start, end, output) of
    every output in ms, and the wall time of all invocations in s. Each ninja
    invocation restarts its clock; lines are appended as steps end, so a drop
    in the end time starts a new invocation."""
    entries, wall, last_end, span = {}, 0.0, -1, 0
    for line in path.read_text().splitlines()[1:]:
        parts = line.split("\t")
        if len(parts) < 4:
            continue
        start, end, output = int(parts[0]), int(parts[1]), parts[3]
        if end < last_end:
            wall += span / 1000
            span = 0
        last_end, span = end, max(span, end)
        entries[output] = (start, end, output)
    return list(entries.values()), wall + span / 1000


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("trees", nargs="*", help="build trees (default: every build/*/ with a .ninja_log)")
    ap.add_argument("--top", type=int, default=5, help="slowest steps to list per tree (default 5)")
    args = ap.parse_args()
    trees = [pathlib.Path(t) for t in args.trees] or sorted(p.parent for p in pathlib.Path("build").glob("*/.ninja_log"))
    if not trees:
        sys.exit("build_times: no build tree with a .ninja_log (run the test command first)")
    for tree in trees:
        log = tree / ".ninja_log"
        if not log.exists():
            print(f"{tree}: no .ninja_log")
            continue
        steps, span = read_log(log)
        if not steps:
            continue
        total = sum(e - s for s, e, _ in steps) / 1000
        print(f"{tree}: {len(steps)} steps, {span:.0f} s wall, {total:.0f} s of compile and link")
        for s, e, o in sorted(steps, key=lambda x: x[0] - x[1])[: args.top]:
            print(f"  {(e - s) / 1000:7.1f} s  {o}")


if __name__ == "__main__":
    main()
