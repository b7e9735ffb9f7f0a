"""A scene as neumann reads it: `neumann scene --canonical`, and the errors of the converter.

neumann parses and checks the scene (every rule of src/scene/desc/ and src/scene/build/) and
prints its canonical form: every default filled in, presets, spectrum references and `to_world`
chains resolved (scenes/README.md, "The canonical form"). The converter maps that form to
Mitsuba, so it never re-implements neumann's defaults or checks; a scene neumann refuses stops
the tool with neumann's own message, naming the file and the JSON path.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


class ConvertError(Exception):
    """A scene that cannot be read, or a field Mitsuba cannot render. `path` is the JSON path."""

    def __init__(self, path: str, msg: str):
        super().__init__(f"{path}: {msg}" if path else msg)
        self.path = path
        self.msg = msg


def binary_candidates(binary: str | None = None, repo: Path = REPO):
    """The neumann binaries to try: `binary`, else $NEUMANN_BIN, else the newest of
    target/release and target/debug (a stale release build must not shadow a fresh debug one),
    else `neumann` on PATH."""
    if binary:
        yield binary
        return
    env = os.environ.get("NEUMANN_BIN")
    if env:
        yield env
        return
    built = [p for p in (repo / "target" / "release" / "neumann", repo / "target" / "debug" / "neumann")
             if p.exists()]
    for p in sorted(built, key=lambda p: p.stat().st_mtime, reverse=True):
        yield str(p)
    w = shutil.which("neumann")
    if w:
        yield w


# "neumann: FILE: PATH: MESSAGE" or "neumann: FILE: MESSAGE"; a JSON path has no spaces.
_PATH = re.compile(r"(?P<path>[^\s:`]+): (?P<msg>.*)", re.S)


def error_from_neumann(stderr: str, file: Path) -> ConvertError:
    """neumann's one-line scene error as a ConvertError with its JSON path."""
    line = stderr.strip().splitlines()[-1] if stderr.strip() else "no message"
    line = line.removeprefix("neumann: ")
    for prefix in (f"{file}: ", f"{file.name}: "):
        if line.startswith(prefix):
            line = line[len(prefix):]
            break
    m = _PATH.fullmatch(line)
    if m and (m["path"][0].isalpha() or m["path"][0] == "_"):
        return ConvertError(m["path"], m["msg"])
    return ConvertError("", line)


class Canonical:
    """Runs `neumann scene --canonical` with the first binary that has the subcommand."""

    def __init__(self, binary: str | None = None, repo: Path = REPO):
        self._candidates = list(binary_candidates(binary, repo))
        self.exe: str | None = None

    def read(self, scene: Path, at_time: float | None = None) -> dict:
        """The canonical form of the scene file `scene`; ConvertError if neumann refuses it.
        With `at_time`, the static scene at that time (`--at-time`: keys interpolated by
        neumann, what the self-test checks the tool's own interpolation against)."""
        reasons = []
        extra = [] if at_time is None else [f"--at-time={at_time!r}"]
        for exe in ([self.exe] if self.exe else self._candidates):
            try:
                r = subprocess.run([exe, "scene", "--canonical", *extra, str(scene)],
                                   capture_output=True, text=True, timeout=300)
            except (OSError, subprocess.SubprocessError) as e:
                reasons.append(f"`{exe}` failed: {str(e)[:120]}")
                continue
            if r.returncode == 0:
                self.exe = exe
                return json.loads(r.stdout)
            if "unrecognized subcommand" in r.stderr:
                reasons.append(f"`{exe}` has no `scene --canonical` (an old build?)")
                continue
            self.exe = exe
            raise error_from_neumann(r.stderr, scene)
        raise ConvertError("", "cannot read the scene through `neumann scene --canonical`: "
                               + ("; ".join(reasons) or "no neumann binary found (build it with "
                                  "`cargo build --release`, or pass --neumann BIN)"))
