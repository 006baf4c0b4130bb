"""The README's commands do what it says (CI runs its test command; this
runs its render and census commands on the bundled example)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from radiance_tools import run
from radparse.octree import read_octree
from rpict_gpu.picture import read_picture

ROOT = Path(__file__).resolve().parents[1]


def _commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return [c.strip() for c in re.findall(r"```\n(.*?)\n```", text, re.S)]


def test_readme_render_command(tmp_path):
    cmd = next(c for c in _commands() if "pip install" in c and "rpict-gpu" in c)
    render = cmd.split("&&")[-1].strip()                 # after the install steps
    assert render.startswith(".venv/bin/rpict-gpu") and render.endswith("> room.hdr")
    args = render.split()[1:-2]
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", *args], cwd=ROOT, capture_output=True)
    assert p.returncode == 0, p.stderr.decode()
    pic = read_picture(p.stdout)
    assert pic.pixels.shape[1] == 256 and np.isfinite(pic.pixels).all() and pic.pixels.mean() > 0


def test_readme_test_command_is_ci():
    cmd = next(c for c in _commands() if "'.[test]'" in c)
    ci = (ROOT / ".ci" / "run").read_text()
    assert cmd in ci


def test_census_against_oconv(tmp_path):
    """census: object counts as in the frozen octree real oconv writes, the
    cube getinfo -d prints, and the triangles of the polygons."""
    rad = ROOT / "examples" / "room.rad"
    frozen = tmp_path / "f.oct"
    frozen.write_bytes(run(["oconv", "-f", str(rad)]))
    p = subprocess.run([sys.executable, "-m", "radparse", "census", "--json", str(rad)], capture_output=True)
    assert p.returncode == 0, p.stderr.decode()
    got = json.loads(p.stdout)
    theirs = read_octree(str(frozen)).scene
    assert got["objects"] == theirs.counts()
    cube = run(["getinfo", "-d", str(frozen)]).decode().split(":")[1].split()
    np.testing.assert_allclose(got["cube"], [float(c) for c in cube], rtol=1e-9)
    quads = sum(1 for i in range(len(theirs)) if theirs.type_name(i) == "polygon")
    assert got["triangles"] == 2 * quads          # the example's polygons are all quadrilaterals
    # the same numbers from the octree itself, and a clear error for bad input
    p2 = subprocess.run([sys.executable, "-m", "radparse", "census", "--json", str(frozen)], capture_output=True)
    assert json.loads(p2.stdout)["objects"] == got["objects"]
    bad = subprocess.run([sys.executable, "-m", "radparse", "census", "nosuch.rad"], capture_output=True)
    assert bad.returncode == 1 and bad.stderr.decode().startswith("radparse: fatal - ")


def test_every_package_is_installed():
    """pyproject's package list finds every package of the tree, subpackages too (a non-editable
    install would otherwise leave rpict_gpu.ambient out)."""
    import pytest
    tomllib = pytest.importorskip("tomllib")            # Python 3.11 and later
    find_packages = pytest.importorskip("setuptools").find_packages
    root = Path(__file__).resolve().parents[1]
    conf = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    found = set(find_packages(str(root), include=conf["include"]))
    have = {str(p.parent.relative_to(root)).replace("/", ".") for p in root.glob("r*/**/__init__.py")}
    assert have and have <= found
