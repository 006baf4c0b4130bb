"""Patterns inside instances and meshes against real rpict.

rt/func.c setfunc puts the instance's world-to-object transform (r->rox->b) before a pattern's own, so a
pattern moves with its instance; t_func.c brings a texture's perturbation back through the instance's forward
transform; o_mesh.c gives mesh surfaces their corners' (u, v) interpolated as Lu and Lv.  Pictures are -ab 0 with
every pixel traced, compared per pixel with radcompare's tolerances and by mean radiance within 1%."""

from __future__ import annotations

import radcompare
from radiance_tools import run
from test_patterns import COMMON, _pictures

INNER = """
void colorfunc stripes 4 .5+.5*sin(4*Px) .6 .5+.5*cos(3*Py+Pz) .
0
0
stripes plastic paint 0 0 5 .7 .7 .7 .02 .05
paint polygon tile 0 0 12 0 0 0  2 0 0  2 2 0  0 2 0
void texfunc ripple 6 rx ry rz wave.cal -rz 15
0
0
ripple metal shiny 0 0 5 .8 .8 .85 .9 0
shiny polygon panel 0 0 12 0 2 0  2 2 0  2 2 1.5  0 2 1.5
paint sphere ball 0 0 4 1 1 .5 .4
"""
WAVE_CAL = "rx = .06 * sin(8 * Px);\nry = 0;\nrz = .05 * cos(6 * Px + Pz);\n"
OUTER = """
void light bright 0 0 3 40 40 40
bright sphere lamp 0 0 4 0 -2 4 .3
void instance a 5 inner.oct -t -3 -.5 0
0
0
void instance b 9 inner.oct -rz 30 -s 1.3 -t .8 -1 0
0
0
"""
TILE_OBJ = """
v 0 0 0
v 3 0 0
v 3 3 0
v 0 3 0
vt 0 0
vt 2 0
vt 2 1.5
vt 0 1.5
vn 0 0 1
usemtl uvpaint
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""
UV_MAT = """
void colorfunc uvpat 4 .5+.5*sin(5*Lu) .5 .5+.5*cos(7*Lv) .
0
0
uvpat plastic uvpaint 0 0 5 .8 .8 .8 0 0
"""
MESHED = """
void light bright 0 0 3 40 40 40
bright sphere lamp 0 0 4 0 -2 4 .3
void mesh tile1 5 tile.rtm -t -3.2 -1 0
0
0
void mesh tile2 7 tile.rtm -rz 20 -t .4 -1.2 0
0
0
"""
VIEW = ["-vp", "-.5", "-6", "3.5", "-vd", "0", "1", "-.55", "-vu", "0", "0", "1", "-vh", "70", "-vv", "60"]


def test_patterns_and_textures_move_with_their_instances(tmp_path, monkeypatch):
    # the same octree placed twice (one rotated and scaled): its colour pattern and its texture follow each
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wave.cal").write_text(WAVE_CAL)
    (tmp_path / "inner.rad").write_text(INNER)
    (tmp_path / "inner.oct").write_bytes(run(["oconv", "-f", "inner.rad"], cwd=tmp_path))
    ours, theirs = _pictures(OUTER, tmp_path, COMMON + VIEW)
    radcompare.assert_matches(ours, theirs)


def test_mesh_local_coordinates_lu_lv(tmp_path, monkeypatch):
    # obj2mesh keeps the OBJ's texture coordinates; a pattern of Lu and Lv on two placements of the mesh
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tile.obj").write_text(TILE_OBJ)
    (tmp_path / "mat.rad").write_text(UV_MAT)
    run(["obj2mesh", "-a", "mat.rad", "tile.obj", "tile.rtm"], cwd=tmp_path)
    ours, theirs = _pictures(MESHED, tmp_path, COMMON + VIEW)
    radcompare.assert_matches(ours, theirs)
