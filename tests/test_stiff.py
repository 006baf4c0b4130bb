"""Stiff and extreme cases: what must not break, each against real rpict or the analytic value.

Every picture must be finite and non-negative; beyond that each case states its own comparison:
per pixel with radcompare's tolerances where both programs are deterministic (-ab 0, every pixel
traced), mean radiance where they sample, the analytic value where there is one.

RPICT_GPU_STIFF_SCALE=N multiplies every picture's size by N: bench/stiff_gpu.sh runs the suite so on the
GPU machine (the full-size pass); CI runs it at 1 on the CPU device."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import radcompare
from radiance_tools import our_picture, rpict_picture, run

SCALE = int(os.environ.get("RPICT_GPU_STIFF_SCALE", "1"))


def _size(x, y=None):
    """-x and -y of a picture of x by y pixels at the suite's scale."""
    return ["-x", str(x * SCALE), "-y", str((y or x) * SCALE)]


COMMON = ["-ps", "1", "-pj", "0", "-dj", "0", *_size(40)]
ROOM = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic grey 0 0 5 .4 .45 .5 .03 .1
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
grey sphere ball 0 0 4 4 2 .5 .5
"""
VIEW = ["-vd", "0", "1", "-.1", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]


def _octree(tmp_path, text, name="s"):
    rad = tmp_path / f"{name}.rad"
    rad.write_text(text)
    oct_path = tmp_path / f"{name}.oct"
    oct_path.write_bytes(run(["oconv", "-f", str(rad)], cwd=tmp_path))
    return oct_path


def _ours(args, oct_path, tmp_path):
    pix = our_picture(args, oct_path, tmp_path)
    assert np.all(np.isfinite(pix)) and pix.min() >= 0.0
    return pix


# at SCALE > 1 every edge crosses SCALE times as many pixel centres, and float32's edges (ours) land a fraction
# of a pixel from double precision's (rpict's) at a few of them: 2 of 102,400 pixels of the slats' shadow edges
# at 8 times the size; the largest error is then taken over a pixel's neighbours, the RMS still pixel for pixel
EDGE_SHIFT = SCALE > 1


def test_scene_far_from_the_origin_matches_rpict(tmp_path):
    # xform -t 1e5 1e5 0: float32 has ~8 mm of resolution there; the device frame is the scene's centre
    _octree(tmp_path, ROOM, "near")
    far = _octree(tmp_path, run(["xform", "-t", "100000", "100000", "0", "near.rad"], cwd=tmp_path).decode(), "far")
    eye = ["-vp", "100003", "100000.3", "1.6"]
    args = COMMON + VIEW + eye + ["-ab", "0"]
    radcompare.assert_matches(_ours(args, far, tmp_path), rpict_picture(args, far), edge_shift=EDGE_SHIFT)
    # the cache: records and the ambient file in world coordinates; rpict samples too, so the means agree
    amb = tmp_path / "far.amb"
    cached = COMMON + VIEW + eye + ["-ab", "1", "-aa", ".15", "-ad", "256", "-as", "64", "-ar", "32"]
    c = _ours(cached + ["-af", str(amb)], far, tmp_path)
    radcompare.assert_matches(c, rpict_picture(cached, far), mean_tol=0.05, per_pixel=False, edge_shift=EDGE_SHIFT)
    from rpict_gpu.ambient.ambfile import read_records
    pos = read_records(str(amb))["pos"]
    assert len(pos) > 10 and np.all(np.abs(pos[:, :2] - 100003) < 5)


SUN_AND_GLASS = """
!gensky 6 21 12 +s -a 40 -o 100 -m 105
skyfunc glow sky_glow 0 0 4 .986 .986 1.205 0
sky_glow source sky 0 0 4 0 0 1 180
void plastic ground 0 0 5 .3 .3 .3 0 0
ground polygon floor 0 0 12 -10 -10 0  10 -10 0  10 10 0  -10 10 0
void glass pane 0 0 3 .86 .86 .86
pane polygon window 0 0 12 -1 2 0.01  1 2 0.01  1 2 2  -1 2 2
"""


@pytest.mark.parametrize("width", ["2", ".7"])
def test_sun_of_millions_seen_directly_and_through_glass(width, tmp_path):
    # gensky's sun is about 6e6 W/sr/m2 in a 0.5 degree disc: a narrow view centred on it, half the
    # frame seen through a pane; at 0.7 degrees a pixel is 0.015 degrees, finer than float32's
    # 2 pi (1 - d.s) resolves near the disc's edge (trace.cone_solid_angle computes it another way)
    lines = run(["gensky", "6", "21", "12", "+s", "-a", "40", "-o", "100", "-m", "105"]).decode().splitlines()
    k = lines.index("solar source sun")             # then 0, 0 and "4 dx dy dz 0.533"
    d = [float(v) for v in lines[k + 3].split()[1:4]]
    oct_path = _octree(tmp_path, SUN_AND_GLASS)
    eye = np.array([0.0, -1.0, 1.0])
    at = eye + 5 * np.array(d)
    args = ["-ps", "1", "-pj", "0", "-dj", "0", *_size(48), "-ab", "0", "-vp", *map(str, eye),
            "-vd", *map(str, at - eye), "-vu", "0", "0", "1", "-vh", width, "-vv", width, "-vs", "0"]
    ours = _ours(args, oct_path, tmp_path)
    theirs = rpict_picture(args, oct_path)
    assert theirs.max() > 1e6                      # the sun is in the frame
    radcompare.assert_matches(ours, theirs, edge_shift=EDGE_SHIFT)


TINY = """
void plastic white 0 0 5 .6 .6 .6 0 0
!genbox white room 4 4 3 -i
void light ringlight 0 0 3 7500 7500 7500
ringlight ring halo 0 0 8 2 2 2.9  0 0 -1  0 .02
void light bulb 0 0 3 2e4 1.8e4 1.5e4
bulb sphere b1 0 0 4 1 1 2.5 .005
bulb sphere b2 0 0 4 1.02 1 2.5 .005
bulb sphere b3 0 0 4 1 1.02 2.5 .005
bulb sphere b4 0 0 4 3 3 1.2 .003
"""


def test_tiny_intense_sources(tmp_path):
    # a ring light of radius 0.02 and radiance 7500, and a cluster of 5 mm bulbs of radiance 2e4
    oct_path = _octree(tmp_path, TINY)
    args = COMMON + ["-ab", "0", "-vp", "2", ".2", "1.5", "-vd", "0", "1", ".2", "-vu", "0", "0", "1", "-vh", "90",
                     "-vv", "70"]
    radcompare.assert_matches(_ours(args, oct_path, tmp_path), rpict_picture(args, oct_path), edge_shift=EDGE_SHIFT)


THIN = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic slat_mat 0 0 5 .8 .8 .8 .02 .05
void glow sky 0 0 4 2 2 2.5 0
sky source skysrc 0 0 4 0 0 1 180
void light sunlight 0 0 3 1e5 1e5 1e5
sunlight source sun 0 0 4 .3 -.5 .8 .5
white polygon floor 0 0 12 -3 -3 0  3 -3 0  3 3 0  -3 3 0
white polygon almost_floor 0 0 12 -1 -1 1e-5  1 -1 1e-5  1 1 1e-5  -1 1 1e-5
white polygon zero_area 0 0 12 0 0 1  1 0 1  2 0 1  3 0 1
white polygon collinear 0 0 9 0 0 .5  1 1 .5  2 2 .5
!genbox slat_mat slat .02 4 .2 | xform -t -.5 -2 1 -a 20 -t .1 0 0
"""


def test_thin_coplanar_and_degenerate_geometry(tmp_path):
    # 2 cm slats lit by a sun, a polygon 10 microns above another, zero-area and collinear polygons
    oct_path = _octree(tmp_path, THIN)
    args = COMMON + ["-ab", "0", "-vp", "1.5", "-4", "3", "-vd", "-.3", "1", "-.6", "-vu", "0", "0", "1",
                     "-vh", "60", "-vv", "60"]
    radcompare.assert_matches(_ours(args, oct_path, tmp_path), rpict_picture(args, oct_path), edge_shift=EDGE_SHIFT)


def test_grazing_view_along_a_floor(tmp_path):
    oct_path = _octree(tmp_path, ROOM)
    args = COMMON + ["-ab", "0", "-vp", "0.2", "3", "0.002", "-vd", "1", "0", "0.0005", "-vu", "0", "0", "1",
                     "-vh", "60", "-vv", "10"]
    radcompare.assert_matches(_ours(args, oct_path, tmp_path), rpict_picture(args, oct_path), edge_shift=EDGE_SHIFT)


def test_closed_sphere_of_reflectance_095_at_twenty_bounces(tmp_path):
    # the integrating sphere (tests/test_ambient.py) at rho .95, -ab 20 without the cache: the analytic
    # 179 Phi / S (1 - rho^21) / (1 - rho) within 3% (the bulb's shadow and sampling noise)
    rho, R, r0, L, ab = 0.95, 1.0, 0.05, 100.0, 20
    oct_path = _octree(tmp_path, f"void plastic wall 0 0 5 {rho} {rho} {rho} 0 0\nvoid light lamp 0 0 3 {L} {L} {L}\n"
                                 f"wall bubble shell 0 0 4 0 0 0 {R}\nlamp sphere bulb 0 0 4 0 0 0 {r0}\n")
    phi = 4 * math.pi * r0 ** 2 * math.pi * L
    expected = 179.0 * phi / (4 * math.pi * R ** 2) * (1 - rho ** (ab + 1)) / (1 - rho)
    args = ["-i", "-ab", str(ab), "-aa", "0", "-ad", "128", "-lw", "1e-6", "-lr", "40", "-ps", "1", "-pj", "0",
            *_size(12), "-vta", "-vp", ".2", "0", "0", "-vd", "1", "0", "0", "-vh", "120", "-vv", "120"]
    ours = _ours(args, oct_path, tmp_path)
    lum = 179.0 * (ours.reshape(-1, 3) @ np.array([0.265, 0.670, 0.065]))
    assert abs(lum.mean() - expected) <= 0.03 * expected, (lum.mean(), expected)


@pytest.mark.parametrize("extra", [["-ad", "1", "-aa", "0"], ["-aa", "1e-3", "-ad", "64"], ["-aa", "1", "-ad", "64"],
                                   ["-lw", "0", "-aa", "0", "-ad", "16"], ["-lr", "0", "-aa", "0", "-ad", "16"],
                                   ["-ab", "20", "-aa", "0", "-ad", "4", "-lr", "-30"]],
                         ids=["ad1", "aa1e-3", "aa1", "lw0", "lr0", "ab20"])
def test_extreme_options_stay_finite_and_agree_with_rpict(extra, tmp_path):
    # each must finish, give finite non-negative pixels and a mean within 15% of rpict's (both sample:
    # with -ad 1 or 4 a picture this small is noisy); -aa 1e-3 and 1 are the cache at its extremes
    oct_path = _octree(tmp_path, ROOM)
    args = ["-ps", "1", "-pj", "0", *_size(24), "-ab", "2", "-vp", "3", ".3", "1.6", *VIEW, *extra]
    ours = _ours(args, oct_path, tmp_path)
    theirs = rpict_picture(args, oct_path)
    radcompare.assert_matches(ours, theirs, mean_tol=0.15, per_pixel=False, edge_shift=EDGE_SHIFT)


def test_shadow_edges_exact_under_a_huge_ground_plane(tmp_path):
    # a 400 m ground plane makes the scene's cube (and eps) large; a shadow ray from the floor that passes
    # a wall's top edge 1 mm below it (blocked) or 1 mm above it (lit) must be decided as rpict decides it:
    # secondary rays once left 10 eps (4 mm here) off the surface, which moved a room's sun patch
    s = np.array([0.512339, -0.566236, 0.645667])
    p = np.array([0.0, 0.8, 0.0])
    z0 = p[2] + (0.0 - p[1]) / s[1] * s[2]          # where the sun ray from p crosses the wall's plane y = 0
    for k, top in enumerate((z0 + 0.001, z0 - 0.001)):
        oct_path = _octree(tmp_path, f"""
void light solar 0 0 3 1e6 1e6 1e6
solar source sun 0 0 4 {s[0]} {s[1]} {s[2]} 0.533
void plastic grey 0 0 5 .5 .5 .5 0 0
grey polygon ground 0 0 12 -200 -200 -.06  200 -200 -.06  200 200 -.06  -200 200 -.06
grey polygon floor 0 0 12 -2 0 0  2 0 0  2 3 0  -2 3 0
grey polygon wall 0 0 12 -2 0 0  -2 0 {top}  2 0 {top}  2 0 0
""", f"edge{k}")
        args = ["-vp", *map(str, p + [0, 0.05, 0.05]), "-vd", "0", "-1", "-1", "-vu", "0", "0", "1",
                "-vh", ".001", "-vv", ".001", "-x", "1", "-y", "1", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0"]
        ours, theirs = _ours(args, oct_path, tmp_path), rpict_picture(args, oct_path)
        assert (theirs.max() > 0) == bool(k), theirs          # rpict: blocked below the edge, lit above it
        radcompare.assert_matches(ours, theirs, per_pixel=False, edge_shift=EDGE_SHIFT)
