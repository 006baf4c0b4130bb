"""ashik2 (Radiance's rt/ashikhmin.c, the Ashikhmin-Shirley model) against real rpict, on Warp's CPU device.

A room lit from the ceiling and by two lamps (one near the floor, lighting it at grazing angles where
Schlick's factor weighs) holds four ashik2 surfaces: a floor patch brushed along a constant direction, one brushed in circles
(its orientation from a function file), a ball whose orientation has a transform and whose diffuse colour a
colorfunc stripes, and a ball oriented along z (at its poles the orientation falls back to a perpendicular and
the powers' harmonic mean).  With -st 1 the specular parts are below the sampling threshold (folded into the
ambient, given here by -av): both renderers compute the same deterministic picture, compared per pixel with
radcompare's tolerances and by mean within 1%.  At rpict's default -st the specular reflections are sampled
(ashiksamp); the means then agree within the noise of a 96 x 96 picture (2%).  The radiance-test inst scene's
ashik2 porsche (an instance whose modifier replaces its materials) is compared the same way."""

from __future__ import annotations


import numpy as np
import pytest

import radcompare
from radiance_tools import SCENES, rpict_and_ours, run
from rpict_gpu.cli import run as rpict_gpu
from rpict_gpu.picture import read_picture
from test_aniso import COMMON, VIEW, brushed_room

RT = SCENES / "radiance-test"

SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
bright sphere back_lamp 0 0 4 5.3 3.2 1.4 .12
bright sphere low_lamp 0 0 4 .2 3 .12 .06
void ashik2 brushed 4 1 0 0 . 0 8 .3 .25 .2 .5 .45 .4 8 200
void ashik2 circles 4 ux uy uz brushed.cal 0 8 .2 .2 .25 .3 .3 .35 40 3
void colorfunc stripes 4 1 .5+.5*sin(8*Px) 1 . 0 0
stripes ashik2 paint 6 0 0 1 . -rx 40 0 8 .5 .2 .2 .1 .1 .1 30 30
void ashik2 along 4 0 0 1 . 0 8 .4 .4 .4 .2 .2 .2 20 60
brushed polygon floor_patch 0 0 12 .5 .5 .001  2.9 .5 .001  2.9 5.5 .001  .5 5.5 .001
circles polygon floor_patch2 0 0 12 3.1 .5 .001  5.5 .5 .001  5.5 5.5 .001  3.1 5.5 .001
paint sphere ball 0 0 4 2 3.5 .6 .6
along sphere ball2 0 0 4 4.2 3.8 .8 .5
"""

@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return brushed_room(tmp_path_factory, "ashik", SCENE)


def test_ashikhmin_highlights_and_ambient_match_rpict(room):
    """dirashik's diffuse (with its Schlick factor) and specular lobes, the Fresnel-raised specular colour
    folded into the ambient, the pattern on the diffuse colour: per pixel."""
    ours, theirs = rpict_and_ours(COMMON + VIEW + ["-x", "60", "-y", "60", "-st", "1", "-av", ".05", ".05", ".05"],
                                  "room.oct", room)
    radcompare.assert_matches(ours, theirs)
    # deterministic on both sides: far closer than radcompare's test (its RMS 0.1 lets a 20% change in the
    # grazing-lit floor's Schlick factor through)
    ok, why = radcompare.check(ours, theirs, rms=0.01)
    assert ok, why


def test_sampled_ashikhmin_reflection_matches_rpict_in_the_mean(room, monkeypatch):
    ours, theirs = rpict_and_ours(COMMON + VIEW + ["-x", "96", "-y", "96"], "room.oct", room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.02, per_pixel=False)
    # the sampled reflections are there: the floor patches are brighter than with specular folded into -av 0,
    # by as much as in real rpict's pictures
    monkeypatch.chdir(room)
    args = COMMON + VIEW + ["-x", "96", "-y", "96", "-st", "1"]
    assert rpict_gpu([*args, "-o", str(room / "folded.hdr"), "room.oct"]) == 0
    folded = read_picture(room / "folded.hdr").pixels
    floor = slice(-ours.shape[0] // 4, None)
    gain_ours = ours[floor].mean() / folded[floor].mean()
    gain_theirs = theirs[floor].mean() / folded[floor].mean()
    assert gain_ours > 1.1 and abs(gain_ours - gain_theirs) < 0.02 * gain_theirs, (gain_ours, gain_theirs)


def test_orientation_along_the_normal_takes_the_harmonic_mean(tmp_path, monkeypatch):
    """A flat ashik2 oriented along its normal: getacoords_as's perpendicular and the harmonic mean of very
    different powers (real rpict also warns 'bad orientation vector' at every hit), per pixel as rpict; the
    same as the isotropic material of that mean power, and unlike the anisotropic one."""
    lamp = "void light bright 0 0 3 9 9 9\nbright sphere l 0 0 4 .3 0 2 .2\n"
    square = "m polygon p 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n"
    hmean = 2.0 / (1.0 / (10 + 1e-5) + 1.0 / (400 + 1e-5))
    for name, orient, powers in (("fb", "0 0 1", "10 400"), ("iso", "1 0 0", f"{hmean:.6f} {hmean:.6f}"),
                                 ("aniso", "1 0 0", "10 400")):
        (tmp_path / f"{name}.rad").write_text(lamp + f"void ashik2 m 4 {orient} . 0 8 .2 .2 .2 .5 .5 .5 {powers}\n"
                                              + square)
        (tmp_path / f"{name}.oct").write_bytes(run(["oconv", "-f", f"{name}.rad"], cwd=tmp_path))
    args = COMMON + ["-x", "32", "-y", "32", "-vp", "0", "-.5", "1.5", "-vd", "0", ".3", "-1", "-vu", "0", "1", "0",
                     "-st", "1", "-av", ".05", ".05", ".05"]
    ours, theirs = rpict_and_ours(args, "fb.oct", tmp_path)
    radcompare.assert_matches(ours, theirs)
    monkeypatch.chdir(tmp_path)
    pics = {}
    for name in ("iso", "aniso"):
        assert rpict_gpu([*args, "-o", f"{name}.hdr", f"{name}.oct"]) == 0
        pics[name] = read_picture(tmp_path / f"{name}.hdr").pixels
    assert np.allclose(ours, pics["iso"], rtol=1e-3, atol=1e-5)
    assert np.abs(ours - pics["aniso"]).max() > 0.05 * ours.max()


def test_bad_ashikhmin_arguments_are_fatal(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.rad").write_text("void ashik2 m 4 1 0 0 . 0 6 .2 .2 .2 .5 .5 .5\n"
                                      "m polygon p 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n")
    (tmp_path / "bad.oct").write_bytes(run(["oconv", "bad.rad"], cwd=tmp_path))
    out = tmp_path / "out.hdr"
    assert rpict_gpu(["-x", "8", "-y", "8", "-vp", "0", "0", "2", "-vd", "0", "0", "-1", "-vu", "0", "1", "0",
                      "-o", str(out), "bad.oct"]) != 0
    err = capsys.readouterr().err
    assert 'ashik2 "m": bad number of arguments' in err and "Traceback" not in err
    assert not out.exists()


def test_inst_scenes_ashikhmin_porsche_matches_rpict(tmp_path):
    """porsches.rad's second car: the frozen porsche.octf as an instance whose ashik2 modifier replaces its
    materials, lit by inst.rif's spotlights and fixtures; real rpict's picture per pixel where the car is."""
    import shutil
    for name in ("basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "porsche.octf",
                 "spotlights.rad", "rect_fixture.rad", "rect_fixture.dat", "glowbulb.rad"):
        shutil.copy(RT / name, tmp_path / name)
    text = (RT / "porsches.rad").read_text()
    (tmp_path / "porsche2.rad").write_text(text[text.index('void ashik2 "ashik mat"'):])
    files = ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "porsche2.rad", "spotlights.rad",
             "rect_fixture.rad", "glowbulb.rad"]
    (tmp_path / "inst.oct").write_bytes(run(["oconv", *files], cwd=tmp_path))
    view = ["-vp", "-0.2", "3.0728", "2.77765", "-vd", "-2.7336", "-0.482008", "-1.02483", "-vh", "45", "-vv", "45"]
    ours, theirs = rpict_and_ours(COMMON + view + ["-x", "48", "-y", "48", "-st", "1", "-ab", "0"], "inst.oct",
                                  tmp_path)
    radcompare.assert_matches(ours, theirs)
    # the car's pixels: where real rtrace's ray through each pixel centre meets the ashik2 modifier
    rays = run(["vwrays", "-ff", *view, "-x", "48", "-y", "48"], cwd=tmp_path)
    hit = run(["rtrace", "-h", "-ffa", "-om", "inst.oct"], cwd=tmp_path, input=rays).decode().splitlines()
    car = np.array([m.strip() == "ashik mat" for m in hit]).reshape(48, 48)
    assert car.sum() > 100 and theirs[car].mean() > 2 * theirs.mean()      # (it is there, and lit)
    radcompare.assert_matches(ours[car], theirs[car])


ALONG_NORMAL = """
void light bright 0 0 3 20 20 20
bright sphere lamp 0 0 4 0 0 3 .2
void plastic2 brushed 4 0 0 1 . 0 6 .5 .5 .5 .05 .05 .2
void ashik2 shiny 4 0 0 1 . 0 8 .5 .5 .5 .3 .3 .3 10 200
void plastic2 round 4 0 0 1 . 0 6 .5 .5 .5 .05 .1 .1
void ashik2 even 4 0 0 1 . 0 8 .5 .5 .5 .3 .3 .3 50 50.05
brushed polygon floor 0 0 12 -2 -2 0  0 -2 0  0 2 0  -2 2 0
shiny polygon floor2 0 0 12 0 -2 0  2 -2 0  2 2 0  0 2 0
round polygon wall 0 0 12 -2 2 0  2 2 0  2 2 2  -2 2 2
even polygon floor3 0 0 12 -2 -2 -.01  2 -2 -.01  2 -4 -.01  -2 -4 -.01
"""


def test_orientation_along_the_normal_warns_as_rpict(tmp_path, monkeypatch, capsys):
    """An orientation vector along the surface normal where the two roughnesses (powers) differ: rpict warns
    at every such hit, "illegal orientation vector" for plastic2 (getacoords) and "bad orientation vector"
    for ashik2 (getacoords_as); rpict-gpu names the same materials, once each.  Not where the axis is
    well defined (the wall) or the roughnesses agree (the last floor)."""
    import subprocess
    (tmp_path / "s.rad").write_text(ALONG_NORMAL)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    args = ["-vp", "0", "-4", "2", "-vd", "0", "1", "-.5", "-vu", "0", "0", "1", "-x", "32", "-y", "32"]

    def warnings(text):
        return [line.split(": warning - ", 1)[1] for line in text.splitlines() if ": warning - " in line]

    p = subprocess.run(["rpict", *args, "s.oct"], cwd=tmp_path, capture_output=True)
    assert p.returncode == 0
    theirs = warnings(p.stderr.decode())
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()

    def ours(*extra):
        assert rpict_gpu([*extra, *args, "-o", f"ours{len(extra)}.hdr", "s.oct"]) == 0
        return warnings(capsys.readouterr().err)

    assert len(theirs) > 10 and set(theirs) == {'illegal orientation vector for plastic2 "brushed"',
                                                 'bad orientation vector for ashik2 "shiny"'}
    assert sorted(ours()) == sorted(set(theirs))
    assert ours("-w-") == []
