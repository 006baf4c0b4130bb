"""-ab 0 pictures against real rpict, on Warp's CPU device: one small scene
per feature, the same options on both (-ps 1 -pj 0), compared pixel by
pixel with Radiance's own test tolerance (radcompare -rel 0.007 -rms 0.1
-max 1.5) and by mean radiance within 1%.

rpict-gpu traces every shadow ray, which is rpict's estimate at -dt 0; the
comparisons give rpict -dt 0 so that both compute the same expectation."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import radcompare
from radiance_tools import SCENES as SCENE_DIR, our_picture, rpict_picture, run
from rpict_gpu.picture import read_picture

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

ROOM = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic grey 0 0 5 .4 .45 .5 .03 .1
void metal gold 0 0 5 .8 .6 .2 .9 0
void plastic shiny 0 0 5 .2 .3 .6 .05 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
grey polygon floor_patch 0 0 12 .5 .5 .001  5.5 .5 .001  5.5 5.5 .001  .5 5.5 .001
"""

SCENES_BY_FEATURE = {
    # polygon light, plastic only
    "plastic-polygon-light": ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
""",
    # a sphere as a source, sphere and bubble occluders, a pentagon light
    "spheres": ROOM + """
bright sphere bulb 0 0 4 3 3 2.5 .2
grey sphere ball 0 0 4 2 2.5 .6 .6
white bubble hollow 0 0 4 4.2 3.5 .5 .5
bright polygon penta 0 0 15 2.6 5.99 1.6  3.4 5.99 1.6  3.5 5.99 2.1  3 5.99 2.5  2.5 5.99 2.1
""",
    # a distant light (a sun) and a glow sky seen through a missing ceiling
    "distant": """
void plastic ground_mat 0 0 5 .3 .3 .3 0 0
void plastic box_mat 0 0 5 .6 .5 .4 0 0
void light sunlight 0 0 3 5e4 5e4 4.8e4
void glow sky_glow 0 0 4 .8 .9 1.2 0
sunlight source sun 0 0 4 .4 -.3 .8 .53
sky_glow source sky 0 0 4 0 0 1 180
ground_mat polygon ground 0 0 12 -20 -20 0  20 -20 0  20 20 0  -20 20 0
!genbox box_mat tower 2 2 4 | xform -t -1 3 0
""",
    # pure specular metal and plastic (Fresnel), reflections of the light
    "mirrors": ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
gold sphere gball 0 0 4 2.3 3.2 .7 .7
gold polygon mirror 0 0 12 5.99 1 .5  5.99 5 .5  5.99 5 2.5  5.99 1 2.5
shiny sphere sball 0 0 4 4 4 .5 .5
""",
    # cones, cups, cylinders, tubes and rings as occluders; a disc and a
    # cylinder as light sources
    "conics": ROOM + """
grey cone kone 0 0 8 1.5 4 0 1.5 4 1 .4 .1
grey cup kup 0 0 8 4.5 1.5 0 4.5 1.5 .8 .1 .4
grey cylinder cyl 0 0 7 2 1.5 0 2 1.5 1.2 .2
white tube tb 0 0 7 4 4.5 0 4 4.5 .8 .3
grey ring rg 0 0 8 3 3 .5 0 0 1 .1 .4
bright ring disc 0 0 8 3 3 2.98 0 0 -1 0 .3
bright cylinder tubelight 0 0 7 1 5.5 2.5 5 5.5 2.5 .04
""",
    # sources narrower than a pixel, drawn by their area (srcdraw.c)
    "tiny-sources": ROOM + """
bright polygon slit 0 0 15 5 5 2.99  5 5.4 2.99  5.3 5.6 2.99  5.6 5.3 2.99  5.5 5 2.99
bright cylinder thin_tube 0 0 7 1 5.8 1.5 5 5.8 1.5 .01
bright sphere pin 0 0 4 1 5.9 2.6 .015
bright polygon tri 0 0 9 2 5.99 2.0  2.05 5.99 2.0  2.02 5.99 2.05
""",
    # spotlights: a cone of light with a focal distance, black outside it
    "spotlights": ROOM + """
void spotlight spot_down 0 0 7 40 35 30 60 0 0 -.5
void spotlight spot_side 0 0 7 30 30 40 40 -1.5 .5 -.5
spot_down ring downlight 0 0 8 3 3 2.98 0 0 -1 0 .15
spot_side sphere sidelight 0 0 4 5 2 2 .1
spot_down polygon spotpanel 0 0 12 1.1 4.6 2.99  1.1 4.9 2.99  1.4 4.9 2.99  1.4 4.6 2.99
""",
    # illum: a source for shadow rays aimed at it, its alternate material
    # (or nothing) to every other ray, passed by shadow rays to other sources
    "illum": ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void illum ill_grey 1 grey 0 3 6 6 5
void illum ill_clear 0 0 3 3 3 4
ill_grey polygon lamp_face 0 0 12 5.99 2 .5  5.99 4 .5  5.99 4 2  5.99 2 2
ill_clear polygon veil 0 0 12 1 2 0  1 2 2.5  1 4 2.5  1 4 0
""",
    # glass: a window the sun shines through, and a pane in the room that
    # reflects and transmits (m_glass); shadow rays pass glass unrefracted
    "glass": """
void plastic ground_mat 0 0 5 .3 .3 .3 0 0
void plastic box_mat 0 0 5 .6 .5 .4 0 0
void light sunlight 0 0 3 5e4 5e4 4.8e4
void glass clear 0 0 3 .96 .96 .96
void glass tinted 0 0 4 .6 .8 .9 1.6
sunlight source sun 0 0 4 .4 -.3 .8 .53
ground_mat polygon ground 0 0 12 -20 -20 0  20 -20 0  20 20 0  -20 20 0
!genbox box_mat tower 2 2 4 | xform -t -1 3 0
clear polygon skylight 0 0 12 -3 1 2  3 1 2  3 6 2  -3 6 2
tinted polygon pane 0 0 12 -2 2 0  2 2 0  2 2 1.8  -2 2 1.8
box_mat sphere ball 0 0 4 1.5 4 .5 .5
""",
    # trans: translucent panels, smooth (shadow rays pass its pure
    # transmission) and rough (diffuse and specular transmission of direct light)
    "trans": ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void trans frosted 0 0 7 .8 .8 .7 .02 .1 .6 .2
void trans clearish 0 0 7 .6 .7 .8 .04 0 .7 .8
void trans leaf 0 0 7 .15 .4 .1 0 .1 .3 0
frosted polygon screen 0 0 12 1.5 2 0  1.5 2 1.8  1.5 4 1.8  1.5 4 0
clearish polygon diffuser 0 0 12 2.3 2.3 2.5  2.3 3.7 2.5  3.7 3.7 2.5  3.7 2.3 2.5
leaf sphere bush 0 0 4 4.3 3.5 .6 .6
""",
    # dielectric: a water-like ball and a coloured block in front of the
    # camera: refraction, total internal reflection, absorption inside
    "dielectric": ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void dielectric water 0 0 5 .98 .98 .99 1.33 0
void dielectric amber 0 0 5 .7 .5 .2 1.5 0
water sphere ball 0 0 4 3 2.2 1.3 .5
!genbox amber slab 1 .6 .8 | xform -t 1.2 2.5 .2
""",
    # glow with a reach (maxrad) as a local source
    "glow": ROOM + """
void glow lamp 0 0 4 15 12 9 4
lamp sphere lampball 0 0 4 3 3 2.3 .15
""",
}

VIEW = ["-vp", "3", ".3", "1.6", "-vd", "0", "1", "-.1", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "40", "-y", "40"]


@pytest.fixture(scope="module")
def octrees(tmp_path_factory):
    out = {}
    d = tmp_path_factory.mktemp("oct")
    for name, text in SCENES_BY_FEATURE.items():
        rad = d / f"{name}.rad"
        rad.write_text(text)
        oct_path = d / f"{name}.oct"
        oct_path.write_bytes(run(["oconv", "-f", str(rad)], cwd=d))
        out[name] = oct_path
    return out


@pytest.mark.parametrize("feature", list(SCENES_BY_FEATURE))
def test_feature_matches_rpict(feature, octrees, tmp_path):
    args = COMMON + VIEW
    radcompare.assert_matches(our_picture(args, octrees[feature], tmp_path), rpict_picture(args, octrees[feature]))


VIEWS = {
    "v": ["-vtv", "-vh", "70", "-vv", "50"],
    "l": ["-vtl", "-vp", "3", "3", "2.9", "-vd", "0", "0", "-1", "-vu", "0", "1", "0", "-vh", "5", "-vv", "4"],
    "c": ["-vtc", "-vp", "3", "3", "1.5", "-vh", "300", "-vv", "60"],
    "h": ["-vth", "-vp", "3", "3", "1", "-vd", "0", "0", "1", "-vu", "0", "1", "0", "-vh", "180", "-vv", "180"],
    "a": ["-vta", "-vp", "3", "3", "1", "-vd", "1", "0", "0", "-vh", "180", "-vv", "160"],
    "s": ["-vts", "-vp", "3", "3", "1", "-vd", "0", "1", "0", "-vh", "200", "-vv", "150"],
    "clip": ["-vp", "3", ".3", "1.6", "-vd", "0", "1", "0", "-vo", "2", "-va", "4.5", "-vs", ".2", "-vl", "-.1"],
}


@pytest.mark.parametrize("vt", list(VIEWS))
def test_view_types_match_rpict(vt, octrees, tmp_path):
    oct_path = octrees["spheres"]
    args = COMMON + VIEWS[vt]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


@pytest.mark.parametrize("opts", [["-dv-"], ["-bv-"], ["-av", ".1", ".05", ".02"], ["-lr", "1"],
                                  ["-ds", "0"], ["-ds", ".05"], ["-i"], ["-i", "-av", ".1", ".1", ".1"]])
def test_options_match_rpict(opts, octrees, tmp_path):
    oct_path = octrees["mirrors"]
    args = COMMON + VIEW + opts
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


def test_example_scene_mean(tmp_path):
    """The bundled example: its rough metal sphere is sampled (gaussamp), so
    only the mean is compared, at rpict's default -ds."""
    cwd = os.getcwd()
    os.chdir(EXAMPLES)
    try:
        args = ["-ps", "1", "-pj", "0", "-x", "48", "-y", "48", "-vf", "room.vf"]
        ours = our_picture(args, "room.oct", tmp_path)
        theirs = rpict_picture(args, "room.oct")
    finally:
        os.chdir(cwd)
    radcompare.assert_matches(ours, theirs, mean_tol=0.02, per_pixel=False)


@pytest.mark.parametrize("feature", ["mirrors", "spheres"])
def test_depth_file_matches_rpict(feature, octrees, tmp_path):
    """-z: the distance rpict writes per pixel (raydistance: through flat
    mirrors where the mirror image dominates), as raw floats."""
    oct_path = octrees[feature]
    args = COMMON + VIEW
    theirs_z = tmp_path / "theirs.z"
    run(["rpict", *args, "-dt", "0", "-z", str(theirs_z), str(oct_path)])
    ours_z = tmp_path / "ours.z"
    our_picture([*args, "-z", str(ours_z)], oct_path, tmp_path)
    a = np.fromfile(ours_z, dtype=np.float32)
    b = np.fromfile(theirs_z, dtype=np.float32)
    assert a.shape == b.shape
    close = np.abs(a - b) <= 1e-3 * np.maximum(np.abs(b), 1.0)
    assert close.mean() >= 0.99, f"{(~close).sum()} of {len(a)} depths differ"


OBJ = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
usemtl red
f 1 4 3 2
f 5 6 7 8
usemtl blue
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""


def test_instances_and_meshes_match_rpict(tmp_path, monkeypatch):
    """Octree instances and Radiance_tmesh meshes placed with transforms
    (scale, rotation, mirror), with their own materials or the instance's."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "part.rad").write_text("""
void plastic part_mat 0 0 5 .6 .3 .2 0 0
void metal part_metal 0 0 5 .7 .7 .7 .9 0
!genbox part_mat b 1 1 .5
part_metal sphere s 0 0 4 .5 .5 .9 .3
part_mat cylinder c 0 0 7 .5 .5 .5 .5 .5 .6 .1
""")
    (tmp_path / "part.oct").write_bytes(run(["oconv", "-f", "part.rad"], cwd=tmp_path))
    (tmp_path / "mats.rad").write_text("void plastic red 0 0 5 .7 .1 .1 0 0\nvoid plastic blue 0 0 5 .1 .1 .7 0 0\n")
    (tmp_path / "cube.obj").write_text(OBJ)
    run(["obj2mesh", "-a", "mats.rad", "cube.obj", "cube.rtm"], cwd=tmp_path)
    (tmp_path / "scene.rad").write_text(ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void instance i1 5 part.oct -t 1 3.5 0 0 0
grey instance i2 10 part.oct -rz 30 -s 1.3 -mx -t 4.5 3 0 0 0
void mesh m1 5 cube.rtm -t 2 4.5 0 0 0
white mesh m2 9 cube.rtm -s .5 -rz 45 -t 3.3 4.6 0 0 0
""")
    (tmp_path / "scene.oct").write_bytes(run(["oconv", "scene.rad"], cwd=tmp_path))
    args = COMMON + VIEW
    theirs = read_picture(run(["rpict", *args, "-dt", "0", "scene.oct"], cwd=tmp_path)).pixels
    radcompare.assert_matches(our_picture(args, "scene.oct", tmp_path / ".."), theirs)


def _smooth_obj() -> str:
    """A 16-sided cylinder with per-vertex normals (smooth shading), and a
    shiny plastic one (its highlights follow the interpolated normals)."""
    import math
    lines = []
    n = 16
    for k in range(n):
        a = 2 * math.pi * k / n
        c, s = math.cos(a), math.sin(a)
        lines += [f"v {0.4 * c:.6f} {0.4 * s:.6f} 0", f"v {0.4 * c:.6f} {0.4 * s:.6f} 1.2",
                  f"vn {c:.6f} {s:.6f} 0", f"vn {c:.6f} {s:.6f} 0"]
    lines.append("usemtl shiny")
    for k in range(n):
        a, b = 2 * k + 1, 2 * ((k + 1) % n) + 1
        lines.append(f"f {a}//{a} {b}//{b} {b + 1}//{b + 1} {a + 1}//{a + 1}")
    return "\n".join(lines) + "\n"


def test_smooth_mesh_normals_match_rpict(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mats.rad").write_text("void metal shiny 0 0 5 .8 .8 .8 .9 0\n")   # a mirror: faceting shows
    (tmp_path / "cyl.obj").write_text(_smooth_obj())
    run(["obj2mesh", "-a", "mats.rad", "cyl.obj", "cyl.rtm"], cwd=tmp_path)
    (tmp_path / "scene.rad").write_text(ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void mesh smooth 5 cyl.rtm -t 3 3.5 0 0 0
void mesh mirrored 8 cyl.rtm -mx -s .8 -t 1.8 2.5 0 0 0
""")
    (tmp_path / "scene.oct").write_bytes(run(["oconv", "scene.rad"], cwd=tmp_path))
    args = COMMON + VIEW
    theirs = read_picture(run(["rpict", *args, "-dt", "0", "scene.oct"], cwd=tmp_path)).pixels
    radcompare.assert_matches(our_picture(args, "scene.oct", tmp_path / ".."), theirs)


def test_cornell_box_dielectric_matches_rpict(tmp_path):
    """The Cornell box of scenes/cornell-box: plastic walls, a light, a dielectric
    sphere (refraction, Fresnel reflection, total internal reflection,
    refracted shadow rays) and a glass sphere."""
    where = SCENE_DIR / "cornell-box"
    oct_path = tmp_path / "c.oct"
    oct_path.write_bytes(run(["oconv", "-f", str(where / "cornell.rad")]))
    args = ["-vf", str(where / "cornell.vf"), *COMMON]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


@pytest.mark.parametrize("extra", [
    ["-vd", "0", "3", "-.3"], ["-vd", ".5", "1.5", "-.3", "-vh", "70"], ["-vd", "0", "3", "-.3", "-vo", ".8"],
    ["-vd", "0", "3", "-.3", "-vth", "-vh", "150", "-vv", "150"], ["-vd", "0", "3", "-.3", "-vta", "-vh", "150",
                                                                   "-vv", "150"],
    ["-vd", "0", "3", "-.3", "-vtc", "-vh", "180", "-vv", "70"], ["-vd", "0", "3", "-.3", "-vts", "-vh", "150",
                                                                  "-vv", "150"],
    ["-vd", "0", "3", "-.3", "-vtl", "-vh", "2", "-vv", "1.5"]],
    ids=["ahead", "oblique", "fore-clip", "fisheye", "angular", "cylindrical", "planisphere", "parallel"])
def test_depth_of_field_mean_matches_rpict(extra, octrees, tmp_path):
    """-pd: one random aperture point per pixel (jitteraperture), focused at
    |vd|, in every view type (a parallel view's rays all through the point
    |vd| ahead, as Radiance's; the others' moved along the view direction
    too) and with a fore clipping plane; both pictures are noisy, so only the
    means are compared."""
    oct_path = octrees["spheres"]
    args = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "64", "-y", "64", "-pd", ".15",
            "-vp", "3", ".3", "1.6", "-vu", "0", "0", "1", "-vh", "60", "-vv", "45", *extra]
    ours, theirs = our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path)
    # the few pixels that see the bulb (radiance 20) dominate a mean and vary
    # by 6% between two of rpict's own seeds: compare the rest, and their count
    lo, lt = ours.mean(-1), theirs.mean(-1)
    dim = (lo < 1.0) & (lt < 1.0)
    np.testing.assert_allclose(ours[dim].mean(0), theirs[dim].mean(0), rtol=0.03)
    assert abs(int((lo >= 1).sum()) - int((lt >= 1).sum())) <= 0.2 * max(1, int((lt >= 1).sum()))


MIRRORS = ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void mirror silver 0 0 3 .9 .85 .8
silver polygon wall_mirror 0 0 12 5.99 1 .3  5.99 5 .3  5.99 5 2.6  5.99 1 2.6
void mirror one_way 1 void 0 3 .9 .9 .9
one_way polygon window_mirror 0 0 12 .01 1 .5  .01 1 2.5  .01 4 2.5  .01 4 .5
void mirror painted 1 grey 0 3 .9 .9 .9
painted sphere ball 0 0 4 3 4 .6 .5
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
"""


@pytest.mark.parametrize("extra", [[], ["-bv-"], ["-lr", "2"]])
def test_mirror_matches_rpict_dr0(extra, tmp_path):
    """m_mirror without virtual sources (rpict -dr 0): a mirror ray per hit, the back black; a mirror
    whose alternate is void is invisible to every ray (shadow rays too), one with a material alternate
    is that material to every ray."""
    (tmp_path / "m.rad").write_text(MIRRORS)
    oct_path = tmp_path / "m.oct"
    oct_path.write_bytes(run(["oconv", "-f", "m.rad"], cwd=tmp_path))
    args = COMMON + ["-vp", "2", ".5", "1.5", "-vd", "1", ".8", "0", "-vh", "90", "-vv", "60", "-dr", "0", *extra]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


def test_mirror_with_virtual_sources_matches_rpict(tmp_path):
    """The same mirrors at rpict's default -dr 1: each mirror polygon relays the panel's light (the one
    whose alternate is void too: a shadow ray aimed through a mirror sees the mirror itself)."""
    (tmp_path / "m.rad").write_text(MIRRORS)
    oct_path = tmp_path / "m.oct"
    oct_path.write_bytes(run(["oconv", "-f", "m.rad"], cwd=tmp_path))
    args = COMMON + ["-vp", "2", ".5", "1.5", "-vd", "1", ".8", "0", "-vh", "90", "-vv", "60"]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


INTERFACE = ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void dielectric glass_body 0 0 5 .95 .97 .96 1.5 0
void interface water_in_glass 0 0 8 .7 .85 .95 1.33 .95 .97 .96 1.5
glass_body sphere bowl 0 0 4 3 3.5 .8 .7
water_in_glass sphere water 0 0 4 3 3.5 .8 .55
void interface tinted_air 0 0 8 .6 .9 .6 1.2 1 1 1 1
tinted_air sphere bubble_of_gas 0 0 4 1.8 2.8 .5 .35
"""


def test_interface_matches_rpict(tmp_path):
    """interface (m_dielectric between two media): water inside a glass bowl, each side's absorption
    (the inside's colour for rays that arrive from inside, the outside's for those from outside),
    refracted shadow rays through both."""
    (tmp_path / "i.rad").write_text(INTERFACE)
    oct_path = tmp_path / "i.oct"
    oct_path.write_bytes(run(["oconv", "-f", "i.rad"], cwd=tmp_path))
    args = COMMON + VIEW
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


IRRADIANCE_SCREENS = ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void dielectric water 0 0 5 .9 .9 .9 1.33 0
void interface pane 0 0 8 .9 .9 .9 1.5 1 1 1 1
void mirror silver 0 0 3 .9 .9 .9
void trans2 veil 4 0 1 0 . 0 8 .6 .7 .8 .2 .15 .05 .6 .4
water polygon s1 0 0 12 .8 3 .3  1.8 3 .3  1.8 3 1.3  .8 3 1.3
pane polygon s2 0 0 12 2 3 .3  2.9 3 .3  2.9 3 1.3  2 3 1.3
silver polygon s3 0 0 12 3.1 3 .3  4 3 .3  4 3 1.3  3.1 3 1.3
veil polygon s4 0 0 12 4.2 3 .3  5.2 3 .3  5.2 3 1.3  4.2 3 1.3
"""


def test_irradiance_picture_passes_transparent_materials_and_flattens_the_rest(tmp_path):
    """-i (raytrace.c raytirrad): a primary ray passes what istransp names (dielectric, interface and trans2
    among them) and sees every other material, a mirror included, as the white Lambertian surface."""
    (tmp_path / "s.rad").write_text(IRRADIANCE_SCREENS)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = COMMON + VIEW + ["-i", "-dr", "0"]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path))


SPECULAR_SAMPLES = ROOM + """
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
void metal rough_gold 0 0 5 .8 .6 .2 .9 .25
void plastic gloss 0 0 5 .1 .2 .6 .2 .15
rough_gold sphere ball 0 0 4 2 3.5 .6 .6
rough_gold sphere ball2 0 0 4 4 3.5 .6 .6
gloss polygon floor_gloss 0 0 12 .5 .5 .002  5.5 .5 .002  5.5 5.5 .002  .5 5.5 .002
"""


def test_multiple_specular_samples_match_rpict_in_the_mean(tmp_path):
    """-ss 16 (normal.c gaussamp): rpict takes 16 x weight samples, each weighted 2 / (1 + rod / (out . N)),
    their sum times nstarget / ntrials; rpict-gpu's one weighted trial has that expectation.  The difference
    from -ss 1 is about 1.5% here; ours agrees with rpict at -ss 16 within 0.5% (300 x 216 pixels)."""
    (tmp_path / "s.rad").write_text(SPECULAR_SAMPLES)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "300", "-y", "216", "-vp", "3", ".3", "1.6", "-vd", "0", "1",
            "-.25", "-vu", "0", "0", "1", "-vh", "70", "-vv", "50"]
    theirs16 = radcompare.mean_radiance(rpict_picture([*args, "-ss", "16"], oct_path))
    theirs1 = radcompare.mean_radiance(rpict_picture([*args, "-ss", "1"], oct_path))
    ours16 = radcompare.mean_radiance(our_picture([*args, "-ss", "16"], oct_path, tmp_path))
    assert theirs1.sum() > 1.008 * theirs16.sum()                 # -ss matters in this scene
    assert np.all(np.abs(ours16 - theirs16) <= 0.005 * theirs16), f"{ours16} vs rpict {theirs16}"
