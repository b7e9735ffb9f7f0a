#!/usr/bin/env python3
"""Speed against accuracy: neumann and Mitsuba 3.9.1 on the same scenes, same machine, same run
(issue 9). Run with the tools venv (tools/setup_venv.sh; matplotlib for the charts):

    export DRJIT_LIBLLVM_PATH="$(bash tools/setup_llvm.sh)"
    tools/.venv/bin/python tools/bench.py                     # every validation scene, full ladder
    tools/.venv/bin/python tools/bench.py --scenes cornell_box --ladder 16,64,256 --repeats 3
    tools/.venv/bin/python tools/bench.py --quick             # a smoke test into a temp dir

For every scene with a committed reference (validation/references) and every spp of the ladder,
in turn (renderers interleaved, point by point, so machine drift hits both alike):
* neumann: `target/release/neumann render SCENE --spp S --seed 10⁶+r`, timed as a whole process
  (scene load and BVH build included); its own "M rays/s" is recorded.
* Mitsuba `llvm_ad_spectral`, in this process, once per sampler (`independent`, Mitsuba's default,
  and `stratified`, `multijitter`, `ldsampler`): the scene is loaded once per sampler and rendered
  once untimed first, so the JIT compilation (timed, reported separately) is excluded, then
  rendered with seeds 10⁶+r (disjoint from the references' seeds 0..). Mitsuba's LLVM backend keeps
  both cores busy only for launches of ≳ 16 M paths; below that a launch measures its overhead. So
  the time of a point with W·H·S < 16 M is measured on one launch of S' = ⌈16 M / (W·H)⌉ spp and
  scaled by S/S' (the throughput a large launch reaches), while its relMSE comes from its own
  S-spp render; the CSV marks such points `scaled`. S and S' are the counts Mitsuba really
  rendered, which its sampler reports: `stratified`, `multijitter` and `ldsampler` round some
  counts up (`ldsampler` 1 or 2 → 4, 219 → 256; `stratified` 2 → 4, 219 → 225; `multijitter`
  219 → 224), so a rung a sampler rounds is left out for it, and S' is the launch's real count.
* relMSE of each image against the committed reference (`neumann compare`'s definition, mean
  over pixels of (a−b)²/(b²+0.01), averaged over R, G, B), and the reference's own noise floor
  mean(var/(ref²+0.01)) (a render cannot measure below it).
Dispersive and animated scenes are charted for neumann alone: Mitsuba has neither dispersion nor
motion blur (their references are sums over bands / time averages of static renders).

Outputs in --out (default validation/bench): `<scene>.csv`, `<scene>.png` (relMSE against
seconds and against spp, log–log, with the 1/spp slope and the reference floor), and README.md
(per scene: time to reach relMSE 1e-2 and 1e-3 per renderer/sampler, by log–log interpolation,
the efficiency ratio neumann ÷ Mitsuba, machine, date, commit; the hand-written `optimisations.md`
in --out, when there is one (each optimisation's interleaved A/B ratio, and what each capability
costs the scenes that do not use it); then the section `scaling.md` that tools/scaling.py wrote in
--out, when there is one).
"""
from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tools"))

SAMPLERS = ["independent", "stratified", "multijitter", "ldsampler"]
NEUMANN_SAMPLERS = ["scene"]
SEED_BASE = 1_000_000
BIG_LAUNCH = 16 * 1024 * 1024
EPS = 1e-2
RAYS = re.compile(r"([0-9.]+) M rays/s")


def git_commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except Exception:
        return "unknown"


def machine() -> str:
    """CPU, cores, widest vector ISA and OS. The ISA is part of the result, not a detail: Mitsuba's
    LLVM backend runs one path per SIMD lane, 16 paths per instruction with AVX-512 and 8 with
    AVX2 (its bundled Dr.Jit says so), while neumann traces one path at a time: under the same
    "AMD EPYC" name, cornell_box's ratio against `multijitter` at relMSE 1e-2 measured 1.04 on a
    Zen 3 (AVX2, commit 410680d) and 1.81 on a Zen 5 (AVX-512, the same images at 0b1d7b2)."""
    cpu, named, flags = platform.processor() or "cpu", False, set()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name") and not named:
                cpu, named = line.split(":", 1)[1].strip(), True
            elif line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    isa = ("AVX-512 (Mitsuba's LLVM packets: 16 lanes)" if "avx512f" in flags else
           "AVX2 (Mitsuba's LLVM packets: 8 lanes)" if "avx2" in flags else "no AVX2")
    l1d = ""
    try:
        size = Path("/sys/devices/system/cpu/cpu0/cache/index0/size").read_text().strip()
        l1d = f", L1d {size} per core"
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {isa}{l1d}, {platform.system()} {platform.release()}"


def rel_mse(img: np.ndarray, ref: np.ndarray) -> float:
    """neumann compare's relMSE (ε = 0.01), averaged over R, G, B."""
    return float(np.mean((img - ref) ** 2 / (ref * ref + EPS)))


def read_rgb(mi, path: Path) -> np.ndarray:
    """R, G, B of an EXR as float64 (H, W, 3), whatever other channels it holds."""
    bmp = mi.Bitmap(str(path))
    names = [c for c in bmp.channel_names()] if hasattr(bmp, "channel_names") else None
    arr = np.array(bmp, dtype=np.float64)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if names and all(n in names for n in ("R", "G", "B")):
        return np.stack([arr[:, :, names.index(n)] for n in ("R", "G", "B")], axis=-1)
    return arr[:, :, :3]


class Bench:
    def __init__(self, a, mi, dr, conv_mod):
        self.a, self.mi, self.dr = a, mi, dr
        self.converter = conv_mod.Converter(mi, a.neumann, REPO)
        self.tmp = Path(tempfile.mkdtemp(prefix="neumann_bench_"))

    # -- neumann -------------------------------------------------------------------------------
    def neumann_point(self, scene: Path, spp: int, rep: int, ref: np.ndarray, extra: list[str],
                      sampler: str):
        out = self.tmp / "n.exr"
        # A sequence frame (--frames) refuses to replace a file that is not one of its frames.
        out.unlink(missing_ok=True)
        cmd = [self.a.neumann, "render", str(scene), "--spp", str(spp), "--seed",
               str(SEED_BASE + rep), "-o", str(out)] + extra
        if sampler != "scene":
            cmd += ["--sampler", sampler]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if p.returncode != 0:
            raise SystemExit(f"bench: {' '.join(cmd)}: {p.stderr.strip()}")
        m = RAYS.search(p.stderr)
        img = read_rgb(self.mi, out)
        return dt, rel_mse(img, ref), float(m.group(1)) * 1e6 if m else None

    # -- Mitsuba -------------------------------------------------------------------------------
    def mitsuba_scene(self, conv, sampler: str, spp: int):
        d = conv.dict()
        d["sensor"]["sampler"] = {"type": sampler, "sample_count": spp}
        t0 = time.perf_counter()
        scene = self.mi.load_dict(d)
        return scene, time.perf_counter() - t0

    def mitsuba_render(self, scene, spp: int, seed: int) -> tuple[np.ndarray, float, int]:
        """The image, its seconds and the spp it really has: `stratified` rounds a count up to a
        square (2 → 4, 219 → 225), `ldsampler` to a square that is a power of two (1 or 2 → 4,
        219 → 256), `multijitter` to a product of near-square factors (219 → 224), each saying so
        only in a log warning; the sampler reports the count it rendered."""
        t0 = time.perf_counter()
        img = self.mi.render(scene, spp=spp, seed=seed)
        arr = np.array(img, dtype=np.float64)  # forces evaluation
        dt = time.perf_counter() - t0
        return arr, dt, int(scene.sensors()[0].sampler().sample_count())


def interp_time(points: list[tuple[float, float]], target: float) -> float | None:
    """Seconds to reach `target` relMSE, by log–log interpolation of (seconds, relMSE) points
    sorted by time; None if the curve never gets there."""
    pts = sorted(points)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 >= target >= e1 and e0 > 0 and e1 > 0 and e0 != e1:
            f = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if pts and pts[0][1] <= target:
        return pts[0][0]
    return None


def time_to(points: list[tuple[float, float]], target: float) -> tuple[float | None, str]:
    """As `interp_time`; a curve that stops above `target` is extended from its last point along
    relMSE ∝ 1/seconds (an unbiased estimator above the reference's floor). Returns (seconds,
    how): how is "" for an interpolated time, "extrapolated" for the extension, and "first" when
    the ladder's first point is already at or below `target` (its time is then an upper bound:
    give the scene a lower first rung)."""
    t = interp_time(points, target)
    if t is not None and min(points) == (t, min(points)[1]) and min(points)[1] <= target:
        return t, "first"
    if t is not None or not points:
        return t, ""
    t_last, e_last = max(points)
    return (t_last * e_last / target, "extrapolated") if e_last > target else (None, "")


def summarize(rows: list[dict]) -> dict:
    """Per (renderer, sampler): mean seconds and relMSE per spp over the repeats."""
    by: dict = {}
    for r in rows:
        k = (r["renderer"], r["sampler"])
        by.setdefault(k, {}).setdefault(int(r["spp"]), []).append((float(r["seconds"]), float(r["rel_mse"])))
    out = {}
    for k, d in by.items():
        out[k] = [(spp, float(np.mean([x[0] for x in v])), float(np.mean([x[1] for x in v])))
                  for spp, v in sorted(d.items())]
    return out


def chart(path: Path, scene: str, curves: dict, floor: float):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 4))
    for (renderer, sampler), pts in sorted(curves.items()):
        label = f"neumann {sampler}" if renderer == "neumann" else f"Mitsuba {sampler}"
        style = "-o" if renderer == "neumann" else "--s"
        ax0.loglog([p[1] for p in pts], [p[2] for p in pts], style, label=label, ms=3)
        ax1.loglog([p[0] for p in pts], [p[2] for p in pts], style, label=label, ms=3)
    n = curves.get(("neumann", "independent")) or next(
        (v for (r, _), v in sorted(curves.items()) if r == "neumann"), None)
    if n:
        s0, e0 = n[0][0], n[0][2]
        xs = [p[0] for p in n]
        ax1.loglog(xs, [e0 * s0 / s for s in xs], ":", color="grey", label="∝ 1/spp")
    for ax in (ax0, ax1):
        ax.axhline(floor, color="black", lw=0.8, ls="-.", label="reference noise floor")
        ax.set_ylabel("relMSE")
        ax.grid(True, which="both", alpha=0.3)
    ax0.set_xlabel("seconds (wall)")
    ax1.set_xlabel("samples per pixel")
    ax0.set_title(f"{scene}: relMSE against time")
    ax1.set_title(f"{scene}: relMSE against spp")
    ax1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="*", help="scene names (default: every scene with a reference)")
    ap.add_argument("--ladder", default="16,64,256,1024", help="spp ladder (comma-separated)")
    ap.add_argument("--ladder-alone", default=None,
                    help="spp ladder of the scenes charted for neumann alone (default: --ladder)")
    ap.add_argument("--repeats", type=int, default=2, help="renders per point")
    ap.add_argument("--samplers", default=",".join(SAMPLERS), help="Mitsuba samplers")
    ap.add_argument("--neumann-samplers", default=",".join(NEUMANN_SAMPLERS),
                    help="neumann samplers (`render --sampler`; `scene`: the scene's own)")
    ap.add_argument("--threads", type=int, default=None, help="threads for both renderers")
    ap.add_argument("--out", type=Path, default=REPO / "validation" / "bench")
    ap.add_argument("--neumann", default=None,
                    help="the binary to time (default: target/release/neumann, built first)")
    ap.add_argument("--quick", action="store_true", help="cornell_box, ladder 4,16, 1 repeat, temp dir")
    ap.add_argument("--reuse-csv", action="store_true",
                    help="take a scene's points from its CSV in --out when there is one (a run "
                         "of the same build that stopped early); Mitsuba's JIT is re-measured")
    a = ap.parse_args(argv)
    if a.quick:
        a.scenes = a.scenes or ["cornell_box"]
        a.ladder, a.repeats = "4,16", 1
        a.samplers = "independent,multijitter"
        a.out = Path(tempfile.mkdtemp(prefix="neumann_bench_quick_"))
    ladder = [int(x) for x in a.ladder.split(",")]
    ladder_alone = [int(x) for x in (a.ladder_alone or a.ladder).split(",")]
    samplers = [s for s in a.samplers.split(",") if s]
    n_samplers = [s for s in a.neumann_samplers.split(",") if s]
    if a.neumann is None:
        # `cargo test --release` leaves its own build at target/release/neumann: its dependencies
        # unified with the dev-dependencies' features (glam's `bytemuck`, for obvhs), so other
        # symbol names, which the PGO profile (trained on `cargo build`'s) does not match. A
        # `cargo build` puts the release build back (a no-op when it is up to date).
        subprocess.run(["cargo", "build", "--release", "--bin", "neumann"], cwd=REPO, check=True)
        a.neumann = str(REPO / "target" / "release" / "neumann")
    if not Path(a.neumann).exists():
        raise SystemExit(f"bench: {a.neumann} not found (cargo build --release)")
    if a.threads:
        os.environ["RAYON_NUM_THREADS"] = str(a.threads)

    from neumann_mitsuba.cli import resolve_variant, setup_mitsuba
    from neumann_mitsuba import convert as conv_mod
    variant, notes = resolve_variant("llvm_ad_spectral")
    for n in notes:
        print(f"warning: {n}", file=sys.stderr)
    mi, dr = setup_mitsuba(variant, a.threads)
    bench = Bench(a, mi, dr, conv_mod)

    refs = REPO / "validation" / "references"
    names = a.scenes or sorted(p.stem for p in refs.glob("*.exr") if not p.stem.endswith(".var"))
    a.out.mkdir(parents=True, exist_ok=True)
    summary = []
    for name in names:
        scene = REPO / "scenes" / f"{name}.json"
        ref = read_rgb(mi, refs / f"{name}.exr")
        var = read_rgb(mi, refs / f"{name}.var.exr")
        floor = float(np.mean(var / (ref * ref + EPS)))
        meta = json.loads((refs / f"{name}.json").read_text()) if (refs / f"{name}.json").exists() else {}
        frame = (meta.get("motion") or {}).get("frame")
        conv = bench.converter.convert_file(scene)
        neumann_only = conv.needs_bands() or conv.animated()
        scene_sampler = (json.loads(scene.read_text()).get("sensor", {}).get("sampler", {})
                         .get("type", "zsobol"))  # neumann's default (scenes/README.md)
        H, W = conv.height, conv.width
        rows, jit = [], {}
        msc, per_spp = {}, {}
        reused = a.reuse_csv and (a.out / f"{name}.csv").exists()
        if reused:
            with open(a.out / f"{name}.csv", newline="") as f:
                rows = list(csv.DictReader(f))
            print(f"{name}: {len(rows)} points reused from {a.out / (name + '.csv')}", flush=True)
        if not neumann_only:
            # A reused scene's JIT is re-measured for the samplers its points are of.
            used = sorted({r["sampler"] for r in rows if r["renderer"] == "mitsuba"})
            for s in used if reused else samplers:
                sc, t_load = bench.mitsuba_scene(conv, s, ladder[0])
                _, t_first, _ = bench.mitsuba_render(sc, ladder[0], 0)
                jit[s] = t_load + t_first
                msc[s] = sc
        for spp in ([] if reused else ladder_alone if neumann_only else ladder):
            for rep in range(a.repeats):
                out_args = []
                if frame is not None:
                    out_args = ["--frames", str(frame)]
                for ns in n_samplers:
                    dt, e, rays = bench.neumann_point(scene, spp, rep, ref, out_args, ns)
                    label = scene_sampler if ns == "scene" else ns
                    rows.append(dict(scene=name, renderer="neumann", sampler=label, spp=spp,
                                     repeat=rep, seconds=f"{dt:.4f}", rel_mse=f"{e:.6e}",
                                     rays_per_s=f"{rays:.4e}" if rays else "", note="whole process"))
                    print(f"{name}: neumann {label} {spp} spp #{rep}: {dt:.2f} s, relMSE {e:.3e}",
                          flush=True)
                for s in ([] if neumann_only else samplers):
                    img, t, got = bench.mitsuba_render(msc[s], spp, SEED_BASE + rep)
                    if got != spp:
                        # A rounded count is another rung's image: timing it as this one's
                        # would credit the sampler with the extra samples for free.
                        print(f"{name}: Mitsuba {s} renders {got} spp when asked for {spp}: "
                              f"point left out", flush=True)
                        continue
                    note = "one launch"
                    if W * H * spp < BIG_LAUNCH:
                        # Seconds per spp of a launch big enough to fill both cores, measured once
                        # per sampler and repeat (at the first small point, so still interleaved),
                        # per spp the launch really rendered.
                        if (s, rep) not in per_spp:
                            big = math.ceil(BIG_LAUNCH / (W * H))
                            _, tb, got_big = bench.mitsuba_render(msc[s], big,
                                                                  SEED_BASE + 500_000 + rep)
                            per_spp[(s, rep)] = (tb / got_big, got_big)
                        rate, got_big = per_spp[(s, rep)]
                        t = rate * spp
                        note = f"scaled from a {got_big}-spp launch"
                    e = rel_mse(img, ref)
                    rows.append(dict(scene=name, renderer="mitsuba", sampler=s, spp=spp, repeat=rep,
                                     seconds=f"{t:.4f}", rel_mse=f"{e:.6e}", rays_per_s="", note=note))
                    print(f"{name}: Mitsuba {s} {spp} spp #{rep}: {t:.2f} s, relMSE {e:.3e}", flush=True)
        with open(a.out / f"{name}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        curves = summarize(rows)
        chart(a.out / f"{name}.png", name, curves, floor)
        entry = {"scene": name, "floor": floor, "jit": jit, "neumann_only": neumann_only, "times": {},
                 "reused": reused, "ladder": sorted({int(r["spp"]) for r in rows}),
                 "repeats": len({int(r["repeat"]) for r in rows})}
        for k, pts in curves.items():
            tp = [(p[1], p[2]) for p in pts]
            (t2, x2), (t3, x3) = time_to(tp, 1e-2), time_to(tp, 1e-3)
            entry["times"][k] = (t2, t3)
            entry.setdefault("how", {})[k] = (x2, x3)
        summary.append(entry)
    # The renders per point as the CSVs hold them (reused scenes may come from another run).
    repeats = max((e["repeats"] for e in summary), default=a.repeats)
    write_readme(a.out, summary, ladder, ladder_alone, repeats)
    print(f"bench: wrote {a.out}")
    return 0


def fmt(t):
    return "—" if t is None else f"{t:.2f} s"


def best_neumann(e) -> str:
    """neumann's sampler that reaches relMSE 1e-3 (else 1e-2) soonest."""
    cands = [(s, t) for (r, s), t in e["times"].items() if r == "neumann"]
    for i in (1, 0):
        timed = [(t[i], s) for s, t in cands if t[i] is not None]
        if timed:
            return min(timed)[1]
    return cands[0][0] if cands else "independent"


def overview(summary: list) -> list[str]:
    """One row per scene that Mitsuba renders: neumann's best sampler against Mitsuba's default
    (`independent`) and its best sampler for that scene, as ratios of the times to reach relMSE
    1e-2 and 1e-3 (below 1: neumann ahead; the issue's target is ≤ 1, its goal ≤ 0.5)."""
    lines = ["| scene | neumann | vs Mitsuba `independent` (1e-2 / 1e-3) | Mitsuba's best | vs best (1e-2 / 1e-3) |",
             "|---|---|---|---|---|"]
    for e in summary:
        if e["neumann_only"]:
            continue
        ns = best_neumann(e)
        n = e["times"].get(("neumann", ns), (None, None))
        mits = {s: t for (r, s), t in e["times"].items() if r == "mitsuba"}
        n_how = e["how"].get(("neumann", ns), ("", ""))

        def ratio(m, s):
            # A ratio whose either time is bounded by the ladder's first rung, or extrapolated,
            # is marked so.
            hows = zip(n_how, e["how"].get(("mitsuba", s), ("", "")))
            return " / ".join("—" if (a is None or b is None) else
                              f"{a / b:.2f}" + ("*" if hn or hm else "")
                              for (a, b), (hn, hm) in zip(zip(n, m), hows))
        timed = [(t[1] if t[1] is not None else math.inf, t[0] if t[0] is not None else math.inf, s)
                 for s, t in mits.items()]
        best = min(timed)[2] if timed and min(timed)[:2] != (math.inf, math.inf) else None
        lines.append(f"| {e['scene']} | `{ns}` | {ratio(mits.get('independent', (None, None)), 'independent')} | "
                     f"`{best}` | {ratio(mits[best], best) if best else '—'} |")
    return lines + ["", "\\*: one of the two times is bounded by the ladder's first rung or extrapolated "
                    "(the scene's table says which).", ""]


def write_readme(out: Path, summary: list, ladder, ladder_alone, repeats):
    lines = ["# Speed against accuracy: neumann and Mitsuba 3.9.1", "",
             f"Written by `tools/bench.py` on {datetime.date.today()}, commit {git_commit()}, "
             f"on {machine()}. Ladder {ladder} spp"
             + ("" if ladder_alone == ladder else f" ({ladder_alone} for the scenes neumann renders alone)")
             + " unless a scene's section gives its own"
             + f", {repeats} render{'' if repeats == 1 else 's'} per point unless a scene's section "
             "says fewer, renderers "
             "interleaved point by point. neumann is timed as a whole process; Mitsuba "
             "(`llvm_ad_spectral`) in-process with its JIT excluded (timed below), launches under "
             "16 M paths timed on a larger launch and scaled. relMSE against the committed "
             "references (ε = 0.01, mean of R, G, B). Time to reach a relMSE by log–log "
             "interpolation of the mean curve; ratio = neumann's time ÷ Mitsuba's (below 1: "
             "neumann ahead). See the script's docstring for every rule.", "",
             "## Overview", ""] + overview(summary)
    # Hand-written sections kept beside the generated ones: the optimisations with their
    # measured A/B ratios, and what each capability costs the scenes that do not use it.
    notes = out / "optimisations.md"
    if notes.exists():
        lines += [notes.read_text().rstrip(), ""]
    for e in summary:
        lines += [f"## {e['scene']}", "", f"![{e['scene']}]({e['scene']}.png)", "",
                  f"Reference noise floor (relMSE): {e['floor']:.2e}."]
        if e["ladder"] not in (ladder, ladder_alone):
            lines.append(f" Ladder {e['ladder']} spp.")
        if e["repeats"] != repeats:
            lines.append(f" {e['repeats']} render{'' if e['repeats'] == 1 else 's'} per point.")
        if e["neumann_only"]:
            lines.append(" Dispersive or animated: Mitsuba cannot render it directly, neumann alone.")
        lines += ["", "| renderer | to relMSE 1e-2 | to 1e-3 | ratio 1e-2 | ratio 1e-3 |", "|---|---|---|---|---|"]
        n = e["times"].get(("neumann", best_neumann(e)), (None, None))
        for (r, s), (t2, t3) in sorted(e["times"].items()):
            label = f"neumann `{s}`" if r == "neumann" else f"Mitsuba `{s}`"
            ratio = lambda nt, mt: "—" if (nt is None or mt is None or r == "neumann") else f"{nt / mt:.2f}"
            how = e["how"][(r, s)]
            mark = lambda t, h: fmt(t) + {"": "", "extrapolated": " (extrapolated ∝ 1/t)",
                                           "first": " (≤: the first rung)"}[h]
            lines.append(f"| {label} | {mark(t2, how[0])} | {mark(t3, how[1])} | {ratio(n[0], t2)} | "
                         f"{ratio(n[1], t3)} |")
        if e["jit"]:
            lines += ["", "Mitsuba load + JIT (first render, excluded): " +
                      ", ".join(f"{s} {t:.2f} s" for s, t in e["jit"].items()) + "."]
        if e.get("reused"):
            lines += ["", "Points from an earlier invocation of the same build (`--reuse-csv`); "
                      "the JIT times above re-measured in this one."]
        lines.append("")
    # The scaling study (tools/scaling.py) writes its section beside; embed it when present.
    scaling = out / "scaling.md"
    if scaling.exists():
        lines += [scaling.read_text().rstrip(), ""]
    (out / "README.md").write_text("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
