#!/usr/bin/env python3
"""Compare neumann's Jakob–Hanika coefficient table with Mitsuba 3's.

Two checks (docs/conventions.md §3.6, §3.7):

1. Raw tables, entry by entry: ``data/srgb.rgb2spec`` (written by ``cargo run --release --bin
   rgb2spec_opt``) against ``mitsuba/data/srgb.coeff`` from the installed wheel. Differences are
   counted in ulps of float32. Entries are split into *in gamut* (the entry's own spectrum
   reproduces its grid colour to 1e-3 under the fit's conditions, computed with the forward model
   stored at the end of Mitsuba's file) and the rest.
2. Fetched coefficients for a grid of colours: our table through a float32 re-implementation of
   ``rgb2spec_fetch`` against Mitsuba itself,
   ``mi.traverse(mi.load_dict({'type': 'srgb', 'color': c}))['value']`` in ``scalar_spectral``.
   A few colours outside [0, 1]³ (which the lookup clamps; ``unbounded=True`` lets Mitsuba accept
   them) are reported separately.

Runs with any Python that has ``mitsuba`` (3.9.1) and ``numpy``. Exit status 1 when an in-gamut
entry or colour differs by more than ``--max-ulps`` (default 4).

    python tools/check_rgb2spec.py [--ours data/srgb.rgb2spec] [--mitsuba PATH] [--no-mitsuba-eval]
"""

import argparse
import os
import struct
import sys

import numpy as np

F32 = np.float32


def load_table(path):
    """(res, scale[res], data[3, res, res, res, 3], forward block or None) from an rgb2spec file."""
    with open(path, "rb") as f:
        raw = f.read()
    if raw[:4] != b"SPEC":
        raise ValueError(f"{path}: not an rgb2spec table")
    res = struct.unpack("<I", raw[4:8])[0]
    off = 8
    scale = np.frombuffer(raw, "<f4", res, off)
    off += 4 * res
    n = 9 * res**3
    data = np.frombuffer(raw, "<f4", n, off).reshape(3, res, res, res, 3)
    off += 4 * n
    fwd = None
    if len(raw) >= off + 4:
        nfine = struct.unpack("<I", raw[off : off + 4])[0]
        blk = np.frombuffer(raw, "<f4", 4 * nfine + 12, off + 4)
        fwd = {
            "lambda01": blk[:nfine],
            "rgb_tbl": blk[nfine : 4 * nfine].reshape(3, nfine),
            "rgb_to_xyz": blk[4 * nfine : 4 * nfine + 9].reshape(3, 3),
            "white": blk[4 * nfine + 9 :],
        }
    return res, scale, data, fwd


def ulps(a, b):
    """|a − b| in float32 ulps (monotone integer mapping of the bit patterns)."""
    def key(x):
        i = np.ascontiguousarray(x, dtype="<f4").view("<i4").astype(np.int64)
        return np.where(i < 0, -(2**31) - i, i)

    return np.abs(key(a) - key(b))


def stats(u, label):
    u = np.asarray(u).ravel()
    if u.size == 0:
        print(f"  {label}: no entries")
        return
    print(
        f"  {label}: n={u.size}, max={int(u.max())}, median={float(np.median(u)):g}, "
        f"exact={100 * np.mean(u == 0):.3f}%, within 4 ulps={100 * np.mean(u <= 4):.3f}%"
    )


def reproduced_rgb(coeffs_nm, fwd):
    """RGB of the sigmoid spectra with nm coefficients (..., 3) under the fit's quadrature."""
    lam = fwd["lambda01"].astype(np.float64) * 470.0 + 360.0  # padding maps to λ = 0, weight 0
    c = coeffs_nm.astype(np.float64)[..., None, :]
    x = (c[..., 0] * lam + c[..., 1]) * lam + c[..., 2]
    s = 0.5 + x / (2.0 * np.sqrt(1.0 + x * x))
    return np.einsum("...i,ji->...j", s, fwd["rgb_tbl"].astype(np.float64))


def grid_colours(res, scale):
    """The RGB colour of every grid node, shape (3, res, res, res, 3)."""
    out = np.zeros((3, res, res, res, 3), np.float64)
    t = np.arange(res, dtype=np.float64) / (res - 1)
    z = scale.astype(np.float64)[:, None, None]
    y = t[None, :, None]
    x = t[None, None, :]
    for l in range(3):
        out[l, ..., l] = z
        out[l, ..., (l + 1) % 3] = x * z
        out[l, ..., (l + 2) % 3] = y * z
    return out


def fetch(res, scale, data, rgb):
    """Mitsuba's rgb2spec_fetch in float32, same association of every operation."""
    rgb = [F32(min(max(F32(v), F32(0)), F32(1))) for v in rgb]
    if rgb[0] == rgb[1] == rgb[2]:
        v = rgb[0]
        if v <= 0:
            c = F32(-8192)
        elif v >= 1:
            c = F32(8192)
        else:
            c = F32((v - F32(0.5)) / np.sqrt(F32(v * (F32(1) - v))))
        return np.array([0, 0, c], np.float32)
    i = 0
    for j in (1, 2):
        if rgb[j] >= rgb[i]:
            i = j
    z = rgb[i]
    if z <= 0:
        return data[0, 0, 0, 0].copy()
    s = F32(res - 1) / z
    x = rgb[(i + 1) % 3] * s
    y = rgb[(i + 2) % 3] * s
    xi = min(int(x), res - 2)
    yi = min(int(y), res - 2)
    zi = min(max(int(np.searchsorted(scale[1 : res - 1], z, side="right")), 0), res - 2)
    x1 = F32(x - F32(xi))
    x0 = F32(1) - x1
    y1 = F32(y - F32(yi))
    y0 = F32(1) - y1
    z1 = F32((z - scale[zi]) / (scale[zi + 1] - scale[zi]))
    z0 = F32(1) - z1
    d = data[i]
    out = np.zeros(3, np.float32)
    for c in range(3):
        out[c] = ((d[zi, yi, xi, c] * x0 + d[zi, yi, xi + 1, c] * x1) * y0
                  + (d[zi, yi + 1, xi, c] * x0 + d[zi, yi + 1, xi + 1, c] * x1) * y1) * z0 + (
                  (d[zi + 1, yi, xi, c] * x0 + d[zi + 1, yi, xi + 1, c] * x1) * y0
                  + (d[zi + 1, yi + 1, xi, c] * x0 + d[zi + 1, yi + 1, xi + 1, c] * x1) * y1) * z1
    return out


def mitsuba_coeff_path():
    import importlib.util

    spec = importlib.util.find_spec("mitsuba")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("mitsuba is not installed; pass --mitsuba PATH/TO/srgb.coeff")
    return os.path.join(list(spec.submodule_search_locations)[0], "data", "srgb.coeff")


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ours", default=os.path.join(root, "data", "srgb.rgb2spec"))
    ap.add_argument("--mitsuba", default=None, help="Mitsuba's srgb.coeff (default: from the wheel)")
    ap.add_argument("--max-ulps", type=int, default=4)
    ap.add_argument("--grid", type=int, default=9, help="colours per axis for the fetch check")
    ap.add_argument("--random", type=int, default=1000, help="random colours for the fetch check")
    ap.add_argument("--no-mitsuba-eval", action="store_true",
                    help="skip the mi.load_dict comparison (raw tables only)")
    args = ap.parse_args()

    mts_path = args.mitsuba or mitsuba_coeff_path()
    res, scale, ours, _ = load_table(args.ours)
    mres, mscale, theirs, fwd = load_table(mts_path)
    print(f"ours:    {args.ours} (res {res})")
    print(f"mitsuba: {mts_path} (res {mres})")
    if res != mres:
        raise SystemExit("resolutions differ")
    ok = True

    # 1. Raw tables.
    su = ulps(scale, mscale)
    print(f"scale axis: max {int(su.max())} ulps")
    ok &= bool(su.max() <= args.max_ulps)
    u = ulps(ours, theirs).max(axis=-1)  # worst of the 3 coefficients per entry
    if fwd is not None:
        err = np.abs(reproduced_rgb(theirs, fwd) - grid_colours(res, mscale)).max(axis=-1)
        in_gamut = err < 1e-3
    else:
        in_gamut = np.ones(u.shape, bool)
    print("raw table, ulps per entry (worst of c0, c1, c2):")
    stats(u[in_gamut], "in gamut")
    stats(u[~in_gamut], "not reproducible (out of gamut)")
    for l, name in enumerate("RGB"):
        stats(u[l][in_gamut[l]], f"  block {name} (in gamut)")
    worst = np.unravel_index(np.argmax(np.where(in_gamut, u, -1)), u.shape)
    if u[worst] > 0:
        print(f"  worst in-gamut entry (block, z, y, x) = {tuple(int(v) for v in worst)}: "
              f"ours {ours[worst]} vs mitsuba {theirs[worst]}")
    ok &= bool(u[in_gamut].max() <= args.max_ulps)

    # 2. Fetched coefficients against Mitsuba itself.
    if not args.no_mitsuba_eval:
        import mitsuba as mi

        mi.set_variant("scalar_spectral")
        mi.set_log_level(mi.LogLevel.Warn)

        def mitsuba_fetch(c, unbounded=False):
            d = {"type": "srgb", "color": [float(v) for v in c]}
            if unbounded:
                d["unbounded"] = True
            return np.array(mi.traverse(mi.load_dict(d))["value"], np.float32)

        n = args.grid
        vals = np.linspace(0.0, 1.0, n)
        colours = [(r, g, b) for r in vals for g in vals for b in vals]
        # Off-node colours exercise the interpolation weights.
        rng = np.random.default_rng(1)
        colours += [tuple(c) for c in rng.random((args.random, 3)).astype(np.float32)]
        ug, uself = [], []
        for c in colours:
            m = mitsuba_fetch(c)
            ug.append(ulps(fetch(res, scale, ours, c), m).max())
            uself.append(ulps(fetch(res, mscale, theirs, c), m).max())
        print(f"fetched coefficients, {n}³ grid + {args.random} random colours in [0, 1]³:")
        stats(uself, "numpy fetch on Mitsuba's table vs Mitsuba (checks the lookup)")
        stats(ug, "our table vs Mitsuba")
        ok &= bool(max(ug) <= args.max_ulps)

        outside = [(1.2, 0.4, 0.6), (2.0, 0.5, 0.1), (-0.1, 0.5, 0.5), (0.2, 0.9, 1.1), (3.9, 2.4, 2.2)]
        uo = []
        for c in outside:
            m = mitsuba_fetch(c, unbounded=True)
            o = fetch(res, scale, ours, c)
            uo.append(ulps(o, m).max())
            print(f"  outside [0,1]³ {c}: ours {o}, mitsuba {m}, {int(uo[-1])} ulps")
        stats(uo, "outside [0, 1]³ (clamped by both)")

    print("OK" if ok else f"FAIL: differences above {args.max_ulps} ulps")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
