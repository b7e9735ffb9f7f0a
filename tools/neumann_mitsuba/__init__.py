"""Mitsuba 3 references for neumann: scene conversion (`convert`), rendering (`render`), CLI (`cli`).

Entry point: tools/mitsuba_reference.py. Methods: validation/README.md.
"""

TOOL_VERSION = "1.2.0"  # 1.2: maps `neumann scene --canonical`
MITSUBA_VERSION = "3.9.1"
