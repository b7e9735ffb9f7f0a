#!/usr/bin/env python3
"""Write a copy of a scene scaled by a uniform factor s, with the same image in expectation.

    python3 tools/scale_scene.py scenes/stress/corridor.json 1e-4 -o scenes/stress/corridor_x1e-4.json
    python3 tools/scale_scene.py scenes/stress/corridor.json 1e4 -o scenes/stress/corridor_x1e4.json

The world is mapped by x -> s*x, with the numbers of the scene scaled directly (no `scale` step
of 1e-4 is put in front of a chain, so the result does not depend on how small a transform's
determinant may be):

* every `translate` and the translation column of every `matrix` step are multiplied by s;
  rotations and scales commute with a uniform scale, so S*T(t)*R*K = T(s*t)*R*(s*K): the last
  step of each shape's chain takes the factor (merged into it when it is a `scale`, appended as
  `{"scale": s}` otherwise);
* a sphere's `center` and `radius`, a point light's `position` and the camera's `look_at`
  origin and target are multiplied by s, as are `near_clip`, `far_clip` (written out even when
  the scene left them at their defaults, 0.01 and 10000), `focus_distance` and `aperture_radius`;
* what is invariant stays: radiance (area lights, the constant environment: radiance is
  constant along rays whatever the distances), directional irradiance, reflectances, IORs,
  roughness, textures' `to_uv`, the camera's field of view, film and sampler;
* a point light's `intensity` (W/sr) is multiplied by s^2, since its irradiance I*cos/r^2 must
  stay the same when every r is multiplied by s.

Scenes with meshes or keyed (animated) transforms are refused: a mesh's vertices would have to be
rewritten too. Numbers are written with 9 significant digits (an f32 has 7 to 8).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


class ScaleError(Exception):
    pass


def num(x: float) -> float | int:
    v = float(f"{x:.9g}")
    return int(v) if v.is_integer() and abs(v) < 1e15 else v


def vec(v, s):
    return [num(c * s) for c in v]


def scale_chain(chain, s: float, path: str, factor_at_end: bool):
    """The steps of `chain` for the world scaled by s (S * chain); with `factor_at_end` the factor s
    that remains after the translations is put on the last step."""
    if isinstance(chain, dict):
        raise ScaleError(f"{path}: keyed (animated) transforms are not supported")
    out = []
    for i, step in enumerate(chain):
        p = f"{path}[{i}]"
        if "translate" in step:
            out.append({"translate": vec(step["translate"], s)})
        elif "rotate" in step:
            out.append(step)
        elif "scale" in step:
            out.append(step)
        elif "matrix" in step:
            m = step["matrix"]
            rows = [m[4 * r:4 * r + 4] for r in range(4)] if len(m) == 16 else [list(r) for r in m]
            for r in range(3):
                rows[r][3] = num(rows[r][3] * s)
            out.append({"matrix": rows})
        elif "look_at" in step:
            la = step["look_at"]
            out.append({"look_at": {"origin": vec(la["origin"], s), "target": vec(la["target"], s),
                                    "up": la["up"]}})
        else:
            raise ScaleError(f"{p}: unknown transform step {sorted(step)}")
    if factor_at_end:
        last = out[-1] if out else None
        if last is not None and "scale" in last:
            k = last["scale"]
            last = {"scale": vec(k, s) if isinstance(k, list) else num(k * s)}
            out[-1] = last
        else:
            out.append({"scale": num(s)})
    return out


def scale_spectrum(spec, f: float, path: str):
    """A spectrum multiplied by f (an emitter's quantity)."""
    if isinstance(spec, (int, float)):
        return num(spec * f)
    if isinstance(spec, str):
        raise ScaleError(f"{path}: a named spectrum cannot be scaled here; inline it")
    t = spec.get("type")
    spec = dict(spec)
    if t == "rgb":
        spec["value"] = vec(spec["value"], f)
    elif t == "spectrum":
        v = spec["value"]
        spec["value"] = num(v * f) if isinstance(v, (int, float)) else [[lam, num(x * f)] for lam, x in v]
    elif t in ("blackbody", "d65"):
        spec["scale"] = num(spec.get("scale", 1.0) * f)
    else:
        raise ScaleError(f"{path}: spectrum type {t!r} not supported")
    return spec


def scale_scene(d: dict, s: float) -> dict:
    d = json.loads(json.dumps(d))
    if "animation" in d:
        raise ScaleError("animation: sequences are not supported")
    sen = d["sensor"]
    if "to_world" in sen:
        sen["to_world"] = scale_chain(sen["to_world"], s, "sensor.to_world", factor_at_end=False)
    sen["near_clip"] = num(sen.get("near_clip", 0.01) * s)
    sen["far_clip"] = num(sen.get("far_clip", 10000.0) * s)
    for k in ("focus_distance", "aperture_radius"):
        if k in sen:
            sen[k] = num(sen[k] * s)
    for i, sh in enumerate(d.get("shapes", [])):
        p = f"shapes[{i}]"
        t = sh["type"]
        if t in ("obj", "ply"):
            raise ScaleError(f"{p}: meshes are not supported (their vertices would need scaling)")
        if t == "sphere":
            sh["center"] = vec(sh.get("center", [0, 0, 0]), s)
            sh["radius"] = num(sh.get("radius", 1.0) * s)
            if "to_world" in sh:
                sh["to_world"] = scale_chain(sh["to_world"], s, f"{p}.to_world", factor_at_end=False)
        elif t in ("rectangle", "cube", "disk"):
            sh["to_world"] = scale_chain(sh.get("to_world", []), s, f"{p}.to_world", factor_at_end=True)
        else:
            raise ScaleError(f"{p}: shape type {t!r} not supported")
    for i, em in enumerate(d.get("emitters", [])):
        p = f"emitters[{i}]"
        t = em["type"]
        if t == "point":
            em["position"] = vec(em.get("position", [0, 0, 0]), s)
            if "to_world" in em:
                em["to_world"] = scale_chain(em["to_world"], s, f"{p}.to_world", factor_at_end=False)
            em["intensity"] = scale_spectrum(em.get("intensity", 1.0), s * s, f"{p}.intensity")
        elif t in ("directional", "constant"):
            pass  # irradiance and radiance do not change with the scene's size
        else:
            raise ScaleError(f"{p}: emitter type {t!r} not supported")
    return d


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", type=Path)
    ap.add_argument("scale", type=float, help="uniform factor s > 0")
    ap.add_argument("-o", "--output", type=Path, required=True)
    a = ap.parse_args(argv)
    if not a.scale > 0:
        ap.error("the scale must be > 0")
    try:
        d = scale_scene(json.loads(a.scene.read_text()), a.scale)
    except ScaleError as e:
        print(f"error: {a.scene}: {e}", file=sys.stderr)
        return 1
    a.output.write_text(compact(d) + "\n")
    return 0


def compact(d, indent: int = 0) -> str:
    """JSON with one shape, emitter or BSDF per line group, as the hand-written scenes are laid out."""
    pad = "  " * indent
    if isinstance(d, dict) and indent < 2:
        items = [f'{pad}  {json.dumps(k)}: {compact(v, indent + 1)}' for k, v in d.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(d, list) and indent < 2 and d and isinstance(d[0], dict):
        items = [f"{pad}  {json.dumps(v)}" for v in d]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    return json.dumps(d)


if __name__ == "__main__":
    sys.exit(main())
