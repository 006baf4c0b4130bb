"""mist volumes (Radiance's rt/m_mist.c, source.c srcscatter) against real rpict, on Warp's CPU device.

A room with a spotlight whose beam is a mist cone naming it (extinction, albedo and eccentricity of its own),
a blue smoke box without sources (radiance-test's mist.rad material) that the cone crosses, and a lamp inside a
mist sphere naming it.  The pictures hold the sources' in-scatter along the rays (sampled at -ms intervals, so
both renders are noisy: compared by mean, over the picture and over the pixels the in-scatter brightens), the
extinction of rays and shadow rays through overlapping mists (the albedo a mist sets applies to all of the
ray's extinction, and leaving the mist takes it back to -ma), a camera inside the cone (m_mist's "fix old":
the segment before leaving a mist the ray did not know it was in), -i (raytirrad passes mist), the ambient
bounce in mist, and a pinhead lamp in a ball of fog, smaller than a pixel (srcdraw draws it through the fog:
drawn without its extinction it would be 50% too bright)."""

from __future__ import annotations

import numpy as np
import pytest

import radcompare
from radiance_tools import rpict_and_ours, run
from rpict_gpu.compile import compile_scene
from rpict_gpu.picture import read_picture

SCENE = """
void plastic white 0 0 5 .6 .6 .6 0 0
!genbox white room 6 4 3 -i
void spotlight pink_spotlight 0 0 7 1000 400 200 30 0 0 -1
pink_spotlight ring pspot 0 0 8 2 2 2.9 0 0 -1 0 .15
void mist pink_mist 1 pspot 0 7 .05 .05 .05 .9 .9 .9 .2
pink_mist cone beam 0 0 8 2 2 2.95 2 2 -.05 .05 1.65
pink_mist ring beam_top 0 0 8 2 2 2.95 0 0 1 0 .05
pink_mist ring beam_bot 0 0 8 2 2 -.05 0 0 -1 0 1.65
void mist blue_mist 0 0 7 .1 .1 .4 .9 .9 .9 .3
!genbox blue_mist smoke 2.5 2.9 2.95 | xform -t 1.2 1 .02
void light bulb 0 0 3 50 50 50
bulb sphere lamp 0 0 4 4.8 2 2.2 .1
void mist lamp_mist 1 lamp 0 7 .05 .05 .05 .8 .8 .8 .5
lamp_mist sphere halo 0 0 4 4.8 2 2.2 .8
bulb sphere pinhead 0 0 4 5.5 3.5 2.5 .01
void mist fog 0 0 7 1.5 1.5 1.5 .3 .3 .3 0
fog sphere fog_ball 0 0 4 5.5 3.5 2.5 .4
"""

OUTSIDE = ["-vp", "3", ".1", "1.5", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-vh", "100", "-vv", "80"]
INSIDE = ["-vp", "2", "2.3", "1.2", "-vd", "0", "1", "-.3", "-vu", "0", "0", "1", "-vh", "90", "-vv", "70"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0", "-ms", ".05"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("mist")
    (d / "room.rad").write_text(SCENE)
    (d / "room.oct").write_bytes(run(["oconv", "-f", "room.rad"], cwd=d))
    # the same mists naming no sources: the picture without their in-scatter
    (d / "quiet.rad").write_text(SCENE.replace("1 pspot", "0").replace("1 lamp", "0"))
    (d / "quiet.oct").write_bytes(run(["oconv", "-f", "quiet.rad"], cwd=d))
    return d


@pytest.mark.parametrize("view", [OUTSIDE, INSIDE, OUTSIDE + ["-me", ".03", ".03", ".04", "-ma", ".5", ".5", ".5",
                                                               "-mg", ".6", "-bv-"]],
                         ids=["outside", "inside-cone", "global-medium"])
def test_mist_matches_rpict(room, view):
    """Mean radiance within 1% in every channel, and within 2% over the pixels the sources' in-scatter
    brightens by a fifth or more (rpict's picture against its picture of the same mists without sources)."""
    args = COMMON + view + ["-x", "96", "-y", "72", "-ab", "0"]
    ours, theirs = rpict_and_ours(args, "room.oct", room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.01, per_pixel=False)
    quiet = read_picture(run(["rpict", *args, "-dt", "0", "quiet.oct"], cwd=room)).pixels
    lit = (theirs - quiet).mean(-1) > 0.2 * theirs.mean(-1)
    assert lit.sum() > 200                       # the in-scatter is a large part of the picture
    m1, m2 = ours[lit].mean(0), theirs[lit].mean(0)
    assert np.all(np.abs(m1 - m2) <= 0.02 * m2), (m1, m2, quiet[lit].mean(0))


def test_pinhead_drawn_through_fog(room):
    """srcdraw draws the pinhead lamp (smaller than a pixel) through its ball of fog: the pixel it brightens most
    (against rpict's picture without it) within 2% of rpict's (drawn without the fog's extinction, 50% over)."""
    args = COMMON + OUTSIDE + ["-x", "96", "-y", "72", "-ab", "0"]
    ours, theirs = rpict_and_ours(args, "room.oct", room)
    (room / "nopin.rad").write_text(SCENE.replace("bulb sphere pinhead", "void sphere pinhead"))
    (room / "nopin.oct").write_bytes(run(["oconv", "-f", "nopin.rad"], cwd=room))
    without = read_picture(run(["rpict", *args, "-dt", "0", "nopin.oct"], cwd=room)).pixels
    gain = (theirs - without).mean(-1)
    drawn = np.unravel_index(np.argmax(gain), gain.shape)        # the pixel the pinhead covers most
    assert gain[drawn] > 5 * theirs.mean()
    assert np.all(np.abs(ours[drawn] - theirs[drawn]) <= 0.02 * theirs[drawn]), (ours[drawn], theirs[drawn])


def test_irradiance_passes_mist(room):
    """-i: raytirrad passes mist as raytrans, so no in-scatter and no extinction of the primary rays."""
    args = COMMON + OUTSIDE + ["-x", "64", "-y", "48", "-ab", "0", "-i"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room))


def test_mist_ambient_bounce(room):
    """-ab 1 without the cache: the hemisphere rays start in the asking ray's medium (its mists' sources too)."""
    args = COMMON + OUTSIDE + ["-x", "32", "-y", "24", "-ab", "1", "-aa", "0", "-ad", "64", "-as", "0"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room), mean_tol=0.03, per_pixel=False)


def test_mist_source_lists(tmp_path):
    """m_mist's source names: an unknown one and a duplicate are warned of (rpict's words); each named source
    gets one bit, shared by the mists that name it."""
    from radparse.reader import read_scene
    (tmp_path / "s.rad").write_text(
        "void light l 0 0 3 9 9 9\nl sphere b1 0 0 4 0 0 3 .2\nl sphere b2 0 0 4 2 0 3 .2\n"
        "void mist m1 3 b2 nothere b2 0 0\nvoid mist m2 1 b1 0 3 .1 .1 .1\nvoid mist m3 1 b2 0 0\n"
        "void mist m4 0 0 7 .1 .1 .1 .5 .6 .7 .3\nvoid mist m5 0 0 6 .1 .1 .1 .2 .2 .2\n"
        "m1 sphere s1 0 0 4 0 0 0 1\nm2 sphere s2 0 0 4 2 0 0 1\nm3 sphere s3 0 0 4 4 0 0 1\n"
        "m4 sphere s4 0 0 4 6 0 0 1\nm5 sphere s5 0 0 4 8 0 0 1\n")
    scene = read_scene([str(tmp_path / "s.rad")])
    c = compile_scene(scene, "cpu")
    assert 'unknown source "nothere" for mist "m1"' in c.notices
    assert 'duplicate source "b2" for mist "m1"' in c.notices
    bits = c.gpu.mat_slights.numpy()
    kinds = c.material_kinds
    names = [n for n in c.material_names]
    by = {n.split('"')[1]: int(b) for n, b, k in zip(names, bits, kinds) if n.startswith("mist")}
    assert by["m1"] == by["m3"] and by["m1"] & by["m2"] == 0 and by["m1"] and by["m2"]
    # the mists that set an albedo are numbered for the medium state, with their eccentricity (-1: -mg)
    slot = {n.split('"')[1]: int(k) for n, k in zip(names, c.gpu.mat_mist.numpy()) if n.startswith("mist")}
    assert slot["m1"] == slot["m2"] == slot["m3"] == -1 and {slot["m4"], slot["m5"]} == {0, 1}
    assert np.allclose(c.gpu.mist_albedo.numpy()[slot["m4"]], [.5, .6, .7])
    assert np.allclose(c.gpu.mist_gecc.numpy()[[slot["m4"], slot["m5"]]], [.3, -1.0])
    src = c.gpu.mist_src.numpy()
    objs = c.sources.obj
    assert scene.names[int(objs[src[by["m1"].bit_length() - 1]])] == "b2"
    assert scene.names[int(objs[src[by["m2"].bit_length() - 1]])] == "b1"


def test_mist_names_relayed_sources(tmp_path):
    """"mirror>source" names the virtual source the mirror makes of the source (srcmatch); without -dr, no
    such source, so the name is unknown, as rpict warns."""
    from radparse.reader import read_scene
    (tmp_path / "s.rad").write_text(
        "void plastic w 0 0 5 .5 .5 .5 0 0\n!genbox w room 6 4 3 -i\nvoid mirror silver 0 0 3 .9 .9 .9\n"
        "silver polygon wallmirror 0 0 12 5.99 1 .5  5.99 1 2.5  5.99 3 2.5  5.99 3 .5\n"
        "void light bulb 0 0 3 200 200 200\nbulb sphere lamp 0 0 4 4.5 2 1.5 .08\n"
        "void mist haze 2 lamp wallmirror>lamp 0 0\nhaze sphere h 0 0 4 3 2 1.5 1\n")
    scene = read_scene([str(tmp_path / "s.rad")], cwd=str(tmp_path))
    c = compile_scene(scene, "cpu", dr=2)
    src = c.gpu.mist_src.numpy()
    assert len(src) == 2 and src[0] == 0 and src[1] >= len(c.sources.kind)     # the lamp, then its image
    assert not any("unknown source" in n for n in c.notices)
    c0 = compile_scene(scene, "cpu", dr=0)
    assert 'unknown source "wallmirror>lamp" for mist "haze"' in c0.notices

