"""Mixtures (mixfunc, mixdata, mixpict) against real rpict.

rt/mx_func.c and mx_data.c compute a coefficient and call raymixture, which mixes the foreground's and the
background's pattern colours and normal perturbations by it (bounded to [0, 1]).  Pictures are -ab 0 with every
pixel traced, compared per pixel with radcompare's tolerances and by mean radiance within 1%, as the other
pattern tests do.  Between materials, raymixture shades both sides: the foreground by the ray, the background
by the same ray traced again (render.py's mixsel), and a shadow ray keeps both sides' transmissions mixed."""

from __future__ import annotations

import shutil

import numpy as np

import radcompare
from radiance_tools import SCENES, rpict_picture, run
from rpict_gpu.cli import run as rpict_gpu
from test_patterns import COMMON, _pictures, scene_octree

MIXED = """
void light bright 0 0 3 40 40 40
bright sphere lamp 0 0 4 0 -1 3 .25
void colorfunc warm 4 1 .55 .3 .
0
0
void colorfunc cool 6 .3 .6 1 . -rz 20
0
0
void mixfunc blend 6 warm cool smooth mix.cal -s 1.5
0
1 .8
blend plastic floorpaint 0 0 5 .7 .7 .7 .02 .05
floorpaint polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void plastic wallpaint 0 0 5 .6 .6 .6 0 0
wallpaint mixfunc checks 4 void warm checker mix.cal
0
0
checks polygon wall 0 0 12 -4 3 0  4 3 0  4 3 3  -4 3 3
void texfunc ripple 4 rx ry rz mix.cal
0
0
void mixfunc bumpmix 4 ripple void smooth mix.cal
0
1 1
bumpmix metal mirrorish 0 0 5 .8 .8 .85 .9 0
mirrorish polygon side 0 0 12 3.5 -4 0  3.5 3 0  3.5 3 3  3.5 -4 3
"""
MIX_CAL = """
smooth = A1 * (.5 + .5 * sin(2 * Px) * cos(3 * Py)) + .3;
checker = if(sin(PI * Px) * sin(PI * Pz), 1, 0);
rx = .08 * sin(9 * Pz);
ry = .06 * cos(7 * Px);
rz = 0;
ramp(v) = 2 * v - .3;
"""

DATA_AND_PICTURE = """
void light bright 0 0 3 30 30 30
bright sphere lamp 0 0 4 0 0 3 .3
void colorfunc warm 4 1 .55 .3 .
0
0
void brightfunc dark 2 .25 .
0
0
void mixdata spots 7 warm dark ramp mix.dat mix.cal Px Py
0
0
spots plastic floorpaint 0 0 5 .8 .8 .8 0 0
floorpaint polygon floor 0 0 12 -4 -4 0  4 -4 0  0 4 0  -4 4 0
void mixpict photo 7 warm void grey flower.hdr . .3+Px/3 .2+Py/2.5
0
0
photo plastic canvas 0 0 5 .9 .9 .9 0 0
canvas polygon floor2 0 0 12 0 4 0  4 -4 0  4 4 0  0 4 0
"""
MIX_DAT = "2\n-4 4 5\n-4 4 4\n0 .2 .9 .1\n.4 .6 0 .3\n.1 .3 .7 .4\n.2 0 .8 .1\n.5 .3 .1 1\n"
VIEW = ["-vp", "0", "-6", "3", "-vd", "0", "1", "-.45", "-vu", "0", "0", "1", "-vh", "75", "-vv", "65"]


def test_mixfunc_of_patterns_textures_and_void_matches_rpict(tmp_path, monkeypatch):
    # a smooth mixture of two colour patterns (its own transform and real argument) on a material's
    # modifier chain, a sharp checker between void and a pattern between a surface and its material, and a
    # texture mixed with void (half the perturbation) on a pure metal
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mix.cal").write_text(MIX_CAL)
    ours, theirs = _pictures(MIXED, tmp_path, COMMON + VIEW)
    radcompare.assert_matches(ours, theirs)
    # the mixture matters here: rpict's picture without it (the foreground alone) fails this comparison
    other = tmp_path / "alone"
    other.mkdir()
    shutil.copy(tmp_path / "mix.cal", other / "mix.cal")
    monkeypatch.chdir(other)
    alone = rpict_picture(COMMON + VIEW, scene_octree(MIXED.replace("blend plastic", "warm plastic"), other), other)
    assert np.abs(alone.mean() / theirs.mean() - 1) > 0.02 or not _passes(alone, theirs)


def _passes(ours, theirs) -> bool:
    try:
        radcompare.assert_matches(ours, theirs)
    except AssertionError:
        return False
    return True


def test_mixdata_and_mixpict_match_rpict(tmp_path, monkeypatch):
    # a 2-D data array through a one-argument function; a picture's three values through rayinit.cal's grey
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mix.cal").write_text(MIX_CAL)
    (tmp_path / "mix.dat").write_text(MIX_DAT)
    shutil.copy(SCENES / "radiance-test" / "flower.hdr", tmp_path / "flower.hdr")
    ours, theirs = _pictures(DATA_AND_PICTURE, tmp_path, COMMON + VIEW)
    radcompare.assert_matches(ours, theirs)


MATERIALS = """
void light bright 0 0 3 30 30 30
bright sphere lamp 0 0 4 0 0 3 .3
void plastic red 0 0 5 .8 .1 .1 0 0
void plastic blue 0 0 5 .1 .1 .8 .04 .05
void metal steel 0 0 5 .6 .6 .65 .8 0
void glass clear 0 0 3 .85 .85 .85
void mixfunc both 4 red blue smooth mix.cal
0
1 .5
both polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void mixfunc perforated 4 steel void checker mix.cal
0
0
perforated polygon screen 0 0 12 -2 -1 2.2  2 -1 2.2  2 1 2.2  -2 1 2.2
void mixfunc frit 4 clear both smooth mix.cal
0
1 .3
frit polygon pane 0 0 12 -3.9 2.5 0  3.9 2.5 0  3.9 2.5 2.8  -3.9 2.5 2.8
void plastic wallpaint 0 0 5 .6 .6 .6 0 0
wallpaint polygon wall 0 0 12 -4 3 0  4 3 0  4 3 3  -4 3 3
"""


def test_mixtures_of_materials_match_rpict(tmp_path, monkeypatch):
    """raymixture shading both sides: a smooth mixture of two plastics on the floor (one with a highlight);
    a perforated steel screen (steel mixed with void) whose holes pass the lamp's light to the floor and
    whose steel reflects it; a fritted pane (glass mixed with the floor's mixture: a mixture inside a
    mixture) before a wall, whose glass side passes shadow rays."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mix.cal").write_text(MIX_CAL)
    ours, theirs = _pictures(MATERIALS, tmp_path, COMMON + VIEW)
    radcompare.assert_matches(ours, theirs)
    from rpict_gpu.compile import compile_scene
    from radparse.reader import read_bytes
    assert "mixture" in compile_scene(read_bytes(MATERIALS.encode(), "m.rad"), "cpu").features
    assert "mixture" not in compile_scene(read_bytes(MIXED.encode(), "p.rad"), "cpu").features


PATTERNED_SIDES = """
void light bright 0 0 3 50 50 50
bright sphere lamp 0 0 4 0 0 3 .3
void colorfunc stripes 4 1 .5+.5*sin(8*Px) 1 .
0
0
stripes plastic striped 0 0 5 .7 .2 .2 0 0
void plastic blue 0 0 5 .2 .2 .7 0 0
void mixfunc both 4 striped blue .5+.5*sin(3*Py) .
0
0
both polygon floor 0 0 12 -2 -2 0  2 -2 0  2 2 0  -2 2 0
void mixfunc half 4 striped blue .5 .
0
0
half texfunc wavy 4 .3*sin(9*Px) 0 0 .
0
0
wavy sphere ball 0 0 4 0 0 .5 .4
half brightfunc dim 2 .6+.4*sin(7*Pz) .
0
0
dim sphere ball2 0 0 4 1 0 .5 .4
"""


def test_patterns_on_and_before_mixtures_of_materials_match_rpict(tmp_path, monkeypatch, capsys):
    """A mixture of materials whose side has a pattern of its own (the floor: only the mixture's row is a
    surface's, the pattern must still be compiled and applied), and patterns between a surface and a mixture
    of materials (a texture, a brightfunc: rayshade applied them to the ray, so both sides see them), per
    pixel far closer than radcompare's test (both are deterministic); a mixture of materials with a modifier
    of its own is rpict's fatal "inappropriate modifier"."""
    monkeypatch.chdir(tmp_path)
    args = ["-x", "48", "-y", "48", "-ps", "1", "-pj", "0", "-dj", "0", "-vp", "0", "-3", "2", "-vd", "0", "1", "-.6",
            "-vu", "0", "0", "1", "-st", "1", "-av", ".05", ".05", ".05"]
    ours, theirs = _pictures(PATTERNED_SIDES, tmp_path, args)
    radcompare.assert_matches(ours, theirs)
    ok, why = radcompare.check(ours, theirs, rms=0.01)
    assert ok, why
    # the patterns matter: without the stripes, or without the texture and brightfunc, rpict's picture fails
    # the comparison that ours passed
    for change in (("stripes plastic striped", "void plastic striped"), ("wavy sphere ball", "half sphere ball"),
                   ("dim sphere ball2", "half sphere ball2")):
        other = tmp_path / change[1].split()[-1]
        other.mkdir()
        alone = rpict_picture(args, scene_octree(PATTERNED_SIDES.replace(*change), other), other)
        assert not radcompare.check(alone, theirs, rms=0.01)[0], change
    (tmp_path / "bad.rad").write_text("void plastic red 0 0 5 .7 .2 .2 0 0\n"
                                      "void texfunc wavy 4 .3*sin(9*Px) 0 0 . 0 0\n"
                                      "wavy mixfunc mx 4 red red .5 . 0 0\nmx sphere b 0 0 4 0 0 .5 .4\n")
    (tmp_path / "bad.oct").write_bytes(run(["oconv", "bad.rad"], cwd=tmp_path))
    assert rpict_gpu(["-x", "8", "-y", "8", *args[6:], "-o", str(tmp_path / "bad.hdr"), "bad.oct"]) != 0
    assert not (tmp_path / "bad.hdr").exists()
    assert 'bad.rad:3: mixfunc "mx": inappropriate modifier' in capsys.readouterr().err
