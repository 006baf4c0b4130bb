"""BRTDfunc (Radiance's rt/m_brdf.c) against real rpict, on Warp's CPU device.

A room with a BRTDfunc cylinder (radiance-test's gymbal.rad material: specular reflection and transmission
that depend on Rdot and RdotP) and a BRTDfunc screen whose expressions read CrP and NzP, with a lamp and a
red ball behind it, so that the picture holds the mirror reflection, the transmitted view, the diffuse
reflection of both sides, the diffuse transmission of direct light and shadow rays through the screen (its
transmission expressions).  Compared per pixel with radcompare's tolerances at -ab 0, with -i (raytirrad
passes a BRTDfunc whose transmission is not "0"), and by mean at -ab 1 (ambient from both sides)."""

from __future__ import annotations

import pytest

import radcompare
from radiance_tools import rpict_and_ours, run
from rpict_gpu.cli import run as rpict_gpu

SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
bright sphere back_lamp 0 0 4 5.3 4.2 1.4 .12
void plastic red 0 0 5 .7 .1 .1 0 0
red sphere redball 0 0 4 5.2 5 .5 .4
void BRTDfunc brtd_mat
10
	.1 .1 .1+if(Rdot-.8,0,.7)
	.1+if(RdotP-.8,.7,0) .1 .1
	0 0 0
	.
0
9 .3 .3 .3 .3 .1 .1 .25 .25 .25
void BRTDfunc coated
10 .08*CrP .08 .08+.1*NzP .5*abs(Rdot) .6 .6 0 0 0 .
0
9 .02 .03 .04 .02 .02 .02 .1 .1 .1
brtd_mat cylinder cyl 0 0 7 2 3.5 0 2 3.5 1.5 .5
coated polygon screen 0 0 12 4.5 2 0  4.5 2 2.5  4.5 4.5 2.5  4.5 4.5 0
"""

VIEW = ["-vp", "3", ".3", "1.6", "-vd", ".3", "1", "-.3", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("brdf")
    (d / "room.rad").write_text(SCENE)
    (d / "room.oct").write_bytes(run(["oconv", "-f", "room.rad"], cwd=d))
    return d


@pytest.mark.parametrize("extra", [[], ["-i"]], ids=["picture", "irradiance"])
def test_brtdfunc_matches_rpict(room, extra):
    radcompare.assert_matches(*rpict_and_ours(COMMON + VIEW + ["-x", "60", "-y", "60", *extra], "room.oct", room))


def test_brtdfunc_ambient_from_both_sides_matches_rpict(room):
    args = COMMON + VIEW + ["-x", "32", "-y", "32", "-ab", "1", "-aa", "0", "-ad", "128", "-as", "0"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room), mean_tol=0.03, per_pixel=False)


def test_brtdfunc_directional_functions_are_named(tmp_path, capsys):
    (tmp_path / "s.rad").write_text("void light l 0 0 3 9 9 9\nl sphere b 0 0 4 0 0 3 .2\n"
                                    "void BRTDfunc d 10 0 0 0 0 0 0 f f f . 0 9 .5 .5 .5 .5 .5 .5 0 0 0\n"
                                    "d polygon p 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    assert rpict_gpu(["-x", "8", "-y", "8", "-vp", "0", "0", "2", "-vd", "0", "0", "-1", "-vu", "0", "1", "0",
                      "-o", str(tmp_path / "o.hdr"), str(tmp_path / "s.oct")]) == 0
    err = capsys.readouterr().err
    assert err.count('BRTDfunc "d": its directional functions (f f f) are not yet evaluated') == 1
