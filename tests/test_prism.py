"""prism1 and prism2 (Radiance's rt/m_direct.c, materials/prism.py) against real rpict, on Warp's CPU device.

radiance-test's prism1.rif and prism2.rif room (its diorama walls, the opening in the end wall, the front cap, and
prism.cal's prismatic glazing in the opening), with a plain glow sky standing in for the photographed sunset (whose
picture radiance-test does not carry) and its sun: the opening's two halves hold prism1.rad's and prism2.rad's
materials, and a patch of prism with no direction lies on the floor.  The room is lit only by the sun's virtual
sources through the prisms (-dr 1, rpict's default): one per prism1, two per prism2 (its two redirections); views
through the prisms see them redirect view rays (the sky, the sun).  Per pixel at -ab 0 (deterministic: -ps 1
-pj 0), also with -i and with -dr 0 (no virtual sources: the prisms' kernel without relays); by mean at -ab 1;
and the "compute error" warning."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import radcompare
from radiance_tools import BIN, SCENES, env, rpict_and_ours, run

RT = SCENES / "radiance-test"
SKY = """
void glow sky_glow
0
0
4 3 3 3 0

sky_glow source west_sky
0
0
4 -1 0 0 180

void light sol_light
0
0
3 2.5e4 2.5e4 2.5e4

sol_light source bigsun
0
0
4 -9.338e-01 -3.5e-01 1e-03 1
"""
# prism1.rad's and prism2.rad's materials, each in half of the opening (x = -8.1, y 1..4, z 1..2)
WINDOWS = """
void prism1 prism1mat
7 coef1 dx1 dy1 dz1 prism.cal -rz 90
0
4 1.52 .2 .1 .2

void prism2 prism2mat
11 coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 prism.cal -rz 90
0
4 1.52 .2 .1 .2

prism1mat polygon prism1_window
0
0
12
	-8.1	1	1
	-8.1	2.5	1
	-8.1	2.5	2
	-8.1	1	2

prism2mat polygon prism2_window
0
0
12
	-8.1	2.5	1
	-8.1	4	1
	-8.1	4	2
	-8.1	2.5	2

void prism1 badprism
5 1 0 0 0 .
0
0

badprism polygon bad_patch
0
0
12
	-0.8	4.4	0.001
	-0.3	4.4	0.001
	-0.3	4.9	0.001
	-0.8	4.9	0.001
"""
FISH = ["-vf", str(RT / "fish.vf")]                     # away from the window: the room the prisms light
WINDOW = ["-vp", "-4", "3", "1.6", "-vd", "-1", "-0.3", "-0.2", "-vu", "0", "0", "1", "-vh", "40", "-vv", "40"]
COMMON = ["-ps", "1", "-pj", "0", "-x", "64", "-y", "64"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("prism")
    for f in ("basic.mat", "diorama_walls.rad", "rect_opening.rad", "front_cap.rad", "prism.cal"):
        shutil.copy(RT / f, d / f)
    (d / "sky.rad").write_text(SKY)
    (d / "windows.rad").write_text(WINDOWS)
    (d / "room.oct").write_bytes(run(["oconv", "-f", "basic.mat", "diorama_walls.rad", "rect_opening.rad",
                                      "front_cap.rad", "sky.rad", "windows.rad"], cwd=d))
    return d


@pytest.mark.parametrize("view,extra", [(FISH, []), (WINDOW, []), (FISH, ["-i"]), (WINDOW, ["-i"]),
                                        (WINDOW, ["-dr", "0"])],
                         ids=["room", "window", "irradiance", "irradiance-at-prisms", "no-virtual-sources"])
def test_prisms_match_rpict(room, view, extra):
    """Per pixel: radcompare's relative error RMS at most 0.02 and at most 2 of the 4096 pixels beyond 0.1 (an
    edge of the opening that float32 and double split differently; measured at 128 x 128: at most 1 of 16384).
    At -ab 0 the room away from the window is lit only by the sun's virtual sources (rpict -dr 0 renders it
    black), so the room's views test the relays."""
    ours, theirs = rpict_and_ours(COMMON + view + ["-ab", "0", *extra], "room.oct", room)
    assert radcompare.mean_radiance(theirs).max() > 0.0
    radcompare.assert_matches(ours, theirs, mean_tol=0.01, per_pixel=False)
    e = radcompare.errors(ours, theirs)
    assert float(np.sqrt(np.mean(e * e))) <= 0.02
    assert int((e > 0.1).sum()) <= 2


def test_prisms_ambient_matches_rpict(room):
    """-ab 1 (no cache): the mean within 3% (the noise of a 48 x 48 picture of -ad 128 hemispheres)."""
    args = ["-ps", "1", "-pj", "0", "-x", "48", "-y", "48", *FISH, "-ab", "1", "-aa", "0", "-ad", "128"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room), mean_tol=0.03, per_pixel=False)


def test_prism_compute_error(room, capsys):
    """The patch on the floor, a prism whose direction is zero: no ray (black there, as rpict), and rpict's
    objerror warning, once (rpict repeats it at every ray)."""
    args = COMMON + FISH + ["-ab", "0"]
    theirs = subprocess.run([str(BIN / "rpict"), *args, "room.oct"], cwd=room, env=env(), capture_output=True)
    warning = {line for line in theirs.stderr.decode().splitlines() if "warning" in line}
    assert len(warning) == 1 and "badprism" in warning.copy().pop(), warning
    ours, theirs = rpict_and_ours(args, "room.oct", room)
    err = capsys.readouterr().err
    assert err.count(warning.pop().replace("rpict:", "rpict-gpu:")) == 1, err
    e = radcompare.errors(ours, theirs)
    assert int((e > 0.1).sum()) <= 2
