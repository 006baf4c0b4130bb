"""Mirror and glass on meshes with vertex normals (o_mesh's interpolated normal as a perturbation, which
m_mirror and m_glass shade with raynormal), against real rpict on Warp's CPU device.

A coarse sphere (12 x 8 facets) of mirror and one of glass in front of a checked wall: reflected about the
flat facets the pictures would show every facet edge.  The mean agrees within 1% and the pixels within
radcompare's rms, but not its maximum: on the spheres' rims near-tangent hits on the coarse mesh differ (at
most 1% of the pixels beyond 0.5 relative error; reflected about the flat facets, 16% are)."""

from __future__ import annotations

import math

import numpy as np

import radcompare
from radiance_tools import rpict_and_ours, run

SCENE = """
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 1 -2 3 .3
void mesh ball1 1 mirror_ball.rtm 0 0
void mesh ball2 5 glass_ball.rtm -t 1.5 0 0 0 0
void colorfunc checks 4 .3+.6*if(sin(5*Px)*sin(5*Py),1,0) .5 .5 .
0
0
checks plastic floor_mat 0 0 5 .7 .7 .7 0 0
floor_mat polygon floor 0 0 12 -4 -4 -.7  4 -4 -.7  4 4 -.7  -4 4 -.7
floor_mat polygon back 0 0 12 -4 3 -.7  4 3 -.7  4 3 3  -4 3 3
"""


def _sphere_obj(material: str, nu: int = 12, nv: int = 8) -> str:
    vs, out = [], [f"usemtl {material}"]
    for j in range(nv + 1):
        th = math.pi * j / nv
        for i in range(nu):
            ph = 2 * math.pi * i / nu
            vs.append((math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)))
    for j in range(nv):
        for i in range(nu):
            a, b, c, d = j * nu + i, j * nu + (i + 1) % nu, (j + 1) * nu + (i + 1) % nu, (j + 1) * nu + i
            if j > 0:
                out.append("f " + " ".join(f"{k + 1}//{k + 1}" for k in (a, d, c)))
            if j < nv - 1:
                out.append("f " + " ".join(f"{k + 1}//{k + 1}" for k in (a, c, b)))
    head = [f"v {.6 * x:g} {.6 * y:g} {.6 * z:g}" for x, y, z in vs] + [f"vn {x:g} {y:g} {z:g}" for x, y, z in vs]
    return "\n".join(head + out) + "\n"


def test_mirror_and_glass_on_smooth_meshes_match_rpict(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mat.rad").write_text("void mirror mirr 0 0 3 .9 .9 .9\nvoid glass clear 0 0 3 .9 .9 .9\n")
    for name, mat in (("mirror_ball", "mirr"), ("glass_ball", "clear")):
        (tmp_path / f"{name}.obj").write_text(_sphere_obj(mat))
        run(["obj2mesh", "-a", "mat.rad", f"{name}.obj", f"{name}.rtm"], cwd=tmp_path)
    (tmp_path / "s.rad").write_text(SCENE)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "120", "-y", "84", "-vp", ".75", "-3", ".3", "-vd", "0",
            "1", "0", "-vu", "0", "0", "1", "-vh", "50", "-vv", "35", "-dr", "0"]
    ours, theirs = rpict_and_ours(args, "s.oct", tmp_path)
    radcompare.assert_matches(ours, theirs, per_pixel=False)
    err = radcompare.errors(ours, theirs)
    assert np.sqrt((err ** 2).mean()) <= 0.1                 # radcompare's rms
    assert (err > 0.5).mean() <= 0.01, f"{(err > 0.5).sum()} pixels beyond 0.5"
