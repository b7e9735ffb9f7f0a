"""A moving scene in Mitsuba 3.9.1, which has no motion: static scenes at shutter instants.

`MovingScene` loads the Mitsuba scene once and moves it from instant to instant through
`mi.traverse` parameters, with neumann's interpolation (anim.py):

| keyed object | Mitsuba parameter written at time t |
|---|---|
| sensor | `to_world` = M(t) |
| sphere | `to_world` = M(t)·translate(center)·scale(radius) (Mitsuba's sphere folds them in) |
| rectangle, disk | `to_world` = M(t) |
| cube, obj, ply | `vertex_positions` = M(t)·p, `vertex_normals` = normalise(M(t)⁻ᵀ·n), from the mesh as
  loaded in object space (neumann keeps a keyed mesh in object space, normals included) |
| point light | `position` = M(t)·position |
| directional light | `to_world`: a frame whose z axis is normalise(M(t)·direction) |

Loading once and updating is faster than loading a scene per instant (validation/README.md,
"Motion blur") and compiles nothing new: the kernels of every instant are the same. The scene
is loaded with `optimize=False` so that Mitsuba does not merge the keyed meshes with others.

`instants(seed, k, shutter)`: one uniform instant in each of k equal strata of the shutter, from
numpy's PCG64 seeded by (MOTION_TAG, seed).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .canonical import ConvertError
from .convert import Conversion, Ctx, directional_frame, sphere_matrix

MOTION_TAG = 0x6D6F74696F6E  # "motion": separates the instants' stream from any other use of a seed

# The Mitsuba parameters each kind of keyed object is moved by.
_PARAMS = {"sensor": ["to_world"], "sphere": ["to_world"], "placed": ["to_world"],
           "mesh": ["vertex_positions", "vertex_normals"], "point": ["position"],
           "directional": ["to_world"]}


def instants(seed: int, k: int, shutter: tuple[float, float], groups: int | None = None):
    """k jittered stratified instants of the shutter [open, close]: t_i = open + (i + u_i)·Δ/k
    with u_i uniform, drawn from PCG64(SeedSequence([MOTION_TAG, seed])).

    With `groups` = N: N lists of k instants, the N·k stratified instants of the shutter dealt
    to the groups (the bands of a band sum) in a random order: each instant is still uniform
    on the shutter, and together they stratify it N·k-fold."""
    lo, hi = shutter
    n = k * (groups or 1)
    if hi <= lo:
        ts = [lo] * n
    else:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([MOTION_TAG, seed])))
        u = rng.random(n)
        ts = [float(lo + (i + u[i]) * (hi - lo) / n) for i in range(n)]
        if groups:
            ts = [ts[i] for i in rng.permutation(n)]
    if groups is None:
        return ts
    return [ts[g * k:(g + 1) * k] for g in range(groups)]


class MovingScene:
    """The Mitsuba scene of `conv` for the job `ctx`, movable to any time by `set_time`."""

    def __init__(self, mi, conv: Conversion, ctx: Ctx, t0: float):
        self.mi = mi
        self.conv = conv
        # Loaded at t0 with keyed meshes in object space, then moved to t0 like any instant.
        self.scene = mi.load_dict(conv.dict(replace(ctx, time=t0, meshes_object_space=True)),
                                  optimize=False)
        self.params = mi.traverse(self.scene)
        self.meshes = {}  # obj -> (object-space positions (n, 3), normals (n, 3) or None)
        for mv in conv.moves:
            for key in self._keys(mv):
                if key not in self.params:
                    raise ConvertError(mv.path, f"Mitsuba has no parameter `{key}` to move "
                                                f"this object with")
            if mv.kind == "mesh":
                p = np.array(self.params[f"{mv.obj}.vertex_positions"], dtype=np.float64).reshape(-1, 3)
                n = np.array(self.params[f"{mv.obj}.vertex_normals"], dtype=np.float64)
                self.meshes[mv.obj] = (p, n.reshape(-1, 3) if n.size else None)
        self.shapes_move = any(mv.kind in ("sphere", "placed", "mesh") for mv in conv.moves)
        self.time = None
        self.set_time(t0)

    @staticmethod
    def _keys(mv) -> list[str]:
        return [f"{mv.obj}.{k}" for k in _PARAMS[mv.kind]]

    def values_at(self, t: float) -> dict:
        """The parameter values of every keyed object at time t (in each parameter's own type:
        the variant's transform, point or float buffer)."""
        out = {}

        def put(key, value):
            out[key] = type(self.params[key])(value)

        for mv in self.conv.moves:
            m = mv.placement.at(t)
            if mv.kind in ("sensor", "placed"):
                put(f"{mv.obj}.to_world", m)
            elif mv.kind == "sphere":
                put(f"{mv.obj}.to_world", sphere_matrix(m, *mv.local))
            elif mv.kind == "mesh":
                p, n = self.meshes[mv.obj]
                put(f"{mv.obj}.vertex_positions", (p @ m[:3, :3].T + m[:3, 3]).astype(np.float32).ravel())
                if n is not None:
                    wn = n @ np.linalg.inv(m[:3, :3])  # rows: (M⁻ᵀ n)ᵀ = nᵀ M⁻¹
                    wn /= np.linalg.norm(wn, axis=1, keepdims=True)
                    put(f"{mv.obj}.vertex_normals", wn.astype(np.float32).ravel())
            elif mv.kind == "point":
                put(f"{mv.obj}.position", [float(x) for x in m[:3, :3] @ np.asarray(mv.local) + m[:3, 3]])
            elif mv.kind == "directional":
                put(f"{mv.obj}.to_world", directional_frame(m[:3, :3] @ np.asarray(mv.local)))
        return out

    def set_time(self, t: float):
        """Move every keyed object to time t."""
        for k, v in self.values_at(t).items():
            self.params[k] = v
        self.params.update()
        if self.shapes_move:
            # Infinite emitters (directional, constant) bound the scene by a sphere taken when
            # they are attached to it; the scene's own update renews only the environment's.
            for e in self.scene.emitters():
                if e.flags() & int(self.mi.EmitterFlags.Infinite):
                    e.set_scene(self.scene)
        self.time = t

