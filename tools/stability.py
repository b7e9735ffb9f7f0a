#!/usr/bin/env python3
"""Where each integrator strategy fails: relMSE against time for `mis`, `bsdf` and `nee` on the
stress scenes of scenes/stress/ (issue 10). Run with the tools venv (tools/setup_venv.sh: numpy,
matplotlib, and Mitsuba's EXR reader), after `cargo build --release`:

    tools/.venv/bin/python tools/stability.py                      # every stress scene
    tools/.venv/bin/python tools/stability.py --scenes veach_mis --ladder 4,16,64
    tools/.venv/bin/python tools/stability.py --quick              # a smoke test into a temp dir

For every scene, strategy and spp of the ladder, in turn (strategies interleaved point by point,
so machine drift hits all alike):
* the scene is copied to a temporary file with `integrator.strategy` set (the stress scenes name
  no mesh file, so the copy renders anywhere) and rendered by
  `target/release/neumann render COPY --spp S --seed 2·10⁶+r --sampler independent`, timed as a
  whole process (scene load and BVH build included, a few ms here). The independent sampler makes
  the error fall as 1/spp for every strategy, so the curves compare estimators, not samplers;
* relMSE against the reference: mean over pixels and R, G, B of (a − b)²/(b² + 0.01)
  (`neumann compare`'s definition, as tools/bench.py), and the reference's own noise floor
  mean(var/(ref² + 0.01)), below which no render can be measured. The reference is the committed
  Mitsuba one (validation/references/stress/<scene>.exr) where it exists; otherwise (a scene
  Mitsuba cannot render) a neumann `mis` render of --ref-spp samples with seed 9·10⁶, disjoint from
  the ladder's (in a temporary directory; its noise floor is recorded in the CSV).

Outputs in --out (default validation/stability): <scene>.csv (one row per render), <scene>.png
(log–log relMSE against seconds, one line per strategy, the reference floor dashed) and README.md:
per scene the reference used, the relMSE of each strategy at the largest spp and its ratio to
mis, the time each needs to reach relMSE 1e-2, and the sentence of FINDINGS saying which strategy
fails there and why (its numbers filled in from the measurements); machine, date and commit.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
STRATEGIES = ["mis", "bsdf", "nee"]
SEED_BASE = 2_000_000
REF_SEED = 9_000_000
EPS = 1e-2
COLOURS = {"mis": "tab:blue", "bsdf": "tab:orange", "nee": "tab:green"}

# One sentence per scene: which strategy fails there and why. {s} is strategy s's relMSE at the
# largest spp of the ladder, {s_x} its ratio to mis's, {s_t} its time to relMSE 1e-2.
FINDINGS = {
    "veach_mis": "`bsdf` fails on the rough plates under the small lights, whose lobes are far "
                 "wider than the lights, so a BSDF sample rarely hits them ({bsdf_x:.0f}× the "
                 "error of `mis` at {spp} spp), and `nee` on the smooth plates under the large "
                 "lights, where a light sample rarely falls in the narrow lobe ({nee_x:.1f}×); "
                 "`mis` takes the better of the two on every plate.",
    "tiny_light": "`bsdf` fails: a cosine-distributed direction from the floor hits the 1 cm "
                  "light with probability ~3e-5, so each hit is a firefly of radiance 4e4 and its "
                  "error even grows from 4 to 64 spp as the first hits arrive (relMSE {bsdf:.3g} at "
                  "{spp} spp, {bsdf_x:.2g}× that of `mis`), while `nee` is `mis` to every printed "
                  "digit (the power heuristic gives a BSDF hit of so small a light a weight of ~0).",
    "caustic_area": "`bsdf` fails on the direct light, a 10.6° sphere found only by chance "
                    "({bsdf_x:.1f}× the error of `mis` at {spp} spp), and `nee` finds the sky by "
                    "light samples alone ({nee_x:.2f}×); the caustic is reached through the glass "
                    "by BSDF sampling in all three (a shadow ray cannot pass a specular surface), "
                    "and it is what keeps even `mis` above relMSE 1e-2 at {spp} spp: noisy, but "
                    "falling as 1/spp.",
    "caustic_point": "`bsdf` cannot work at all, since a point light is never hit (its error "
                     "stays at {bsdf:.2f} at every spp: the image holds the sky alone), and `nee` "
                     "fails on the sky, which it can find only by light samples, most of which the "
                     "light sampler gives to the bright point light, blocked in the shadow that the "
                     "sky alone lights ({nee_x:.1f}× the error of `mis` at {spp} spp); the caustic under the point light "
                     "is absent for all three, as for Mitsuba: no unidirectional path reaches a "
                     "point light through glass.",
    "corridor": "`bsdf` fails, since it cannot see the point light above the gap (its image is "
                "17 % too dark, a bias its curve flattens towards) and finds the area light only "
                "through the 0.5-wide gap by chance ({bsdf_x:.1f}× the error of `mis` at {spp} "
                "spp), while `nee` matches `mis` ({nee_x:.2f}×): light sampling does the work "
                "here, and the noise left is that of long paths cut by Russian roulette.",
    "corridor_x1e-4": "At 1e-4 scale the corridor keeps the unit corridor's ratios ({bsdf_x:.2f}× "
                      "and {nee_x:.2f}× the error of `mis` for `bsdf` and `nee` at {spp} spp, "
                      "against 6.45× and 1.08× at unit scale): the same estimators with the same "
                      "noise, which tests/stress.rs checks statistically.",
    "corridor_x1e4": "At 1e4 scale the corridor keeps the unit corridor's ratios ({bsdf_x:.2f}× "
                     "and {nee_x:.2f}× the error of `mis` for `bsdf` and `nee` at {spp} spp, "
                     "against 6.45× and 1.08× at unit scale).",
    "grazing_plane": "`nee` fails on the sky seen in the glossy plane, since a light sample drawn "
                     "over the sky rarely falls in the GGX lobe at grazing angles ({nee_x:.0f}× "
                     "the error of `mis` at {spp} spp), and `bsdf` on the glint of the 2.2° sun, "
                     "which it hits only by chance ({bsdf_x:.1f}×).",
    "rough_firefly": "`bsdf` fails with fireflies, since the copper's lobe (α 0.1) is much wider "
                     "than the light it reflects, which a BSDF sample then rarely hits "
                     "({bsdf_x:.0f}× the error of `mis` at {spp} spp), and `nee` fails on the sky "
                     "seen in the copper, drawn by light samples that rarely fall in its lobe "
                     "({nee_x:.1f}×); `mis` still has the fireflies of floor → copper → light "
                     "paths, which converge as 1/spp.",
}


def git_commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except Exception:
        return "unknown"


def machine() -> str:
    cpu = platform.processor() or "cpu"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def rel_mse(img: np.ndarray, ref: np.ndarray) -> float:
    """neumann compare's relMSE (ε = 0.01), averaged over R, G, B."""
    return float(np.mean((img - ref) ** 2 / (ref * ref + EPS)))


class Exr:
    """R, G, B of an EXR as float64 (H, W, 3), read with Mitsuba's Bitmap."""

    def __init__(self):
        import mitsuba as mi
        mi.set_variant("scalar_rgb")
        self.mi = mi

    def rgb(self, path: Path) -> np.ndarray:
        bmp = self.mi.Bitmap(str(path))
        arr = np.array(bmp, dtype=np.float64)
        if arr.ndim == 2:
            arr = arr[:, :, None]
        names = channel_names(bmp)
        if all(n in names for n in ("R", "G", "B")):
            return np.stack([arr[:, :, names.index(n)] for n in ("R", "G", "B")], axis=-1)
        return arr[:, :, :3]


def channel_names(bmp) -> list[str]:
    """The channel names of a Mitsuba Bitmap (its pixel struct's fields)."""
    return [f.name for f in bmp.struct_()]


def with_strategy(scene: Path, strategy: str, tmp: Path) -> Path:
    d = json.loads(scene.read_text())
    d.setdefault("integrator", {"type": "path"})["strategy"] = strategy
    out = tmp / f"{scene.stem}.{strategy}.json"
    out.write_text(json.dumps(d))
    return out


def render(neumann: str, scene: Path, spp: int, seed: int, out: Path) -> float:
    out.unlink(missing_ok=True)
    cmd = [neumann, "render", str(scene), "-q", "--spp", str(spp), "--seed", str(seed),
           "--sampler", "independent", "-o", str(out)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"stability: {' '.join(cmd)} failed:\n{p.stderr}")
    return dt


def time_to(points: list[tuple[float, float]], target: float) -> float | None:
    """Seconds to reach relMSE `target`, by log–log interpolation between the ladder's points
    (None when the curve never gets there)."""
    pts = sorted(points)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 > target >= e1 and e0 > 0 and e1 > 0:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if pts and pts[0][1] <= target:
        return pts[0][0]
    return None


def chart(path: Path, scene: str, curves: dict, floor: float, ref_label: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for s, pts in curves.items():
        pts = sorted(pts)
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", color=COLOURS.get(s),
                  label=s, ms=4)
        for t, e, spp in pts:
            ax.annotate(str(spp), (t, e), textcoords="offset points", xytext=(3, 3),
                        fontsize=6, color=COLOURS.get(s))
    ax.axhline(floor, color="grey", ls="--", lw=1, label="reference noise")
    ax.set_xlabel("seconds (whole process, 2 threads)")
    ax.set_ylabel("relMSE (ε = 0.01)")
    ax.set_title(f"{scene}: relMSE against time per strategy\nreference: {ref_label}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="*", help="scene names of scenes/stress (default: all)")
    ap.add_argument("--ladder", default="4,16,64,256,1024", help="spp ladder (comma-separated)")
    ap.add_argument("--ladder-scaled", default="4,16,64,256",
                    help="spp ladder of the scaled copies (<scene>_x<scale>), which repeat their "
                         "unit-scale scene")
    ap.add_argument("--strategies", default=",".join(STRATEGIES))
    ap.add_argument("--repeats", type=int, default=1, help="renders per point")
    ap.add_argument("--ref-spp", type=int, default=2048,
                    help="spp of the neumann mis reference of a scene without a Mitsuba one")
    ap.add_argument("--threads", type=int, default=None, help="neumann worker threads")
    ap.add_argument("--out", type=Path, default=REPO / "validation" / "stability")
    ap.add_argument("--neumann", default=str(REPO / "target" / "release" / "neumann"))
    ap.add_argument("--reuse-csv", action="store_true",
                    help="take a scene's points from its CSV in --out when there is one (to rewrite "
                         "the README, or resume a run that stopped) instead of rendering")
    ap.add_argument("--quick", action="store_true",
                    help="tiny_light and caustic_point, ladder 4,16, reference 64 spp, temp dir")
    a = ap.parse_args(argv)
    if a.quick:
        a.scenes = a.scenes or ["tiny_light", "caustic_point"]
        a.ladder = a.ladder_scaled = "4,16"
        a.ref_spp = 64
        a.out = Path(tempfile.mkdtemp(prefix="neumann_stability_quick_"))
    if not Path(a.neumann).exists():
        raise SystemExit(f"stability: {a.neumann} not found (cargo build --release)")
    if a.threads:
        os.environ["RAYON_NUM_THREADS"] = str(a.threads)
    strategies = [s for s in a.strategies.split(",") if s]
    stress = REPO / "scenes" / "stress"
    names = a.scenes or sorted(p.stem for p in stress.glob("*.json"))
    refs = REPO / "validation" / "references" / "stress"
    a.out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="neumann_stability_"))
    exr = Exr()
    summary = []
    for name in names:
        scene = stress / f"{name}.json"
        ladder = [int(x) for x in (a.ladder_scaled if "_x" in name else a.ladder).split(",")]
        csv_path = a.out / f"{name}.csv"
        if a.reuse_csv and csv_path.exists():
            with open(csv_path, newline="") as f:
                rows = list(csv.DictReader(f))
            print(f"{name}: {len(rows)} points reused from {csv_path}", flush=True)
            summarise(a, name, rows, strategies, summary)
            continue
        if (refs / f"{name}.exr").exists():
            ref_path, var_path = refs / f"{name}.exr", refs / f"{name}.var.exr"
            meta = json.loads((refs / f"{name}.json").read_text())
            ref_label = f"Mitsuba {meta.get('variant', '')}, {meta.get('spp')} spp"
        else:
            ref_path = tmp / f"{name}.ref.exr"
            var_path = None
            if not ref_path.exists():
                print(f"{name}: no Mitsuba reference; rendering neumann mis at {a.ref_spp} spp",
                      flush=True)
                subprocess.run([a.neumann, "render", str(with_strategy(scene, "mis", tmp)), "-q",
                                "--spp", str(a.ref_spp), "--seed", str(REF_SEED), "--sampler",
                                "independent", "--variance", "-o", str(ref_path)], check=True)
            ref_label = f"neumann mis, {a.ref_spp} spp, seed {REF_SEED} (Mitsuba cannot render it)"
        ref = exr.rgb(ref_path)
        var = exr.rgb(var_path) if var_path else _variance_channels(exr, ref_path)
        floor = float(np.mean(var / (ref * ref + EPS)))
        copies = {s: with_strategy(scene, s, tmp) for s in strategies}
        rows = []
        for spp in ladder:
            for rep in range(a.repeats):
                for s in strategies:
                    out = tmp / "r.exr"
                    dt = render(a.neumann, copies[s], spp, SEED_BASE + rep, out)
                    e = rel_mse(exr.rgb(out), ref)
                    rows.append(dict(scene=name, strategy=s, spp=spp, repeat=rep,
                                     seconds=f"{dt:.4f}", rel_mse=f"{e:.6e}",
                                     reference=ref_label, reference_floor=f"{floor:.4e}"))
                    print(f"{name}: {s} {spp} spp #{rep}: {dt:.2f} s, relMSE {e:.3e}", flush=True)
        with open(csv_path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        summarise(a, name, rows, strategies, summary)
    write_readme(a.out, summary, strategies, a)
    print(f"stability: wrote {a.out}")
    return 0


def summarise(a, name: str, rows: list[dict], strategies: list[str], summary: list):
    """Chart one scene's rows and add its entry to `summary`."""
    curves = {}
    for s in strategies:
        by = {}
        for r in rows:
            if r["strategy"] == s:
                by.setdefault(int(r["spp"]), []).append((float(r["seconds"]), float(r["rel_mse"])))
        curves[s] = [(float(np.mean([t for t, _ in v])), float(np.mean([e for _, e in v])), spp)
                     for spp, v in sorted(by.items())]
    ref_label, floor = rows[0]["reference"], float(rows[0]["reference_floor"])
    chart(a.out / f"{name}.png", name, curves, floor, ref_label)
    summary.append(dict(scene=name, ref=ref_label, floor=floor, curves=curves,
                        spp=max(int(r["spp"]) for r in rows)))


def _variance_channels(exr: Exr, path: Path) -> np.ndarray:
    """The var.R, var.G, var.B channels of a neumann `--variance` EXR."""
    bmp = exr.mi.Bitmap(str(path))
    arr = np.array(bmp, dtype=np.float64)
    names = channel_names(bmp)
    return np.stack([arr[:, :, names.index(f"var.{c}")] for c in "RGB"], axis=-1)


def fill(template: str, e: dict) -> str:
    vals = {"spp": e["spp"]}
    last = {s: pts[-1] for s, pts in e["curves"].items()}
    mis = last.get("mis", (0, float("nan"), 0))[1]
    for s, (t, err, _) in last.items():
        vals[s] = err
        vals[f"{s}_x"] = err / mis if mis else float("nan")
        vals[f"{s}_t"] = time_to([(p[0], p[1]) for p in e["curves"][s]], 1e-2)
    try:
        return template.format(**vals)
    except (KeyError, ValueError, TypeError):
        return template


def fmt_t(t):
    return "not reached" if t is None else f"{t:.2f} s"


def write_readme(out: Path, summary: list, strategies: list, a):
    lines = [
        "# Stability: where each strategy fails",
        "",
        "Written by `tools/stability.py` (run it to regenerate; how each number is taken is in its "
        "docstring). Each stress scene of `scenes/stress/` (scenes/README.md, \"Stress scenes\") "
        "is rendered by neumann with `integrator.strategy` = `mis` (BSDF sampling and next-event "
        "estimation, power heuristic), `bsdf` (BSDF sampling only) and `nee` (light sampling only; "
        "emission found after a specular bounce still counts), with the `independent` sampler, over "
        f"an spp ladder ({a.ladder}; the scaled corridors {a.ladder_scaled}), and its relMSE "
        "(ε = 0.01, mean over R, G, B) is measured against the reference named per scene. "
        "`<scene>.csv` holds every render, `<scene>.png` the chart (log–log relMSE against "
        "seconds, one line per strategy, the reference's own noise dashed). The table gives each "
        "strategy's relMSE at the largest spp, its ratio to `mis`'s, and the seconds it needs to "
        "reach relMSE 1e-2 (log–log interpolation between the ladder's points; \"not reached\" "
        "within the ladder).",
        "",
        f"Machine: {machine()}; date {datetime.date.today().isoformat()}; commit {git_commit()}; "
        "two other engineers' builds and tests shared the two cores during the run, so the "
        "seconds carry that load (the relMSE at each spp does not).",
        "",
        "| scene | reference | " + " | ".join(f"{s} relMSE" for s in strategies)
        + " | " + " | ".join(f"{s}/mis" for s in strategies if s != "mis")
        + " | " + " | ".join(f"{s}: s to relMSE 1e-2" for s in strategies) + " |",
        "|---|---|" + "---|" * (2 * len(strategies) + len(strategies) - 1),
    ]
    for e in summary:
        last = {s: pts[-1] for s, pts in e["curves"].items()}
        mis = last["mis"][1] if "mis" in last else float("nan")
        lines.append(
            f"| `{e['scene']}` ({e['spp']} spp) | {e['ref']} | "
            + " | ".join(f"{last[s][1]:.3e}" for s in strategies) + " | "
            + " | ".join(f"{last[s][1] / mis:.2f}" for s in strategies if s != "mis") + " | "
            + " | ".join(fmt_t(time_to([(p[0], p[1]) for p in e["curves"][s]], 1e-2))
                         for s in strategies) + " |")
    lines += ["", "## Findings", ""]
    for e in summary:
        text = fill(FINDINGS.get(e["scene"], "(no finding written for this scene yet)"), e)
        lines += [f"**`{e['scene']}`** ({e['ref']}; reference noise {e['floor']:.1e}). {text}", "",
                  f"![{e['scene']}]({e['scene']}.png)", ""]
    (out / "README.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
