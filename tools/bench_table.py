#!/usr/bin/env python3
"""The criterion benches' medians as a markdown table (benches/README.md), from what
`cargo bench` left in target/criterion: per bench the median time of one iteration, the time per
element (ray, call, sample, pixel: the bench's `Throughput`) and the rate; with `--baseline NAME`
also the saved baseline's median per element and the change.

    python3 tools/bench_table.py                    # the last run ("new")
    python3 tools/bench_table.py --baseline main    # against `cargo bench -- --save-baseline main`
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def read(d: Path):
    """(full id, elements per iteration, median ns per iteration, 95 % interval) of a run dir."""
    try:
        b = json.loads((d / "benchmark.json").read_text())
        e = json.loads((d / "estimates.json").read_text())
    except (OSError, ValueError):
        return None
    n = (b.get("throughput") or {}).get("Elements") or 1
    m = e["median"]
    ci = m["confidence_interval"]
    return b["full_id"], n, m["point_estimate"], (ci["lower_bound"], ci["upper_bound"])


def fmt_ns(ns: float) -> str:
    for unit, f in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= f:
            return f"{ns / f:.3g} {unit}"
    return f"{ns:.3g} ns"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", type=Path, default=REPO / "target" / "criterion")
    ap.add_argument("--baseline", help="a baseline saved with --save-baseline NAME")
    a = ap.parse_args(argv)
    runs = sorted(p.parent for p in a.dir.glob("**/new/benchmark.json"))
    if not runs:
        print(f"bench_table: no criterion results under {a.dir} (run cargo bench)", file=sys.stderr)
        return 1
    head = "| bench | median / iteration | per element | rate |"
    rule = "|---|---|---|---|"
    if a.baseline:
        head += f" {a.baseline} per element | change |"
        rule += "---|---|"
    print(head)
    print(rule)
    for d in runs:
        r = read(d)
        if r is None:
            continue
        name, n, med, (lo, hi) = r
        row = (f"| {name} | {fmt_ns(med)} (±{(hi - lo) / 2 / med * 100:.1f} %) | "
               f"{fmt_ns(med / n)} | {n / med * 1e3:.3g} M/s |")
        if a.baseline:
            base = read(d.parent / a.baseline)
            if base is None:
                row += " — | — |"
            else:
                row += f" {fmt_ns(base[2] / base[1])} | {(med / base[2] - 1) * 100:+.1f} % |"
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
