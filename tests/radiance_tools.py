"""Where the real Radiance (the pyradiance wheel's binaries) is, for tests.

The real Radiance is the oracle: tests run its programs and compare.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pyradiance

PKG = Path(pyradiance.__file__).resolve().parent
BIN = PKG / "bin"
LIB = PKG / "lib"
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenes"))
from standins import scene_tree  # noqa: E402

SCENES = scene_tree()            # the repository's scenes/, with its large binaries made by the real tools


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


def rpict_picture(args, octree, cwd=None, raypath=None):
    """Real rpict's picture (pixels) of ``octree`` with ``args`` and -dt 0: the expectation rpict-gpu
    computes (it traces every shadow ray)."""
    from rpict_gpu.picture import read_picture
    return read_picture(run(["rpict", *args, "-dt", "0", str(octree)], cwd=cwd, raypath=raypath)).pixels


def our_picture(args, octree, out_dir, cwd=None):
    """rpict-gpu's picture (pixels) of ``octree`` with ``args``, written to a new file in ``out_dir``; run in
    ``cwd`` (None: the test process's folder), with RAYPATH as the test process has it."""
    from rpict_gpu.cli import run as rpict_gpu
    from rpict_gpu.picture import read_picture
    out = Path(out_dir) / f"ours{len(list(Path(out_dir).glob('ours*.hdr')))}.hdr"
    here = os.getcwd()
    os.chdir(cwd or here)
    try:
        assert rpict_gpu([*args, "-o", str(out), str(octree)]) == 0
    finally:
        os.chdir(here)
    return read_picture(out).pixels


def rpict_and_ours(args, octree, cwd, raypath=None, ours_only=()):
    """(rpict-gpu's picture, real rpict's) of ``octree`` with the same ``args``, both run in ``cwd``;
    ``ours_only``: options for rpict-gpu alone (-w-, its own -ac)."""
    theirs = rpict_picture(args, octree, cwd, raypath)
    return our_picture([*ours_only, *args], octree, cwd, cwd), theirs
