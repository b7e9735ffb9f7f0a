"""Mitsuba 3 references for neumann: scene conversion (`convert`), rendering (`render`), CLI (`cli`).

Entry point: tools/mitsuba_reference.py. Methods: validation/README.md.
"""

TOOL_VERSION = "1.3.0"  # 1.2: maps `neumann scene --canonical`; 1.3: moving scenes (shutter instants)
MITSUBA_VERSION = "3.9.1"
