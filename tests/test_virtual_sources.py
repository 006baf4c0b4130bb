"""Virtual light sources through planar mirrors (-dr, virtuals.c): light
reflected by a mirror onto other surfaces, per pixel against real rpict at
-ab 0, where Radiance is deterministic (-dj 0, -pj 0)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import radcompare
from radiance_tools import rpict_and_ours, run

COMMON = ["-x", "40", "-y", "40", "-ps", "1", "-pj", "0", "-ab", "0", "-w-"]
ROOM = """
void plastic white 0 0 5 .6 .6 .6 0 0
void mirror silver 0 0 3 .9 .8 .7
!genbox white room 4 4 3 -i
"""
UP = ["-vp", "2", ".2", "1.2", "-vd", "0", "1", ".6", "-vu", "0", "0", "1", "-vh", "90", "-vv", "70"]

SCENES = {
    # a ceiling panel facing down over a floor mirror: the ceiling gets its reflection
    "floor_mirror": (ROOM + """
void light bright 0 0 3 50 50 50
silver polygon floormirror 0 0 12  1 1 .01  3 1 .01  3 2.5 .01  1 2.5 .01
bright polygon lamp 0 0 12  1.8 3.2 2.5  2.2 3.2 2.5  2.2 2.8 2.5  1.8 2.8 2.5
""", UP),
    # a bulb before a wall mirror, a box shadowing part of the reflected light, and a mirror facing
    # away from the bulb (no virtual source), seen from the side
    "wall_mirror_shadowed": (ROOM + """
void light bright 0 0 3 80 80 80
bright sphere bulb 0 0 4 2.6 2 1.5 .08
silver polygon wallmirror 0 0 12  3.99 1 2.4  3.99 3 2.4  3.99 3 .4  3.99 1 .4
silver polygon awaymirror 0 0 12  .5 .5 .02  .5 1.2 .02  1.2 1.2 .02  1.2 .5 .02
!genbox white blocker .3 .3 .3 | xform -t 3.3 2.2 1.3
""", ["-vp", ".3", "2", "1.5", "-vd", "1", "0", "-.2", "-vu", "0", "0", "1", "-vh", "100", "-vv", "80"]),
    # the sun (a distant source) off a tilted mirror onto the underside of a canopy
    "sun_on_canopy": ("""
void plastic white 0 0 5 .6 .6 .6 0 0
void plastic grey 0 0 5 .3 .3 .3 0 0
void mirror silver 0 0 3 .9 .9 .9
void light solar 0 0 3 5e3 5e3 5e3
solar source sun 0 0 4 .3 -.6 .75 .53
grey polygon ground 0 0 12  -10 -10 0  10 -10 0  10 10 0  -10 10 0
white polygon canopy 0 0 12  -2 -1 3  -2 3 3  2 3 3  2 -1 3
silver polygon tilted 0 0 12  -1 -1 .5  1 -1 .5  1 .5 .9  -1 .5 .9
""", ["-vp", "0", "-6", "1.2", "-vd", "0", "1", ".35", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]),
    # two mirrors at a right angle: light relayed by both (-dr 2)
    "corner_dr2": (ROOM + """
void light bright 0 0 3 60 60 60
silver polygon m1 0 0 12  3.99 .01 2.5  3.99 2 2.5  3.99 2 .3  3.99 .01 .3
silver polygon m2 0 0 12  2 .01 2.5  3.99 .01 2.5  3.99 .01 .3  2 .01 .3
bright sphere bulb 0 0 4 3.3 .8 1.2 .1
""", ["-vp", ".4", "3.6", "1.5", "-vd", "1", "-1", "-.1", "-vu", "0", "0", "1", "-vh", "80", "-vv", "70",
      "-dr", "2"]),
    # a spotlight aimed at a floor mirror, and a glow within reach of part of the room
    "spot_and_glow": (ROOM + """
void spotlight beam 0 0 7 400 400 400 30 .3 0 -1
void glow halo 0 0 4 5 5 5 2.5
silver polygon floormirror 0 0 12  1 1 .01  3 1 .01  3 3 .01  1 3 .01
beam sphere spot 0 0 4 1.6 2 2.7 .05
halo sphere orb 0 0 4 3 3 1 .1
""", UP),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_virtual_sources_match_rpict(tmp_path, name):
    """Per pixel against rpict (its default -dr 1, or the scene's -dr), and the relayed light is really
    there: rpict -dr 0 differs from it by more than the tolerance."""
    rad, view = SCENES[name]
    (tmp_path / "s.rad").write_text(rad)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    ours, theirs = rpict_and_ours(COMMON + view, tmp_path / "s.oct", tmp_path)
    radcompare.assert_matches(ours, theirs)
    without = run(["rpict", *COMMON, *view, "-dr", "0", "-dt", "0", str(tmp_path / "s.oct")])
    from rpict_gpu.picture import read_picture
    m0 = radcompare.mean_radiance(read_picture(without).pixels)
    assert np.all(radcompare.mean_radiance(theirs) > 1.03 * m0)


def test_virtual_sources_compiled_only_with_mirrors_and_dr(tmp_path):
    """The virtual-source code is compiled in only where a mirror relays a source and -dr > 0; a sphere
    mirror gets Radiance's warning."""
    from radparse.octree import read_octree
    from rpict_gpu.compile import compile_scene
    rad, _ = SCENES["floor_mirror"]
    (tmp_path / "s.rad").write_text(rad + "silver sphere ball 0 0 4 3 3 .5 .3\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    oc = read_octree(str(tmp_path / "s.oct"))
    with_dr = compile_scene(oc.scene, "cpu", float(oc.cusize), dr=1)
    assert "virtual_sources" in with_dr.features
    assert with_dr.gpu.nsrc == 2 and len(with_dr.sources.kind) == 1
    assert any("ball" in n and "secondary sources not supported" in n for n in with_dr.notices)
    assert "virtual_sources" not in compile_scene(oc.scene, "cpu", float(oc.cusize), dr=0).features


def test_radiance_test_mirror_scene(tmp_path):
    """Radiance's own test of mirrors, virtual sources and antimatter (test/renders mirror.rif: the
    diorama, its end wall cut by antimatter_portal.rad behind blue glass, the water cube with its ruby
    bubble, the wall mirror whose pink alternate material the eye sees), with a gensky sky of the sunset's sun
    position in place of its photograph (the repository keeps no sunset.hdr), its sun, and mirror.rif's fisheye view, at -ab 0 (-st 1:
    the pink alternate's highlight is not sampled, so both renders are deterministic)."""
    import shutil
    from radiance_tools import SCENES as SCENE_DIR
    rt = SCENE_DIR / "radiance-test"
    files = ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "glass_pane.rad",
             "antimatter_portal.rad", "bubble_in_cube.rad", "mirror.rad", "fish.vf"]
    for f in files:
        shutil.copy(rt / f, tmp_path / f)
    (tmp_path / "sky.rad").write_text("""
!gensky -ang 1 69.5 -s
skyfunc glow sky_glow 0 0 4 1 1 1 0
sky_glow source sky 0 0 4 0 0 1 180
void light sol_light 0 0 3 2.5e4 2.5e4 2.5e4
sol_light source bigsun 0 0 4 -9.338e-01 -3.5e-01 1e-03 1
""")
    (tmp_path / "m.oct").write_bytes(run(["oconv", "-f", *files[:-1], "sky.rad"], cwd=tmp_path))
    args = ["-vf", "fish.vf", "-x", "64", "-y", "64", "-ps", "1", "-pj", "0", "-ab", "0", "-st", "1", "-w-"]
    ours, theirs = rpict_and_ours(args, tmp_path / "m.oct", tmp_path)
    radcompare.assert_matches(ours, theirs)
    from rpict_gpu.picture import read_picture
    without = read_picture(run(["rpict", *args, "-dr", "0", "-dt", "0", "m.oct"], cwd=tmp_path)).pixels
    assert np.all(radcompare.mean_radiance(theirs) > 1.1 * radcompare.mean_radiance(without))


def test_pretest_option_warns(tmp_path):
    """-dp sets rpict's pretest of virtual sources, which is not done here: one warning where the scene has
    virtual sources and -dp is given, none otherwise."""
    import subprocess
    import sys
    rad, view = SCENES["floor_mirror"]
    (tmp_path / "s.rad").write_text(rad)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    base = [sys.executable, "-m", "rpict_gpu", "-x", "8", "-y", "8", *view]
    p = subprocess.run([*base, "-dp", "256", "s.oct"], cwd=tmp_path, capture_output=True)
    assert p.returncode == 0 and p.stderr.count(b"-dp 256: virtual sources are not pretested") == 1
    assert p.stderr.count(b"-dp") == 1                  # that warning only
    p = subprocess.run([*base, "s.oct"], cwd=tmp_path, capture_output=True)
    assert p.returncode == 0 and b"pretested" not in p.stderr
