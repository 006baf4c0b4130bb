"""WGMDfunc (Radiance's rt/m_wgmdf.c) against real rpict, on Warp's CPU device.

The programmable room's WGMDfunc objects (tests/programmable_room.py, after radiance-test's gymbal2.rad), seen
from their own side of the room: mirror and rough reflection, pure and rough transmission and diffuse
transmission, each component through its own modifier (checked patterns, a pyramid texture bumping a mirror,
"inherit" and void), mirror-Fresnel, the orientation vector, shadow rays through a tinted pane.  Per pixel at
-ab 0 with -st 1 (every rough component below the threshold: no sampled rays, deterministic renders), with -i
(raytirrad passes a WGMDfunc whose transmission is not "0") and -bv-; by mean at the default -st (sampled rough
reflection and transmission) and at -ab 1 (ambient from both sides, about each diffuse component's normal)."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import radcompare
from programmable_room import make_room
from radiance_tools import BIN, env, rpict_and_ours, run
from rpict_gpu.cli import run as rpict_gpu

VIEW = ["-vp", "4.9", "3.8", "1.5", "-vd", ".15", "-1", "-.2", "-vu", "0", "0", "1", "-vh", "60", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return make_room(tmp_path_factory.mktemp("wgmdf"))


@pytest.mark.parametrize("extra", [[], ["-i"], ["-bv-"]], ids=["picture", "irradiance", "backfaces-invisible"])
def test_wgmdf_matches_rpict(room, extra):
    """Per pixel: radcompare's relative error RMS at most 0.01 and at most 2 of the 4096 pixels beyond 0.1 (a
    texture's or a shadow's edge that float32 and double split differently)."""
    ours, theirs = rpict_and_ours(COMMON + VIEW + ["-x", "64", "-y", "64", "-st", "1", *extra], "room.oct", room)
    radcompare.assert_matches(ours, theirs)
    err = radcompare.errors(ours, theirs)
    assert np.sqrt((err ** 2).mean()) <= 0.01, f"rms {np.sqrt((err ** 2).mean()):.4f}"
    assert int((err > 0.1).sum()) <= 2, f"{int((err > 0.1).sum())} pixels beyond 0.1"


def test_wgmdf_sampled_specular_matches_rpict(room):
    """The rough reflection and transmission sampled (-st .15): the mean within 1%, and the mean of the
    sampled objects' pixels (the rough ball and pane) within 3%."""
    ours, theirs = rpict_and_ours(COMMON + VIEW + ["-x", "64", "-y", "64"], "room.oct", room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.01, per_pixel=False)
    flat, _ = rpict_and_ours(COMMON + VIEW + ["-x", "64", "-y", "64", "-st", "1"], "room.oct", room)
    sampled = radcompare.errors(ours, flat) > 0.05         # where sampling changed our picture
    assert sampled.sum() > 100
    a, b = ours[sampled].mean(axis=0), theirs[sampled].mean(axis=0)
    assert np.all(np.abs(a / b - 1.0) < 0.03), (a, b)


def test_wgmdf_ambient_from_both_sides_matches_rpict(room):
    args = COMMON + VIEW + ["-x", "32", "-y", "32", "-ab", "1", "-aa", "0", "-ad", "128", "-as", "0"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room), mean_tol=0.03, per_pixel=False)


def test_wgmdf_unknown_modifier(tmp_path, capsys, monkeypatch):
    """A component's modifier that is not defined: rpict stops where the component is used, and so do we, before
    any output; a specular coefficient that is the constant 0 needs no modifier."""
    (tmp_path / "s.rad").write_text("void light l 0 0 3 9 9 9\nl sphere b 0 0 4 0 0 3 .2\n"
                                    "void WGMDfunc w 13 nosuch .1 0 0 void 0 0 0 void 0 0 1 . 0 9 .5 .5 .5 0 0 0 0 0 0\n"
                                    "void WGMDfunc z 13 nosuch 0 0 0 void 0 0 0 void 0 0 1 . 0 9 .5 .5 .5 0 0 0 0 0 0\n"
                                    "w polygon p 0 0 12 -1 -1 0 0 -1 0 0 1 0 -1 1 0\n"
                                    "z polygon q 0 0 12 0 -1 0 1 -1 0 1 1 0 0 1 0\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-x", "8", "-y", "8", "-vp", "0", "0", "2", "-vd", "0", "0", "-1", "-vu", "0", "1", "0"]
    theirs = subprocess.run([str(BIN / "rpict"), *args, "s.oct"], cwd=tmp_path, env=env(), capture_output=True)
    assert theirs.returncode != 0 and b"unknown specular reflection modifier 'nosuch'" in theirs.stderr
    out = tmp_path / "o.hdr"
    monkeypatch.chdir(tmp_path)
    assert rpict_gpu([*args, "-o", str(out), "s.oct"]) != 0
    err = capsys.readouterr().err
    assert "unknown specular reflection modifier 'nosuch'" in err and 'WGMDfunc "w"' in err, err
    assert not out.exists()
    (tmp_path / "t.rad").write_text((tmp_path / "s.rad").read_text().replace("w polygon", "z polygon"))
    (tmp_path / "t.oct").write_bytes(run(["oconv", "-f", "t.rad"], cwd=tmp_path))
    assert rpict_gpu([*args, "-o", str(out), "t.oct"]) == 0
