"""Ray-cast throughput of neumann's BVH against Mitsuba 3's (Embree, in `llvm_ad_spectral`) on
the same rays of one scene: is the gap of the speed-against-accuracy bench in the traversal or in
the shading? Run with the tools venv and a release build of the example:

    cargo build --release --example raycast
    export DRJIT_LIBLLVM_PATH="$(bash tools/setup_llvm.sh)"
    tools/.venv/bin/python tools/raycast_compare.py scenes/torus_knot.json

Two sets of 2^24 rays (seeded): `incoherent`, origins uniform in the bounds of the scene's shape
with the most primitives (a mesh, when there is one) and directions uniform on the sphere;
`primary`, Mitsuba's sensor's rays through uniform film positions, in random order. Mitsuba
traces each set as one launch (its LLVM backend runs 16 or 8 rays per SIMD packet, consecutive
rays in one packet), neumann one ray at a time on its rayon pool; both on every core, `t_max` ∞;
Mitsuba's time the best of 3 launches after a first one (its JIT), neumann's the best of 4
passes. Mitsuba's `preliminary` is `ray_intersect_preliminary` (distance and primitive, no
surface interaction), `full` `ray_intersect` with the position, normals, uv and distance
evaluated (what neumann's `intersect` computes; neumann's `preliminary` is without them), `test`
`ray_test` (neumann's `occluded`). The hit counts of the two must agree (to a ray or so: rays that graze an edge).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tools"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", type=Path)
    ap.add_argument("--rays", type=int, default=1 << 24)
    ap.add_argument("--neumann-example", default=str(REPO / "target/release/examples/raycast"))
    ap.add_argument("--neumann", default=str(REPO / "target/release/neumann"),
                    help="the neumann binary the scene converter asks for scene facts")
    ap.add_argument("--keep-rays", type=Path, metavar="DIR",
                    help="write the ray files into DIR and keep them (to rerun the example alone)")
    a = ap.parse_args(argv)
    if not Path(a.neumann_example).exists():
        raise SystemExit(f"raycast_compare: {a.neumann_example} not found "
                         "(cargo build --release --example raycast)")
    from neumann_mitsuba.cli import resolve_variant, setup_mitsuba
    from neumann_mitsuba import convert as conv_mod
    variant, _ = resolve_variant("llvm_ad_spectral")
    mi, dr = setup_mitsuba(variant, None)
    conv = conv_mod.Converter(mi, a.neumann, REPO).convert_file(a.scene)
    scene = mi.load_dict(conv.dict())
    rng = np.random.default_rng(7)
    n = a.rays
    if a.keep_rays:
        a.keep_rays.mkdir(parents=True, exist_ok=True)
    tmp = a.keep_rays or Path(tempfile.mkdtemp(prefix="neumann_raycast_"))
    files = []
    for kind in ("incoherent", "primary"):
        if kind == "incoherent":
            big = max(scene.shapes(), key=lambda s: s.primitive_count()).bbox()
            lo, hi = np.array(big.min), np.array(big.max)
            o = lo + (hi - lo) * rng.random((n, 3))
            d = rng.normal(size=(n, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
        else:
            sensor = scene.sensors()[0]
            u = rng.random((n, 2))
            ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(mi.Float(u[:, 0]), mi.Float(u[:, 1])),
                                       mi.Point2f(0.5, 0.5))
            o, d = np.array(ray.o), np.array(ray.d)
            o, d = (o.T, d.T) if o.shape[0] == 3 and o.shape[-1] != 3 else (o, d)
        rays = np.hstack([o, d]).astype("<f4")
        path = tmp / f"{kind}.bin"
        rays.tofile(path)
        files.append(path)
        r = mi.Ray3f(mi.Point3f(*[mi.Float(rays[:, i]) for i in range(3)]),
                     mi.Vector3f(*[mi.Float(rays[:, i]) for i in range(3, 6)]))
        for fn in ("preliminary", "full", "test"):
            best, hits = float("inf"), 0
            for rep in range(4):
                t0 = time.perf_counter()
                if fn == "preliminary":
                    valid = dr.isfinite(scene.ray_intersect_preliminary(r).t)
                elif fn == "full":
                    si = scene.ray_intersect(r)
                    dr.eval(si.p, si.n, si.sh_frame.n, si.uv, si.t)
                    valid = si.is_valid()
                else:
                    valid = scene.ray_test(r)
                hits = int(np.array(dr.count(valid)).ravel()[0])
                if rep > 0:
                    best = min(best, time.perf_counter() - t0)
            print(f"mitsuba {kind:10s} {fn:11s} {n / best / 1e6:8.2f} Mrays/s  hits {hits}", flush=True)
    out = subprocess.run([a.neumann_example, str(a.scene)] + [str(f) for f in files],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"raycast_compare: {out.stderr.strip()}")
    for line in out.stdout.splitlines():
        _, f, what, mrays, hits = line.split()
        print(f"neumann {Path(f).stem:10s} {what:11s} {float(mrays):8.2f} Mrays/s  hits {hits}")
    if not a.keep_rays:
        for f in files:
            f.unlink()
        tmp.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
