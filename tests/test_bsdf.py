"""BSDF and aBSDF (Radiance's rt/m_bsdf.c with libBSDF's Klems matrices and tensor trees, materials/bsdf.py,
bsdf_tree.py) against real rpict, on Warp's CPU device.

A room whose west wall is a window of files real wrapBSDF makes here from matrices (a transmission with a peak along
the view and a floor, front and back reflections with floors of their own, so that every component has a Lambertian
part; grey, and bluish through CIE-X and CIE-Z blocks): a third thin BSDF in colour, a third a grey BSDF proxy
(thickness .1) for the slats just inside it, a third grey aBSDF; outside a sky, a sun and the ground, inside a lamp;
on the floor a panel of radiance-test's sawtooth.xml (genBSDF's front reflection only) with added diffuse
reflectance, another in an instance (turned, its up vector with it), a mixture of one with plastic, and a small one
whose up vector lies along its normal; tensor trees (bsdf_trees.py) on the east wall and standing in the room. The
aBSDF's "through" component passes the sun's shadow rays onto the floor and view rays straight through; the proxy
passes view and shadow rays to the slats and only its outside's specular and ambient rays see it, its transmitted
samples leaving from past the slats. Per pixel with -st 1 -ss 0 (the matrices' specular parts below the threshold,
folded into the diffuse; no jitter: deterministic), from inside, from outside, toward the floor and the panels, with
-bv- and with -i; by mean with the default sampling (-st .15 -ss 1: one sampled reflected and transmitted ray per
hit, direct_specular_OK's jittered evaluations); at -ab 1 from inside and from outside (where the ground's ambient
rays see the proxy); and the errors."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import radcompare
from bsdf_trees import make_trees
from radiance_tools import BIN, SCENES, env, rpict_and_ours, run
from radparse.bsdf import KLEMS
from rpict_gpu.cli import run as rpict_gpu

ROOM = """
void plastic white 0 0 5 .6 .6 .6 0 0
void plastic floor 0 0 5 .3 .25 .2 0 0
floor polygon f 0 0 12  0 0 0  0 4 0  4 4 0  4 0 0
white polygon c 0 0 12  0 0 3  4 0 3  4 4 3  0 4 3
white polygon w1 0 0 12  0 0 0  4 0 0  4 0 3  0 0 3
white polygon w2 0 0 12  0 4 0  0 4 3  4 4 3  4 4 0
white polygon w3 0 0 12  4 0 0  4 4 0  4 4 3  4 0 3
floor polygon ground 0 0 12  -10 -6 -.01  0 -6 -.01  0 10 -.01  -10 10 -.01
void BSDF win
6 0 colour.xml 0 0 1 .
0
0
win polygon window 0 0 12  0 0 0  0 0 3  0 1.3 3  0 1.3 0
void BSDF pwin
6 .1 window.xml 0 0 1 .
0
0
pwin polygon pwindow 0 0 12  0 1.3 0  0 1.3 3  0 2.6 3  0 2.6 0
!for z in .3 .8 1.3 1.8 2.3 2.8; do genbox white slat$z .08 1.3 .02 | xform -t .01 1.3 $z; done
void aBSDF awin
5 window.xml 0 0 1 .
0
0
awin polygon awindow 0 0 12  0 2.6 0  0 2.6 3  0 4 3  0 4 0
void BSDF saw
6 0 sawtooth.xml -1 0 0 .
0
3 .05 .05 .05
saw polygon panel 0 0 12  2 .5 .01  3.5 .5 .01  3.5 2 .01  2 2 .01
void BSDF sawbad
6 0 sawtooth.xml 0 0 1 .
0
0
sawbad polygon badpanel 0 0 12  3.5 3.5 .01  3.9 3.5 .01  3.9 3.9 .01  3.5 3.9 .01
void instance turned
7 panel.oct -rz 30 -t 2 2.3 .01
0
0
void plastic pink 0 0 5 .4 .2 .2 0 0
void BSDF saw2
6 0 sawtooth.xml -1 0 0 .
0
0
void mixfunc sawmix
4 saw2 pink if(sin(Px*6),1,0) .
0
0
sawmix polygon mixpanel 0 0 12  .3 2.5 .01  1.2 2.5 .01  1.2 3.4 .01  .3 3.4 .01
void BSDF gloss
6 0 gloss3.xml 0 0 1 .
0
0
gloss polygon glosspanel 0 0 12  3.99 .3 .5  3.99 .3 1.7  3.99 1.5 1.7  3.99 1.5 .5
void BSDF red
6 0 col3.xml 0 0 1 .
0
0
red polygon redpanel 0 0 12  3.99 2.5 .5  3.99 3.7 .5  3.99 3.7 1.7  3.99 2.5 1.7
void BSDF aniso
6 0 col4.xml 0 0 1 .
0
0
aniso polygon standing 0 0 12  2.6 3 0  2.6 3.9 0  2.6 3.9 1.2  2.6 3 1.2
void light lamp 0 0 3 40 40 40
lamp sphere bulb 0 0 4 3 1.2 2.5 .15
void glow skyglow 0 0 4 2 2.5 3 0
skyglow source sky 0 0 4 -1 0 .3 180
void light sunl 0 0 3 1e5 1e5 1e5
sunl source sun 0 0 4 -0.8 -0.3 0.5 0.53
"""
INSIDE = ["-vp", "3.5", "2", "1.6", "-vd", "-1", "0", "0", "-vu", "0", "0", "1", "-vh", "60", "-vv", "50"]
OUTSIDE = ["-vp", "-3", "2", "1.6", "-vd", "1", "0", "-.1", "-vu", "0", "0", "1", "-vh", "60", "-vv", "50"]
PANEL = ["-vp", "1", "3.5", "2", "-vd", "1", "-1", "-1", "-vu", "0", "0", "1", "-vh", "60", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-x", "48", "-y", "48"]
FLAT = ["-st", "1", "-ss", "0"]


def _window(d) -> None:
    """window.xml (grey) and colour.xml (bluish): Klems Full matrices through real wrapBSDF (rows: outgoing
    patches)."""
    b = KLEMS["lbnl/klems full"]
    n, ohm = b.nangles, b.ohm()
    rng = np.random.default_rng(7)
    mats = {"tf": 0.06 + 0.15 * np.eye(n) / ohm[None, :] + rng.uniform(0, 0.02, (n, n)),
            "rf": 0.1 + rng.uniform(0, 0.2, (n, n)), "rb": 0.05 + rng.uniform(0, 0.1, (n, n))}
    for k, m in mats.items():
        np.savetxt(d / f"{k}.txt", m, fmt="%.6g")
    (d / "window.xml").write_bytes(run(["wrapBSDF", "-a", "kf", "-tf", "tf.txt", "-rf", "rf.txt", "-rb", "rb.txt"],
                                       cwd=d))
    # colour.xml: the same, bluish (CIE-X and CIE-Z blocks)
    args = ["-a", "kf"]
    for k, m in mats.items():
        np.savetxt(d / f"{k}x.txt", m * rng.uniform(0.7, 0.8, m.shape), fmt="%.6g")
        np.savetxt(d / f"{k}z.txt", m * rng.uniform(1.2, 1.4, m.shape), fmt="%.6g")
        args += ["-s", "Visible", f"-{k}", f"{k}.txt", "-s", "CIE-X", f"-{k}", f"{k}x.txt", "-s", "CIE-Z",
                 f"-{k}", f"{k}z.txt"]
    (d / "colour.xml").write_bytes(run(["wrapBSDF", *args], cwd=d))


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("bsdf")
    _window(d)
    make_trees(d)
    shutil.copy(SCENES / "radiance-test" / "sawtooth.xml", d / "sawtooth.xml")
    (d / "panel.rad").write_text("void BSDF saw\n6 0 sawtooth.xml -1 0 0 .\n0\n3 .05 .05 .05\n"
                                 "saw polygon p 0 0 12  0 0 0  1.5 0 0  1.5 1.5 0  0 1.5 0\n")
    (d / "panel.oct").write_bytes(run(["oconv", "-f", "panel.rad"], cwd=d))
    (d / "room.rad").write_text(ROOM)
    (d / "room.oct").write_bytes(run(["oconv", "room.rad"], cwd=d))
    return d


TREES = ["-vp", "1.6", "2.2", "1.3", "-vd", "1", "0", "-.15", "-vu", "0", "0", "1", "-vh", "70", "-vv", "55"]
BEHIND = ["-vp", "3.6", "3.4", "1", "-vd", "-1", "0", "-.1", "-vu", "0", "0", "1", "-vh", "50", "-vv", "50"]
# tensor trees: on the east wall an isotropic glossy panel (front reflection) and one in colour (its back: the
# colour lost, its values in the sharpened red primary's), standing in the room an anisotropic one in colour (back
# reflection and transmission), seen from its back and (BEHIND) from its front, through it
FLOOR = ["-vp", "3.5", "2", "1.6", "-vd", "-1", ".3", "-.6", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]
TOP = ["-vp", "2", "3", "2.9", "-vd", "0", "0", "-1", "-vu", "0", "1", "0", "-vh", "80", "-vv", "80"]  # the turned
# instance of the panel (its up vector turned with it) and the mixture of a BSDF and plastic


@pytest.mark.parametrize("view,extra", [(INSIDE, FLAT), (OUTSIDE, FLAT), (PANEL, FLAT), (FLOOR, FLAT), (TOP, FLAT),
                                        (TREES, FLAT), (BEHIND, FLAT), (INSIDE, ["-bv-"]), (INSIDE, ["-i"])],
                         ids=["inside", "outside", "panel", "floor", "instance-and-mixture", "trees", "tree-front",
                              "backfaces-invisible", "irradiance"])
def test_bsdf_matches_rpict(room, view, extra):
    """Per pixel: at most 2 of the 2304 pixels beyond 0.1 in radcompare's relative error (an edge that float32 and
    double split differently: measured, at most 1 here), and the RMS of the others at most 0.01 (measured: 0.0002
    or less before the instance and the mixture were added, 0.01 with their patterned edges in view)."""
    ours, theirs = rpict_and_ours(COMMON + view + ["-ab", "0", *extra], "room.oct", room)
    assert radcompare.mean_radiance(theirs).max() > 0.01
    radcompare.assert_matches(ours, theirs, mean_tol=0.01, per_pixel=False)
    e = np.sort(radcompare.errors(ours, theirs).reshape(-1))
    assert float(np.sqrt(np.mean(e[:-2] ** 2))) <= 0.01
    assert int((e > 0.1).sum()) <= 2


@pytest.mark.parametrize("view", [INSIDE, OUTSIDE, PANEL, TREES, BEHIND],
                         ids=["inside", "outside", "panel", "trees", "tree-front"])
def test_bsdf_sampled_matches_rpict(room, view):
    """The default -st and -ss: sampled specular rays and jittered source evaluations; the mean within 3% (the
    noise of a 64 x 64 picture with the sampled panels and windows in view).  Not toward the sunlit floor, whose
    panels' highlights of the sun make rpict's own 64 x 64 and 192 x 192 means differ by 9% (ours within 0.6% of
    rpict's at 192 x 192)."""
    ours, theirs = rpict_and_ours(["-ps", "1", "-pj", "0", "-x", "64", "-y", "64"] + view + ["-ab", "0"], "room.oct",
                                  room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.03, per_pixel=False)


@pytest.mark.parametrize("view", [PANEL, OUTSIDE, TREES], ids=["inside", "outside", "trees"])
def test_bsdf_ambient_matches_rpict(room, view):
    """-ab 1 (no cache): ambient from both sides of the windows, about their perturbed normals, and through the
    proxy; the mean within 3% (measured at 48 x 48 with -ad 256: 0.05% to 0.15%)."""
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", *view, "-ab", "1", "-aa", "0", "-ad", "128"]
    radcompare.assert_matches(*rpict_and_ours(args, "room.oct", room), mean_tol=0.03, per_pixel=False)


def test_bsdf_illegal_orientation(room, capsys):
    """The small panel's up vector along its normal: rpict's warning (once here; rpict repeats it at every ray
    that hits it), and black there (the picture per pixel as above)."""
    view = ["-vp", "2", "2", "1.6", "-vd", "1", "1", "-1", "-vu", "0", "0", "1", "-vh", "40", "-vv", "40"]
    args = COMMON + view + ["-ab", "0"] + FLAT
    theirs = subprocess.run([str(BIN / "rpict"), *args, "room.oct"], cwd=room, env=env(), capture_output=True)
    warning = {line for line in theirs.stderr.decode().splitlines() if "warning" in line}
    assert len(warning) == 1 and "sawbad" in warning.copy().pop(), warning
    ours, theirs = rpict_and_ours(args, "room.oct", room)
    assert capsys.readouterr().err.count(warning.pop().replace("rpict:", "rpict-gpu:")) == 1
    e = radcompare.errors(ours, theirs)
    assert float(np.sqrt(np.mean(e * e))) <= 0.01


@pytest.mark.parametrize("replace,message,says", [("sawtooth.xml -1", "missing.xml -1", "cannot find"),
                                                  ("sawtooth.xml -1", "tt.xml -1", "Extra characters")],
                         ids=["missing", "broken-tree"])
def test_bsdf_bad_file(room, capsys, replace, message, says):
    """A BSDF file not found, or a tensor tree with a brace missing: one line, fatal, nothing on stdout."""
    (room / "tt.xml").write_text((room / "gloss3.xml").read_text().replace("</ScatteringData>", "}</ScatteringData>"))
    (room / "b2.rad").write_text(ROOM.replace(*((replace, message))))
    (room / "b2.oct").write_bytes(run(["oconv", "b2.rad"], cwd=room))
    import os
    here = os.getcwd()
    os.chdir(room)
    try:
        rc = rpict_gpu([*COMMON, *PANEL, "-o", "never.hdr", "b2.oct"])
    finally:
        os.chdir(here)
    err = capsys.readouterr().err
    assert rc != 0 and not (room / "never.hdr").exists()
    lines = [ln for ln in err.splitlines() if ln.startswith(("rpict-gpu: fatal - ", "rpict-gpu: system - "))]
    assert len(lines) == 1 and says in lines[0], err
