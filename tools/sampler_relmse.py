#!/usr/bin/env python3
"""relMSE of neumann's samplers at equal spp against the committed Mitsuba references.

    python3 tools/sampler_relmse.py [--scenes cornell_box,metals] [--spp 64,256] [--seeds 2]
        [--samplers independent,zsobol] [--neumann target/release/neumann]

For every scene, spp and sampler, renders `--seeds` images (seeds 1..N, `render --sampler`) and
reads `neumann compare`'s relMSE (mean over pixels of (ours − ref)² / (ref² + 0.01), the
definition of tools/bench.py) for R, G and B; prints a Markdown table of the mean over R, G, B
and seeds, with the ratio of each sampler to the first. The reference's own noise adds a floor
(its relMSE against the truth, ~ 1/4096 spp of the independent error) that both samplers share.
"""
import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
ROW = re.compile(r"^([RGB])\s+\S+\s+\S+\s+\S+\s+\(\S+\)\s+(\S+)\s", re.M)


def rel_mse(neumann: str, scene: str, sampler: str, spp: int, seed: int, out: Path) -> float:
    subprocess.run([neumann, "render", str(REPO / "scenes" / f"{scene}.json"), "-q", "--spp",
                    str(spp), "--seed", str(seed), "--sampler", sampler, "-o", str(out)],
                   check=True, capture_output=True)
    p = subprocess.run([neumann, "compare", str(out),
                        str(REPO / "validation" / "references" / f"{scene}.exr")],
                       capture_output=True, text=True)
    vals = [float(v) for _, v in ROW.findall(p.stdout)]
    if len(vals) != 3:
        sys.exit(f"sampler_relmse: cannot read relMSE from:\n{p.stdout}{p.stderr}")
    return sum(vals) / 3


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="cornell_box,metals,seed_case1,torus_knot,features_lens")
    ap.add_argument("--spp", default="64,256")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--samplers", default="independent,zsobol")
    ap.add_argument("--neumann", default=str(REPO / "target/release/neumann"))
    a = ap.parse_args()
    samplers = a.samplers.split(",")
    tmp = Path(tempfile.mkdtemp(prefix="neumann_relmse_"))
    print("| scene | spp | " + " | ".join(f"{s} relMSE" for s in samplers)
          + "".join(f" | {s} / {samplers[0]}" for s in samplers[1:]) + " |")
    print("|---|---|" + "---|" * (2 * len(samplers) - 1))
    for scene in a.scenes.split(","):
        for spp in (int(s) for s in a.spp.split(",")):
            means = []
            for s in samplers:
                e = [rel_mse(a.neumann, scene, s, spp, seed, tmp / "r.exr")
                     for seed in range(1, a.seeds + 1)]
                means.append(sum(e) / len(e))
            print(f"| {scene} | {spp} | " + " | ".join(f"{m:.3e}" for m in means)
                  + "".join(f" | {m / means[0]:.2f}" for m in means[1:]) + " |", flush=True)


if __name__ == "__main__":
    main()
