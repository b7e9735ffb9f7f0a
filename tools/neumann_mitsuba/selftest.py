"""Self-test of the converter: every branch of the mapping on small inline scenes.

Run with `tools/mitsuba_reference.py --selftest` (a few seconds; it needs a neumann build, found
as the tool finds it). Each case either converts and loads in Mitsuba (and, where it matters,
evaluates to the expected values), or must fail with a ConvertError at the expected JSON path:
neumann's own refusal of the scene (`neumann scene --canonical`), or the converter's of what
Mitsuba cannot render.
"""

from __future__ import annotations

import copy
import tempfile
import traceback
from pathlib import Path

import numpy as np

from . import spectra as sp
from .convert import Converter, Ctx
from .canonical import ConvertError
from .render import plan
from .selftest_anim import check_interpolation, check_motion


def base_scene() -> dict:
    return {
        "sensor": {"type": "perspective", "fov": 40,
                   "to_world": [{"look_at": {"origin": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0]}}],
                   "film": {"width": 8, "height": 8}},
        "shapes": [{"type": "rectangle", "bsdf": {"type": "diffuse"}}],
        "emitters": [{"type": "constant"}],
    }


def with_(scene: dict, path: str, value) -> dict:
    """A copy of `scene` with the value at a dotted path (`shapes.0.bsdf`) replaced."""
    s = copy.deepcopy(scene)
    keys = path.split(".")
    node = s
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return s


class Runner:
    def __init__(self, mi, variant: str = "scalar_spectral"):
        self.mi = mi
        self.variant = variant
        self.tmp = Path(tempfile.mkdtemp(prefix="nm_selftest_"))
        self.conv = Converter(mi)
        self.fails = []
        self.count = 0

    def convert(self, scene):
        return self.conv.convert(scene, self.tmp / "scene.json")

    def ok(self, name, scene, check=None):
        self.count += 1
        try:
            c = self.convert(scene)
            jobs = plan(c, 3, "srf", False)
            for job in jobs:
                self.mi.load_dict(c.dict(job.ctx))
            if check:
                check(c)
        except Exception as e:
            self.fails.append(f"{name}: unexpected {type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}")

    def err(self, name, scene, path, contains=""):
        self.count += 1
        try:
            c = self.convert(scene)
            for job in plan(c, 3, "srf", False):
                c.dict(job.ctx)
        except ConvertError as e:
            if e.path != path or contains not in e.msg:
                self.fails.append(f"{name}: error at `{e.path}` ({e.msg}), expected `{path}` containing `{contains}`")
            return
        except Exception as e:
            self.fails.append(f"{name}: {type(e).__name__} instead of ConvertError: {e}")
            return
        self.fails.append(f"{name}: converted, expected an error at `{path}`")

    def expect(self, name, cond, msg=""):
        self.count += 1
        if not cond:
            self.fails.append(f"{name}: {msg}")

    # -------------------------------------------------------------------------------------------
    def eval_texture(self, d, lams, emitter=False):
        """Evaluate a converted spectrum dict at wavelengths (in its role) through Mitsuba."""
        mi = self.mi
        import drjit as dr
        if emitter:
            obj = mi.load_dict({"type": "constant", "radiance": d})
        else:
            obj = mi.load_dict({"type": "diffuse", "reflectance": d})
        si = dr.zeros(mi.SurfaceInteraction3f)
        out = []
        for i in range(0, len(lams), 4):
            ch = list(lams[i:i + 4])
            n = len(ch)
            si.wavelengths = mi.Spectrum(ch + [ch[-1]] * (4 - n))
            if emitter:
                v = obj.eval(si)
            else:
                si.wi = mi.Vector3f(0, 0, 1)
                ctx = mi.BSDFContext()
                v = obj.eval(ctx, si, mi.Vector3f(0, 0, 1)) * np.pi
            out += list(np.array(v).ravel())[:n]
        return np.array(out)

    def run(self) -> int:
        mi = self.mi
        b = base_scene()
        T = mi.ScalarTransform4f

        # --- structure and unknown fields -------------------------------------------------------
        self.ok("minimal", b)
        self.count += 1
        try:
            Converter(mi, "/nonexistent/neumann").convert(b, self.tmp / "scene.json")
            self.fails.append("no neumann: converted")
        except ConvertError as e:
            if e.path or "cannot read the scene" not in e.msg:
                self.fails.append(f"no neumann: {e}")
        self.err("unknown top-level", with_(b, "foo", 1), "foo", "unknown field")
        self.err("missing sensor", {"shapes": []}, "", "missing field `sensor`")
        self.err("unknown sensor field", with_(b, "sensor.aperture", 1), "sensor.aperture", "unknown field")
        self.err("unknown sensor type", with_(b, "sensor.type", "ortho"), "sensor.type", "valid types")
        self.err("film type field", with_(b, "sensor.film.type", "hdrfilm"), "sensor.film.type", "unknown field")
        self.err("film width float", with_(b, "sensor.film.width", 8.0), "sensor.film.width", "expected u32")
        self.err("rfilter unknown", with_(b, "sensor.film.rfilter", {"type": "tent"}), "sensor.film.rfilter.type", "valid types")
        self.err("box radius", with_(b, "sensor.film.rfilter", {"type": "box", "radius": 1}), "sensor.film.rfilter.radius", "unknown field")
        self.err("sampler type", with_(b, "sensor.sampler", {"type": "stratified"}), "sensor.sampler.type", "unknown variant")
        self.err("sampler seed 2^32", with_(b, "sensor.sampler", {"seed": 2**32}), "sensor.sampler.seed", "32-bit")
        self.err("integrator type", with_(b, "integrator", {"type": "volpath"}), "integrator.type", "valid types")
        self.err("integrator field", with_(b, "integrator", {"type": "path", "samples": 3}), "integrator.samples", "unknown field")
        self.err("strategy nee", with_(b, "integrator", {"type": "path", "strategy": "nee"}), "integrator.strategy", "no switch")
        self.err("strategy bsdf", with_(b, "integrator", {"type": "path", "strategy": "bsdf"}), "integrator.strategy", "no switch")
        self.err("shape type", with_(b, "shapes.0", {"type": "cylinder"}), "shapes[0].type", "valid types")
        self.err("shape field", with_(b, "shapes.0.radius", 1), "shapes[0].radius", "unknown field")
        self.err("emitter type", with_(b, "emitters.0", {"type": "spot"}), "emitters[0].type", "valid types")
        self.err("shape emitter type", with_(b, "shapes.0.emitter", {"type": "point"}), "shapes[0].emitter.type", "expected `area`")
        self.err("two constants", with_(b, "emitters", [{"type": "constant"}, {"type": "constant"}]), "emitters[1]", "only one")
        self.err("bool as number", with_(b, "sensor.fov", True), "sensor.fov", "expected f32")

        def check_integrator(c):
            i = c.template["integrator"]
            self.expect("integrator values", i == {"type": "path", "max_depth": 7, "rr_depth": 3, "hide_emitters": True}, str(i))
        self.ok("integrator", with_(b, "integrator", {"type": "path", "max_depth": 7, "rr_depth": 3,
                                                      "hide_emitters": True, "strategy": "mis"}), check_integrator)

        # --- sensor -----------------------------------------------------------------------------
        def check_film(c):
            f = c.template["sensor"]["film"]
            self.expect("film defaults", f["width"] == 768 and f["height"] == 576 and f["rfilter"] == {"type": "box"}
                        and f["component_format"] == "float32" and f["pixel_format"] == "rgb", str(f))
        self.ok("film defaults", with_(b, "sensor.film", {}), check_film)
        self.ok("gaussian", with_(b, "sensor.film.rfilter", {"type": "gaussian", "stddev": 0.7}),
                lambda c: self.expect("gaussian", c.template["sensor"]["film"]["rfilter"] == {"type": "gaussian", "stddev": 0.7}))
        self.ok("focal length", with_(with_(b, "sensor.fov", None), "sensor.focal_length", "35mm"))
        s = copy.deepcopy(b)
        del s["sensor"]["fov"]
        self.ok("no fov (50mm)", s)
        self.err("fov and focal", with_(b, "sensor.focal_length", "35mm"), "sensor.fov", "not both")
        s2 = with_(s, "sensor.fov_axis", "y")
        # neumann reads `fov_axis` only with `fov`; a focal length is a diagonal field of view.
        self.ok("fov_axis without fov", s2,
                lambda c: self.expect("focal length: diagonal", c.template["sensor"]["fov_axis"] == "diagonal"))
        self.err("bad focal", with_(s, "sensor.focal_length", "wide"), "sensor.focal_length", "a finite length > 0 like")
        for ax in ["x", "y", "diagonal", "smaller", "larger"]:
            self.ok(f"fov_axis {ax}", with_(b, "sensor.fov_axis", ax))
        self.err("fov_axis bad", with_(b, "sensor.fov_axis", "z"), "sensor.fov_axis", "unknown variant")
        self.err("camera scale", with_(b, "sensor.to_world", [{"scale": 2}]), "sensor.to_world", "scale")
        self.ok("thinlens", with_(with_(b, "sensor.type", "thinlens"), "sensor.aperture_radius", 0.1))
        self.err("pinhole focus", with_(b, "sensor.focus_distance", 3), "sensor.focus_distance", "thinlens")
        self.ok("thinlens focus", with_(with_(with_(b, "sensor.type", "thinlens"), "sensor.aperture_radius", 0.1), "sensor.focus_distance", 3))
        self.err("thinlens no aperture", with_(b, "sensor.type", "thinlens"), "sensor", "aperture_radius")
        self.err("pinhole aperture", with_(b, "sensor.aperture_radius", 0.1), "sensor.aperture_radius", "thinlens")
        self.err("near >= far", with_(b, "sensor.near_clip", 1e5), "sensor.far_clip", "must exceed near_clip")

        # --- transforms -------------------------------------------------------------------------
        ops = [{"translate": [1, 2, 3]}, {"rotate": {"axis": [0, 1, 1], "angle": 33}}, {"scale": [1, 2, 3]},
               {"matrix": [1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
               {"look_at": {"origin": [1, 0, 0], "target": [0, 0, 1], "up": [0, 1, 0]}}, {"scale": 0.5}]
        want = (T().translate([1, 2, 3]).rotate([0, 0.5**0.5, 0.5**0.5], 33).scale([1, 2, 3])
                @ T([[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])).look_at(
            origin=[1, 0, 0], target=[0, 0, 1], up=[0, 1, 0]).scale(0.5)

        def check_tw(c):
            got = np.array(c.template["shape_000"]["to_world"].matrix)
            # neumann's product of the chain (f32) against Mitsuba's own: equal to rounding.
            self.expect("transform chain", np.allclose(got, np.array(want.matrix), rtol=1e-6, atol=1e-6),
                        f"{got} vs {np.array(want.matrix)}")
        self.ok("transform chain", with_(b, "shapes.0.to_world", ops), check_tw)
        rows = [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
        self.ok("matrix rows", with_(b, "shapes.0.to_world", [{"matrix": rows}]),
                lambda c: self.expect("matrix rows", np.array_equal(np.array(c.template["shape_000"]["to_world"].matrix), np.array(rows, np.float32))))
        self.err("matrix projective", with_(b, "shapes.0.to_world", [{"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]}]),
                 "shapes[0].to_world[0].matrix", "affine")
        self.err("matrix 15", with_(b, "shapes.0.to_world", [{"matrix": [1] * 15}]), "shapes[0].to_world[0].matrix", "16 numbers")
        self.err("op unknown", with_(b, "shapes.0.to_world", [{"shear": 1}]), "shapes[0].to_world[0]", "unknown variant `shear`")
        self.err("op two keys", with_(b, "shapes.0.to_world", [{"translate": [0, 0, 0], "scale": 1}]), "shapes[0].to_world[0]", "a single key")
        self.err("rotate zero axis", with_(b, "shapes.0.to_world", [{"rotate": {"axis": [0, 0, 0], "angle": 3}}]), "shapes[0].to_world[0].rotate.axis", "zero")
        self.err("rotate field", with_(b, "shapes.0.to_world", [{"rotate": {"axis": [0, 0, 1], "degrees": 3}}]), "shapes[0].to_world[0].rotate.degrees", "unknown field")
        self.err("look_at parallel", with_(b, "sensor.to_world", [{"look_at": {"origin": [0, 0, 4], "target": [0, 0, 0], "up": [0, 0, 1]}}]),
                 "sensor.to_world[0].look_at", "parallel")
        def check_axis(c):
            got = np.array(c.template["shape_000"]["to_world"].matrix)
            want = np.array(T().rotate([0, 0.6, 0.8], 30).matrix)
            self.expect("rotate normalises axis", np.allclose(got, want, atol=1e-6), f"{got} vs {want}")
        self.ok("rotate axis length", with_(b, "shapes.0.to_world", [{"rotate": {"axis": [0, 3, 4], "angle": 30}}]), check_axis)
        self.err("scale zero", with_(b, "shapes.0.to_world", [{"scale": [1, 0, 1]}]), "shapes[0].to_world[0].scale", "non-zero")
        self.err("integrator null", with_(b, "integrator", None), "integrator", "null")
        self.err("translate 2", with_(b, "shapes.0.to_world", [{"translate": [0, 0]}]), "shapes[0].to_world[0].translate", "length 3")

        # --- keyed transforms: the tool's interpolation against neumann's (--at-time) ---------
        n, fails = check_interpolation(self.conv.neumann, self.tmp)
        self.count += n
        self.fails += fails
        check_motion(self)

        # --- spectra ----------------------------------------------------------------------------
        lams = np.array([360.0, 400.0, 455.5, 500.0, 561.0, 650.0, 700.0, 829.0])
        def refl(spec):
            return with_(b, "shapes.0.bsdf", {"type": "diffuse", "reflectance": spec})

        def check_refl(spec, expected, name):
            def f(c):
                got = self.eval_texture(c.template["shape_000"]["bsdf"]["reflectance"], lams)
                self.expect(name, np.allclose(got, expected, rtol=1e-5, atol=1e-6), f"{got} vs {expected}")
            self.ok(name, refl(spec), f)
        check_refl(0.25, np.full(8, 0.25), "refl number")
        check_refl({"type": "spectrum", "value": 0.3}, np.full(8, 0.3), "refl uniform")
        check_refl({"type": "spectrum", "value": [[400, 0.1], [500, 0.5], [650, 0.9]]},
                   np.interp(lams, [400, 500, 650], [0.1, 0.5, 0.9], left=0, right=0), "refl tabulated")
        # Nearly even spacing (within Mitsuba's 1e-3 'regular' tolerance) must keep its nodes.
        nodes = [[400, 0.0], [500, 1.0], [600.05, 0.0]]
        check_refl({"type": "spectrum", "value": nodes},
                   np.interp(lams, [400, 500, 600.05], [0, 1, 0], left=0, right=0), "refl nearly regular")
        check_refl({"type": "spectrum", "value": [[400, 0], [700, 0]]}, np.zeros(8), "refl all-zero table")
        check_refl({"type": "d65", "scale": 0.0}, np.zeros(8), "refl d65 0")
        rgb = [0.2, 0.5, 0.7]
        want_rgb = self.eval_texture({"type": "rgb", "value": rgb}, lams)
        check_refl({"type": "rgb", "value": rgb}, want_rgb, "refl rgb")
        self.err("refl rgb > 1", refl({"type": "rgb", "value": [1.2, 0.5, 0.5]}), "shapes[0].bsdf.reflectance.value", "must be in [0, 1]")
        self.err("rgb scalar", refl({"type": "rgb", "value": 0.5}), "shapes[0].bsdf.reflectance.value", "length 3")
        self.err("rgb extra", refl({"type": "rgb", "value": rgb, "scale": 2}), "shapes[0].bsdf.reflectance.scale", "unknown field")
        self.err("spectrum no type", refl({"value": 0.5}), "shapes[0].bsdf.reflectance", "string `type`")
        self.err("spectrum bad type", refl({"type": "srgb", "value": 0.5}), "shapes[0].bsdf.reflectance.type", "valid types")
        self.err("tab decreasing", refl({"type": "spectrum", "value": [[500, 0.1], [400, 0.2]]}), "shapes[0].bsdf.reflectance.value[1][0]", "strictly increase")
        self.err("tab negative", refl({"type": "spectrum", "value": [[400, 0.1], [500, -0.2]]}), "shapes[0].bsdf.reflectance.value[1][1]", ">= 0")
        self.err("tab one", refl({"type": "spectrum", "value": [[400, 0.1]]}), "shapes[0].bsdf.reflectance.value", "at least 2")
        self.err("tab triple", refl({"type": "spectrum", "value": [[400, 0.1, 3]]}), "shapes[0].bsdf.reflectance.value", "[wavelength_nm, value] pairs")
        self.err("spectrum bool", refl(True), "shapes[0].bsdf.reflectance", "boolean")
        self.err("spectrum list", refl([0.1, 0.2, 0.3]), "shapes[0].bsdf.reflectance", "an array")

        # Named spectra and references.
        s = with_(refl("grey"), "spectra", {"grey": {"type": "spectrum", "value": 0.4}})
        check = lambda c: self.expect("ref", np.allclose(self.eval_texture(c.template["shape_000"]["bsdf"]["reflectance"], lams), 0.4))
        self.ok("ref", s, check)
        self.err("ref unknown", refl("nope"), "shapes[0].bsdf.reflectance", "unknown spectrum id")
        self.err("ref chain", with_(refl("a"), "spectra", {"a": "b", "b": 0.5}), "spectra.a", "cannot be a reference")
        self.err("bad named spectrum", with_(b, "spectra", {"x": {"type": "rgb", "value": [1, 2]}}), "spectra.x.value", "length 3")
        self.err("spectra not object", with_(b, "spectra", [1]), "spectra", "expected a map")

        # Emitter role.
        def emit(spec):
            return with_(b, "emitters.0", {"type": "constant", "radiance": spec})

        def check_emit(spec, expected, name, rtol=1e-5):
            def f(c):
                got = self.eval_texture(c.dict(Ctx())["emitter_000"]["radiance"], lams, emitter=True)
                self.expect(name, np.allclose(got, expected, rtol=rtol, atol=1e-6), f"{got} vs {expected}")
            self.ok(name, emit(spec), f)
        d65 = self.eval_texture({"type": "d65"}, lams, emitter=True)
        check_emit(2.0, 2.0 * d65, "emit number = v*D65")
        check_emit(0.0, np.zeros(8), "emit 0")
        check_emit({"type": "rgb", "value": [0, 0, 0]}, np.zeros(8), "emit rgb black")
        check_emit({"type": "rgb", "value": [3, 3, 3]}, 3.0 * d65, "emit rgb grey = v*D65", rtol=1e-4)
        check_emit({"type": "spectrum", "value": 2.0}, np.full(8, 2.0), "emit uniform (no D65)")
        check_emit({"type": "d65", "scale": 0.5}, 0.5 * d65, "emit d65 scale")
        check_emit({"type": "blackbody", "temperature": 3000}, sp.blackbody(lams, 3000), "emit blackbody", rtol=1e-4)
        for t in (1000.0, 3000.0, 6500.0, 20000.0):
            check_emit({"type": "blackbody", "temperature": t, "scale": 0.01}, 0.01 * sp.blackbody(lams, t),
                       f"emit scaled blackbody {t:g} K", rtol=1e-4)
        check_emit({"type": "blackbody", "temperature": 3000, "scale": 0}, np.zeros(8), "emit blackbody scale 0")
        self.err("emit negative", emit(-1.0), "emitters[0].radiance", ">= 0")
        self.err("emit rgb negative", emit({"type": "rgb", "value": [1, -1, 1]}), "emitters[0].radiance.value[1]", ">= 0")
        self.err("blackbody T", emit({"type": "blackbody", "temperature": -5}), "emitters[0].radiance.temperature", "> 0")
        self.err("blackbody scale<0", emit({"type": "blackbody", "temperature": 5, "scale": -1}), "emitters[0].radiance.scale", ">= 0")
        self.err("blackbody field", emit({"type": "blackbody", "temperature": 5, "wavelength_min": 400}), "emitters[0].radiance.wavelength_min", "unknown field")
        # Fine tabulation of a scaled blackbody against the analytic law between the nodes.
        fine = np.linspace(360, 830, 4701)
        for t in (1000.0, 2000.0, 5000.0):
            lam, val = sp.blackbody_table(t, 1.0)
            err = np.max(np.abs(np.interp(fine, lam, val) / sp.blackbody(fine, t) - 1))
            self.expect(f"blackbody table {t:g} K", err < 1e-4, f"max rel error {err:.2e}")

        self.ok("point", with_(b, "emitters", [{"type": "point", "position": [1, 2, 3], "intensity": 5}]),
                lambda c: self.expect("point", c.template["emitter_000"]["position"] == [1.0, 2.0, 3.0]))
        self.ok("directional", with_(b, "emitters", [{"type": "directional", "direction": [0, -1, 0], "irradiance": {"type": "rgb", "value": [1, 2, 3]}}]))
        self.err("directional zero", with_(b, "emitters", [{"type": "directional", "direction": [0, 0, 0]}]), "emitters[0].direction", "zero")
        self.ok("area", with_(b, "shapes.0.emitter", {"type": "area", "radiance": {"type": "rgb", "value": [5, 4, 3]}}))
        s = copy.deepcopy(b)
        s["shapes"][0] = {"type": "rectangle", "emitter": {"type": "area"}}
        # neumann's default BSDF under an emitter, written out: black diffuse (Mitsuba's too).
        self.ok("area no bsdf", s, lambda c: self.expect(
            "area default bsdf", c.template["shape_000"]["bsdf"] == {"type": "diffuse", "reflectance": 0.0},
            str(c.template["shape_000"].get("bsdf"))))

        # --- BSDFs ------------------------------------------------------------------------------
        def bsdf(d):
            return with_(b, "shapes.0.bsdf", d)
        self.ok("bsdf by id", with_(with_(b, "bsdfs", {"w": {"type": "diffuse"}}), "shapes.0.bsdf", "w"))
        self.err("bsdf id unknown", bsdf("nope"), "shapes[0].bsdf", "unknown bsdf id")
        self.err("bsdf number", bsdf(3), "shapes[0].bsdf", "bsdf id or a bsdf object")
        self.err("bsdf type", bsdf({"type": "plastic"}), "shapes[0].bsdf.type", "valid types")
        self.err("unused bsdf checked", with_(b, "bsdfs", {"bad": {"type": "diffuse", "roughness": 1}}), "bsdfs.bad.roughness", "unknown field")

        def check_mirror(c):
            d = c.template["shape_000"]["bsdf"]
            self.expect("mirror", d["eta"] == 0.0 and d["k"] == 1.0, str(d))
        self.ok("conductor default", bsdf({"type": "conductor"}), check_mirror)
        self.ok("conductor none", bsdf({"type": "conductor", "material": "none"}), check_mirror)
        self.ok("conductor eta/k", bsdf({"type": "conductor", "eta": 0.2, "k": {"type": "spectrum", "value": [[350, 3], [850, 4]]}}))
        self.ok("conductor k only", bsdf({"type": "conductor", "k": 2.0}),
                lambda c: self.expect("k only", c.template["shape_000"]["bsdf"]["eta"] == 0.0))
        self.err("conductor rgb eta", bsdf({"type": "conductor", "eta": {"type": "rgb", "value": [0.2, 0.9, 1.1]}}),
                 "shapes[0].bsdf.eta", "RGB is not accepted")
        self.err("conductor rgb k via ref", with_(bsdf({"type": "conductor", "k": "kk"}), "spectra", {"kk": {"type": "rgb", "value": [3.9, 2.4, 2.2]}}),
                 "spectra.kk", "RGB is not accepted")

        def check_au(c):
            d = c.template["shape_000"]["bsdf"]
            got = self.eval_texture(d["eta"], np.array([450.0, 600.0, 750.0]), emitter=True)
            # neumann's own table, from the canonical form.
            table = np.array(c.canonical["shapes"][0]["bsdf"]["eta"]["value"])
            want = np.interp([450, 600, 750], table[:, 0], table[:, 1])
            self.expect("preset data", np.allclose(got, want, rtol=1e-5), f"{got} vs {want}")
        self.ok("conductor preset", bsdf({"type": "conductor", "material": "Au"}), check_au)
        self.ok("roughconductor preset", bsdf({"type": "roughconductor", "material": "Au", "distribution": "ggx", "alpha": 0.2}))
        self.ok("short table warns", bsdf({"type": "conductor", "eta": {"type": "spectrum", "value": [[400, 1], [700, 1]]}}),
                lambda c: self.expect("short preset warns", any("covers only" in w for w in c.warnings)))
        self.err("none + k", bsdf({"type": "conductor", "material": "none", "k": 1.0}), "shapes[0].bsdf.material", "not both")
        self.err("blackbody reflectance", refl({"type": "blackbody", "temperature": 3000}), "shapes[0].bsdf.reflectance", "only valid as emission")
        self.err("alpha zero", bsdf({"type": "roughconductor", "alpha": 0}), "shapes[0].bsdf.alpha", "> 0")
        self.err("roughdielectric name = value", bsdf({"type": "roughdielectric", "int_ior": "bk7", "ext_ior": 1.5046}), "shapes[0].bsdf.int_ior", "must differ")
        self.err("sellmeier n < 1", bsdf({"type": "dielectric", "int_ior": {"type": "sellmeier", "B": [1, 0, 0], "C": [1, 0, 0]}}), "shapes[0].bsdf.int_ior", ">= 1")
        self.ok("sellmeier constant", bsdf({"type": "dielectric", "int_ior": {"type": "sellmeier", "B": [0, 0, 0], "C": [0, 0, 0]}}))
        self.err("tab lambda 0", refl({"type": "spectrum", "value": [[0, 0.1], [500, 0.2]]}), "shapes[0].bsdf.reflectance.value[0][0]", "> 0")
        self.err("preset + eta", bsdf({"type": "conductor", "material": "Au", "eta": 1.0}), "shapes[0].bsdf.material", "not both")
        self.err("preset unknown", bsdf({"type": "conductor", "material": "Xx"}), "shapes[0].bsdf.material", "unknown conductor `Xx`")
        self.ok("roughconductor aniso", bsdf({"type": "roughconductor", "alpha_u": 0.1, "alpha_v": 0.3, "sample_visible": False}))
        self.ok("roughconductor default alpha", bsdf({"type": "roughconductor"}))
        self.err("alpha + alpha_u", bsdf({"type": "roughconductor", "alpha": 0.1, "alpha_u": 0.2, "alpha_v": 0.2}), "shapes[0].bsdf", "not both")
        self.err("alpha_u alone", bsdf({"type": "roughconductor", "alpha_u": 0.2}), "shapes[0].bsdf.alpha_v", "`alpha_u` needs `alpha_v`")
        self.err("distribution", bsdf({"type": "roughconductor", "distribution": "phong"}), "shapes[0].bsdf.distribution", "unknown variant")
        self.err("conductor alpha", bsdf({"type": "conductor", "alpha": 0.1}), "shapes[0].bsdf.alpha", "unknown field")

        def check_diel(c):
            d = c.template["shape_000"]["bsdf"]
            # Mitsuba's bk7 and air, as numbers (neumann resolves the names).
            self.expect("dielectric defaults", d["int_ior"] == 1.5046 and d["ext_ior"] == 1.000277, str(d))
        self.ok("dielectric defaults explicit", bsdf({"type": "dielectric"}), check_diel)
        self.ok("dielectric numbers", bsdf({"type": "dielectric", "int_ior": 1.5, "ext_ior": 1}),
                lambda c: self.expect("ior float", isinstance(c.template["shape_000"]["bsdf"]["ext_ior"], float)))
        self.ok("dielectric named caps", bsdf({"type": "dielectric", "int_ior": "Diamond", "ext_ior": "water"}))
        self.err("dielectric unknown name", bsdf({"type": "dielectric", "int_ior": "glass"}), "shapes[0].bsdf.int_ior", "unknown IOR preset")
        self.err("dielectric negative", bsdf({"type": "dielectric", "int_ior": -1.5}), "shapes[0].bsdf.int_ior", "> 0")
        self.err("dielectric spectrum ior", bsdf({"type": "dielectric", "int_ior": {"type": "spectrum", "value": 1.5}}),
                 "shapes[0].bsdf.int_ior.type", "expected `sellmeier`")
        self.ok("roughdielectric", bsdf({"type": "roughdielectric", "distribution": "ggx", "alpha": 0.2, "int_ior": 1.33,
                                         "specular_transmittance": 0.9}))
        self.err("roughdielectric equal", bsdf({"type": "roughdielectric", "int_ior": 1.2, "ext_ior": 1.2}), "shapes[0].bsdf.int_ior", "must differ")

        # Sellmeier: dispersive, rendered as a band sum.
        sf11 = {"type": "sellmeier", "B": [1.73848403, 0.311168974, 1.17490871], "C": [0.0136068604, 0.0615960463, 121.922711]}

        def check_disp(c):
            self.expect("dispersive", c.needs_bands() and c.dispersive == ["shapes[0].bsdf.int_ior"], str(c.dispersive))
            jobs = plan(c, 5, "srf", False)
            iors = [c.dict(j.ctx)["shape_000"]["bsdf"]["int_ior"] for j in jobs]
            cent = [sp.sellmeier(j.ctx.band.centre, sf11["B"], sf11["C"]) for j in jobs]
            self.expect("ior at band centre", np.allclose(iors, cent) and all(np.diff(iors) < 0), str(iors))
            srf = c.dict(jobs[2].ctx)["sensor"]["srf"]
            self.expect("srf", srf["type"] == "regular" and srf["wavelength_min"] == jobs[2].ctx.band.lo, str(srf))
            try:
                c.dict(Ctx())
                self.expect("dispersive needs band", False, "no error")
            except ConvertError:
                pass
        self.ok("sellmeier B/C", bsdf({"type": "dielectric", "int_ior": sf11, "ext_ior": 1.0}), check_disp)
        self.ok("sellmeier preset", bsdf({"type": "dielectric", "int_ior": {"type": "sellmeier", "material": "SF11"}}))
        self.ok("sellmeier ext", bsdf({"type": "roughdielectric", "ext_ior": sf11, "int_ior": 1.0}))
        self.err("sellmeier both", bsdf({"type": "dielectric", "int_ior": dict(sf11, material="sf11")}), "shapes[0].bsdf.int_ior", "either `material` or both")
        self.err("sellmeier B only", bsdf({"type": "dielectric", "int_ior": {"type": "sellmeier", "B": [1, 1, 1]}}), "shapes[0].bsdf.int_ior", "either `material` or both")
        self.err("sellmeier unknown", bsdf({"type": "dielectric", "int_ior": {"type": "sellmeier", "material": "flint"}}),
                 "shapes[0].bsdf.int_ior.material", "unknown Sellmeier glass")
        self.err("sellmeier field", bsdf({"type": "dielectric", "int_ior": dict(sf11, D=[1, 2, 3])}), "shapes[0].bsdf.int_ior.D", "unknown field")
        # Known values: N-BK7 n_d = 1.5168 at 587.56 nm; Sellmeier formula with C in um^2.
        nd = sp.sellmeier(587.56, [1.03961212, 0.231792344, 1.01046945], [0.00600069867, 0.0200179144, 103.560653])
        self.expect("BK7 n_d", abs(nd - 1.5168) < 1e-4, f"{nd}")
        # Bands: contiguous, exactly 360-830; equal-IOR spacing gives equal |dn| per band.
        for glasses in ([], [(sf11["B"], sf11["C"])]):
            bs = sp.bands(50, glasses)
            cont = all(abs(x.hi - y.lo) == 0 for x, y in zip(bs, bs[1:])) and bs[0].lo == 360 and bs[-1].hi == 830
            self.expect(f"bands contiguous ({len(glasses)} glasses)", cont)
            if glasses:
                dn = [sp.sellmeier(x.lo, *glasses[0]) - sp.sellmeier(x.hi, *glasses[0]) for x in bs]
                self.expect("bands equal in n", max(dn) / min(dn) < 1.6, f"dn ratio {max(dn) / min(dn):.2f}")

        # --- textures ---------------------------------------------------------------------------
        to_uv = [{"scale": [4, 2, 1]}, {"rotate": {"axis": [0, 0, 1], "angle": 30}}, {"translate": [0.1, -0.3, 0]}]
        checker = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.8, 0.3, 0.1]}, "color1": 0.1,
                   "to_uv": to_uv}

        def check_checker(c):
            d = c.template["shape_000"]["bsdf"]["reflectance"]
            tex = mi.load_dict(d)
            import drjit as dr
            m = np.array(c.canonical["shapes"][0]["bsdf"]["reflectance"]["to_uv"][0]["matrix"], np.float64)
            c0 = self.eval_texture(d["color0"], np.array([550.0]))[0]
            rng = np.random.default_rng(5)
            uvs = rng.uniform(-2, 2, (64, 2))
            bad = []
            for u, v in uvs:
                x, y = (m @ [u, v, 0.0, 1.0])[:2]
                fx, fy = x - np.floor(x), y - np.floor(y)
                if min(abs(fx - 0.5), abs(fy - 0.5), fx, fy, 1 - fx, 1 - fy) < 1e-4:
                    continue  # too close to a cell boundary for f32 against f64
                want = c0 if (fx > 0.5) == (fy > 0.5) else 0.1
                si = dr.zeros(mi.SurfaceInteraction3f)
                si.uv = mi.Point2f(u, v)
                si.wavelengths = mi.Spectrum([550.0] * 4)
                got = np.array(tex.eval(si)).ravel()[0]
                if abs(got - want) > 1e-5:
                    bad.append((u, v, got, want))
            self.expect("checkerboard cells", not bad, str(bad[:3]))
        self.ok("checkerboard", refl(checker), check_checker)
        self.ok("checkerboard defaults", bsdf({"type": "conductor", "specular_reflectance": {"type": "checkerboard"}}),
                lambda c: self.expect("checkerboard defaults", {k: c.template["shape_000"]["bsdf"]["specular_reflectance"][k]
                                                                for k in ("color0", "color1")} == {"color0": 0.4, "color1": 0.2}))
        self.ok("checkerboard dielectric", bsdf({"type": "roughdielectric", "specular_transmittance": checker,
                                                 "specular_reflectance": {"type": "checkerboard", "color1": "c"}}) | {"spectra": {"c": 0.7}})
        self.err("checkerboard field", refl({"type": "checkerboard", "scale": 2}), "shapes[0].bsdf.reflectance.scale", "unknown field")
        self.err("checkerboard colour", refl({"type": "checkerboard", "color0": 1.5}), "shapes[0].bsdf.reflectance.color0", "[0, 1]")
        self.err("checkerboard to_uv", refl({"type": "checkerboard", "to_uv": [{"scale": 0}]}), "shapes[0].bsdf.reflectance.to_uv[0].scale", "non-zero")
        textured_sphere = {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": checker}}
        self.ok("textured sphere", with_(b, "shapes.0", dict(textured_sphere, to_world=[{"translate": [1, 0, 0]}, {"scale": 2}])))
        # A rotation turns the sphere's uv in both renderers (object-space uv).
        self.ok("textured sphere rotated", with_(b, "shapes.0", dict(textured_sphere, to_world=[{"rotate": {"axis": [0, 1, 0], "angle": 20}}])))
        self.ok("plain sphere rotated", with_(b, "shapes.0", {"type": "sphere", "to_world": [{"rotate": {"axis": [0, 1, 0], "angle": 20}}]}))

        # --- shapes -----------------------------------------------------------------------------
        self.ok("sphere", with_(b, "shapes.0", {"type": "sphere", "center": [0, 1, 0], "radius": 0.5, "to_world": [{"scale": 2}], "flip_normals": True}))
        self.err("sphere nonuniform", with_(b, "shapes.0", {"type": "sphere", "to_world": [{"scale": [1, 2, 1]}]}), "shapes[0].to_world", "only uniform scale")
        self.err("sphere mirror", with_(b, "shapes.0", {"type": "sphere", "to_world": [{"scale": [-1, 1, 1]}]}), "shapes[0].to_world", "rotation")
        self.err("sphere radius", with_(b, "shapes.0", {"type": "sphere", "radius": 0}), "shapes[0].radius", "> 0")
        self.ok("cube", with_(b, "shapes.0", {"type": "cube", "to_world": [{"scale": [1, 2, 3]}]}))
        self.ok("disk", with_(b, "shapes.0", {"type": "disk", "to_world": [{"scale": 2}]}))
        self.err("disk ellipse", with_(b, "shapes.0", {"type": "disk", "to_world": [{"scale": [1, 2, 1]}]}), "shapes[0].to_world", "non-uniform")
        obj = self.tmp / "tri.obj"
        obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        ply = self.tmp / "tri.ply"
        ply.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")

        def check_mesh(c):
            d = c.template["shape_000"]
            self.expect("mesh flags", d["face_normals"] is True and d["flip_tex_coords"] is True
                        and Path(d["filename"]).is_absolute(), str(d))
        self.ok("obj", with_(b, "shapes.0", {"type": "obj", "filename": "tri.obj", "face_normals": True}), check_mesh)
        self.ok("ply", with_(b, "shapes.0", {"type": "ply", "filename": "tri.ply", "face_normals": True, "flip_normals": True}), check_mesh)
        self.ok("ply flip_tex false", with_(b, "shapes.0", {"type": "ply", "filename": "tri.ply", "flip_tex_coords": False}))
        self.err("mesh missing", with_(b, "shapes.0", {"type": "obj", "filename": "nope.obj"}), "shapes[0].filename", "not found")
        self.err("mesh no filename", with_(b, "shapes.0", {"type": "obj"}), "shapes[0]", "missing field `filename`")

        # --- seeds of consecutive passes -------------------------------------------------------
        from .render import seed_stride
        self.expect("seed stride", seed_stride(480, 320, "scalar_spectral") == 1
                    and seed_stride(500, 300, "scalar_spectral") == 2
                    and seed_stride(500, 300, "llvm_ad_spectral") == 1)

        # --- renders: a band sum equals the full render (srf and emission methods) ---------------
        env = {"integrator": {"type": "path", "max_depth": 2},
               "sensor": {"type": "perspective", "fov": 30, "film": {"width": 8, "height": 8}},
               "emitters": [{"type": "constant", "radiance": {"type": "rgb", "value": [0.9, 0.5, 0.1]}}]}
        c = self.convert(env)
        scene = mi.load_dict(c.dict())
        full = np.array(mi.render(scene, spp=64, seed=0), np.float64).mean((0, 1))
        for method in ("srf", "emission"):
            tot = np.zeros(3)
            for j, job in enumerate(plan(c, 6, method, True)):
                sc = mi.load_dict(c.dict(job.ctx))
                tot += np.array(mi.render(sc, spp=64, seed=1 + j), np.float64).mean((0, 1))
            self.expect(f"band sum ({method})", np.allclose(tot, full, rtol=0.03), f"{tot} vs {full}")

        print(f"selftest: {self.count - len(self.fails)}/{self.count} passed")
        for f in self.fails:
            print("FAIL", f)
        return 1 if self.fails else 0


def run(mi, variant: str = "scalar_spectral") -> int:
    return Runner(mi, variant).run()
