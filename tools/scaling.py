#!/usr/bin/env python3
"""Scaling of neumann's cost (issue 9): render time against pixel count and against spp, and
BVH build time, peak memory and trace rate against triangle count. Run with the tools venv
(tools/setup_venv.sh; numpy and matplotlib) after `cargo build --release`:

    tools/.venv/bin/python tools/scaling.py                  # everything, into validation/bench
    tools/.venv/bin/python tools/scaling.py --only mesh      # one study: pixels, spp or mesh
    tools/.venv/bin/python tools/scaling.py --quick          # a smoke test into a temp dir

Each point is a fresh `neumann render SCENE --spp S --quiet --stats` process, run `--repeats`
times (the table keeps the median):
* wall seconds of the whole process; from its `--stats` lines, the render's seconds (the render
  loop alone: no load, no EXR written), paths, rays and shadow rays (M rays/s counts both, as
  neumann's own summary), scene load seconds (parse, mesh read, BVH) and BVH build seconds;
* peak RSS: `ru_maxrss` of that child alone (`os.wait4`), so sizes do not mix.

Studies:
* `pixels`: scenes/cornell_box.json at 64², 128², 256², 512², 1024² and 16 spp;
* `spp`: cornell_box at 256² and 1, 4, 16, 64, 256 spp;
* `mesh`: scenes/torus_knot.json (glass knot, cube, ground, disk light and sky) with its knot
  replaced by a procedural (3, 2) torus knot tube of ≈ 10k, 100k, 1M, 10M triangles (the
  generator of tools/gen_meshes.py, vectorised, into a temporary binary PLY), 320 × 240 at 4 spp.
Pixel and spp times should be linear: the charts draw the slope-1 line through the largest point
and the table gives the fitted log–log exponent over the points from `FIT_FROM` paths up (below it
fixed costs — thread start, tile scheduling, writing the EXR — dominate).

Outputs in --out (default validation/bench): `scaling.csv` (every run), `scaling_render.png`
(time against pixels and against spp, log–log), `scaling_mesh.png` (build time, peak RSS and trace
rate against triangles) and `scaling.md` (the tables, machine, date, commit, load average), which
tools/bench.py embeds in the README it writes there.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tools"))
from bench import git_commit, machine  # noqa: E402

STATS = re.compile(r"paths (\d+) rays (\d+) shadow rays (\d+), render ([0-9.]+) s")
LOAD = re.compile(r"scene load ([0-9.]+) s, BVH build ([0-9.]+) s of it \((\d+) primitives")
FIT_FROM = 1_000_000
FIELDS = ["study", "width", "height", "spp", "triangles", "repeat", "wall_s", "render_s",
          "load_s", "bvh_build_s", "primitives", "peak_rss_mib", "m_rays_per_s", "m_paths_per_s"]


def run_neumann(neumann: str, scene: Path, spp: int, out_dir: Path) -> dict:
    """One render in a fresh process: its timings, counters and peak RSS."""
    exr = out_dir / "scaling.exr"
    log = out_dir / "stderr.txt"
    cmd = [neumann, "render", str(scene), "--spp", str(spp), "-o", str(exr), "--quiet", "--stats"]
    with open(log, "w") as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    text = log.read_text()
    if p.returncode != 0:
        raise SystemExit(f"scaling: {' '.join(cmd)} failed ({p.returncode}): {text.strip()}")
    st, ld = STATS.search(text), LOAD.search(text)
    if not st or not ld:
        raise SystemExit(f"scaling: cannot read neumann's report:\n{text}")
    # Rates from the exact counters and the 4-decimal render time (the summary line rounds
    # them to 2 decimals, too coarse for the smallest renders).
    paths, rays, shadow, render_s = (int(st.group(1)), int(st.group(2)), int(st.group(3)),
                                     float(st.group(4)))
    return dict(wall_s=wall, render_s=render_s, m_paths_per_s=paths / render_s / 1e6,
                m_rays_per_s=(rays + shadow) / render_s / 1e6, load_s=float(ld.group(1)),
                bvh_build_s=float(ld.group(2)), primitives=int(ld.group(3)),
                peak_rss_mib=ru.ru_maxrss / 1024.0)  # Linux: KiB


def scene_with(base: Path, tmp: Path, name: str, width: int, height: int, mesh: Path | None = None) -> Path:
    """A copy of a scene with its film resized (and its first shape's mesh replaced)."""
    d = json.loads(base.read_text())
    d["sensor"]["film"]["width"], d["sensor"]["film"]["height"] = width, height
    if mesh is not None:
        d["shapes"][0]["filename"] = str(mesh)
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(d))
    return path


def torus_knot(triangles: int, p: int = 3, q: int = 2, R: float = 1.0, r: float = 0.42,
               tube: float = 0.17) -> tuple[np.ndarray, np.ndarray]:
    """tools/gen_meshes.py's rippled (3, 2) torus knot tube with `nu × nv × 2 ≈ triangles`
    (nu : nv = 3.25, as its 416 × 128), vectorised: (vertices float32 (V, 3), faces int32 (F, 3))."""
    quads = max(triangles // 2, 16)
    nv = max(4, round(math.sqrt(quads / 3.25)))
    nu = max(4, round(quads / nv))

    def curve(t):
        c = R + r * np.cos(q * t)
        return np.stack([c * np.cos(p * t), r * np.sin(q * t) * 1.6, c * np.sin(p * t)], axis=-1)

    t = 2 * np.pi * np.arange(nu) / nu
    c0, c1, cm = curve(t), curve(t + 1e-4), curve(t - 1e-4)
    tan = c1 - c0
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    acc = c1 - 2 * c0 + cm
    nrm = acc - np.sum(acc * tan, axis=1, keepdims=True) * tan
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
    bin_ = np.cross(tan, nrm)
    a = 2 * np.pi * np.arange(nv) / nv
    rad = tube * (1.0 + 0.08 * np.sin(9 * a[None, :] + 23 * t[:, None]))  # (nu, nv)
    ring = np.cos(a)[None, :, None] * nrm[:, None, :] + np.sin(a)[None, :, None] * bin_[:, None, :]
    verts = (c0[:, None, :] + rad[:, :, None] * ring).reshape(-1, 3).astype(np.float32)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    va = i * nv + j
    vb = ((i + 1) % nu) * nv + j
    vc = ((i + 1) % nu) * nv + (j + 1) % nv
    vd = i * nv + (j + 1) % nv
    faces = np.stack([np.stack([va, vb, vc], -1), np.stack([va, vc, vd], -1)], axis=2)
    return verts, faces.reshape(-1, 3).astype(np.int32)


def write_ply(path: Path, verts: np.ndarray, faces: np.ndarray):
    """Binary little-endian PLY, positions only, as tools/gen_meshes.py writes."""
    header = ("ply\nformat binary_little_endian 1.0\ncomment neumann tools/scaling.py\n"
              f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    rec = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    rec["n"], rec["v"] = 3, faces
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(verts.astype("<f4").tobytes())
        f.write(rec.tobytes())


def median_rows(rows: list[dict], key: str) -> list[dict]:
    """Per value of `key`, the median of every numeric field over the repeats (each field on its
    own), its minimum as `<field>_min` (the run least disturbed by other work on the machine),
    and the runs themselves as `runs`."""
    out = []
    for k in sorted({r[key] for r in rows}):
        rs = [r for r in rows if r[key] == k]
        m = dict(rs[0])
        for f in FIELDS[6:]:
            m[f] = statistics.median(r[f] for r in rs)
            m[f + "_min"] = min(r[f] for r in rs)
        m["runs"] = rs
        out.append(m)
    return out


def fit_exponent(xs, ys) -> float | None:
    """Least-squares slope of log y against log x (None with fewer than two points)."""
    if len(xs) < 2:
        return None
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def fitted(points: list[dict], size, field: str = "render_s", at_least: float = FIT_FROM) -> str:
    """The log–log exponent of `field` against `size`, of the medians and of the minima."""
    big = [m for m in points if size(m) >= at_least]
    xs = [size(m) for m in big]
    e, e_min = fit_exponent(xs, [m[field] for m in big]), fit_exponent(xs, [m[field + "_min"] for m in big])
    return "—" if e is None else f"{e:.2f} (medians), {e_min:.2f} (minima)"


def chart_render(path: Path, pix: list[dict], spp: list[dict]):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [(pix, lambda m: m["width"] * m["height"], f"pixels ({pix and pix[0]['spp']} spp)",
               "render time against pixels"),
              (spp, lambda m: m["spp"], f"samples per pixel ({spp and spp[0]['width']}²)",
               "render time against spp")]
    panels = [p for p in panels if p[0]]
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), squeeze=False)
    for ax, (pts, x, xlabel, title) in zip(axes[0], panels):
        xs = [x(m) for m in pts]
        for f, style, label in [("wall_s", "-s", "whole process (wall), median"),
                                ("render_s", "-o", "render (neumann), median")]:
            ax.loglog(xs, [m[f] for m in pts], style, ms=4, label=label)
        ax.loglog(xs, [m["render_s_min"] for m in pts], "--", color="C1", lw=1, label="render, minimum")
        ax.scatter([x(r) for m in pts for r in m["runs"]], [r["render_s"] for m in pts for r in m["runs"]],
                   s=10, color="C1", alpha=0.35, label="render, each run")
        x1, y1 = xs[-1], pts[-1]["render_s"]
        ax.loglog(xs, [y1 * v / x1 for v in xs], ":", color="grey", label="linear (through the largest)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("seconds")
        ax.set_title(f"cornell_box: {title}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def chart_mesh(path: Path, mesh: list[dict]):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    xs = [m["triangles"] for m in mesh]
    fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=(14, 4))
    a0.loglog(xs, [m["bvh_build_s"] for m in mesh], "-o", ms=4, label="BVH build, median")
    a0.scatter([r["triangles"] for m in mesh for r in m["runs"]], [r["bvh_build_s"] for m in mesh for r in m["runs"]],
               s=10, color="C0", alpha=0.35, label="BVH build, each run")
    a0.loglog(xs, [m["load_s"] for m in mesh], "-s", ms=4, label="scene load (PLY read + build), median")
    ref = mesh[-1]["bvh_build_s"]
    a0.loglog(xs, [ref * v / xs[-1] for v in xs], ":", color="grey", label="linear")
    a0.set_ylabel("seconds")
    a0.set_title("build time against triangles")
    a1.loglog(xs, [m["peak_rss_mib"] for m in mesh], "-o", ms=4, label="peak RSS")
    top = mesh[-1]["peak_rss_mib"]
    a1.loglog(xs, [top * v / xs[-1] for v in xs], ":", color="grey", label="linear")
    a1.set_ylabel("MiB")
    a1.set_title("peak memory against triangles")
    a2.semilogx(xs, [m["m_rays_per_s"] for m in mesh], "-o", ms=4, label="trace rate, median")
    a2.scatter([r["triangles"] for m in mesh for r in m["runs"]], [r["m_rays_per_s"] for m in mesh for r in m["runs"]],
               s=10, color="C0", alpha=0.35, label="each run")
    a2.set_ylabel("M rays/s")
    a2.set_ylim(bottom=0)
    a2.set_title(f"trace rate against triangles ({mesh[0]['width']}×{mesh[0]['height']}, "
                 f"{mesh[0]['spp']} spp)")
    for ax in (a0, a1, a2):
        ax.set_xlabel("triangles")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)



def render_row(m: dict, first: str) -> str:
    """A row of the pixels or spp table: `first`, paths, times and rates (ends with "|")."""
    return (f"| {first} | {m['width'] * m['height'] * m['spp']:,} | {m['wall_s']:.3f} | "
            f"{m['render_s']:.3f} | {m['render_s_min']:.3f} | {m['m_paths_per_s']:.2f} | "
            f"{m['m_rays_per_s']:.2f} |")

def write_md(out: Path, pix, spp, mesh, a, started: str, loads: list[tuple]):
    load = "; ".join(f"{w} {l[0]:.2f}, {l[1]:.2f}, {l[2]:.2f}" for w, l in loads)
    runs = f"{a.repeats} runs" if a.repeats != 1 else "1 run"
    lines = ["## Scaling", "",
             f"Written by `tools/scaling.py`{' --quick' if a.quick else ''} on {started}, commit "
             f"{git_commit()}, on {machine()}. Load average (1, 5, 15 min): {load}. Median of "
             f"{runs} per point (repeats as the outer loop, so drift spreads over every size), "
             "each a fresh `neumann render … --quiet --stats` process; the rules are in the "
             "script's docstring." + (f" **{a.note}**" if a.note else ""), ""]
    if pix or spp:
        lines += ["![render time against pixels and spp](scaling_render.png)", ""]
    if pix:
        lines += [f"**Pixels** (cornell_box, {pix[0]['spp']} spp). Fitted exponent of render time over the points "
                  f"from {FIT_FROM / 1e6:g} M paths: {fitted(pix, lambda m: m['width'] * m['height'] * m['spp'])}.", "",
                  "| pixels | paths | wall s | render s | render s, min | M paths/s | M rays/s | peak RSS MiB |",
                  "|---|---|---|---|---|---|---|---|"]
        for m in pix:
            lines.append(render_row(m, f"{m['width']}×{m['height']}") + f" {m['peak_rss_mib']:.0f} |")
        lines.append("")
    if spp:
        lines += [f"**Samples per pixel** (cornell_box, {spp[0]['width']}²). Fitted exponent from {FIT_FROM / 1e6:g} M "
                  f"paths: {fitted(spp, lambda m: m['width'] * m['height'] * m['spp'])}.", "",
                  "| spp | paths | wall s | render s | render s, min | M paths/s | M rays/s |",
                  "|---|---|---|---|---|---|---|"]
        for m in spp:
            lines.append(render_row(m, str(m["spp"])))
        lines.append("")
    if mesh:
        lines += ["![build time, memory and trace rate against triangles](scaling_mesh.png)", "",
                  f"**Triangles** (torus_knot with a procedural knot, {mesh[0]['width']}×{mesh[0]['height']}, "
                  f"{mesh[0]['spp']} spp). Peak RSS is the "
                  "whole process (film, scene, BVH, the PLY read); bytes/triangle is the RSS growth "
                  "from the previous size divided by the triangles added.", "",
                  "| triangles | primitives | scene load s | BVH build s | BVH build s, min | build ns/primitive (min) | peak RSS MiB | bytes/triangle | M rays/s | render s |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        prev = None
        for m in mesh:
            per = "—"
            if prev is not None and m["triangles"] > prev["triangles"]:
                per = f"{(m['peak_rss_mib'] - prev['peak_rss_mib']) * 2**20 / (m['triangles'] - prev['triangles']):.0f}"
            lines.append(f"| {m['triangles']:,} | {m['primitives']:,} | {m['load_s']:.3f} | {m['bvh_build_s']:.3f} | "
                         f"{m['bvh_build_s_min']:.3f} | {m['bvh_build_s_min'] / m['primitives'] * 1e9:.0f} | "
                         f"{m['peak_rss_mib']:.0f} | {per} | "
                         f"{m['m_rays_per_s']:.2f} | {m['render_s']:.2f} |")
            prev = m
        if len([m for m in mesh if m["primitives"] >= 50_000]) >= 2:
            e = fitted(mesh, lambda m: m["primitives"], "bvh_build_s", 50_000)
            lines += ["", f"Fitted exponent of BVH build time against primitives (from 50k): {e}."]
        lines.append("")
    (out / "scaling.md").write_text("\n".join(lines))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", choices=["pixels", "spp", "mesh"], help="studies to run (default: all)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per point (the median is kept)")
    ap.add_argument("--sizes", default="64,128,256,512,1024", help="square film sizes of the pixel study")
    ap.add_argument("--ladder", default="1,4,16,64,256", help="spp of the spp study")
    ap.add_argument("--tris", default="1e4,1e5,1e6,1e7", help="triangle counts of the mesh study")
    ap.add_argument("--out", type=Path, default=REPO / "validation" / "bench")
    ap.add_argument("--neumann", default=str(REPO / "target" / "release" / "neumann"))
    ap.add_argument("--quick", action="store_true", help="tiny sizes, 1 run each, temp output dir")
    ap.add_argument("--note", default="", help="a sentence for scaling.md on the conditions (e.g. a shared machine)")
    a = ap.parse_args(argv)
    pix_spp, spp_res, mesh_res, mesh_spp = 16, 256, (320, 240), 4
    if a.quick:
        a.sizes, a.ladder, a.tris, a.repeats = "16,32", "1,2", "2e3,2e4", 1
        pix_spp, spp_res, mesh_res, mesh_spp = 1, 16, (32, 24), 1
        a.out = Path(tempfile.mkdtemp(prefix="neumann_scaling_quick_"))
    if not Path(a.neumann).exists():
        raise SystemExit(f"scaling: {a.neumann} not found (cargo build --release)")
    studies = a.only or ["pixels", "spp", "mesh"]
    a.out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="neumann_scaling_"))
    started = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    load = os.getloadavg()
    cornell = REPO / "scenes" / "cornell_box.json"
    rows: list[dict] = []

    def point(study, scene, w, h, spp, tris, rep):
        r = run_neumann(a.neumann, scene, spp, tmp)
        row = dict(study=study, width=w, height=h, spp=spp, triangles=tris, repeat=rep, **r)
        rows.append(row)
        print(f"scaling: {study} {w}×{h} {spp} spp {tris or ''} #{rep}: wall {r['wall_s']:.2f} s, "
              f"render {r['render_s']:.2f} s, build {r['bvh_build_s']:.3f} s, "
              f"{r['peak_rss_mib']:.0f} MiB, {r['m_rays_per_s']:.2f} M rays/s", flush=True)

    # Repeats are the outer loop, so that machine drift spreads over every size alike.
    if "pixels" in studies:
        sizes = [int(s) for s in a.sizes.split(",")]
        scenes = {s: scene_with(cornell, tmp, f"cornell_{s}", s, s) for s in sizes}
        for rep in range(a.repeats):
            for s in sizes:
                point("pixels", scenes[s], s, s, pix_spp, 0, rep)
    if "spp" in studies:
        scene = scene_with(cornell, tmp, f"cornell_{spp_res}", spp_res, spp_res)
        for rep in range(a.repeats):
            for spp in [int(s) for s in a.ladder.split(",")]:
                point("spp", scene, spp_res, spp_res, spp, 0, rep)
    if "mesh" in studies:
        knot = REPO / "scenes" / "torus_knot.json"
        for n in [int(float(t)) for t in a.tris.split(",")]:
            t0 = time.perf_counter()
            verts, faces = torus_knot(n)
            ply = tmp / "knot.ply"
            write_ply(ply, verts, faces)
            tris = len(faces)
            del verts, faces
            print(f"scaling: mesh of {tris:,} triangles written in {time.perf_counter() - t0:.1f} s "
                  f"({ply.stat().st_size / 2**20:.0f} MiB)", flush=True)
            scene = scene_with(knot, tmp, f"knot_{tris}", *mesh_res, mesh=ply)
            for rep in range(a.repeats):
                point("mesh", scene, *mesh_res, mesh_spp, tris, rep)
            ply.unlink()

    with open(a.out / "scaling.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    by = lambda s: [r for r in rows if r["study"] == s]
    pix = median_rows(by("pixels"), "width")
    spp = median_rows(by("spp"), "spp")
    mesh = median_rows(by("mesh"), "triangles")
    if pix or spp:
        chart_render(a.out / "scaling_render.png", pix, spp)
    if mesh:
        chart_mesh(a.out / "scaling_mesh.png", mesh)
    write_md(a.out, pix, spp, mesh, a, started, [("at the start", load), ("at the end", os.getloadavg())])
    print(f"scaling: wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
