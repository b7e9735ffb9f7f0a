"""neumann scene -> Mitsuba 3.9.1 scene dict (`mitsuba.load_dict`).

The converter maps neumann's *canonical* form of a scene (`neumann scene --canonical`,
scenes/README.md): neumann has already read and checked the file, filled in every default,
resolved presets and spectrum references and multiplied out the `to_world` chains. So this file
holds no field lists, defaults or checks of neumann's; it only says how each canonical field is
written for Mitsuba, and stops with a `ConvertError` naming the JSON path where Mitsuba cannot
render what neumann does. The conventions it must respect are in docs/conventions.md (from the
repository root); the comments cite its sections (§).

Some scenes need several Mitsuba renders combined (a dispersive glass is the sum of narrow-band
renders; motion blur, later, the average over shutter instants). So the converter builds a
*template*: a dict whose job-dependent leaves are `Deferred`, resolved per `Ctx` by
`instantiate`; `render.plan` lists the renders of a reference. See validation/README.md.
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
    # time: float | None = None  # motion blur (a later issue): the shutter instant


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
            out[f"shape_{i:03d}"] = self.shape(s, f"shapes[{i}]")
        for i, e in enumerate(scene["emitters"]):
            out[f"emitter_{i:03d}"] = self.emitter(e, f"emitters[{i}]")

        film, sampler = sensor["film"], sensor["sampler"]
        return Conversion(path, out, film["width"], film["height"], sampler["sample_count"],
                          self.disp, self.glasses, self.emit, self.warnings, self.notes, scene)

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
        tw = self.transform(v["to_world"])
        if not is_affine_rigid(np.array(tw.matrix)):
            # neumann allows a shear without scale; Mitsuba forbids both (§9.3).
            raise ConvertError(f"{path}.to_world", "Mitsuba forbids scale or shear in a camera's to_world")
        d["to_world"] = tw
        d["near_clip"] = float(v["near_clip"])
        d["far_clip"] = float(v["far_clip"])
        # Mitsuba's sensor has the same box shutter; with nothing animated it changes nothing.
        d["shutter_open"] = float(v["shutter_open"])
        d["shutter_close"] = float(v["shutter_close"])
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
        return {"type": v["type"], "sample_count": v["sample_count"], "seed": v["seed"]}

    # --------------------------------------------------------------------------------------------
    # transforms

    def transform(self, chain: list):
        """A canonical `to_world`: one row-major matrix, neumann's product of the scene's chain."""
        (step,) = chain
        return self.mi.ScalarTransform4f(step["matrix"])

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

    def bsdf_has_texture(self, v: Any) -> bool:
        b = self.canonical_bsdfs.get(v, {}) if isinstance(v, str) else v
        return any(is_texture(x) for x in b.values())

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
        tw = self.transform(v["to_world"])
        if ty == "sphere":
            d["center"] = [float(x) for x in v["center"]]
            d["radius"] = float(v["radius"])
            a = np.array(tw.matrix, dtype=np.float64)[:3, :3]
            g = a.T @ a
            s2 = np.trace(g) / 3
            if not np.all(np.abs(g - s2 * np.eye(3)) <= 1e-5 * s2) or np.linalg.det(a) <= 0:
                # neumann's sphere stays a sphere; Mitsuba only warns, then uses the x-axis
                # radius (or flips the normals for a mirroring transform).
                raise ConvertError(f"{path}.to_world", "a sphere's to_world must be a rotation, uniform "
                                                       "positive scale and translation (Mitsuba cannot do ellipsoids)")
            if self.bsdf_has_texture(v["bsdf"]) and not np.allclose(a, np.sqrt(s2) * np.eye(3), atol=1e-6 * np.sqrt(s2)):
                # Mitsuba's sphere uv is in object space and turns with to_world; neumann folds
                # to_world into centre and radius, so its uv would not turn.
                raise ConvertError(f"{path}.to_world", "a textured sphere's to_world must not rotate: "
                                                       "neumann's sphere uv ignores the rotation, Mitsuba's follows it")
        elif ty in ("obj", "ply"):
            d["filename"] = v["filename"]  # absolute in the canonical form
            # Passed as neumann has them (both follow Mitsuba: smooth angle-weighted vertex
            # normals when the file has none, unless face_normals; §5.3).
            d["face_normals"] = v["face_normals"]
            # Explicit: neumann's default is true for both formats, Mitsuba's ply default false.
            d["flip_tex_coords"] = v["flip_tex_coords"]
        d["to_world"] = tw
        d["flip_normals"] = v["flip_normals"]
        d["bsdf"] = self.bsdf_ref(v["bsdf"], f"{path}.bsdf")
        if "emitter" in v:
            d["emitter"] = {"type": "area", "radiance": self.spectrum(
                v["emitter"]["radiance"], f"{path}.emitter.radiance", EMITTER)}
        return d

    def emitter(self, v: dict, path: str) -> dict:
        ty = v["type"]
        if ty == "point":
            return {"type": "point", "position": [float(x) for x in v["position"]],
                    "intensity": self.spectrum(v["intensity"], f"{path}.intensity", EMITTER)}
        if ty == "directional":
            return {"type": "directional", "direction": [float(x) for x in v["direction"]],
                    "irradiance": self.spectrum(v["irradiance"], f"{path}.irradiance", EMITTER)}
        return {"type": "constant", "radiance": self.spectrum(v["radiance"], f"{path}.radiance", EMITTER)}
