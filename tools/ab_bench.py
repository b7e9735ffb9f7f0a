#!/usr/bin/env python3
"""Interleaved A/B timing of neumann renders (the machine drifts by +-20 % over minutes, so only
ratios of runs taken in turn mean anything).

    python3 tools/ab_bench.py A:BIN_A:SCENE_A[:SAMPLER] B:BIN_B:SCENE_B[:SAMPLER] [--pairs 6]
        [--spp N] [--threads T]

Each argument is LABEL:BINARY:SCENE, optionally with a fourth field, the --sampler of that side
(default: the scene's). The runs alternate A, B, A, B, ... (the order within a
pair flips every pair, so neither side always runs first); each run renders SCENE to a scratch
EXR and reports neumann's own "M paths/s" (render loop only, no scene load or BVH build). Prints
every pair's ratio B/A of paths/s, their median and their geometric mean with a 95 % interval
(t distribution over the log-ratios). Time `cargo build --release` binaries: `cargo test --release`
leaves its own build at target/release/neumann (dependencies with the dev-dependencies'
features, so other symbol names than the PGO profile's: 0.84-0.87 of the paths/s of the release
build on cornell_box and metals); a `cargo build --release` puts the release build back.
Examples:

    # static scenes pay nothing for motion code: the same scene, two builds
    python3 tools/ab_bench.py old:/tmp/old/neumann:scenes/cornell_box.json \\
        new:target/release/neumann:scenes/cornell_box.json
    # the cost of blur: a blurred scene against its static version, one build
    python3 tools/ab_bench.py static:target/release/neumann:scenes/cornell_box.json \\
        blurred:target/release/neumann:scenes/cornell_motion.json
    # two samplers, one build and scene
    python3 tools/ab_bench.py z:target/release/neumann:scenes/metals.json:zsobol \\
        p:target/release/neumann:scenes/metals.json:paddedsobol
"""
import argparse
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

RATE = re.compile(r"([0-9.]+) M paths/s")
# two-sided 97.5 % quantiles of Student's t for 1..30 degrees of freedom
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def run(binary, scene, sampler, spp, threads, out):
    cmd = [binary, "render", scene, "-o", out]
    if sampler:
        cmd += ["--sampler", sampler]
    if spp:
        cmd += ["--spp", str(spp)]
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"ab_bench: {' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    m = RATE.search(p.stderr)
    if not m:
        sys.exit(f"ab_bench: no 'M paths/s' in the output of {' '.join(cmd)}")
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", help="LABEL:BINARY:SCENE[:SAMPLER]")
    ap.add_argument("b", help="LABEL:BINARY:SCENE[:SAMPLER]")
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--spp", type=int, default=0, help="override the scenes' spp")
    ap.add_argument("--threads", type=int, default=0, help="RAYON_NUM_THREADS (default: all)")
    args = ap.parse_args()
    sides = []
    for s in (args.a, args.b):
        parts = s.split(":", 3)
        if len(parts) not in (3, 4):
            sys.exit(f"ab_bench: expected LABEL:BINARY:SCENE[:SAMPLER], got {s!r}")
        sides.append(parts + [""] * (4 - len(parts)))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ab.exr")
        ratios = []
        for i in range(args.pairs):
            order = (0, 1) if i % 2 == 0 else (1, 0)
            rate = {}
            for k in order:
                label, binary, scene, sampler = sides[k]
                rate[k] = run(binary, scene, sampler, args.spp, args.threads, out)
            ratios.append(rate[1] / rate[0])
            print(f"pair {i + 1}: {sides[0][0]} {rate[0]:.3f}, {sides[1][0]} {rate[1]:.3f} M paths/s,"
                  f" ratio {ratios[-1]:.3f}", flush=True)
    logs = [math.log(r) for r in ratios]
    g = math.exp(statistics.mean(logs))
    line = f"{sides[1][0]}/{sides[0][0]} paths/s: median {statistics.median(ratios):.3f}, geometric mean {g:.3f}"
    if len(logs) > 1:
        half = T975[min(len(logs) - 2, len(T975) - 1)] * statistics.stdev(logs) / math.sqrt(len(logs))
        line += f" (95 % interval {math.exp(statistics.mean(logs) - half):.3f}..{math.exp(statistics.mean(logs) + half):.3f})"
    print(line + f", {len(ratios)} interleaved pairs")


if __name__ == "__main__":
    main()
