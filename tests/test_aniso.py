"""plastic2, metal2 and trans2 (Radiance's rt/aniso.c) against real rpict, on Warp's CPU device.

One room holds all three: a metal2 floor patch brushed along a constant direction, one brushed in circles (the
orientation from a function file, in world coordinates), a plastic2 ball whose orientation has a transform,
and a trans2 screen with a texture and a lamp behind it.  With -st 1 every specular part is below the
sampling threshold, so both renderers compute the same deterministic picture (diraniso's highlights and
transmission, no sampled rays): compared per pixel with radcompare's tolerances and by mean within 1%.  At
rpict's default -st the rough reflections and transmission are sampled (agaussamp); the means then agree
within the noise of a 96 x 96 picture (2%)."""

from __future__ import annotations

import pytest

import radcompare
from radiance_tools import rpict_and_ours, run
from rpict_gpu.cli import run as rpict_gpu
from rpict_gpu.picture import read_picture

BRUSHED_CAL = """{ brushed in circles about (cx, cy): the tangent }
cx = 3; cy = 3;
ux = -(Py - cy); uy = Px - cx; uz = 0;
"""

SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
bright sphere back_lamp 0 0 4 5.3 3.2 1.4 .12
void metal2 brushed 4 1 0 0 . 0 6 .8 .7 .5 .9 .05 .3
void metal2 circles 4 ux uy uz brushed.cal 0 6 .7 .7 .8 .8 .25 .04
void plastic2 satin 6 0 0 1 . -rx 40 0 6 .5 .2 .2 .3 .1 .35
void texfunc wavy 4 .15*sin(6*Pz) 0 0 .
0
0
wavy trans2 veil 4 0 1 0 . 0 8 .6 .7 .8 .2 .15 .05 .6 .4
brushed polygon floor_patch 0 0 12 .5 .5 .001  2.9 .5 .001  2.9 5.5 .001  .5 5.5 .001
circles polygon floor_patch2 0 0 12 3.1 .5 .001  5.5 .5 .001  5.5 5.5 .001  3.1 5.5 .001
satin sphere ball 0 0 4 2 3.5 .6 .6
veil polygon screen 0 0 12 4.5 2 0  4.5 2 2.5  4.5 4.5 2.5  4.5 4.5 0
"""

VIEW = ["-vp", "3", ".3", "1.6", "-vd", "0", "1", "-.3", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0"]


def brushed_room(tmp_path_factory, name: str, scene: str):
    """A folder with brushed.cal, ``scene`` as room.rad and its octree room.oct (real oconv)."""
    d = tmp_path_factory.mktemp(name)
    (d / "brushed.cal").write_text(BRUSHED_CAL)
    (d / "room.rad").write_text(scene)
    (d / "room.oct").write_bytes(run(["oconv", "room.rad"], cwd=d))
    return d


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return brushed_room(tmp_path_factory, "aniso", SCENE)


def _ours(args, room, monkeypatch):
    """rpict-gpu's picture alone, in the room's folder (its function file is found there)."""
    monkeypatch.chdir(room)
    out = room / "alone.hdr"
    assert rpict_gpu([*args, "-o", str(out), str(room / "room.oct")]) == 0
    return out


def test_anisotropic_highlights_and_transmission_match_rpict(room):
    radcompare.assert_matches(*rpict_and_ours(COMMON + VIEW + ["-x", "60", "-y", "60", "-st", "1"], "room.oct", room))


def test_sampled_anisotropic_reflection_matches_rpict_in_the_mean(room, monkeypatch):
    ours, theirs = rpict_and_ours(COMMON + VIEW + ["-x", "96", "-y", "96"], "room.oct", room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.02, per_pixel=False)
    # the reflections are there: the floor patches are brighter than with specular folded into ambient
    folded = read_picture(_ours(COMMON + VIEW + ["-x", "96", "-y", "96", "-st", "1"], room, monkeypatch)).pixels
    floor = slice(-ours.shape[0] // 4, None)      # the picture's bottom rows
    assert ours[floor].mean() > 1.05 * folded[floor].mean()


def test_orientation_along_the_normal_falls_back_and_bad_roughness_is_fatal(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.rad").write_text("void light bright 0 0 3 9 9 9\nbright sphere l 0 0 4 0 0 3 .2\n"
                                      "void metal2 m 4 0 0 1 . 0 6 .5 .5 .5 .9 0 .1\n"
                                      "m polygon p 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n")
    (tmp_path / "bad.oct").write_bytes(run(["oconv", "bad.rad"], cwd=tmp_path))
    assert rpict_gpu(["-x", "8", "-y", "8", "-vp", "0", "0", "2", "-vd", "0", "0", "-1", "-vu", "0", "1", "0",
                      "-o", str(tmp_path / "out.hdr"), "bad.oct"]) != 0
    err = capsys.readouterr().err
    assert 'metal2 "m": roughness too small' in err and "Traceback" not in err
    assert not (tmp_path / "out.hdr").exists()


OBJECT = """
void metal2 brushed 4 1 0 0 . 0 6 .8 .7 .5 .9 .05 .3
void metal2 circles 4 ux uy uz brushed.cal 0 6 .7 .7 .8 .8 .25 .04
brushed polygon p1 0 0 12 -1 -1 0  1 -1 0  1 1 0  -1 1 0
circles sphere s1 0 0 4 0 0 .5 .4
"""

PLACED = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void instance a 7 object.oct -rz 90 -t 1.6 3 .01
0
0
void instance b 9 object.oct -rz 30 -s 1.2 -t 4.4 3 .01
0
0
"""


def test_anisotropic_materials_inside_instances_match_rpict(tmp_path):
    """In an instance the orientation's expressions see the object's coordinates (setfunc), and the vector is
    not turned back by the placement (getacoords applies only the material's own transform): rotating the
    placement 90 degrees leaves a constant orientation along the world's x, as in rpict."""
    (tmp_path / "brushed.cal").write_text(BRUSHED_CAL)
    (tmp_path / "object.rad").write_text(OBJECT)
    (tmp_path / "object.oct").write_bytes(run(["oconv", "-f", "object.rad"], cwd=tmp_path))
    (tmp_path / "room.rad").write_text(PLACED)
    (tmp_path / "room.oct").write_bytes(run(["oconv", "room.rad"], cwd=tmp_path))
    radcompare.assert_matches(*rpict_and_ours(COMMON + VIEW + ["-x", "60", "-y", "60", "-st", "1"], "room.oct",
                                              tmp_path))
