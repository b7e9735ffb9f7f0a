"""Command line of tools/mitsuba_reference.py."""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from . import MITSUBA_VERSION, TOOL_VERSION
from .canonical import REPO, ConvertError

SPECTRAL_VARIANTS = ["scalar_spectral", "llvm_ad_spectral"]
# Where Debian's libllvm19 puts LLVM (tools/setup_llvm.sh installs it).
DEFAULT_LIBLLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"


def resolve_variant(requested: str) -> tuple[str, list[str]]:
    """`auto` picks llvm_ad_spectral when libLLVM 19 is available, else scalar_spectral.

    References should come from llvm_ad_spectral: Mitsuba's scalar renderer seeds each pixel's
    PCG32 with consecutive integers as the initial state on one shared stream, so neighbouring
    pixels and consecutive passes of a pixel draw statistically dependent numbers, and the
    variance estimated from the passes is wrong (validation/README.md, "Mitsuba's scalar RNG";
    tools/check_mitsuba_rng.py). The vectorised variants scramble seed and index with TEA."""
    notes = []
    if requested != "scalar_spectral" and not os.environ.get("DRJIT_LIBLLVM_PATH") \
            and os.path.exists(DEFAULT_LIBLLVM):
        os.environ["DRJIT_LIBLLVM_PATH"] = DEFAULT_LIBLLVM
    if requested == "auto":
        requested = "llvm_ad_spectral" if os.environ.get("DRJIT_LIBLLVM_PATH") else "scalar_spectral"
    if requested == "scalar_spectral":
        notes.append("scalar_spectral: Mitsuba seeds pixel RNGs with consecutive PCG32 states, so "
                     "pixels and passes are correlated and the variance of the mean is unreliable; "
                     "use llvm_ad_spectral for references (tools/setup_llvm.sh)")
    return requested, notes


def parse_args(argv):
    ap = argparse.ArgumentParser(
        prog="mitsuba_reference.py",
        description="Convert neumann JSON scenes to Mitsuba 3 and render reference images "
                    "(mean + variance of the mean, linear sRGB EXR). See validation/README.md.")
    ap.add_argument("scenes", nargs="*", help="scene files (neumann JSON)")
    ap.add_argument("--all", action="store_true",
                    help="every scenes/*.json and scenes/*/*.json (e.g. scenes/stress/)")
    ap.add_argument("--spp", type=int, default=1024,
                    help="samples per pixel in total over all passes (and bands) (default 1024)")
    ap.add_argument("--passes", type=int, default=None,
                    help="independent passes, for the variance (default 16; 8 per band for static "
                         "band sums, whose variance also sums over the bands)")
    ap.add_argument("--quick", action="store_true",
                    help="CI check: convert, load, render 2 passes x 1 spp (4 bands) into a temp dir")
    ap.add_argument("--check", action="store_true", help="convert and load only, no render")
    ap.add_argument("--dump", action="store_true", help="print the Mitsuba dict of each scene")
    ap.add_argument("--variant", default="auto", choices=["auto"] + SPECTRAL_VARIANTS,
                    help="Mitsuba variant: llvm_ad_spectral (needs libLLVM 19: tools/setup_llvm.sh, "
                         "or DRJIT_LIBLLVM_PATH) or scalar_spectral, whose pixel RNGs are correlated "
                         "(validation/README.md); auto (default): llvm_ad_spectral if libLLVM 19 is "
                         "found, else scalar_spectral with a warning")
    ap.add_argument("--threads", type=int, default=None, help="drjit thread count (default: all cores)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default validation/references; --quick: a temp dir); "
                         "a scene of a subdirectory of scenes/ (scenes/stress/x.json) is written "
                         "to the same subdirectory of it")
    ap.add_argument("--bands", type=int, default=None,
                    help="wavelength bands for dispersive scenes, equally spaced in IOR "
                         "(default 200; --quick 4); see validation/README.md")
    ap.add_argument("--band-method", choices=["srf", "emission"], default="srf",
                    help="restrict each band through the sensor response (default, less noise) "
                         "or through the emitters' spectra (same expectation)")
    ap.add_argument("--force-bands", action="store_true",
                    help="render as a band sum even without dispersion (to validate the method)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (passes use consecutive streams)")
    ap.add_argument("--instants", type=int, default=None,
                    help="moving scenes (a keyed to_world): shutter instants per pass, one jittered "
                         "in each of K equal strata (default: one per path per pixel of the pass, "
                         "spp/passes; --quick 2); see validation/README.md")
    ap.add_argument("--frame", type=int, default=None,
                    help="scenes with an `animation` block: the frame whose shutter is averaged "
                         "(default 0, with a warning); an error for other scenes")
    ap.add_argument("--neumann", default=None,
                    help="neumann binary that reads the scene (`neumann scene --canonical`; "
                         "default: $NEUMANN_BIN, the newer of target/release/neumann and "
                         "target/debug/neumann, PATH)")
    ap.add_argument("--selftest", action="store_true", help="run the converter's self-test and exit")
    ap.add_argument("--version", action="version",
                    version=f"mitsuba_reference {TOOL_VERSION} (Mitsuba {MITSUBA_VERSION})")
    a = ap.parse_args(argv)
    if a.quick:
        a.spp, a.passes = 2, 2
        if a.bands is None:
            a.bands = 4
        if a.instants is None:
            a.instants = 2
    if a.bands is None:
        a.bands = 200
    if a.passes is not None and a.passes < 2:
        ap.error("--passes must be >= 2 (the variance needs two passes)")
    if a.spp < 1 or a.bands < 1:
        ap.error("--spp and --bands must be >= 1")
    if a.instants is not None and a.instants < 1:
        ap.error("--instants must be >= 1")
    if a.frame is not None and a.frame < 0:
        ap.error("--frame must be >= 0")
    if not a.all and not a.scenes and not a.selftest:
        ap.error("give scene files or --all")
    return a


def setup_mitsuba(variant: str, threads: int | None):
    if variant.startswith("llvm") and not os.environ.get("DRJIT_LIBLLVM_PATH"):
        raise SystemExit("error: --variant llvm_ad_spectral needs DRJIT_LIBLLVM_PATH pointing at "
                         "libLLVM (19), e.g. /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")
    import drjit as dr
    import mitsuba as mi
    if mi.__version__ != MITSUBA_VERSION:
        raise SystemExit(f"error: Mitsuba {mi.__version__} found, the references need "
                         f"{MITSUBA_VERSION} (tools/setup_venv.sh)")
    mi.set_variant(variant)
    mi.set_log_level(mi.LogLevel.Warn)
    if threads:
        dr.set_thread_count(threads)
    return mi, dr


def _jsonable(x):
    if hasattr(x, "matrix"):
        import numpy as np
        return {"matrix": np.array(x.matrix).tolist()}
    return str(x)


def scene_subdir(f: Path) -> Path:
    """The subdirectory of scenes/ that holds `f` (`stress` for scenes/stress/x.json; empty for
    scenes/x.json and for files outside scenes/): its reference goes to the same subdirectory of
    the output directory, where neumann's validation looks for it (src/validation)."""
    try:
        rel = f.resolve().parent.relative_to((REPO / "scenes").resolve())
    except ValueError:
        return Path()
    return rel


def main(argv=None) -> int:
    a = parse_args(sys.argv[1:] if argv is None else argv)
    if a.selftest and a.variant == "auto":
        a.variant = "scalar_spectral"  # the self-test evaluates spectra pointwise, scalar-style
    a.variant, variant_notes = resolve_variant(a.variant)
    mi, dr = setup_mitsuba(a.variant, a.threads)
    if a.selftest:
        from .selftest import run
        return run(mi, a.variant)

    from dataclasses import replace

    from .convert import Converter
    from .motion import MovingScene
    from .render import plan, render_reference

    files = [Path(f) for f in a.scenes]
    if a.all:
        files += [Path(os.path.relpath(f)) for f in sorted(glob.glob(str(REPO / "scenes" / "*.json")))
                  + sorted(glob.glob(str(REPO / "scenes" / "*" / "*.json")))]
    if not files:
        print("error: no scenes found", file=sys.stderr)
        return 1

    conv = Converter(mi, a.neumann, REPO)
    tmp = None
    out = a.out
    if out is None:
        if a.quick:
            tmp = Path(tempfile.mkdtemp(prefix="mitsuba_quick_"))
            out = tmp
        else:
            out = REPO / "validation" / "references"
    failures = 0
    if not (a.dump or a.check):
        for n in variant_notes:
            print(f"warning: {n}", file=sys.stderr)
    try:
        for f in files:
            try:
                c = conv.convert_file(f)
            except ConvertError as e:
                print(f"error: {f}: {e}", file=sys.stderr)
                failures += 1
                continue
            for w in c.warnings:
                print(f"warning: {f}: {w}", file=sys.stderr)
            try:
                frame = a.frame
                if frame is None and c.animation():
                    frame = 0
                    if not (a.dump or a.check or a.quick):
                        print(f"warning: {f}: the scene is a sequence (`animation`); rendering "
                              "frame 0 (--frame F for another)", file=sys.stderr)
                shutter = c.shutter(frame)
                if a.dump or a.check:
                    jobs = plan(c, a.bands, a.band_method, a.force_bands)
                    for job in (jobs if a.check else jobs[:1]):
                        if c.animated():
                            # The scene at the shutter's opening; --check also moves it to the
                            # closing through Mitsuba's parameters, as a reference render does.
                            ctx = replace(job.ctx, time=shutter[0])
                            if a.check:
                                MovingScene(mi, c, job.ctx, shutter[0]).set_time(shutter[1])
                        else:
                            ctx = job.ctx
                        d = c.dict(ctx)
                        if a.dump:
                            label = job.label + (f", t = {shutter[0]:g}" if c.animated() else "")
                            print(f"# {f} ({label})")
                            print(json.dumps(d, indent=1, default=_jsonable))
                        if a.check:
                            mi.load_dict(d)
                    if a.check:
                        moving = f", moving: {len(c.moves)} keyed" if c.animated() else ""
                        print(f"{f}: ok ({len(jobs)} Mitsuba scene{'s' if len(jobs) > 1 else ''}{moving})")
                    continue
                t0 = time.perf_counter()
                banded = c.needs_bands() or a.force_bands
                # A band sum's variance sums the bands' (N*(P-1) degrees of freedom); a moving
                # one's comes from its P pass sums (P-1), as a plain scene's.
                passes = a.passes or (8 if banded and not c.animated() else 16)
                out_f = out / scene_subdir(f)
                meta = render_reference(c, mi, dr, spp=a.spp, passes=passes, n_bands=a.bands,
                                        band_method=a.band_method, force_bands=a.force_bands,
                                        seed=a.seed, variant=a.variant, out_dir=out_f,
                                        extra_warnings=variant_notes,
                                        instants_requested=a.instants, frame=frame)
                mo = meta["motion"]
                moving = (f" ({mo['instants_per_pass']} instants per pass of the shutter "
                          f"[{mo['shutter'][0]:g}, {mo['shutter'][1]:g}])") if mo else ""
                print(f"{f}: wrote {out_f / (c.name + '.exr')} (+ .var.exr, .json): "
                      f"{meta['spp']} spp, {meta['passes']} passes{moving}, render {meta['render_time_s']} s, "
                      f"{meta['paths_per_s']} paths/s, total {time.perf_counter() - t0:.1f} s")
            except ConvertError as e:
                print(f"error: {f}: {e}", file=sys.stderr)
                failures += 1
            except Exception as e:  # Mitsuba's own errors (load_dict, render)
                msg = " ".join(str(e).split())
                print(f"error: {f}: Mitsuba: {msg[:400]}", file=sys.stderr)
                failures += 1
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0
