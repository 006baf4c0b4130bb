"""Patterns and skies against real rpict: gensky and gendaylit skies seen in every direction, brightfunc and
colorfunc on materials (with transforms), on light sources (through their shadow rays) and on glass.

Pictures are -ab 0 with every pixel traced (-ps 1 -pj 0), compared per pixel with radcompare's tolerances
and by mean radiance within 1%, as the direct-light tests do (real rpict at -dt 0)."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import radcompare
from radiance_tools import BIN, LIB, SCENES as SCENE_DIR, env, rpict_and_ours, run
from rpict_gpu.cli import run as rpict_gpu
from rpict_gpu.picture import read_picture

SKY_SCENE = """
skyfunc glow sky_glow 0 0 4 .986 .986 1.205 0
sky_glow source sky 0 0 4 0 0 1 180
skyfunc glow ground_glow 0 0 4 1.2 .8 .4 0
ground_glow source ground 0 0 4 0 0 -1 180
"""
FISHEYE = ["-vta", "-vp", "0", "0", "0", "-vd", "0.3", "1", "0.2", "-vu", "0", "0", "1", "-vh", "200", "-vv", "200"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "48", "-y", "48", "-ab", "0"]
FLOOR_VIEW = ["-vp", "0", "-6", "4", "-vd", "0", "1", "-.8", "-vu", "0", "0", "1", "-vh", "80", "-vv", "70"]

SKIES = {
    "gensky-sunny": "!gensky 6 21 14 +s -a 40 -o 100 -m 105",
    "gensky-sunny-nosun": "!gensky 3 21 9.5 -s -a 52 -o -5 -m 0",
    "gensky-overcast": "!gensky 12 21 12 -c -a 40 -o 100 -m 105",
    "gensky-intermediate": "!gensky 9 1 16 +i -a 33.9 -o 118.4 -m 120",
    "gensky-intermediate-nosun": "!gensky 4 10 11 -i -a -33.9 -o -151.2 -m -150",
    "gensky-uniform": "!gensky 6 21 12 -u -B 20",
    "gendaylit-perez": "!gendaylit 6 21 11.5 -a 40 -o 100 -m 105 -W 600 120",
    "gendaylit-perez-low-sun": "!gendaylit 12 21 13.5 -a 52 -o -5 -m 0 -W 300 200",
    "gendaylit-perez-colour": "!gendaylit 6 21 11.5 -a 40 -o 100 -m 105 -W 600 120 -C",
}


def scene_octree(rad_text, folder):
    """folder/scene.oct, real oconv's octree of the scene ``rad_text`` (written to folder/scene.rad)."""
    (folder / "scene.rad").write_text(rad_text)
    oct_path = folder / "scene.oct"
    oct_path.write_bytes(run(["oconv", "scene.rad"], cwd=folder))
    return oct_path


def _pictures(rad_text, tmp_path, args):
    """(rpict-gpu's picture, real rpict's) of the scene ``rad_text``, both run in tmp_path."""
    return rpict_and_ours(args, scene_octree(rad_text, tmp_path), tmp_path)


@pytest.mark.parametrize("sky", sorted(SKIES))
def test_sky_matches_rpict_in_every_direction(sky, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ours, theirs = _pictures(SKIES[sky] + "\n" + SKY_SCENE, tmp_path, COMMON + FISHEYE)
    assert theirs.max() > 0
    radcompare.assert_matches(ours, theirs)


PATTERNED = """
!gensky 6 21 10 +s -a 40 -o 100 -m 105
skyfunc glow sky_glow 0 0 4 .986 .986 1.205 0
sky_glow source sky 0 0 4 0 0 1 180
void colorfunc checker
12 cr cg cb check.cal -s .5 -rz 30 -t .2 .1 0
0
2 .9 .2
checker plastic floor_mat 0 0 5 .6 .6 .6 0 0
floor_mat polygon floor 0 0 12 -6 -6 0  6 -6 0  6 6 0  -6 6 0
void brightfunc stripes 2 stripe check.cal 0 1 3
stripes plastic wall_mat 0 0 5 .5 .4 .3 .02 .05
wall_mat polygon wall 0 0 12 -6 4 0  6 4 0  6 4 4  -6 4 4
void brightfunc lampdist 2 lampfall check.cal 0 0
lampdist light lamp_mat 0 0 3 400 380 300
lamp_mat sphere lamp 0 0 4 1 1 2.5 .15
void brightfunc tint 2 tinted check.cal 0 0
tint glass pane_mat 0 0 3 .8 .85 .9
pane_mat polygon pane 0 0 12 -1 -1 .01  -1 -1 2  -1 2 2  -1 2 .01
"""
CHECK_CAL = """
{ a checker board in function space, coloured by the pattern's two arguments }
sq(x) : x*x;
cell = mod(floor(Px) + floor(Py), 2);
cr = if(cell - .5, A1, A2);
cg = if(cell - .5, A2, A1) * .8;
cb = .5 + .5*cos(PI*Px);
stripe = 1 + .5*sin(A1*Pz) * Rdot + .3*noise3(2*Px, 2*Py, 2*Pz);
lampfall = 1 / (1 + sq(max(0, -Dz)) * 4);
tinted = .6 + .4*abs(Dz);
"""


def test_brightfunc_and_colorfunc_on_materials_sources_and_glass(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "check.cal").write_text(CHECK_CAL)
    view = ["-vp", "0", "-5", "2", "-vd", "0", "1", "-.35", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]
    ours, theirs = _pictures(PATTERNED, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


def test_patterns_are_compiled_only_where_a_scene_uses_them(tmp_path, monkeypatch):
    from radparse.reader import read_scene
    from rpict_gpu.compile import compile_scene
    import warp as wp
    monkeypatch.chdir(tmp_path)
    (tmp_path / "check.cal").write_text(CHECK_CAL)
    plain = tmp_path / "plain.rad"
    plain.write_text("void plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 4 0 0 0 1\n")
    pat = tmp_path / "pat.rad"
    pat.write_text("void brightfunc b 2 stripe check.cal 0 1 3\nb plastic m 0 0 5 .5 .5 .5 0 0\n"
                   "m sphere s 0 0 4 0 0 0 1\n")
    c0 = compile_scene(read_scene([str(plain)]), wp.get_device("cpu"))
    from rpict_gpu.patterns.table import program_for
    assert "patterns" not in c0.features and program_for(c0.features) is None
    c1 = compile_scene(read_scene([str(pat)]), wp.get_device("cpu"))
    assert "patterns" in c1.features
    import sys
    key = next(f for f in c1.features if f.startswith("pattern_module:")).split(":")[1]
    source = open(sys.modules[f"rpict_gpu_patterns_{key}"].__file__).read()
    assert "wp.sin" in source and "wp.cos" not in source      # only what stripe reaches


def test_pattern_errors_are_one_line_in_rpicts_style(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.cal").write_text("f = 1 +;\n")
    cases = {"void brightfunc b 2 f nosuch.cal 0 0": "cannot find function file",
             "void brightfunc b 2 f bad.cal 0 0": "bad.cal:1:",
             "void brightfunc b 2 undefined_thing . 0 0": 'undefined variable "undefined_thing"'}
    for line, want in cases.items():
        rad = tmp_path / "s.rad"
        rad.write_text(line + "\nb plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 4 0 2 0 1\n")
        oct_path = tmp_path / "s.oct"
        oct_path.write_bytes(run(["oconv", str(rad)], cwd=tmp_path))
        out = tmp_path / "o.hdr"
        rc = rpict_gpu(["-vp", "0", "-3", "0", "-vd", "0", "1", "0", "-x", "8", "-y", "8", "-o", str(out),
                        str(oct_path)])
        err = capsys.readouterr().err
        assert rc != 0 and want in err and "Traceback" not in err, err
        word = "system" if "cannot find" in want else "fatal"        # rpict's classes (test_exit_status.py)
        assert err.startswith(f"rpict-gpu: {word} - ") and err.count("\n") == 1, err
        assert not out.exists()


def test_brightdata_luminaire_distribution_matches_rpict(tmp_path, monkeypatch):
    # radiance-test's rect_fixture: an IES distribution (brightdata, source.cal's flatcorr, src_phi4, src_theta)
    import shutil
    from radiance_tools import SCENES
    monkeypatch.chdir(tmp_path)
    for f in ("rect_fixture.rad", "rect_fixture.dat"):
        shutil.copy(SCENES / "radiance-test" / f, tmp_path / f)
    scene = "void plastic white 0 0 5 .6 .6 .6 0 0\n!genbox white room 8 5 3 -i | xform -t -8 0 0\n!cat rect_fixture.rad\n"
    view = ["-vp", "-6", "1", "1.5", "-vd", "1", "0.6", "0.1", "-vu", "0", "0", "1", "-vh", "90", "-vv", "70"]
    ours, theirs = _pictures(scene, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


COLORDATA = """
void colordata tintmap
13 redf greenf bluef tint.dat tint.dat tint2.dat tint.cal Px Py -rz 20 -s 1.5
0
1 .8
tintmap plastic floor_mat 0 0 5 .7 .7 .7 0 0
floor_mat polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void light bright 0 0 3 30 30 30
bright sphere lamp 0 0 4 0 0 3 .3
"""
TINT_CAL = "redf(r, g, b) = A1 * r;\ngreenf(v) = sqrt(abs(v));\nbluef(r, g, b) = (r + g + b) / 3;\n"
TINT_DAT = """2
-3 3 4
0 0 5  -2.5 -1 0 .5 2.6   # given points
.1 .5 .9 .3 .2
.8 .6 .4 .2 .1
.3 .3 .9 .9 .5
1 .7 .2 .6 .4
"""
TINT2_DAT = "2\n-2 2 2\n2 -2 3\n.2 .9 .4\n.7 .1 .8\n"


def test_colordata_with_given_points_and_extrapolation_matches_rpict(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tint.cal").write_text(TINT_CAL)
    (tmp_path / "tint.dat").write_text(TINT_DAT)
    (tmp_path / "tint2.dat").write_text(TINT2_DAT)
    view = FLOOR_VIEW
    ours, theirs = _pictures(COLORDATA, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


def test_daylit_tutorial_room_with_gendaylit_matches_rpict(tmp_path):
    # the tutorial room (its materials, walls and glazing) under a gendaylit sky and sun, two ambient bounces
    # through the cache: mean radiance within the cache's 5% of real rpict at -ab 2.  rpict itself at -ad 256
    # varies by +-4% from one random seed to another here (-u+), so its picture is made at settings where it
    # has converged (-ad 2048 -as 512 -aa .05: 9.63 against 9.45 at -aa 0 -ad 1024); ours at -ac 256 (refined),
    # within 1.1% of it, as at -ac 4096
    from radiance_tools import SCENES
    room = SCENES / "tutorial-rooms" / "room"
    (tmp_path / "sky.rad").write_text(
        "!gendaylit 3 21 10 -a 40.78 -o 73.97 -m 75 -W 700 80\n"
        "skyfunc glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
        "skyfunc glow ground_glow 0 0 4 1 1 1 0\nground_glow source ground 0 0 4 0 0 -1 180\n")
    oct_path = tmp_path / "room.oct"
    oct_path.write_bytes(run(["oconv", "-f", "materials.rad", "room.rad", "objects/Glazing.rad",
                              str(tmp_path / "sky.rad")], cwd=room))
    args = ["-vf", str(room / "views" / "south.vf"), "-x", "40", "-y", "26", "-ps", "1", "-pj", "0", "-ab", "2",
            "-ar", "64"]
    theirs = read_picture(run(["rpict", *args, "-aa", ".05", "-ad", "2048", "-as", "512", "-dt", "0", str(oct_path)],
                              cwd=tmp_path)).pixels
    out = tmp_path / "ours.hdr"
    assert rpict_gpu([*args, "-aa", "0.1", "-ad", "256", "-as", "64", "-ac", "256", "-o", str(out), str(oct_path)]) == 0
    ours = read_picture(out).pixels
    m1, m2 = radcompare.mean_radiance(ours), radcompare.mean_radiance(theirs)
    assert np.all(np.abs(m1 - m2) <= 0.05 * m2), f"mean {m1} vs rpict {m2}"


TEXTURED = """
void light bright 0 0 3 40 40 40
bright sphere lamp 0 0 4 0 -1 3 .25
void texfunc waves 8 wx wy wz wave.cal -rz 30 -s .7
0
1 .25
waves plastic bumpy 0 0 5 .6 .5 .4 .04 .02
bumpy polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void texfunc ripple 4 rx ry rz wave.cal 0 0
ripple metal brushed 0 0 5 .8 .8 .85 .9 0
brushed polygon wall 0 0 12 -4 3 0  4 3 0  4 3 3  -4 3 3
"""
WAVE_CAL = """
wx = A1 * cos(4*Px) * sin(3*Py);
wy = A1 * .5 * sin(5*Py + noise3(Px, Py, 0));
wz = 0;
rx = .05 * sin(9*Px);
ry = 0;
rz = .05 * cos(7*Pz);
"""


def test_texfunc_perturbs_the_normal_as_rpict(tmp_path, monkeypatch):
    # a diffuse-and-specular floor and a pure metal wall, each bumped by a texfunc (one with a transform);
    # a rough metal would be sampled (gaussamp) and differ per pixel by noise, so the wall is pure
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wave.cal").write_text(WAVE_CAL)
    view = ["-vp", "0", "-5", "2", "-vd", "0", "1", "-.35", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]
    ours, theirs = _pictures(TEXTURED, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


PICTURE = """
void colorpict flower_pat
9 red green blue flower.hdr . .3+Px/3 .2+Py/2.5 -rz 10
0
0
flower_pat plastic canvas 0 0 5 .9 .9 .9 0 0
canvas polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void light bright 0 0 3 30 30 30
bright sphere lamp 0 0 4 0 0 3 .3
"""


def test_colorpict_picture_texture_matches_rpict(tmp_path, monkeypatch):
    # radiance-test's flower.hdr mapped onto a floor (interpolated, and extrapolated past its edges)
    import shutil
    from radiance_tools import SCENES
    monkeypatch.chdir(tmp_path)
    shutil.copy(SCENES / "radiance-test" / "flower.hdr", tmp_path / "flower.hdr")
    view = FLOOR_VIEW
    ours, theirs = _pictures(PICTURE, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


WOVEN = """
void brightfunc woven 2 weave woven.cal 0 1 .35
woven plastic carpet 0 0 5 .6 .5 .4 0 0
carpet polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
void light bright 0 0 3 30 30 30
bright sphere lamp 0 0 4 0 0 3 .3
"""
# a diagonal weave as Radiance's lib/weave.cal draws one: a recursion whose depth (0 to 2) the hit point decides
WOVEN_CAL = """
weave = strands(frac((Px + Py) / 1.4142 / A1), frac((Px - Py) / 1.4142 / A1));
strands(a, b) = if(a - .5, if(a - .55, strands(b, 1.05 - a), .1),
                   if(b - .5, if(b - .55, strands(1.05 - b, a), .1), if(a - .05, if(b - .25, .5, 1), .1)));
"""


def test_pattern_recursion_decided_per_hit_matches_rpict(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "woven.cal").write_text(WOVEN_CAL)
    view = FLOOR_VIEW
    ours, theirs = _pictures(WOVEN, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)
    assert theirs.std() > 0.2 * theirs.mean()            # the weave is there
    # strands calls itself in two places: unrolled log2(UNROLLED_COPIES) deep, not RECURSION_LIMIT (whose
    # 2^16 copies would take hours to compile)
    import warp as wp
    from radparse.octree import read_octree
    from rpict_gpu.compile import compile_scene
    from rpict_gpu.patterns.calcgen import UNROLLED_COPIES
    oc = read_octree(str(tmp_path / "scene.oct"))
    cut = compile_scene(oc.scene, wp.get_device("cpu"), float(oc.cusize), cwd=str(tmp_path)).recursions_cut
    assert [depth for _, depth in cut.values()] == [int(np.log2(UNROLLED_COPIES))]


def _old_header(picture: bytes) -> bytes:
    """The picture with an old header, as Radiance's lib/pine.hdr has: no "#?RADIANCE" line and no FORMAT=,
    its first line the command that made it."""
    head, body = picture.split(b"\n\n", 1)
    return b"oconv background !zcat pine.9.Z\nrpict -vf pine.vf -x 96 -y 72\n\n" + body


def test_colorpict_picture_with_an_old_header_matches_rpict(tmp_path, monkeypatch):
    from radiance_tools import SCENES
    monkeypatch.chdir(tmp_path)
    (tmp_path / "flower.hdr").write_bytes(_old_header((SCENES / "radiance-test" / "flower.hdr").read_bytes()))
    view = FLOOR_VIEW
    ours, theirs = _pictures(PICTURE, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)
    assert theirs.std() > 0.1 * theirs.mean()            # the texture is there


@pytest.mark.parametrize("damage", ["truncated", "no-blank-line", "bad-resolution"])
def test_bad_picture_file_is_one_fatal_line(damage, tmp_path, monkeypatch, capsys):
    """A picture that cannot be read: rpict's exit status and one line naming the file."""
    from radiance_tools import SCENES
    monkeypatch.chdir(tmp_path)
    good = (SCENES / "radiance-test" / "flower.hdr").read_bytes()
    head, body = good.split(b"\n\n", 1)
    bad = {"truncated": good[:len(good) // 2], "no-blank-line": head,
           "bad-resolution": head + b"\n\n-Y 72 -Y 96\n" + body.split(b"\n", 1)[1]}[damage]
    (tmp_path / "flower.hdr").write_bytes(bad)
    oct_path = scene_octree(PICTURE, tmp_path)
    args = COMMON + FLOOR_VIEW
    theirs = subprocess.run([str(BIN / "rpict"), *args, str(oct_path)], capture_output=True, env=env())
    rc = rpict_gpu([*args, "-o", "never.hdr", str(oct_path)])
    err = capsys.readouterr().err.splitlines()
    assert rc == theirs.returncode != 0
    assert len(err) == 1 and err[0].startswith("rpict-gpu: fatal - ") and "flower.hdr" in err[0], err
    assert not (tmp_path / "never.hdr").exists()


TEXDATA = """
void light bright 0 0 3 40 40 40
bright sphere lamp 0 0 4 0 -1 3 .25
void texdata bumps 9 bx by bz bump.dat bump.dat bump2.dat bump.cal Px Py
0
0
bumps plastic bumpy 0 0 5 .6 .5 .4 .03 .02
bumpy polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
"""
BUMP_CAL = "bx(a, b, c) = 2 * a;\nby(a, b, c) = 1.5 * (c - b);\nbz(a, b, c) = 0;\n"
BUMP_DAT = "2\n-4 4 5\n-4 4 4\n0 .2 -.3 .1\n.4 -.2 0 .3\n-.1 .3 .2 -.4\n.2 0 -.2 .1\n.3 -.3 .1 0\n"
BUMP2_DAT = "2\n-4 4 3\n-4 4 3\n.1 -.2 .3\n0 .2 -.1\n-.3 .1 .2\n"


def test_texdata_perturbs_the_normal_as_rpict(tmp_path, monkeypatch):
    # three data arrays (two the same file, one coarser), each value through a 3-argument function (t_data);
    # strong enough that the untextured floor fails this comparison (rms 0.14 against rpict's textured one)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bump.cal").write_text(BUMP_CAL)
    (tmp_path / "bump.dat").write_text(BUMP_DAT)
    (tmp_path / "bump2.dat").write_text(BUMP2_DAT)
    view = ["-vp", "0", "-5", "2", "-vd", "0", "1", "-.35", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]
    ours, theirs = _pictures(TEXDATA, tmp_path, COMMON + view)
    radcompare.assert_matches(ours, theirs)


SMALL_PATTERNED_SOURCES = """
void plastic white 0 0 5 .6 .6 .6 0 0
!genbox white room 4 4 3 -i
void brightfunc dim 2 .4+.6*abs(Dx) . 0 0
dim light bulb 0 0 3 2e3 1.8e3 1.5e3
bulb sphere b1 0 0 4 1 3.8 1.5 .01
bulb sphere b2 0 0 4 3 3.8 1.2 .008
"""


def test_small_patterned_sources_are_drawn_with_their_patterns(tmp_path, monkeypatch):
    # sources narrower than a pixel are drawn by srcdraw's shadow rays, which see the source's patterns
    monkeypatch.chdir(tmp_path)
    view = ["-vp", "2", ".2", "1.5", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-vh", "90", "-vv", "70"]
    ours, theirs = _pictures(SMALL_PATTERNED_SOURCES, tmp_path, COMMON[:6] + ["-x", "40", "-y", "40", "-ab", "0"]
                             + view)
    assert theirs.max() > 100 * np.median(theirs)    # the bulbs are drawn
    radcompare.assert_matches(ours, theirs)


# patterns on the colours of materials that pass or bend rays, each in a scene that shows it (name: scene,
# view); rpict -dr 0 for the mirror, whose lamp image lighting the floor (a virtual source) is not built yet
PATTERNED_PASSING = {
    # a smooth trans panel between a lamp and the floor: the floor is lit through it in the pattern's colours
    # (m_normal's mcolor includes the pattern, shadow rays keep tspec of it)
    "trans shadow rays": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 0 3.5 .25
void colorfunc tint 4 .6+.4*sin(3*Px) .7 .6+.4*cos(2*Py) .
0
0
tint trans panel_mat 0 0 7 .8 .8 .8 0 0 .6 .9
panel_mat polygon panel 0 0 12 -2 -2 2  2 -2 2  2 2 2  -2 2 2
void plastic white 0 0 5 .7 .7 .7 0 0
white polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
""", ["-vp", "0", "-6", "1.5", "-vd", "0", "1", "-.3", "-vh", "80", "-vv", "60"]),
    # m_normal: a texture bends a smooth trans panel's transmitted ray (prdir = rdir - pert), not its shadow rays
    "trans transmitted ray": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 2 3.5 .25
void texfunc ripple 4 .3*sin(4*Px) .3*cos(3*Py) 0 .
0
0
ripple trans panel_mat 0 0 7 .8 .8 .8 0 0 .7 1
panel_mat polygon panel 0 0 12 -2 -2 2  2 -2 2  2 2 2  -2 2 2
void colorfunc checks 4 .3+.6*if(sin(5*Px)*sin(5*Py),1,0) .5 .5 .
0
0
checks plastic floor_mat 0 0 5 .7 .7 .7 0 0
floor_mat polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
""", ["-vp", "0", "-3", "4", "-vd", "0", ".6", "-1", "-vh", "60", "-vv", "50"]),
    # m_glass and m_mirror with textures: the perturbed normal sets glass's coefficients and reflected ray and
    # bends its transmitted ray (rdir + 2 (1 - n) pert); a mirror reflects about it; glass's pattern changes its
    # transmission only
    "textured glass and mirror": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 -1 3 .3
void texfunc ripple 4 .25*sin(5*Px) .2*cos(4*Pz) 0 .
0
0
void colorfunc tint 4 .5+.5*abs(sin(3*Px)) .8 .7 .
0
0
tint texfunc ripple2 4 .25*sin(5*Px) .2*cos(4*Pz) 0 .
0
0
ripple2 glass rippled 0 0 3 .9 .9 .9
ripple mirror wavy 0 0 3 .9 .8 .7
rippled polygon pane 0 0 12 -3 1 0  0 1 0  0 1 2.5  -3 1 2.5
wavy polygon mwall 0 0 12 0 2 0  3 2 0  3 2 2.5  0 2 2.5
void colorfunc checks 4 .3+.6*if(sin(5*Px)*sin(5*Py),1,0) .5 .5 .
0
0
checks plastic floor_mat 0 0 5 .7 .7 .7 0 0
floor_mat polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
floor_mat polygon back 0 0 12 -4 4 0  4 4 0  4 4 3  -4 4 3
""", ["-vp", "0", "-3", "1.5", "-vd", "0", "1", "-.1", "-vh", "70", "-vv", "55", "-dr", "0"]),
    # m_mirror: the reflected ray's coefficient is the mirror's colour times its patterns
    "mirror reflection": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 -1 3 .3
void colorfunc tint 4 .2+.8*abs(sin(3*Px)) .5 .2+.8*abs(cos(4*Pz)) .
0
0
tint mirror tinted 0 0 3 .9 .9 .9
tinted polygon glass_wall 0 0 12 -3 2 0  3 2 0  3 2 2.5  -3 2 2.5
void plastic white 0 0 5 .7 .6 .5 0 0
white polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
""", ["-vp", "0", "-3", "1.5", "-vd", "0", "1", "-.1", "-vh", "70", "-vv", "55", "-dr", "0"]),
    # m_dielectric with a texture: Fresnel's terms and both directions from the perturbed normal, each taken
    # back to the unperturbed one where it would turn through the surface (the lamp lights the room behind the
    # slab without shadow rays through it: those are not bent by textures here)
    "textured dielectric": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 2.2 2.4 .25
void texfunc ripple 4 .25*sin(6*Px) .2*cos(5*Pz) 0 .
0
0
ripple dielectric bumpy_glass 0 0 5 .9 .95 .9 1.5 0
!genbox bumpy_glass slab 2.4 .3 1.6 | xform -t -1.2 1 .2
void colorfunc smooth 4 .5+.4*sin(3*Px)*sin(3*Pz) .5 .5 .
0
0
smooth plastic wall_mat 0 0 5 .7 .7 .7 0 0
wall_mat polygon back 0 0 12 -4 3 0  4 3 0  4 3 3  -4 3 3
wall_mat polygon floor 0 0 12 -4 1.35 0  4 1.35 0  4 3 0  -4 3 0
""", ["-vp", "0", "-2", "1", "-vd", "0", "1", "0", "-vh", "50", "-vv", "40"]),
    # m_dielectric: each crossing's extinction is -log(colour x pattern) at that point (the inside path's
    # recomputed where it leaves), for the rays that see the ball and the shadow rays through it
    "dielectric absorption": ("""
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 -1 3.5 .25
void colorfunc tint 4 .5+.5*abs(sin(4*Px)) .9 .5+.5*abs(cos(3*Pz)) .
0
0
tint dielectric tinted_glass 0 0 5 .7 .8 .9 1.5 0
tinted_glass sphere ball 0 0 4 0 0 1 .8
void plastic white 0 0 5 .7 .7 .7 0 0
white polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
""", ["-vp", "0", "-4", "1.5", "-vd", "0", "1", "-.15", "-vh", "60", "-vv", "50"]),
}


@pytest.mark.parametrize("case", sorted(PATTERNED_PASSING))
def test_patterns_on_passing_and_bending_materials_match_rpict(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scene, view = PATTERNED_PASSING[case]
    ours, theirs = _pictures(scene, tmp_path, COMMON + view + ["-vu", "0", "0", "1"])
    radcompare.assert_matches(ours, theirs)
    if case == "textured glass and mirror":
        # the floor behind the rippled pane is lit through it: its shadow rays keep m_glass's transmission at
        # the perturbed normal (the unperturbed one gives an RMS error of 0.008 here)
        ok, msg = radcompare.check(ours, theirs, rms=0.002)
        assert ok, msg


def test_radiance_test_patterns_scene_matches_rpict(tmp_path, monkeypatch):
    """radiance-test's patterns.rif scene at -ab 0 (its reference picture's octree and view): nine saucers
    painted with fnoise3, colortext and brighttext lines and files, colorfunc noise and aliases that replace
    or inherit a material's modifier (m_alias: the alias's own modifier), under an IES-style brightdata
    fixture; the saucers are stacks of 55 thin cones (trace.hit_conic solves them in double).  Per pixel
    within radcompare's tolerances, the mean within 1%."""
    test_dir = SCENE_DIR / "radiance-test"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", f".:{test_dir}:{SCENE_DIR / 'fonts'}:{LIB}")
    files = ["basic.mat", "patterns.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "disks.rad",
             "rect_fixture.rad"]
    (tmp_path / "p.oct").write_bytes(run(["oconv", "-f", *files], cwd=test_dir))
    args = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "96", "-y", "96", "-vta", "-vp", "-0.2", "3.07", "2.78",
            "-vd", "-2.64", "-0.48", "-1.25", "-vh", "66.6667", "-vv", "37.5"]
    radcompare.assert_matches(*rpict_and_ours(args, "p.oct", tmp_path, raypath=[test_dir, SCENE_DIR / "fonts"]))


def test_same_expressions_compile_once_per_file_and_context(tmp_path):
    """A converted model gives each polygon a texfunc of its own with the same expressions and different
    real arguments: those share one program (compiled once).  The same expressions through different
    function files (different contexts: their own f) do not."""
    from radparse.reader import read_bytes
    from rpict_gpu.patterns.table import PatternSet
    (tmp_path / "a.cal").write_text("f(x) = x;\n")
    (tmp_path / "b.cal").write_text("f(x) = 2*x;\n")
    text = "".join(f"void colorfunc p{i} 4 f(A1) 1 1 a.cal 0 1 {i}\n" for i in range(50))
    text += "void colorfunc q 4 f(A1) 1 1 b.cal 0 1 3\n"
    scene = read_bytes(text.encode(), "t.rad")
    import os
    ps = PatternSet(searchpath=os.pathsep.join([str(tmp_path), str(LIB)]), cwd=str(tmp_path))
    rows = [ps.row(scene, i) for i in range(len(scene))]
    progs = {ps.rows[r]["prog"] for r in rows[:50]}
    assert len(progs) == 1 and ps.rows[rows[50]]["prog"] not in progs
    assert len({tuple(ps.rows[r]["reals"]) for r in rows[:50]}) == 50
