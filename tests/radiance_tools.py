"""Where the real Radiance (the pyradiance wheel's binaries) is, for tests.

The real Radiance is the oracle: tests run its programs and compare.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pyradiance

PKG = Path(pyradiance.__file__).resolve().parent
BIN = PKG / "bin"
LIB = PKG / "lib"
SHARED = Path(__file__).resolve().parents[1].parent / "shared"
SCENES = SHARED / "scenes"


def env(raypath: list[str | os.PathLike] | None = None) -> dict:
    """The environment for running Radiance programs: BIN first on PATH,
    RAYPATH = the given folders, '.', and Radiance's library."""
    e = dict(os.environ)
    e["PATH"] = f"{BIN}{os.pathsep}{e.get('PATH', '')}"
    parts = [str(p) for p in (raypath or [])] + [".", str(LIB)]
    e["RAYPATH"] = os.pathsep.join(parts)
    return e


def run(cmd, cwd=None, input: bytes | None = None, raypath=None, check: bool = True) -> bytes:
    """Run a Radiance program (a list, or a string for the shell); return stdout."""
    shell = isinstance(cmd, str)
    if not shell and not os.path.isabs(str(cmd[0])):
        cmd = [str(BIN / cmd[0])] + [str(c) for c in cmd[1:]]
    proc = subprocess.run(cmd, cwd=cwd, input=input, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, env=env(raypath), shell=shell)
    if check and proc.returncode != 0:
        raise RuntimeError(f"{cmd!r} failed ({proc.returncode}): {proc.stderr.decode(errors='replace')}")
    return proc.stdout


def rpict_and_ours(args, octree, cwd, raypath=None):
    """(rpict-gpu's picture, real rpict's) of ``octree`` with the same ``args``, both run in ``cwd`` (rpict with
    -dt 0: the expectation rpict-gpu computes; rpict-gpu with RAYPATH as the test process has it)."""
    from rpict_gpu.cli import run as rpict_gpu
    from rpict_gpu.picture import read_picture
    cwd = Path(cwd)
    theirs = read_picture(run(["rpict", *args, "-dt", "0", str(octree)], cwd=cwd, raypath=raypath)).pixels
    out = cwd / f"ours{len(list(cwd.glob('ours*.hdr')))}.hdr"
    here = os.getcwd()
    os.chdir(cwd)
    try:
        assert rpict_gpu([*args, "-o", str(out), str(octree)]) == 0
    finally:
        os.chdir(here)
    return read_picture(out).pixels, theirs
