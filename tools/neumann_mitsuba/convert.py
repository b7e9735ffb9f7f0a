"""neumann scene -> Mitsuba 3.9.1 scene dict (`mitsuba.load_dict`).

The converter maps neumann's *canonical* form of a scene (`neumann scene --canonical`,
scenes/README.md): neumann has already read and checked the file, filled in every default,
resolved presets and spectrum references and multiplied out the `to_world` chains. So this file
holds no field lists, defaults or checks of neumann's; it only says how each canonical field is
written for Mitsuba, and stops with a `ConvertError` naming the JSON path where Mitsuba cannot
render what neumann does. The conventions it must respect are in docs/conventions.md (from the
repository root); the comments cite its sections (§).

Some scenes need several Mitsuba renders combined (a dispersive glass is the sum of narrow-band
renders; a moving scene the average over shutter instants). So the converter builds a
*template*: a dict whose job-dependent leaves are `Deferred`, resolved per `Ctx` by
`instantiate`; `render.plan` lists the renders of a reference. A keyed `to_world` becomes a
leaf resolved at `Ctx.time` with neumann's interpolation (anim.py) and a `Move`, through which
motion.py moves an already loaded Mitsuba scene from instant to instant. See
validation/README.md.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import anim
from . import spectra as sp
from .canonical import REPO, Canonical, ConvertError

# Spectrum roles (docs/conventions.md §3.1): how a plain number or an RGB triple is read.
REFLECTANCE = "reflectance"  # number = flat; rgb = bounded sigmoid upsampling
UNBOUNDED = "unbounded"      # conductor eta/k: number = flat (neumann refuses rgb: P4)
EMITTER = "emitter"          # number v = v*D65; rgb = D65-based (§3.8)


# ------------------------------------------------------------------------------------------------
# Job-dependent leaves


@dataclass(frozen=True)
class Ctx:
    """What one Mitsuba render of a reference represents."""
    band: sp.Band | None = None  # restrict to this wavelength band (dispersion)
    band_method: str = "srf"     # "srf": sensor response = band; "emission": emitters x band
    time: float | None = None    # the instant of a moving scene (scene time)
    # A keyed mesh (cube, obj, ply) in object space (to_world identity), as motion.py loads it
    # before writing its vertices at each instant; otherwise placed at `time`.
    meshes_object_space: bool = False


class Deferred:
    """A dict leaf computed per job: `fn(ctx)` gives the value, or OMIT to drop the key."""

    def __init__(self, fn: Callable[[Ctx], Any]):
        self.fn = fn


OMIT = object()


def instantiate(x: Any, ctx: Ctx) -> Any:
    if isinstance(x, Deferred):
        return instantiate(x.fn(ctx), ctx)
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            v = instantiate(v, ctx)
            if v is not OMIT:
                out[k] = v
        return out
    if isinstance(x, list):
        return [instantiate(v, ctx) for v in x]
    return x


# ------------------------------------------------------------------------------------------------
# Spectra


ZERO = {"type": "spectrum", "value": 0.0}


def map_spectrum(s: Any, role: str) -> Any:
    """One canonical spectrum (a number or a `{"type": ...}` object) in one role -> the Mitsuba
    value with the same meaning.

    A spectrum that is zero everywhere becomes `uniform` 0: Mitsuba builds a sampling
    distribution for emitters and tabulated spectra and rejects one without mass
    ("no probability mass found"), even for the number 0 as an emission (0 x D65)."""
    if isinstance(s, (int, float)):
        # Reflectance/IOR: a float is `uniform` v. Emitter: a float is v*D65 in Mitsuba, which is
        # also neumann's meaning (§3.1), so the number maps as is in every role.
        return ZERO if role == EMITTER and s == 0 else float(s)
    ty = s["type"]
    if ty == "rgb":
        rgb = [float(c) for c in s["value"]]
        return ZERO if role == EMITTER and max(rgb) == 0.0 else {"type": "rgb", "value": rgb}
    if ty == "spectrum" and not isinstance(s["value"], list):
        # Flat, equal-energy even for emitters (no D65): Mitsuba's `uniform`, same meaning.
        return {"type": "spectrum", "value": float(s["value"])}
    if ty == "spectrum":
        lam = np.array([p[0] for p in s["value"]], dtype=np.float64)
        val = np.array([p[1] for p in s["value"]], dtype=np.float64)
        return sp.irregular(lam, val) if np.any(val > 0) else ZERO
    if ty == "blackbody":
        t, scale = float(s["temperature"]), float(s["scale"])
        if scale == 0:
            return ZERO
        if scale == 1.0:
            return {"type": "blackbody", "temperature": t}
        # Mitsuba's blackbody has no `scale` (§3.4): tabulate s*B(lambda) finely instead.
        lam, val = sp.blackbody_table(t, scale)
        return sp.regular(lam[0], lam[-1], val)
    if ty == "d65":
        return ZERO if s["scale"] == 0 else {"type": "d65", "scale": float(s["scale"])}
    raise AssertionError(f"not a canonical spectrum: {s}")


def is_texture(v: Any) -> bool:
    """A canonical reflectance-like value that is a texture rather than a spectrum."""
    return isinstance(v, dict) and v.get("type") == "checkerboard"


# ------------------------------------------------------------------------------------------------
# Transforms


def is_affine_rigid(m: np.ndarray, tol: float = 1e-3) -> bool:
    """Mitsuba's `has_scale()` test, negated: the rows of the linear part are orthonormal."""
    a = m[:3, :3].astype(np.float64)
    return bool(np.all(np.abs(a @ a.T - np.eye(3)) <= tol))


@dataclass
class Move:
    """A keyed `to_world` of the scene: the Mitsuba object `obj` (its key in the dict) of kind
    `sensor`, `sphere` (`local` = (center, radius)), `placed` (rectangle, disk), `mesh` (cube,
    obj, ply), `point` (`local` = object-space position) or `directional` (`local` = object-space
    direction), placed by `placement` (anim.Placement) at each time."""
    obj: str
    kind: str
    path: str
    placement: Any
    local: Any = None


def _need_time(ctx: Ctx, path: str) -> float:
    if ctx.time is None:
        raise ConvertError(path, "a keyed to_world needs an instant (this scene is rendered as an "
                                 "average over shutter instants)")
    return ctx.time


def sphere_matrix(m: np.ndarray, center, radius) -> np.ndarray:
    """Mitsuba's sphere `to_world` parameter: to_world · translate(center) · scale(radius)."""
    out = np.array(m, dtype=np.float64).copy()
    out[:3, 3] = m[:3, :3] @ np.asarray(center, dtype=np.float64) + m[:3, 3]
    out[:3, :3] = m[:3, :3] * float(radius)
    return out


def directional_frame(d) -> np.ndarray:
    """A rotation whose z axis is the unit direction `d` (Mitsuba's directional emitter reads
    only `to_world · (0, 0, 1)`)."""
    d = np.asarray(d, dtype=np.float64)
    d = d / np.linalg.norm(d)
    helper = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, d)
    x /= np.linalg.norm(x)
    y = np.cross(d, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y, d
    return m


# ------------------------------------------------------------------------------------------------


@dataclass
class Conversion:
    """The result of converting one scene file."""
    path: Path
    template: dict
    width: int
    height: int
    sample_count: int
    dispersive: list[str] = field(default_factory=list)  # JSON paths of Sellmeier IORs
    glasses: list = field(default_factory=list)          # their (B, C)
    emitters: list[str] = field(default_factory=list)    # JSON paths of emitted spectra
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    canonical: dict = field(default_factory=dict)        # what neumann read (`scene --canonical`)
    moves: list[Move] = field(default_factory=list)      # the keyed to_worlds

    def animated(self) -> bool:
        """Something moves: the reference is an average over shutter instants."""
        return bool(self.moves)

    def animation(self) -> dict | None:
        """The scene's top-level `animation` block (a sequence of frames), if any."""
        return self.canonical.get("animation")

    def shutter(self, frame: int | None = None) -> tuple[float, float]:
        """The shutter [open, close] in scene time: frame `frame` of the `animation` block
        (opening at start + f/fps for shutter_angle/360/fps), else the sensor's."""
        a = self.animation()
        if frame is not None:
            if not a:
                raise ConvertError("animation", f"--frame {frame} given, but the scene has no "
                                                "`animation` block (its shutter is the sensor's)")
            if not 0 <= frame < a["frames"]:
                raise ConvertError("animation.frames", f"frame {frame} is outside 0..{a['frames'] - 1}")
            # As neumann (render::Animation::shutter): in f64 from the f32 fields, rounded once.
            fps = anim.f32(a["fps"])
            t0 = anim.f32(a.get("start", 0.0)) + frame / fps
            t1 = t0 + anim.f32(a.get("shutter_angle", 180.0)) / 360.0 / fps
            return anim.f32(t0), anim.f32(t1)
        s = self.canonical["sensor"]
        return anim.f32(s["shutter_open"]), anim.f32(s["shutter_close"])

    @property
    def name(self) -> str:
        return self.path.stem

    def needs_bands(self) -> bool:
        return bool(self.dispersive)

    def dict(self, ctx: Ctx = Ctx()) -> dict:
        if self.dispersive and ctx.band is None:
            raise ConvertError(self.dispersive[0], "a dispersive IOR needs a wavelength band "
                                                   "(this scene is rendered as a sum of bands)")
        return instantiate(self.template, ctx)


def path_key(path: str) -> str:
    """The dict key of the Mitsuba object of a canonical JSON path (`shapes[3]` -> `shape_003`)."""
    if path == "sensor":
        return "sensor"
    kind, idx = path.rstrip("]").split("[")
    return f"{kind[:-1]}_{int(idx):03d}"


class Converter:
    """`binary`: the neumann executable (default: see canonical.binary_candidates)."""

    def __init__(self, mi, binary: str | None = None, repo: Path = REPO):
        self.mi = mi
        self.neumann = Canonical(binary, repo)

    # --------------------------------------------------------------------------------------------
    def convert_file(self, path: str | Path) -> Conversion:
        path = Path(path)
        return self.convert_canonical(self.neumann.read(path), path)

    def convert(self, raw: Any, path: Path) -> Conversion:
        """Convert a scene given as JSON data, as if it were the file `path` (its mesh paths
        resolve against `path`'s directory)."""
        fd, tmp = tempfile.mkstemp(suffix=".json", prefix=f".{path.stem}.", dir=path.parent)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump(raw, f)
            canonical = self.neumann.read(Path(tmp))
        finally:
            os.unlink(tmp)
        return self.convert_canonical(canonical, path)

    def convert_canonical(self, scene: dict, path: Path) -> Conversion:
        self.disp: list[str] = []
        self.glasses: list = []
        self.emit: list[str] = []
        self.warnings: list[str] = []
        self.moves: list[Move] = []
        self.notes = [f"scene read through `{self.neumann.exe} scene --canonical` (defaults, "
                      "presets and transforms as neumann resolves them)"]

        self.canonical_bsdfs: dict = scene.get("bsdfs", {})

        out: dict[str, Any] = {"type": "scene"}
        out["integrator"] = self.integrator(scene["integrator"], "integrator")
        sensor = scene["sensor"]
        out["sensor"] = self.sensor(sensor, "sensor")
        for bid, b in scene.get("bsdfs", {}).items():
            out[self.bsdf_key(bid)] = self.bsdf(b, f"bsdfs.{bid}")
        for i, s in enumerate(scene["shapes"]):
            out[path_key(f"shapes[{i}]")] = self.shape(s, f"shapes[{i}]")
        for i, e in enumerate(scene["emitters"]):
            out[path_key(f"emitters[{i}]")] = self.emitter(e, f"emitters[{i}]")

        film, sampler = sensor["film"], sensor["sampler"]
        return Conversion(path, out, film["width"], film["height"], sampler["sample_count"],
                          self.disp, self.glasses, self.emit, self.warnings, self.notes, scene,
                          self.moves)

    # --------------------------------------------------------------------------------------------
    # spectra

    def spectrum(self, v: Any, path: str, role: str) -> Any:
        m = map_spectrum(v, role)
        if role == EMITTER:
            self.emit.append(path)
            return self.band_limited_emission(m)
        return m

    def band_limited_emission(self, m: Any) -> Deferred:
        """An emitted spectrum; with `band_method == "emission"` it is multiplied by the band's
        indicator (tabulated from Mitsuba's own evaluation of the spectrum in emitter role)."""
        mi = self.mi

        def fn(ctx: Ctx):
            if ctx.band is None or ctx.band_method != "emission":
                return m
            lo, hi = ctx.band.lo, ctx.band.hi
            n = max(2, int(math.ceil((hi - lo) / 0.25)) + 1)
            grid = np.linspace(lo, hi, n)
            d65_nodes = np.arange(360.0, 830.0 + 1e-9, 5.0)
            grid = np.union1d(grid, d65_nodes[(d65_nodes > lo) & (d65_nodes < hi)])
            em = mi.load_dict({"type": "constant", "radiance": m})
            import drjit as dr
            si = dr.zeros(mi.SurfaceInteraction3f)
            vals = []
            for i in range(0, len(grid), 4):
                chunk = list(grid[i:i + 4]) + [grid[-1]] * (4 - len(grid[i:i + 4]))
                si.wavelengths = mi.Spectrum(chunk)
                vals.extend(np.array(em.eval(si)).ravel().tolist()[: len(grid[i:i + 4])])
            vals = np.maximum(np.array(vals), 0.0)
            if not np.any(vals > 0):
                return {"type": "spectrum", "value": 0.0}
            return sp.irregular(grid, vals)

        return Deferred(fn)

    # --------------------------------------------------------------------------------------------
    # integrator, sensor

    def integrator(self, v: dict, path: str) -> dict:
        if v["strategy"] != "mis":
            raise ConvertError(f"{path}.strategy",
                               f"strategy `{v['strategy']}` has no Mitsuba equivalent: Mitsuba's "
                               "`path` integrator always combines BSDF sampling and NEE with MIS "
                               "(power heuristic) and has no switch; only `mis` can be referenced")
        # Both count path segments, as neumann (§7.1).
        return {"type": "path", "max_depth": v["max_depth"], "rr_depth": v["rr_depth"],
                "hide_emitters": v["hide_emitters"]}

    def sensor(self, v: dict, path: str) -> dict:
        d: dict[str, Any] = {"type": v["type"], "fov": float(v["fov"]), "fov_axis": v["fov_axis"]}

        def rigid(m, p):
            if not is_affine_rigid(m):
                # neumann allows a shear without scale; Mitsuba forbids both (§9.3).
                raise ConvertError(p, "Mitsuba forbids scale or shear in a camera's to_world")
        d["to_world"] = self.placed(v["to_world"], f"{path}.to_world", "sensor", "sensor", check=rigid)
        d["near_clip"] = float(v["near_clip"])
        d["far_clip"] = float(v["far_clip"])
        # Mitsuba's sensor has the same box shutter; with nothing animated it changes nothing
        # (but which random numbers are drawn). Mitsuba moves nothing in time: a moving scene is
        # rendered as static scenes at instants, each with its shutter closed at the instant
        # it was loaded at (as `neumann scene --canonical --at-time`), so no time is drawn.
        for key in ("shutter_open", "shutter_close"):
            d[key] = Deferred(lambda ctx, x=float(v[key]): x if ctx.time is None else float(ctx.time))
        if v["type"] == "thinlens":
            d["aperture_radius"] = float(v["aperture_radius"])
            d["focus_distance"] = float(v["focus_distance"])
        d["film"] = self.film(v["film"])
        d["sampler"] = self.sampler(v["sampler"], f"{path}.sampler")
        # Band-sum references restrict the sensor's spectral response to the band (README).
        d["srf"] = Deferred(lambda ctx: self.band_srf(ctx))
        return d

    @staticmethod
    def band_srf(ctx: Ctx):
        if ctx.band is None or ctx.band_method != "srf":
            return OMIT
        # Indicator of [lo, hi]: 1 on the band, 0 outside. Mitsuba samples the 4 wavelengths of
        # a camera sample uniformly in it, with weight = its integral (hi - lo).
        return sp.regular(ctx.band.lo, ctx.band.hi, [1.0, 1.0])

    @staticmethod
    def film(v: dict) -> dict:
        rf = v["rfilter"]
        rf = {"type": "box"} if rf["type"] == "box" else {"type": "gaussian", "stddev": float(rf["stddev"])}
        # Always explicit: neumann's default filter is box, Mitsuba's gaussian (§8.1); float32 (§11.6).
        return {"type": "hdrfilm", "width": v["width"], "height": v["height"], "rfilter": rf,
                "pixel_format": "rgb", "component_format": "float32"}

    @staticmethod
    def sampler(v: dict, path: str) -> dict:
        if v["seed"] >= 2**32:
            raise ConvertError(f"{path}.seed", "Mitsuba's sampler seed is 32-bit")
        # The reference renders override sample_count and seed per pass (mi.render(spp, seed)).
        # Mitsuba has no `zsobol`: a sampler never changes the expected image, and a reference's
        # variance wants independent samples anyway, so it renders with `independent`.
        kind = "independent" if v["type"] == "zsobol" else v["type"]
        return {"type": kind, "sample_count": v["sample_count"], "seed": v["seed"]}

    # --------------------------------------------------------------------------------------------
    # transforms

    def transform(self, chain: list):
        """A canonical `to_world`: one row-major matrix, neumann's product of the scene's chain."""
        (step,) = chain
        return self.mi.ScalarTransform4f(step["matrix"])

    def placed(self, tw, path: str, obj: str, kind: str, check=None, local=None,
               value=None, static=None) -> Any:
        """The Mitsuba value of a `to_world`. Static: `static` if given (the canonical form has
        applied the placement), else the transform. Keyed: a `Deferred` giving `value(matrix at
        Ctx.time)` (default: the transform), and a `Move` for motion.py. `check(matrix, path)`
        is run on the static matrix, or on each key's."""
        if not anim.is_keyed(tw):
            if check:
                check(anim.matrix_of(tw), path)
            return static if static is not None else self.transform(tw)
        for j, key in enumerate(tw["keys"]):
            if check:
                check(anim.matrix_of(key["to_world"]), f"{path}.keys[{j}].to_world")
        value = value or (lambda m: self.mi.ScalarTransform4f(m))
        pl = anim.Placement(tw)
        self.moves.append(Move(obj, kind, path, pl, local))
        if kind == "mesh":
            return Deferred(lambda ctx: self.mi.ScalarTransform4f() if ctx.meshes_object_space
                            else value(pl.at(_need_time(ctx, path))))
        return Deferred(lambda ctx: value(pl.at(_need_time(ctx, path))))

    # --------------------------------------------------------------------------------------------
    # BSDFs

    def bsdf_key(self, bid: str) -> str:
        return f"bsdf_{bid}"

    def bsdf_ref(self, v: Any, path: str) -> Any:
        if isinstance(v, str):
            return {"type": "ref", "id": self.bsdf_key(v)}
        return self.bsdf(v, path)

    def bsdf(self, v: dict, path: str) -> dict:
        ty = v["type"]
        d: dict[str, Any] = {"type": ty}
        if ty == "diffuse":
            d["reflectance"] = self.texture(v["reflectance"], f"{path}.reflectance")
            return d
        if ty.startswith("rough"):
            d["distribution"] = v["distribution"]
            # One `alpha` when isotropic, as a scene usually states it (same meaning).
            if v["alpha_u"] == v["alpha_v"]:
                d["alpha"] = float(v["alpha_u"])
            else:
                d["alpha_u"], d["alpha_v"] = float(v["alpha_u"]), float(v["alpha_v"])
            d["sample_visible"] = v["sample_visible"]
        if ty.endswith("conductor"):
            for key in ("eta", "k"):
                d[key] = self.spectrum(v[key], f"{path}.{key}", UNBOUNDED)
                self.warn_partial_table(v[key], f"{path}.{key}")
        else:
            # Always both, explicitly: Mitsuba's defaults are bk7/air (§6.4).
            for key in ("int_ior", "ext_ior"):
                d[key] = self.ior_value(v[key], f"{path}.{key}")
            d["specular_transmittance"] = self.texture(v["specular_transmittance"],
                                                       f"{path}.specular_transmittance")
        d["specular_reflectance"] = self.texture(v["specular_reflectance"],
                                                 f"{path}.specular_reflectance")
        return d

    # --------------------------------------------------------------------------------------------
    # textures

    def texture(self, v: Any, path: str) -> Any:
        """A reflectance-like parameter: a spectrum, or a texture whose colours are reflectances."""
        if not is_texture(v):
            return self.spectrum(v, path, REFLECTANCE)
        # `checkerboard` (the only texture): the same lookup in both (scenes/README.md, Textures).
        return {"type": "checkerboard",
                "color0": self.spectrum(v["color0"], f"{path}.color0", REFLECTANCE),
                "color1": self.spectrum(v["color1"], f"{path}.color1", REFLECTANCE),
                "to_uv": self.uv_transform(v["to_uv"])}

    def uv_transform(self, chain: list):
        """A canonical `to_uv` (one 4x4 matrix, applied to (u, v, 0)) as Mitsuba's 3x3 affine map:
        the upper-left 2x2 block and the first two entries of the translation column, which is
        also what Mitsuba keeps of a 4x4 (`Transform4f::extract`)."""
        (step,) = chain
        m = np.array(step["matrix"], dtype=np.float64)
        return self.mi.ScalarTransform3f([[m[0, 0], m[0, 1], m[0, 3]],
                                          [m[1, 0], m[1, 1], m[1, 3]],
                                          [0.0, 0.0, 1.0]])

    def warn_partial_table(self, s: Any, path: str):
        if isinstance(s, dict) and s["type"] == "spectrum" and isinstance(s["value"], list):
            lo, hi = s["value"][0][0], s["value"][-1][0]
            if lo > sp.LAMBDA_MIN or hi < sp.LAMBDA_MAX:
                self.warnings.append(f"{path}: the table covers only {lo:g}-{hi:g} nm; it is 0 "
                                     "outside (a perfect mirror there for k), as in neumann")

    def ior_value(self, ior: Any, path: str) -> Any:
        if isinstance(ior, (int, float)):
            return float(ior)
        # The f32 coefficients neumann renders with, exactly (n(λ) and the bands are computed
        # from them in double).
        b, c = ([float(np.float32(x)) for x in ior[key]] for key in ("B", "C"))
        self.disp.append(path)
        self.glasses.append((b, c))

        def fn(ctx: Ctx):
            # Mitsuba 3.9.1 has one scalar IOR per BSDF: the band's centre (README).
            return sp.sellmeier(ctx.band.centre, b, c)

        return Deferred(fn)

    # --------------------------------------------------------------------------------------------
    # shapes and emitters

    def shape(self, v: dict, path: str) -> dict:
        ty = v["type"]
        d: dict[str, Any] = {"type": ty}
        obj = path_key(path)
        check = None
        if ty == "sphere":
            d["center"] = [float(x) for x in v["center"]]
            d["radius"] = float(v["radius"])

            def check(m, p):
                a = m[:3, :3]
                g = a.T @ a
                s2 = np.trace(g) / 3
                if not np.all(np.abs(g - s2 * np.eye(3)) <= 1e-5 * s2) or np.linalg.det(a) <= 0:
                    # neumann's sphere stays a sphere; Mitsuba only warns, then uses the x-axis
                    # radius (or flips the normals for a mirroring transform).
                    raise ConvertError(p, "a sphere's to_world must be a rotation, uniform positive "
                                          "scale and translation (Mitsuba cannot do ellipsoids)")
        elif ty in ("obj", "ply"):
            d["filename"] = v["filename"]  # absolute in the canonical form
            # Passed as neumann has them (both follow Mitsuba: smooth angle-weighted vertex
            # normals when the file has none, unless face_normals; §5.3).
            d["face_normals"] = v["face_normals"]
            # Explicit: neumann's default is true for both formats, Mitsuba's ply default false.
            d["flip_tex_coords"] = v["flip_tex_coords"]
        kind = {"sphere": "sphere", "rectangle": "placed", "disk": "placed"}.get(ty, "mesh")
        local = (d["center"], d["radius"]) if ty == "sphere" else None
        d["to_world"] = self.placed(v["to_world"], f"{path}.to_world", obj, kind, check, local)
        d["flip_normals"] = v["flip_normals"]
        d["bsdf"] = self.bsdf_ref(v["bsdf"], f"{path}.bsdf")
        if "emitter" in v:
            d["emitter"] = {"type": "area", "radiance": self.spectrum(
                v["emitter"]["radiance"], f"{path}.emitter.radiance", EMITTER)}
        return d

    def emitter(self, v: dict, path: str) -> dict:
        ty = v["type"]
        obj = path_key(path)
        tw = v.get("to_world", [])
        # The canonical form applies a static placement (`to_world` []); a keyed one places the
        # object-space position or direction at each instant.
        fixed = anim.matrix_of(tw) if tw and not anim.is_keyed(tw) else None
        if ty == "point":
            p = [float(x) for x in v["position"]]
            place = lambda m: [float(x) for x in anim.apply_point(m, p)]  # noqa: E731
            pos = self.placed(tw, f"{path}.to_world", obj, "point", local=p, value=place,
                              static=p if fixed is None else place(fixed))
            return {"type": "point", "position": pos,
                    "intensity": self.spectrum(v["intensity"], f"{path}.intensity", EMITTER)}
        if ty == "directional":
            dd = [float(x) for x in v["direction"]]
            turn = lambda m: [float(x) for x in anim.apply_direction(m, dd)]  # noqa: E731
            dirn = self.placed(tw, f"{path}.to_world", obj, "directional", local=dd, value=turn,
                               static=dd if fixed is None else turn(fixed))
            return {"type": "directional", "direction": dirn,
                    "irradiance": self.spectrum(v["irradiance"], f"{path}.irradiance", EMITTER)}
        return {"type": "constant", "radiance": self.spectrum(v["radiance"], f"{path}.radiance", EMITTER)}
