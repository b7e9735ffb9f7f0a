#!/usr/bin/env python3
"""Mitsuba 3.9.1 reference renders for neumann's scenes.

    tools/setup_venv.sh                                   # once: tools/.venv
    tools/.venv/bin/python tools/mitsuba_reference.py scenes/cornell_box.json
    tools/.venv/bin/python tools/mitsuba_reference.py --all --quick    # CI: converter check
    tools/.venv/bin/python tools/mitsuba_reference.py --help

Reads a scene as neumann reads it (`neumann scene --canonical`: defaults, presets and transforms
resolved, the scene checked), converts it into a Mitsuba scene dict (every field maps, or the
tool stops naming the field), renders P independent passes and
writes validation/references/<scene>.exr (mean, linear sRGB), <scene>.var.exr (variance of the
mean) and <scene>.json (spp, passes, variant, versions, timings). Methods: validation/README.md.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from neumann_mitsuba.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
