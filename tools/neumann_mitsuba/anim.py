"""Keyed transforms at an instant: neumann's interpolation (src/anim/mod.rs), once, in numpy.

A keyed `to_world` in the canonical form is `{"keys": [{"time": t, "to_world": [{"matrix":
rows}]}, ...]}` (two or more keys, strictly increasing times, checked by neumann). Each key's
matrix is split by the polar decomposition M = T·R·S (Shoemake & Duff 1992, as pbrt-v4's
`AnimatedTransform`): R is the orthogonal factor of the upper 3×3 block A, found by the
iteration R ← (R + R⁻ᵀ)/2 in double precision, negated if it mirrors (the reflection then stays
in S = Rᵀ·A). Between two keys T and S are interpolated linearly and the rotation quaternion by
slerp along the shortest arc (the second quaternion negated when the dot product is negative);
before the first key and after the last the transform is held. Times are neumann's `f32`.

`scene_at(canonical, t)` is the Python twin of `neumann scene --canonical --at-time t`: the
static scene at t. The self-test (selftest.py, `check_interpolation`) compares the two on random
keyed scenes, so this file is the one place where the tool's interpolation lives.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np


def f32(x) -> float:
    """The `f32` value neumann holds for a printed number (shortest round-trip digits)."""
    return float(np.float32(x))


def matrix_of(chain) -> np.ndarray:
    """A canonical static `to_world` (`[{"matrix": rows}]`, or `[]` for identity) as a 4×4
    float64 array of neumann's f32 values."""
    if not chain:
        return np.eye(4)
    (step,) = chain
    return np.array(step["matrix"], dtype=np.float32).astype(np.float64)


def is_keyed(tw) -> bool:
    return isinstance(tw, dict) and "keys" in tw


# ------------------------------------------------------------------------------------------------
# Decomposition and interpolation


@dataclass(frozen=True)
class Decomposed:
    """M = T·R·S: translation (3,), rotation as a unit quaternion (w, x, y, z), stretch (3, 3)."""
    translation: np.ndarray
    rotation: np.ndarray
    stretch: np.ndarray

    def matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = quat_to_mat3(self.rotation) @ self.stretch
        m[:3, 3] = self.translation
        return m


def quat_from_mat3(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method; the sign is
    irrelevant: the interpolation takes the shortest arc)."""
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def quat_to_mat3(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def decompose(m: np.ndarray) -> Decomposed:
    """The polar decomposition of an affine 4×4 matrix (neumann's `Decomposed::new`)."""
    m = np.asarray(m, dtype=np.float64)
    a = m[:3, :3]
    r = a.copy()
    for _ in range(100):
        nxt = 0.5 * (r + np.linalg.inv(r).T)
        diff = np.max(np.abs(nxt - r))
        r = nxt
        if diff < 1e-15:
            break
    if np.linalg.det(r) < 0:
        r = -r  # a mirror keeps its reflection in the stretch; R is a proper rotation
    return Decomposed(m[:3, 3].copy(), quat_from_mat3(r), r.T @ a)


def slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """Spherical interpolation along the shortest arc (glam's `DQuat::slerp`, then normalised)."""
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 1.0 - np.finfo(float).eps:
        q = q0 + (q1 - q0) * u  # (nearly) equal: linear, as glam
    else:
        theta = math.acos(min(dot, 1.0))
        q = (q0 * math.sin(theta * (1.0 - u)) + q1 * math.sin(theta * u)) / math.sin(theta)
    return q / np.linalg.norm(q)


def interpolate(a: Decomposed, b: Decomposed, u: float) -> Decomposed:
    """From a (u = 0) to b (u = 1): translation and stretch lerped, rotation slerped."""
    return Decomposed(a.translation + (b.translation - a.translation) * u,
                      slerp(a.rotation, b.rotation, u),
                      a.stretch * (1.0 - u) + b.stretch * u)


class Keyed:
    """A keyed `to_world` (canonical form), evaluated at any time."""

    def __init__(self, tw: dict):
        keys = tw["keys"]
        self.times = [f32(k["time"]) for k in keys]
        self.keys = [decompose(matrix_of(k["to_world"])) for k in keys]
        if len(keys) < 2 or any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("keys need two or more strictly increasing times (neumann checks this)")

    def decomposed_at(self, time: float) -> Decomposed:
        t = f32(time)
        if math.isnan(t) or t <= self.times[0]:
            return self.keys[0]
        if t >= self.times[-1]:
            return self.keys[-1]
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        u = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        return interpolate(self.keys[i], self.keys[i + 1], u)

    def at(self, time: float) -> np.ndarray:
        """The 4×4 matrix at `time` (float64; neumann renders with its f32 rounding)."""
        return self.decomposed_at(time).matrix()


class Placement:
    """A canonical `to_world`, static or keyed: `at(t)` is its matrix at time t."""

    def __init__(self, tw):
        self.keyed = Keyed(tw) if is_keyed(tw) else None
        self.static = None if self.keyed else matrix_of(tw)

    def at(self, time: float) -> np.ndarray:
        return self.keyed.at(time) if self.keyed else self.static


# ------------------------------------------------------------------------------------------------
# The scene at an instant


def apply_point(m: np.ndarray, p) -> np.ndarray:
    return m[:3, :3] @ np.asarray(p, dtype=np.float64) + m[:3, 3]


def apply_direction(m: np.ndarray, d) -> np.ndarray:
    v = m[:3, :3] @ np.asarray(d, dtype=np.float64)
    return v / np.linalg.norm(v)


def _rows(m: np.ndarray) -> list:
    return [{"matrix": [[f32(x) for x in row] for row in m]}]


def keyed_paths(canonical: dict) -> list[str]:
    """The JSON paths of the keyed `to_world`s of a canonical scene (empty: nothing moves)."""
    out = []
    if is_keyed(canonical["sensor"]["to_world"]):
        out.append("sensor.to_world")
    for i, s in enumerate(canonical["shapes"]):
        if is_keyed(s["to_world"]):
            out.append(f"shapes[{i}].to_world")
    for i, e in enumerate(canonical["emitters"]):
        if is_keyed(e.get("to_world")):
            out.append(f"emitters[{i}].to_world")
    return out


def scene_at(canonical: dict, time: float) -> dict:
    """The static canonical scene at `time`, as `neumann scene --canonical --at-time` prints it
    (up to the f32 rounding of the interpolated matrices): every keyed `to_world` interpolated
    to one matrix, point positions and directions placed in world space, the shutter closed at
    `time`."""
    s = copy.deepcopy(canonical)
    t = f32(time)
    for obj in [s["sensor"]] + s["shapes"]:
        if is_keyed(obj["to_world"]):
            obj["to_world"] = _rows(Keyed(obj["to_world"]).at(t))
    for e in s["emitters"]:
        if is_keyed(e.get("to_world")):
            m = Keyed(e["to_world"]).at(t)
            if e["type"] == "point":
                e["position"] = [f32(x) for x in apply_point(m, e["position"])]
            else:
                e["direction"] = [f32(x) for x in apply_direction(m, e["direction"])]
            e["to_world"] = []
    s["sensor"]["shutter_open"] = s["sensor"]["shutter_close"] = t
    return s
