"""Self-test of the tool's interpolation (anim.py) against neumann's own (src/anim/mod.rs).

Random keyed scenes (every kind of keyed `to_world`: meshes and rectangles with non-uniform
scale, shear and a mirror, spheres and disks with uniform scale, a camera moving by `look_at`
keys, a moving point light and a turning directional light; 2-4 keys whose neighbouring
rotations are less than 160° apart) are evaluated at random times, inside the keys, at the keys
and outside them, by `anim.scene_at` and by `neumann scene --canonical --at-time T`; every
number must agree to 1e-5 relative. The same comparison must *fail* for deliberately wrong
interpolations (normalised lerp of the quaternions, lerp of the matrices, the long arc,
extrapolation instead of holding), so the check has the power to see a wrong implementation.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import anim

TOL = 1e-5


def _axis(rng) -> list[float]:
    v = rng.normal(size=3)
    return [float(x) for x in v / np.linalg.norm(v)]


def _f32(x) -> float:
    return float(np.float32(x))


def _times(rng, n: int) -> list[float]:
    t = np.sort(rng.uniform(-1.0, 2.0, size=n)).astype(np.float32)
    while np.any(np.diff(t) <= 1e-3):
        t = np.sort(rng.uniform(-1.0, 2.0, size=n)).astype(np.float32)
    return [float(x) for x in t]


def _trs_keys(rng, n: int, scale, shear: bool = False) -> dict:
    """n keys T·R·(S·H): each rotation turns by < 160° from the previous key's (chained steps),
    `scale()` draws the key's scale step (a number or three), H a small shear."""
    times = _times(rng, n)
    rots: list[dict] = [{"rotate": {"axis": _axis(rng), "angle": float(rng.uniform(-180, 180))}}]
    keys = []
    for k in range(n):
        if k:
            rots.insert(0, {"rotate": {"axis": _axis(rng), "angle": float(rng.uniform(-160, 160))}})
        chain = [{"translate": [float(x) for x in rng.uniform(-5, 5, 3)]}] + list(rots)
        chain.append({"scale": scale()})
        if shear:
            h = np.eye(4)
            h[0, 1], h[1, 2] = rng.uniform(-0.15, 0.15, 2)
            chain.append({"matrix": [float(x) for x in h.ravel()]})
        keys.append({"time": times[k], "to_world": chain})
    return {"keys": keys}


def random_keyed_scene(rng) -> dict:
    n = lambda: int(rng.integers(2, 5))  # noqa: E731
    nonuniform = lambda: [float(x) for x in rng.uniform(0.3, 2.5, 3)]  # noqa: E731
    uniform = lambda: float(rng.uniform(0.3, 2.5))  # noqa: E731
    mirror = lambda: [-float(rng.uniform(0.3, 2.5))] + [float(x) for x in rng.uniform(0.3, 2.5, 2)]  # noqa: E731
    target = rng.uniform(-1, 1, 3)
    cam_times = _times(rng, n())
    cam = []
    for t in cam_times:
        # Origins within ±60° around +z of the target: neighbouring frames turn < 120°.
        th, ph = rng.uniform(-1.0, 1.0), rng.uniform(-0.5, 0.5)
        o = target + 6 * np.array([math.sin(th) * math.cos(ph), math.sin(ph), math.cos(th) * math.cos(ph)])
        tg = target + rng.uniform(-0.3, 0.3, 3)
        cam.append({"time": t, "to_world": [{"look_at": {"origin": [float(x) for x in o],
                                                         "target": [float(x) for x in tg], "up": [0, 1, 0]}}]})
    return {
        "sensor": {"type": "perspective", "fov": 40, "shutter_open": 0, "shutter_close": 1,
                   "to_world": {"keys": cam}, "film": {"width": 8, "height": 8}},
        "shapes": [
            {"type": "rectangle", "to_world": _trs_keys(rng, n(), nonuniform, shear=True)},
            {"type": "cube", "to_world": _trs_keys(rng, n(), nonuniform)},
            {"type": "cube", "to_world": _trs_keys(rng, n(), mirror)},
            {"type": "sphere", "center": [float(x) for x in rng.uniform(-1, 1, 3)],
             "radius": float(rng.uniform(0.2, 2)), "to_world": _trs_keys(rng, n(), uniform)},
            {"type": "disk", "to_world": _trs_keys(rng, n(), uniform),
             "emitter": {"type": "area", "radiance": 2}},
            {"type": "rectangle", "to_world": [{"translate": [0, -3, 0]}, {"scale": [4, 1, 2]}]},
        ],
        "emitters": [
            {"type": "point", "position": [float(x) for x in rng.uniform(-1, 1, 3)],
             "to_world": _trs_keys(rng, n(), nonuniform)},
            {"type": "directional", "direction": _axis(rng), "to_world": _trs_keys(rng, n(), uniform)},
            {"type": "point", "position": [1, 2, 3]},
        ],
    }


def _mismatches(a, b, path: str = "") -> list[str]:
    """Differences between two canonical scenes: numbers beyond TOL relative (to max(1, |b|)),
    anything else unequal."""
    if isinstance(b, bool) or isinstance(a, bool) or isinstance(b, str) or b is None:
        return [] if a == b else [f"{path}: {a!r} vs {b!r}"]
    if isinstance(b, (int, float)):
        ok = isinstance(a, (int, float)) and abs(a - b) <= TOL * max(1.0, abs(b))
        return [] if ok else [f"{path}: {a!r} vs {b!r}"]
    if isinstance(b, dict):
        if not isinstance(a, dict) or a.keys() != b.keys():
            return [f"{path}: keys {sorted(a) if isinstance(a, dict) else a!r} vs {sorted(b)}"]
        return [m for k in b for m in _mismatches(a[k], b[k], f"{path}.{k}")]
    if isinstance(b, list):
        if not isinstance(a, list) or len(a) != len(b):
            return [f"{path}: {a!r} vs {b!r}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in _mismatches(x, y, f"{path}[{i}]")]
    return [f"{path}: unexpected {type(b).__name__}"]


def _nlerp(q0, q1, u):
    q1 = -q1 if np.dot(q0, q1) < 0 else q1
    q = q0 + (q1 - q0) * u
    return q / np.linalg.norm(q)


def _long_arc(q0, q1, u):
    dot = float(np.clip(np.dot(q0, q1), -1, 1))
    th = math.acos(dot)
    if math.sin(th) < 1e-12:
        return q0
    return (q0 * math.sin(th * (1 - u)) + q1 * math.sin(th * u)) / math.sin(th)


class _MatrixLerp(anim.Keyed):
    def at(self, time):
        t = anim.f32(time)
        ts = self.times
        i = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
        u = float(np.clip((t - ts[i]) / (ts[i + 1] - ts[i]), 0, 1))
        return self.keys[i].matrix() * (1 - u) + self.keys[i + 1].matrix() * u


class _Extrapolate(anim.Keyed):
    def decomposed_at(self, time):
        t = anim.f32(time)
        ts = self.times
        i = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
        return anim.interpolate(self.keys[i], self.keys[i + 1], (t - ts[i]) / (ts[i + 1] - ts[i]))


@contextmanager
def _patched(**repl):
    saved = {k: getattr(anim, k) for k in repl}
    for k, v in repl.items():
        setattr(anim, k, v)
    try:
        yield
    finally:
        for k, v in saved.items():
            setattr(anim, k, v)


MUTANTS = {
    "nlerp instead of slerp": {"slerp": _nlerp},
    "slerp on the long arc": {"slerp": _long_arc},
    "lerp of the matrices": {"Keyed": _MatrixLerp},
    "extrapolated outside the keys": {"Keyed": _Extrapolate},
}


def check_interpolation(canonical_reader, tmp: Path, n_scenes: int = 6, n_times: int = 10,
                        seed: int = 8) -> tuple[int, list[str]]:
    """(number of checks, failures). `canonical_reader` is a canonical.Canonical."""
    rng = np.random.default_rng(seed)
    cases = []  # (canonical, [(t, neumann's scene at t)])
    checks, fails = 0, []
    for s in range(n_scenes):
        scene = random_keyed_scene(rng)
        fd, name = tempfile.mkstemp(suffix=".json", prefix=".keyed.", dir=tmp)
        with os.fdopen(fd, "w") as f:
            json.dump(scene, f)
        try:
            c = canonical_reader.read(Path(name))
            lo = min(anim.f32(k["time"]) for tw in _keyed(c) for k in tw["keys"])
            hi = max(anim.f32(k["time"]) for tw in _keyed(c) for k in tw["keys"])
            ts = list(rng.uniform(lo - 0.5, hi + 0.5, n_times - 3))
            ts += [lo - 1.0, hi + 1.0, anim.f32(c["shapes"][0]["to_world"]["keys"][1]["time"])]
            ts = [_f32(t) for t in ts]
            cases.append((c, [(t, canonical_reader.read(Path(name), at_time=t)) for t in ts]))
        finally:
            os.unlink(name)
    for c, at in cases:
        for t, want in at:
            checks += 1
            bad = _mismatches(anim.scene_at(c, t), want)
            if bad:
                fails.append(f"interpolation at t = {t}: {len(bad)} numbers differ, e.g. {bad[:2]}")
    # The check must see each wrong interpolation.
    for what, repl in MUTANTS.items():
        checks += 1
        with _patched(**repl):
            caught = sum(bool(_mismatches(anim.scene_at(c, t), want)) for c, at in cases for t, want in at)
        if caught == 0:
            fails.append(f"interpolation check is blind to {what}")
    return checks, fails


def _keyed(c: dict):
    for obj in [c["sensor"]] + c["shapes"] + c["emitters"]:
        if anim.is_keyed(obj.get("to_world")):
            yield obj["to_world"]


# ------------------------------------------------------------------------------------------------
# The converter and the Mitsuba side of moving scenes


def _params_close(a, b) -> float:
    a = np.array(a.matrix if hasattr(a, "matrix") else a, dtype=np.float64).ravel()
    b = np.array(b.matrix if hasattr(b, "matrix") else b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        return math.inf
    return float(np.max(np.abs(a - b), initial=0.0) / max(1.0, float(np.max(np.abs(b), initial=0.0))))


def edge_scene(width: int = 16) -> tuple[dict, np.ndarray]:
    """A lit rectangle (radiance 1) whose left edge moves across a black view at constant
    speed during the shutter, seen by a pinhole (max_depth 1). Returns the scene and each pixel
    column's expected fraction of the shutter × pixel it is covered (time and area average)."""
    dist, fov = 4.0, 40.0
    half = dist * math.tan(math.radians(fov) / 2)  # the view spans x in [-half, half] at z = 0
    # The rectangle spans x in [c - w, c + w]: its right edge sweeps [-0.75, 0.75]·half, its
    # left edge stays out of view, so the first column is covered at every instant.
    c0, c1, w = -3.75 * half, -2.25 * half, 3.0 * half
    scene = {
        "integrator": {"type": "path", "max_depth": 1},
        "sensor": {"type": "perspective", "fov": fov, "shutter_open": 0.0, "shutter_close": 1.0,
                   "to_world": [{"look_at": {"origin": [0, 0, dist], "target": [0, 0, 0], "up": [0, 1, 0]}}],
                   "film": {"width": width, "height": 2}},
        "shapes": [{"type": "rectangle", "emitter": {"type": "area", "radiance": 1.0},
                    "to_world": {"keys": [
                        {"time": 0.0, "to_world": [{"translate": [c0, 0, 0]}, {"scale": [w, 10, 1]}]},
                        {"time": 1.0, "to_world": [{"translate": [c1, 0, 0]}, {"scale": [w, 10, 1]}]}]}}],
    }
    edges = np.linspace(-half, half, width + 1)
    t = (np.arange(20000) + 0.5) / 20000
    lo, hi = (c0 + (c1 - c0) * t - w)[:, None], (c0 + (c1 - c0) * t + w)[:, None]
    cover = np.clip(np.minimum(hi, edges[1:]) - np.maximum(lo, edges[:-1]), 0, None) / np.diff(edges)
    return scene, cover.mean(0)


def check_motion(r) -> None:
    """`r`: the selftest Runner (mi, conv, tmp, expect, ok, err)."""
    from dataclasses import replace

    from .canonical import ConvertError
    from .convert import Conversion, Ctx
    from .motion import MovingScene, instants

    mi = r.mi
    rng = np.random.default_rng(11)
    scene = random_keyed_scene(rng)
    c = r.convert(scene)
    r.expect("moves", [m.path for m in c.moves] == [
        "sensor.to_world", "shapes[0].to_world", "shapes[1].to_world", "shapes[2].to_world",
        "shapes[3].to_world", "shapes[4].to_world", "emitters[0].to_world", "emitters[1].to_world"],
        str([m.path for m in c.moves]))
    r.count += 1
    try:
        c.dict(Ctx())
        r.fails.append("a keyed scene converted without an instant")
    except ConvertError as e:
        if e.path != "sensor.to_world":
            r.fails.append(f"keyed scene without instant: error at {e.path}")

    # The template at t, and the loaded scene moved to t, equal the static scene at t.
    ms = MovingScene(mi, c, Ctx(), 0.0)
    for t in (-0.5, 0.3, 1.2, 2.5):
        st = r.conv.convert_canonical(anim.scene_at(c.canonical, t), r.tmp / "scene.json")
        want = st.dict()
        got = c.dict(Ctx(time=t))
        for key in want:
            if isinstance(want[key], dict) and "to_world" in want[key]:
                d = _params_close(got[key]["to_world"], want[key]["to_world"])
                r.expect(f"template {key} at {t}", d < 1e-6, f"{d:.2e}")
        for key in ("position", "direction"):
            for e in ("emitter_000", "emitter_001"):
                if key in want[e]:
                    r.expect(f"template {e}.{key} at {t}", np.allclose(got[e][key], want[e][key], atol=1e-6))
        ms.set_time(t)
        fresh = mi.traverse(mi.load_dict(want, optimize=False))
        for k in ms.values_at(t):
            if k == "emitter_001.to_world":  # only its z axis (the direction) matters
                a = np.array(ms.params[k].matrix, dtype=np.float64).reshape(4, 4)[:3, 2]
                b = np.array(fresh[k].matrix, dtype=np.float64).reshape(4, 4)[:3, 2]
                d = float(np.max(np.abs(a - b)))
            else:
                d = _params_close(ms.params[k], fresh[k])
            r.expect(f"moved {k} at {t}", d < 1e-6, f"differs from a scene loaded at t by {d:.2e}")

    # Moving a loaded scene renders what loading the scene at that time renders.
    small = copy_scene_small(scene)
    cs = r.convert(small)
    ms = MovingScene(mi, cs, Ctx(), 0.0)
    for t in (0.2, 0.9):
        ms.set_time(t)
        a = np.array(mi.render(ms.scene, spp=16, seed=5), dtype=np.float64)
        st = r.conv.convert_canonical(anim.scene_at(cs.canonical, t), r.tmp / "scene.json")
        b = np.array(mi.render(mi.load_dict(st.dict(), optimize=False), spp=16, seed=5), dtype=np.float64)
        # (The same random numbers meet the same geometry, up to f32 rounding.)
        r.expect(f"moved render at {t}", abs(a.mean() - b.mean()) <= 1e-5 * b.mean()
                 and np.mean(np.abs(a - b) > 1e-4 * max(b.max(), 1e-9)) < 0.01,
                 f"means {a.mean():.7g} vs {b.mean():.7g}")

    # Instants: one in each stratum, new per seed, reproducible; a closed shutter is one instant.
    ts = instants(7, 8, (1.0, 3.0))
    r.expect("instants strata", all(1.0 + i * 0.25 <= x < 1.0 + (i + 1) * 0.25 for i, x in enumerate(ts)), str(ts))
    r.expect("instants seeded", ts == instants(7, 8, (1.0, 3.0)) and ts != instants(8, 8, (1.0, 3.0)))
    r.expect("closed shutter", instants(3, 2, (0.5, 0.5)) == [0.5, 0.5])
    g = instants(7, 4, (0.0, 1.0), groups=5)
    flat = sorted(x for grp in g for x in grp)
    r.expect("instants dealt to groups", len(g) == 5 and all(len(x) == 4 for x in g)
             and all(i / 20 <= x < (i + 1) / 20 for i, x in enumerate(flat))
             and g != [flat[i * 4:(i + 1) * 4] for i in range(5)], str(g))

    # The shutter: the sensor's, or frame f of an `animation` block.
    conv = Conversion(r.tmp / "x.json", {}, 1, 1, 1, canonical={
        "sensor": {"shutter_open": 0.25, "shutter_close": 0.5},
        "animation": {"fps": 24, "frames": 48, "shutter_angle": 180, "start": 1.0}})
    r.expect("frame shutter", conv.shutter(12) == (1.5, float(np.float32(1.5 + 1 / 48))), str(conv.shutter(12)))
    conv.canonical["animation"] = {"fps": 24, "frames": 48}  # defaults: 180°, start 0
    r.expect("frame shutter defaults", conv.shutter(0) == (0.0, float(np.float32(0.5 / 24))), str(conv.shutter(0)))
    conv.canonical["animation"] = {"fps": 24, "frames": 48, "shutter_angle": 180, "start": 1.0}
    r.expect("sensor shutter", conv.shutter() == (0.25, 0.5))
    for frame, path in ((48, "animation.frames"),):
        r.count += 1
        try:
            conv.shutter(frame)
            r.fails.append("frame out of range accepted")
        except ConvertError as e:
            if e.path != path:
                r.fails.append(f"frame out of range: error at {e.path}")
    conv.canonical.pop("animation")
    r.count += 1
    try:
        conv.shutter(0)
        r.fails.append("--frame accepted without an animation block")
    except ConvertError as e:
        if e.path != "animation":
            r.fails.append(f"--frame without animation: error at {e.path}")

    # Keys obey the static rules of their object (neumann's and the converter's).
    cam_shear = {"keys": [{"time": 0, "to_world": []},
                          {"time": 1, "to_world": [{"matrix": [1, 0.2, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}]}]}
    b = {"sensor": {"type": "perspective", "fov": 40, "film": {"width": 8, "height": 8}, "to_world": cam_shear},
         "shapes": [{"type": "rectangle"}]}
    r.err("keyed camera shear", b, "sensor.to_world.keys[1].to_world", "scale")
    sph = {"keys": [{"time": 0, "to_world": []}, {"time": 1, "to_world": [{"scale": [1, 2, 1]}]}]}
    r.err("keyed sphere ellipsoid", {"sensor": b["sensor"] | {"to_world": []}, "shapes": [{"type": "sphere", "to_world": sph}]},
          "shapes[0].to_world.keys[1].to_world", "uniform scale")

    # The whole reference path: a moving edge averages into the predicted ramp (plain, and as a
    # band sum whose bands share the stratification of the shutter).
    scene, cover = edge_scene()
    (r.tmp / "edge.json").write_text(json.dumps(scene))
    ce = r.conv.convert_file(r.tmp / "edge.json")
    for bands in (None, 3):
        edge_ramp(r, ce, cover, bands)


def edge_ramp(r, ce, cover, bands):
    import drjit as dr

    from .render import render_reference
    mi = r.mi
    out = r.tmp / f"edge{bands}"
    meta = render_reference(ce, mi, dr, spp=128, passes=8, n_bands=bands or 1, band_method="srf",
                            force_bands=bands is not None, seed=0, variant=r.variant, out_dir=out,
                            log=lambda *_: None)
    img = np.array(mi.Bitmap(str(out / "edge.exr")), dtype=np.float64)
    var = np.array(mi.Bitmap(str(out / "edge.var.exr")), dtype=np.float64)
    # Column means (2 rows) against the coverage times the always-covered first column.
    col, cvar = img.mean(0), var.mean(0) / 2
    pred = cover[:, None] * col[0][None, :]
    part = (cover > 0.02) & (cover < 0.98)
    z = (col - pred)[part] / np.sqrt(cvar[part] + cvar[0] * cover[part, None] ** 2)
    mo = meta["motion"]
    if bands:
        r.expect("edge bands: one instant per path", mo["instants_per_pass"] == 6
                 and meta["bands"]["count"] == 3 and "band sums" in meta["variance"]["estimator"], str(meta))
    else:
        r.expect("edge: one instant per path", mo["instants_per_pass"] == 16 and mo["spp_per_instant"] == 1
                 and meta["spp"] == 128 and len(mo["pass_instants"]) == 8, str(mo))
    r.expect("edge: partly covered columns", part.sum() >= 8, str(cover))
    r.expect(f"edge ramp{' (bands)' if bands else ''}", np.max(np.abs(z)) < 6 and np.mean(z**2) < 3,
             f"max |z| {np.max(np.abs(z)):.1f}, mean z² {np.mean(z**2):.2f}; cover {np.round(cover, 3)}, "
             f"got {np.round(col[:, 1] / max(col[0, 1], 1e-9), 3)}")
    r.expect("edge variance", np.all(cvar[part] > 0), "no time variance")


def copy_scene_small(scene: dict) -> dict:
    """`scene` at 24×24 px with a constant environment, for renders."""
    s = json.loads(json.dumps(scene))
    s["sensor"]["film"] = {"width": 24, "height": 24}
    s["emitters"].append({"type": "constant", "radiance": 0.5})
    return s
