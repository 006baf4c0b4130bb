"""Antimatter (m_clip.c, materials/antimatter.py): holes cut in the materials
it names, per pixel against real rpict at -ab 0 (deterministic: -pj 0)."""

from __future__ import annotations

import pytest

import radcompare
from radiance_tools import rpict_and_ours, run

COMMON = ["-x", "48", "-y", "48", "-ps", "1", "-pj", "0", "-ab", "0", "-w-"]

CASES = {
    # a sphere of antimatter through a thick wall: the cut's faces shaded as the wall (its first argument)
    # where a ray leaves the sphere inside the wall, light from a bulb behind it through the hole
    "hole_with_faces": ("""
void plastic wall_mat 0 0 5 .6 .5 .4 0 0
void plastic floor_mat 0 0 5 .3 .3 .3 0 0
void light bright 0 0 3 30 30 30
void antimatter eraser 1 wall_mat 0 0
!genbox floor_mat room 6 4 3 -i
!genbox wall_mat thick 2 .2 2 | xform -t 2 2 0
eraser sphere hole 0 0 4 3 2.1 1 .5
bright polygon panel 0 0 12 2.5 3.2 2.99  3.5 3.2 2.99  3.5 3.8 2.99  2.5 3.8 2.99
bright sphere bulb 0 0 4 3 3.3 1 .1
""", ["-vp", "3", ".3", "1.2", "-vd", "0", "1", "-.05", "-vu", "0", "0", "1", "-vh", "60", "-vv", "50"]),
    # a window cut with a void first argument (no faces) by a box of antimatter: the sun through it
    # onto the floor (shadow rays that enter and leave the antimatter), a second material the cut
    # does not name left whole (a shelf through the opening)
    "window_void_first": ("""
void plastic wall_mat 0 0 5 .6 .6 .6 0 0
void plastic shelf_mat 0 0 5 .2 .4 .2 0 0
void light solar 0 0 3 5e3 5e3 5e3
solar source sun 0 0 4 .2 1 .6 .53
void antimatter opening 2 void wall_mat 0 0
!genbox wall_mat room 5 4 3 -i
!genbox wall_mat outer 5.4 4.4 3.2 | xform -t -.2 -.2 -.1
!genbox opening cut 2 1 1.2 | xform -t 1.5 3.7 1
!genbox shelf_mat shelf 1 1 .05 | xform -t 2 3.5 1.5
""", ["-vp", "2.5", ".4", "1.6", "-vd", "0", "1", "-.45", "-vu", "0", "0", "1", "-vh", "80", "-vv", "70"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_antimatter_matches_rpict(tmp_path, name):
    rad, view = CASES[name]
    (tmp_path / "s.rad").write_text(rad)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    ours, theirs = rpict_and_ours(COMMON + view, tmp_path / "s.oct", tmp_path)
    radcompare.assert_matches(ours, theirs)


def test_antimatter_compiled_only_where_used():
    """The antimatter code is in the kernel only for scenes with antimatter; an unknown modifier in its
    list is Radiance's warning."""
    from radparse.reader import read_bytes
    from rpict_gpu.compile import compile_scene
    rad = CASES["window_void_first"][0].replace("2 void wall_mat", "3 void wall_mat no_such_mat")
    rad = "\n".join(ln for ln in rad.splitlines() if not ln.startswith("!"))
    rad += "\nwall_mat polygon w 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0\nopening sphere s 0 0 4 0 0 0 1\n"
    c = compile_scene(read_bytes(rad.encode(), "a.rad"), "cpu")
    assert "antimatter" in c.features
    assert any('unknown modifier "no_such_mat"' in n for n in c.notices)
    plain = compile_scene(read_bytes(b"void plastic p 0 0 5 .5 .5 .5 0 0\np polygon w 0 0 9 0 0 0 1 0 0 0 1 0\n",
                                     "p.rad"), "cpu")
    assert "antimatter" not in plain.features
