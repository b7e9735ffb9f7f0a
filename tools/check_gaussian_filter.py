#!/usr/bin/env python3
"""neumann's Gaussian pixel filter against Mitsuba's, on a scene rendered with both.

With a Gaussian filter a sample counts in several pixels, so neighbouring pixels are correlated
and the per-pixel variances of `neumann compare` do not add up to a block's variance. This check
therefore renders P independent passes with each renderer (neumann: seeds 1..P; Mitsuba
llvm_ad_spectral: seeds 5000..) and estimates the variance of every 8x8 block sum from the spread
of the passes. It prints chi2/B of the block z-scores and the mean relative difference, next to
the same statistics between the two halves of each renderer's own passes (their calibration:
with P/2 passes a side the z-scores are Student-t-like, so chi2/B ~ 1.1 is expected).

    export DRJIT_LIBLLVM_PATH="$(tools/setup_llvm.sh)"
    tools/.venv/bin/python tools/check_gaussian_filter.py scenes/seed_case1.json --stddev 0.5

Measured (seed_case1, stddev 0.5, 32 passes, 32 spp neumann / 256 spp Mitsuba per pass):
chi2/B 1.107 against Mitsuba, 1.120 and 1.086 for the halves; mean rel diff -0.002 %, -0.003 %,
+0.002 % (+- 0.004-0.008 %).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from neumann_mitsuba.cli import REPO, setup_mitsuba  # noqa: E402
from neumann_mitsuba.convert import Converter  # noqa: E402


def blocks(img: np.ndarray, bs: int) -> np.ndarray:
    h, w = img.shape[:2]
    return img[:h // bs * bs, :w // bs * bs].reshape(h // bs, bs, w // bs, bs, -1).sum(axis=(1, 3))


def stats(a: np.ndarray, b: np.ndarray) -> str:
    ma, mb = a.mean(0), b.mean(0)
    v = a.var(0, ddof=1) / len(a) + b.var(0, ddof=1) / len(b)
    ok = v > 0
    z = (ma - mb)[ok] / np.sqrt(v[ok])
    tot = mb.sum((0, 1))
    rel = (ma.sum((0, 1)) - tot) / tot
    se = np.sqrt(v.sum((0, 1))) / tot
    return (f"chi2/B {np.mean(z**2):.3f} (B = {z.size}), mean rel diff R/G/B "
            + " ".join(f"{100 * r:+.3f}% +- {100 * s:.3f}%" for r, s in zip(rel, se)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--stddev", type=float, default=0.5)
    ap.add_argument("--passes", type=int, default=32)
    ap.add_argument("--spp", type=int, default=32, help="neumann spp per pass")
    ap.add_argument("--mitsuba-spp", type=int, default=256, help="Mitsuba spp per pass")
    ap.add_argument("--block", type=int, default=8)
    ap.add_argument("--neumann", default=str(REPO / "target" / "release" / "neumann"))
    a = ap.parse_args()
    mi, _ = setup_mitsuba("llvm_ad_spectral", None)

    d = json.loads(Path(a.scene).read_text())
    d["sensor"].setdefault("film", {})["rfilter"] = {"type": "gaussian", "stddev": a.stddev}
    with tempfile.TemporaryDirectory() as tmp:
        # Mesh paths are relative to the scene file: keep the modified copy beside it.
        scene = Path(a.scene).resolve().parent / f".gaussian_check_{Path(a.scene).name}"
        scene.write_text(json.dumps(d))
        try:
            conv = Converter(mi, a.neumann, REPO).convert_file(scene)
            ms = mi.load_dict(conv.dict())
            m = np.array([blocks(np.array(mi.render(ms, spp=a.mitsuba_spp, seed=5000 + k),
                                          dtype=np.float64), a.block) for k in range(a.passes)])
            n = []
            for k in range(a.passes):
                out = Path(tmp) / f"n{k}.exr"
                subprocess.run([a.neumann, "render", str(scene), "--spp", str(a.spp), "--seed",
                                str(k + 1), "-q", "-o", str(out)], check=True)
                bm = mi.Bitmap(str(out))
                img = np.array(bm, dtype=np.float64)[..., :3]
                n.append(blocks(img, a.block))
            n = np.array(n)
        finally:
            scene.unlink(missing_ok=True)
    h = a.passes // 2
    print(f"neumann vs Mitsuba:   {stats(n, m)}")
    print(f"neumann half vs half: {stats(n[:h], n[h:])}")
    print(f"Mitsuba half vs half: {stats(m[:h], m[h:])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
