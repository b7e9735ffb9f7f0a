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
