#!/usr/bin/env python3
"""Bad-input sweep through the whole renderer: every value of every committed scene replaced by
edge cases, every key dropped, every object written as the array of its values, and each
variant *rendered* (1 spp, a 12×8 film, one thread), not only loaded.

`cargo test --test fuzz` mutates the bytes of the scene files and checks the loader; this sweep
checks what a well-formed but wrong scene does to the rest of the program (the builder, the
BVH, the integrator, the film and the EXR writer). Standard library only; after
`cargo build --release`:

    python3 tools/scene_sweep.py                     # every scene in scenes/ and scenes/stress/
    python3 tools/scene_sweep.py --scenes cornell_box,metals --jobs 2

A variant passes when the render exits 0, or exits 2 with one line on stderr that names the
scene file (the JSON path is the message's business; `tests/bad_input.rs` checks it class by
class). Anything else — a panic, an abort, a signal, a hang over 60 s, a second line — is
printed with the JSON path and the value, and the sweep exits 1. An object written as an array
must be refused: its acceptance counts as a failure too.

Replacements of each leaf and object: 0, −1, 1e-30, 1e30, 3.5e38, −0.0, 1e-45, 2^31, 2^53,
0.5, "x", null, [], {}, true, [1e30, 1e30, 1e30], [0, 0, 0], the key removed. Within an array
of numbers only the first element is replaced (the rest behave alike). Temporary scenes are
written beside the original (so relative mesh paths resolve) as `.sweep_*.json` and removed.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import copy
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VALUES = [0, -1, 1e-30, 1e30, 3.5e38, -0.0, 1e-45, 2**31, 2**53, 0.5, "x", None, [], {}, True,
          [1e30, 1e30, 1e30], [0, 0, 0]]
DROP = object()
AS_ARRAY = object()


def nodes(o, path=()):
    """Every (path, value) below `o`, depth first."""
    items = o.items() if isinstance(o, dict) else enumerate(o) if isinstance(o, list) else []
    for k, v in items:
        yield path + (k,), v
        yield from nodes(v, path + (k,))


def parent(doc, path):
    for p in path[:-1]:
        doc = doc[p]
    return doc


def variants(doc):
    """(path, label, mutated document) for every mutation of `doc`."""
    yield (), "as array", list(doc.values())
    for path, v in list(nodes(doc)):
        par = parent(doc, path)
        if isinstance(path[-1], int) and path[-1] > 0 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in par):
            continue
        if path[-2:-1] == ("film",) and path[-1] in ("width", "height"):
            cands = [0, -1, 2**31, 1e9, 0.5, "x"]  # not 2^53 pixels: a size error, tested apart
        else:
            cands = VALUES + [DROP]
        if isinstance(v, dict):
            cands = cands + [AS_ARRAY]
        for c in cands:
            m = copy.deepcopy(doc)
            target = parent(m, path)
            if c is DROP:
                if isinstance(target, list):
                    continue
                del target[path[-1]]
                label = "removed"
            elif c is AS_ARRAY:
                target[path[-1]] = list(target[path[-1]].values())
                label = "as array"
            else:
                target[path[-1]] = c
                label = repr(c)
            yield path, label, m


def shrink(doc):
    film = doc.setdefault("sensor", {}).setdefault("film", {})
    if isinstance(film, dict):
        film["width"], film["height"] = 12, 8


def run(args):
    binary, scene_dir, stem, i, path, label, doc = args
    fd, fn = tempfile.mkstemp(prefix=f".sweep_{stem}_{i}_", suffix=".json", dir=scene_dir)
    out = fn[:-5] + ".exr"
    with os.fdopen(fd, "w") as fh:
        json.dump(doc, fh)
    try:
        p = subprocess.run([binary, "render", fn, "--spp", "1", "--threads", "1", "-q",
                            "-o", out], capture_output=True, text=True, timeout=60)
        code, err = p.returncode, p.stderr.strip()
    except subprocess.TimeoutExpired:
        code, err = "timeout", ""
    finally:
        for f in (fn, out):
            if os.path.exists(f):
                os.remove(f)
    lines = err.splitlines()
    if code == 0:
        ok = label != "as array"
    else:
        ok = code == 2 and len(lines) == 1 and os.path.basename(fn) in lines[0]
    return ok, stem, path, label, code, err[:300]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--neumann", default=os.path.join(ROOT, "target", "release", "neumann"))
    ap.add_argument("--scenes", help="comma-separated scene names (default: all)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    files = []
    for d in ("scenes", os.path.join("scenes", "stress")):
        full = os.path.join(ROOT, d)
        files += sorted(os.path.join(full, f) for f in os.listdir(full) if f.endswith(".json"))
    only = set(a.scenes.split(",")) if a.scenes else None
    jobs = []
    for f in files:
        stem = os.path.basename(f)[:-5]
        if only and stem not in only:
            continue
        doc = json.load(open(f))
        shrink(doc)
        for i, (path, label, m) in enumerate(variants(doc)):
            jobs.append((a.neumann, os.path.dirname(f), stem, i, path, label, m))
    print(f"{len(jobs)} variants of {len(set(j[2] for j in jobs))} scenes", flush=True)
    counts, bad = {}, 0
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for ok, stem, path, label, code, err in ex.map(run, jobs, chunksize=8):
            counts[code] = counts.get(code, 0) + 1
            if not ok:
                bad += 1
                print(f"FAIL {stem}: {'.'.join(map(str, path)) or '(whole scene)'} = {label}: "
                      f"exit {code}: {err}", flush=True)
    print("exit codes:", ", ".join(f"{k}: {v}" for k, v in sorted(counts.items(), key=str)))
    print(f"{bad} failures")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
