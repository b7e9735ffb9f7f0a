"""Rendering a reference: P independent passes per job, mean and variance of the mean, EXR + JSON.

A moving scene (a keyed `to_world`) is rendered as the time average of static scenes: each pass
of each job is the mean of K renders at K instants, one uniform in each of K equal strata of the
shutter, new instants every pass (motion.py). A pass is then an unbiased estimate of the shutter
average, passes are independent, and the pass-to-pass variance includes the time sampling."""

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
from .motion import MOTION_TAG, MovingScene, instants


@dataclass
class Job:
    """One Mitsuba render whose image enters the reference with `weight` (band sums: 1)."""
    label: str
    weight: float
    ctx: Ctx


def plan(conv: Conversion, n_bands: int, band_method: str, force_bands: bool) -> list[Job]:
    """The renders a reference is made of. A dispersive scene is a sum over wavelength bands.
    (A moving scene is, within each job and pass, an average over shutter instants:
    render_reference.)"""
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


def instants_per_pass(conv: Conversion, spp_job: int, requested: int | None,
                      shutter: tuple[float, float]) -> int:
    """K, the shutter instants of each pass: 1 for a static scene or a closed shutter, else
    `requested`, by default one per sample of the pass (spp_job: one path per pixel and
    instant), the finest stratification of time a pass allows."""
    if not conv.animated() or shutter[1] <= shutter[0]:
        return 1
    return max(1, requested or spp_job)


def block_variance_ratio(block_var_passes: np.ndarray, pixel_var: np.ndarray, b: int = 8) -> dict:
    """How well the per-pixel variance predicts the variance of 8×8 block means, the quantity
    the block test builds from it (Σ var / n²): the ratio of the block means' own pass-to-pass
    variance to it, over the blocks where it is positive. ≈ 1 when pixels are independent;
    above 1 where pixels share errors (all pixels of a pass see the same shutter instants)."""
    H, W, C = pixel_var.shape
    hb, wb = H // b, W // b
    if hb == 0 or wb == 0:
        return {"block": b, "blocks": 0}
    pred = pixel_var[:hb * b, :wb * b].reshape(hb, b, wb, b, C).sum((1, 3)) / (b * b) ** 2
    ok = pred > 0
    r = block_var_passes[ok] / pred[ok]
    if r.size == 0:
        return {"block": b, "blocks": 0}
    return {"block": b, "blocks": int(r.size), "mean": round(float(r.mean()), 4),
            "p99": round(float(np.quantile(r, 0.99)), 3), "max": round(float(r.max()), 3)}


def block_means(img: np.ndarray, b: int = 8) -> np.ndarray:
    H, W, C = img.shape
    hb, wb = H // b, W // b
    if hb == 0 or wb == 0:
        return np.zeros((hb, wb, C))
    return img[:hb * b, :wb * b].reshape(hb, b, wb, b, C).mean((1, 3))


def _rel(p: Path) -> str:
    repo = Path(__file__).resolve().parents[2]
    try:
        return str(p.resolve().relative_to(repo))
    except ValueError:
        return str(p)


def file_sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


class Moments:
    """Welford's running mean and sum of squared deviations of pass images, and of their 8×8
    block means (for the check of the block variances)."""

    def __init__(self, H: int, W: int):
        self.n = 0
        self.mean, self.m2 = np.zeros((H, W, 3)), np.zeros((H, W, 3))
        self.bmean, self.bm2 = np.zeros((H // 8, W // 8, 3)), np.zeros((H // 8, W // 8, 3))

    def add(self, img: np.ndarray):
        self.n += 1
        for mean, m2, x in ((self.mean, self.m2, img), (self.bmean, self.bm2, block_means(img))):
            delta = x - mean
            mean += delta / self.n
            m2 += delta * (x - mean)

    def var_of_mean(self) -> np.ndarray:
        """The variance of the mean of the n independent passes: s² / n."""
        return self.m2 / (self.n - 1) / self.n if self.n > 1 else np.full_like(self.m2, np.nan)

    def block_var_of_mean(self) -> np.ndarray:
        return self.bm2 / (self.n - 1) / self.n if self.n > 1 else np.full_like(self.bm2, np.nan)


def render_reference(conv: Conversion, mi, dr, *, spp: int, passes: int, n_bands: int,
                     band_method: str, force_bands: bool, seed: int, variant: str,
                     out_dir: Path, log=print, extra_warnings: list[str] = (),
                     instants_requested: int | None = None, frame: int | None = None) -> dict:
    jobs = plan(conv, n_bands, band_method, force_bands)
    banded = jobs[0].ctx.band is not None
    spp_job = spp_per_job_pass(spp, passes, len(jobs), banded)
    shutter = conv.shutter(frame)
    animated = conv.animated()
    K = instants_per_pass(conv, spp_job, instants_requested, shutter)
    spp_instant = max(1, math.ceil(spp_job / K))
    spp_job = spp_instant * K  # each instant renders spp_instant paths per pixel
    H, W = conv.height, conv.width
    stride = seed_stride(W, H, variant)
    # Render r (job j, pass p, instant k: r = (j*P + p)*K + k) uses seed + stride*r.
    last_seed = seed + stride * (len(jobs) * passes * K - 1)
    scale = W * H if variant.startswith("scalar") else 1
    if (last_seed + stride) * scale > 2**32:
        raise RuntimeError(f"seeds up to {last_seed} overflow Mitsuba's 32-bit seed"
                           f"{'*W*H' if scale > 1 else ''}; "
                           "use fewer passes or bands")

    # A moving band sum stratifies time over all bands of a pass (below): its bands are then
    # dependent within a pass, and its variance comes from the pass-to-pass spread of the
    # band sums instead of a sum of per-band variances.
    joint = animated and banded
    mean_tot = np.zeros((H, W, 3))
    var_tot = np.zeros((H, W, 3))
    block_var_tot = np.zeros((H // 8, W // 8, 3))
    pass_sums = np.zeros((passes, H, W, 3)) if joint else None
    t_load = t_render = t_move = 0.0
    t_start = time.perf_counter()
    pass_instants = []
    for j, job in enumerate(jobs):
        t0 = time.perf_counter()
        if animated:
            moving = MovingScene(mi, conv, job.ctx, shutter[0])
            scene = moving.scene
        else:
            scene = mi.load_dict(conv.dict(job.ctx))
        t_load += time.perf_counter() - t0
        acc = Moments(H, W)
        tj = 0.0
        for p in range(passes):
            s = seed + stride * (j * passes + p) * K
            t0 = time.perf_counter()
            if not animated:
                img = np.array(mi.render(scene, spp=spp_job, seed=s), dtype=np.float64)
            else:
                # The mean over K jittered instants. Plain: seeded by the pass's first seed s.
                # Band sum: the N*K instants of pass p are stratified over the shutter jointly
                # and dealt to the bands in random order (seeded by band 0's seed of the pass),
                # so that the sum over bands, too, sees the shutter stratified.
                if joint:
                    ts = instants(seed + stride * p * K, K, shutter, groups=len(jobs))[j]
                else:
                    ts = instants(s, K, shutter)
                    pass_instants.append(ts)
                img = np.zeros((H, W, 3))
                for k, t in enumerate(ts):
                    tm = time.perf_counter()
                    moving.set_time(t)
                    t_move += time.perf_counter() - tm
                    img += np.array(mi.render(scene, spp=spp_instant, seed=s + stride * k),
                                    dtype=np.float64)
                img /= K
            dt = time.perf_counter() - t0
            t_render += dt
            tj += dt
            if img.shape != (H, W, 3):
                raise RuntimeError(f"unexpected image shape {img.shape}")
            if joint:
                pass_sums[p] += job.weight * img
            else:
                acc.add(img)
            if len(jobs) == 1:
                what = (f"{K} instants x {spp_instant} spp, seeds {s}..{s + stride * (K - 1)}"
                        if animated else f"{spp_job} spp, seed {s}")
                log(f"{conv.name}: pass {p + 1}/{passes}: {what}, {dt:.2f} s")
        if len(jobs) > 1:
            per = f"{K} instants x {spp_instant} spp" if animated else f"{spp_job} spp"
            log(f"{conv.name}: {job.label}: {passes} passes x {per}, {tj:.2f} s")
        if not joint:
            mean_tot += job.weight * acc.mean
            var_tot += job.weight**2 * acc.var_of_mean()  # jobs use disjoint seeds: independent
            block_var_tot += job.weight**2 * acc.block_var_of_mean()
        del scene
        if animated:
            del moving
    if joint:
        acc = Moments(H, W)
        for img in pass_sums:
            acc.add(img)
        mean_tot, var_tot, block_var_tot = acc.mean, acc.var_of_mean(), acc.block_var_of_mean()
    wall = time.perf_counter() - t_start

    out_dir.mkdir(parents=True, exist_ok=True)
    exr = out_dir / f"{conv.name}.exr"
    var_exr = out_dir / f"{conv.name}.var.exr"
    meta_path = out_dir / f"{conv.name}.json"
    mi.Bitmap(mean_tot.astype(np.float32)).write(str(exr))
    mi.Bitmap(var_tot.astype(np.float32)).write(str(var_exr))

    paths = W * H * spp_job * passes * len(jobs)
    motion = None
    if animated:
        motion = {
            "keyed": [m.path for m in conv.moves],
            "shutter": [shutter[0], shutter[1]],
            "frame": frame,
            "animation": conv.animation(),
            "instants_per_pass": K,
            "spp_per_instant": spp_instant,
            "instants": "one uniform in each of K equal strata of the shutter, new every pass "
                        "(and band): t_k = open + (k + u_k)(close - open)/K, u = numpy "
                        f"Generator(PCG64(SeedSequence([{MOTION_TAG:#x}, s]))).random(K) with s "
                        "the Mitsuba seed of the pass's first instant (band sums: the N*K instants "
                        "of pass p stratified jointly with s = band 0's seed of pass p, then dealt "
                        "to the bands in the order of rng.permutation(N*K)); instant k renders with "
                        "seed s + k*stride; transforms interpolated as neumann (anim.py), in f64 "
                        "at the f32 time",
            "moved_by": "mi.traverse parameters of one loaded scene (motion.py)",
            "pass_instants": pass_instants if not banded else None,
            "move_time_s": round(t_move, 3),
        }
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
        "motion": motion,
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
                         + (", of the band sums" if joint else ", summed over bands" if banded else ""),
            "dof_per_job": passes - 1,
            "block_check": block_variance_ratio(block_var_tot, var_tot),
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
