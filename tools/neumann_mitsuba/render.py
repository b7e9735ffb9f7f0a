"""Rendering a reference: P independent passes per job, mean and variance of the mean, EXR + JSON."""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import TOOL_VERSION
from . import spectra as sp
from .convert import Conversion, Ctx


@dataclass
class Job:
    """One Mitsuba render whose image enters the reference with `weight` (band sums: 1)."""
    label: str
    weight: float
    ctx: Ctx


def plan(conv: Conversion, n_bands: int, band_method: str, force_bands: bool) -> list[Job]:
    """The renders a reference is made of. A dispersive scene is a sum over wavelength bands.
    (Motion blur, later: an average over stratified shutter instants, weight 1/M each, which
    composes with the bands as a product.)"""
    if conv.needs_bands() or force_bands:
        return [Job(f"band {b.index + 1}/{b.count} [{b.lo:.2f}, {b.hi:.2f}] nm", 1.0,
                    Ctx(band=b, band_method=band_method)) for b in sp.bands(n_bands, conv.glasses)]
    return [Job("full", 1.0, Ctx())]


def seed_stride(width: int, height: int, variant: str) -> int:
    """Distance between the seeds of consecutive passes.

    Mitsuba's scalar renderer seeds pixel streams as seed*W*H + block_id*32*32 + i, and the
    block grid can cover more than W*H pixels; consecutive seeds this far apart never share a
    stream (they are still correlated: validation/README.md). The vectorised variants seed
    sample i of a render with TEA(seed, i), so consecutive seeds are distinct streams."""
    if not variant.startswith("scalar"):
        return 1
    covered = math.ceil(width / 32) * math.ceil(height / 32) * 1024
    return max(1, math.ceil(covered / (width * height)))


def spp_per_job_pass(spp: int, passes: int, n_jobs: int, banded: bool) -> int:
    # In a band render all 4 wavelengths of a sample fall in the band (srf), so a band needs
    # ~1/N of the samples of a full render for the same noise: --spp counts the paths per pixel
    # over all bands.
    per = spp / passes / (n_jobs if banded else 1)
    return max(1, math.ceil(per))


def _rel(p: Path) -> str:
    repo = Path(__file__).resolve().parents[2]
    try:
        return str(p.resolve().relative_to(repo))
    except ValueError:
        return str(p)


def file_sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def render_reference(conv: Conversion, mi, dr, *, spp: int, passes: int, n_bands: int,
                     band_method: str, force_bands: bool, seed: int, variant: str,
                     out_dir: Path, log=print, extra_warnings: list[str] = ()) -> dict:
    jobs = plan(conv, n_bands, band_method, force_bands)
    banded = jobs[0].ctx.band is not None
    spp_job = spp_per_job_pass(spp, passes, len(jobs), banded)
    H, W = conv.height, conv.width
    stride = seed_stride(W, H, variant)
    last_seed = seed + stride * (len(jobs) * passes - 1)
    scale = W * H if variant.startswith("scalar") else 1
    if (last_seed + stride) * scale > 2**32:
        raise RuntimeError(f"seeds up to {last_seed} overflow Mitsuba's 32-bit seed"
                           f"{'*W*H' if scale > 1 else ''}; "
                           "use fewer passes or bands")

    mean_tot = np.zeros((H, W, 3))
    var_tot = np.zeros((H, W, 3))
    t_load = t_render = 0.0
    t_start = time.perf_counter()
    pass_times = []
    for j, job in enumerate(jobs):
        t0 = time.perf_counter()
        scene = mi.load_dict(conv.dict(job.ctx))
        t_load += time.perf_counter() - t0
        mean = np.zeros((H, W, 3))
        m2 = np.zeros((H, W, 3))
        tj = 0.0
        for p in range(passes):
            s = seed + stride * (j * passes + p)
            t0 = time.perf_counter()
            img = np.array(mi.render(scene, spp=spp_job, seed=s), dtype=np.float64)
            dt = time.perf_counter() - t0
            t_render += dt
            tj += dt
            pass_times.append(dt)
            if img.shape != (H, W, 3):
                raise RuntimeError(f"unexpected image shape {img.shape}")
            # Welford: running mean and sum of squared deviations of the pass images.
            delta = img - mean
            mean += delta / (p + 1)
            m2 += delta * (img - mean)
            if len(jobs) == 1:
                log(f"{conv.name}: pass {p + 1}/{passes}: {spp_job} spp, seed {s}, {dt:.2f} s")
        if len(jobs) > 1:
            log(f"{conv.name}: {job.label}: {passes} passes x {spp_job} spp, {tj:.2f} s")
        # Variance of the mean of this job's P independent passes: s^2 / P.
        var_mean = m2 / (passes - 1) / passes if passes > 1 else np.full_like(m2, np.nan)
        mean_tot += job.weight * mean
        var_tot += job.weight**2 * var_mean  # jobs use disjoint seeds: independent
        del scene
    wall = time.perf_counter() - t_start

    out_dir.mkdir(parents=True, exist_ok=True)
    exr = out_dir / f"{conv.name}.exr"
    var_exr = out_dir / f"{conv.name}.var.exr"
    meta_path = out_dir / f"{conv.name}.json"
    mi.Bitmap(mean_tot.astype(np.float32)).write(str(exr))
    mi.Bitmap(var_tot.astype(np.float32)).write(str(var_exr))

    paths = W * H * spp_job * passes * len(jobs)
    meta = {
        "scene": _rel(conv.path),
        "scene_sha256": file_sha256(conv.path),
        "tool": "tools/mitsuba_reference.py",
        "tool_version": TOOL_VERSION,
        "mitsuba_version": mi.__version__,
        "drjit_version": dr.__version__,
        "variant": variant,
        "threads": int(dr.thread_count()),
        "width": W,
        "height": H,
        "passes": passes,
        "spp_per_pass": spp_job,
        "spp": spp_job * passes * len(jobs),  # paths per pixel, over all bands
        "seeds": [seed, last_seed, stride],
        "render_time_s": round(t_render, 3),
        "load_time_s": round(t_load, 3),
        "wall_time_s": round(wall, 3),
        "paths_per_s": round(paths / t_render) if t_render > 0 else None,
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "mean": exr.name,
        "variance": {
            "file": var_exr.name,
            "what": "per-pixel variance of the mean (R, G, B)",
            "estimator": "sample variance of the P pass means / P"
                         + (", summed over bands" if banded else ""),
            "dof_per_job": passes - 1,
        },
        "bands": None,
        "warnings": list(conv.warnings) + list(extra_warnings),
        "notes": conv.notes,
    }
    if banded:
        meta["bands"] = {
            "count": len(jobs),
            "spacing": "equal in IOR (sum of |dn/dlambda| of the glasses)" if conv.glasses else "equal in wavelength",
            "width_nm": [min(j.ctx.band.hi - j.ctx.band.lo for j in jobs), max(j.ctx.band.hi - j.ctx.band.lo for j in jobs)],
            "method": band_method,
            "ior_at": "band centre",
            "spp_per_band": spp_job * passes,
            "spp_total_over_bands": spp_job * passes * len(jobs),
            "dispersive_fields": conv.dispersive,
            "forced": bool(force_bands and not conv.needs_bands()),
        }
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    return meta
