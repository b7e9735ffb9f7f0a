"""Mitsuba 3 references for neumann: scene conversion (`convert`), rendering (`render`), CLI (`cli`).

Entry point: tools/mitsuba_reference.py. Methods: validation/README.md.
"""

TOOL_VERSION = "1.1.0"
MITSUBA_VERSION = "3.9.1"
