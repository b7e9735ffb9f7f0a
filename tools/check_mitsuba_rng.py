#!/usr/bin/env python3
"""Are Mitsuba's per-sample random streams independent, as the references assume?

A reference's variance of the mean comes from the spread of independent passes, and the block
test sums per-pixel variances, which assumes independent pixels. Both hold only if the random
streams Mitsuba gives to different pixels and to different passes are independent.

Mitsuba 3.9.1's scalar renderer seeds pixel i of block b in a render with seed s as
PCG32(initstate = s*W*H + b*1024 + i, one fixed stream); its vectorised variants seed sample i
as PCG32(TEA(s, i)). For pairs of streams whose seeds differ by `delta` (neighbour pixels in a
32x32 Morton-ordered block: 1, 256 = 16 px to the right, 512 = 16 px down; the same pixel in the
next pass: W*H), this draws the first three numbers of both streams for many base seeds and
tests their joint 8x8 histogram against independence (chi-square, 63 degrees of freedom,
Wilson-Hilferty p-value, Bonferroni over all tests).

    tools/.venv/bin/python tools/check_mitsuba_rng.py                     # both variants
    tools/.venv/bin/python tools/check_mitsuba_rng.py --variant llvm_ad_spectral --require-independent

Exit status 1 with --require-independent when a tested variant shows dependence.
Measured (3.9.1): scalar_spectral fails (chi2/dof up to ~100 at delta = 12345, ~15 at
delta = W*H = 153600, the next pass of a 480x320 pixel); llvm_ad_spectral passes.
"""
from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

DELTAS = [1, 2, 256, 512, 1000, 1024, 12345, 65536, 153600]
DIMS = 3
BINS = 8


def p_chi2_upper(x: float, k: int) -> float:
    # Wilson-Hilferty: (x/k)^(1/3) is nearly normal with mean 1 - 2/(9k), variance 2/(9k).
    z = ((x / k) ** (1 / 3) - (1 - 2 / (9 * k))) / math.sqrt(2 / (9 * k))
    return 0.5 * math.erfc(z / math.sqrt(2))


def chi2_independent(a: np.ndarray, b: np.ndarray) -> float:
    h, _, _ = np.histogram2d(a, b, bins=BINS, range=[[0, 1], [0, 1]])
    e = len(a) / BINS**2
    return float(((h - e) ** 2 / e).sum())


def draws_scalar(mi, seeds: np.ndarray) -> np.ndarray:
    s = mi.load_dict({"type": "independent"})
    out = np.empty((len(seeds), DIMS))
    for j, v in enumerate(seeds):
        s.seed(int(v))
        out[j] = [s.next_1d() for _ in range(DIMS)]
    return out


def run_variant(variant: str, n: int) -> list[tuple[str, float, float]]:
    import mitsuba as mi
    mi.set_variant(variant)
    rng = np.random.default_rng(1)
    results = []
    if variant.startswith("scalar"):
        base = rng.integers(0, 2**31, n)
        a = draws_scalar(mi, base)
        for d in DELTAS:
            b = draws_scalar(mi, base + d)
            for k in range(DIMS):
                c = chi2_independent(a[:, k], b[:, k])
                results.append((f"seed +{d} dim {k}", c, p_chi2_upper(c, BINS**2 - 1)))
    else:
        s = mi.load_dict({"type": "independent"})
        width = n + max(DELTAS)

        def draws(seed):
            s.seed(seed, width)
            return np.array([np.array(s.next_1d()) for _ in range(DIMS)])

        a0, a1 = draws(0), draws(1)
        idx = np.arange(n)
        for d in DELTAS:
            for k in range(DIMS):
                c = chi2_independent(a0[k][idx], a0[k][idx + d])
                results.append((f"index +{d} dim {k}", c, p_chi2_upper(c, BINS**2 - 1)))
        for k in range(DIMS):
            c = chi2_independent(a0[k][idx], a1[k][idx])
            results.append((f"seed +1 (next pass) dim {k}", c, p_chi2_upper(c, BINS**2 - 1)))
    return results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variant", action="append", choices=["scalar_spectral", "llvm_ad_spectral"],
                    help="variant(s) to test (default: scalar_spectral, and llvm_ad_spectral "
                         "when DRJIT_LIBLLVM_PATH is set)")
    ap.add_argument("--samples", type=int, default=20000, help="stream pairs per test")
    ap.add_argument("--alpha", type=float, default=1e-3, help="family-wise significance level")
    ap.add_argument("--require-independent", action="store_true",
                    help="exit 1 if a tested variant shows dependence")
    a = ap.parse_args()
    variants = a.variant or (["scalar_spectral"]
                             + (["llvm_ad_spectral"] if os.environ.get("DRJIT_LIBLLVM_PATH") else []))
    failed = False
    for v in variants:
        res = run_variant(v, a.samples)
        bound = a.alpha / len(res)
        bad = [r for r in res if r[2] < bound]
        worst = max(res, key=lambda r: r[1])
        verdict = "independent" if not bad else f"DEPENDENT in {len(bad)} of {len(res)} tests"
        print(f"{v}: {verdict}; worst {worst[0]}: chi2/dof {worst[1] / (BINS**2 - 1):.2f}, "
              f"p {worst[2]:.2e} (Bonferroni bound {bound:.1e}, {a.samples} pairs)")
        for name, c, p in bad[:12]:
            print(f"    {name}: chi2/dof {c / (BINS**2 - 1):.2f}, p {p:.1e}")
        failed |= bool(bad)
    return 1 if (failed and a.require_independent) else 0


if __name__ == "__main__":
    sys.exit(main())
