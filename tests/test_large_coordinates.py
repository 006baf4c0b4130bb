"""Scenes that float32 must not change: surfaces far larger than the rest and rooms far from the origin,
each per pixel against real rpict (which computes in double) on Warp's CPU device (rpict_gpu/frame.py).

Real models put ground planes and sky boxes of 1e4 to 1e6 m around small rooms, and site models sit at
survey coordinates.  The scene: a 10 x 10 m floor under a 2 x 2 m light 3 m up, with either a 1 m strip
reaching to x = E 1 m above the floor (its shadow on the floor) or the floor itself +-E wide.  Up to E = 1e6
and offsets of 1e6 m: radcompare's test and the mean within 1%.  Beyond, to 1e38: the same picture, and a
warning naming each object float32 cannot hold."""

from __future__ import annotations

import shutil

import pytest

import radcompare
from radiance_tools import SCENES, rpict_and_ours, rpict_picture, run

BASE = """
void plastic grey 0 0 5 .5 .5 .5 0 0
void light bright 0 0 3 10 10 10
grey polygon floor 0 0 12 -{F} -{F} 0  {F} -{F} 0  {F} {F} 0  -{F} {F} 0
bright polygon lamp 0 0 12 -1 -1 3  -1 1 3  1 1 3  1 -1 3
"""
STRIP = "grey polygon huge 0 0 12 0 0 1  {E} 0 1  {E} 1 1  0 1 1\n"
VIEW = ["-vp", "-4", "-4", "1.6", "-vd", "1", "1", "-0.35", "-vu", "0", "0", "1", "-vh", "60", "-vv", "45"]
ARGS = ["-x", "48", "-y", "36", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", *VIEW]


def _scene(kind: str, e: str) -> str:
    return BASE.format(F=5) + STRIP.format(E=e) if kind == "strip" else BASE.format(F=e)


def _render(tmp_path, text, args=ARGS):
    (tmp_path / "s.rad").write_text(text)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    return rpict_and_ours(args, tmp_path / "s.oct", tmp_path)


@pytest.mark.parametrize("e", ["1e3", "1e4", "1e5", "1e6"])
@pytest.mark.parametrize("kind", ["strip", "floor"])
def test_huge_surfaces_match_rpict(kind, e, tmp_path):
    ours, theirs = _render(tmp_path, _scene(kind, e))
    radcompare.assert_matches(ours, theirs)
    if kind == "strip":                     # the strip and its shadow are in the picture
        (tmp_path / "plain.rad").write_text(BASE.format(F=5))
        (tmp_path / "plain.oct").write_bytes(run(["oconv", "plain.rad"], cwd=tmp_path))
        plain = rpict_picture(ARGS, tmp_path / "plain.oct", tmp_path)
        assert (radcompare.errors(theirs, plain) > 0.2).mean() > 0.02


@pytest.mark.parametrize("e", ["1e10", "1e20", "1e38"])
def test_beyond_the_goal_the_same_picture_and_a_warning(e, tmp_path, capsys):
    """E past float32's reach (1e18): the picture still rpict's near the scene, with one warning for
    each object that reaches beyond (its far parts may be missed)."""
    for kind in ("strip", "floor"):
        ours, theirs = _render(tmp_path, _scene(kind, e))
        radcompare.assert_matches(ours, theirs)
        err = capsys.readouterr().err
        name = "huge" if kind == "strip" else "floor"
        said = [ln for ln in err.splitlines() if "float32" in ln]
        if float(e) > 1e18:
            assert said == [f'rpict-gpu: warning - polygon "{name}": reaches beyond float32\'s range; '
                            "rays may miss it far from the scene"], err
        else:
            assert not said, err


@pytest.mark.parametrize("offset", ["1e5", "1e6"])
def test_sunlit_room_far_from_the_origin_matches_rpict(offset, tmp_path):
    """The tutorial room under gendaylit's sun, moved by (offset, offset, 0): the sun patch's edges and the
    window's, per pixel as rpict draws them."""
    src = SCENES / "tutorial-rooms" / "room"
    shutil.copytree(src, tmp_path / "room")
    room = tmp_path / "room"
    (room / "sky.rad").write_text("!gendaylit 3 21 10 -a 40.78 -o 73.97 -m 75 -W 700 80\n"
                                  "skyfunc glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n")
    (room / "moved.rad").write_text(f"!xform -t {offset} {offset} 0 materials.rad room.rad objects/Glazing.rad\n")
    (room / "room.oct").write_bytes(run(["oconv", "materials.rad", "moved.rad", "sky.rad"], cwd=room))
    o = float(offset)
    view = ["-vp", str(2.67625 + o), str(5.50846 + o), "1.42293", "-vd", "-0.0231152", "-0.999331", "0.0283235",
            "-vu", "0", "0", "1", "-vh", "79.1", "-vv", "49.3"]
    args = ["-x", "64", "-y", "40", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", *view]
    ours, theirs = rpict_and_ours(args, room / "room.oct", room)
    assert theirs.max() > 5 * theirs.mean()               # the sun patch is in the view
    radcompare.assert_matches(ours, theirs)
