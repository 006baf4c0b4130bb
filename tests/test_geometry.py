"""radparse.geometry against the real Radiance.

- the bounding cube against ``getinfo -d`` of real oconv's octree, for every
  shared scene oconv accepts;
- triangulated polygons against real ``rtrace``: rays at random points of
  each polygon's plane, hit (by name) exactly where our triangles are, except
  within a hair of an edge; and the triangles' area against the polygon's
  own (vector) area;
- analytic primitives against rtrace's hit distances and normals;
- bad input: argument counts, degenerate polygons, non-finite values.
"""

from __future__ import annotations

import math
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from radiance_tools import BIN, SCENES, env, run
from radparse.errors import RadError
from radparse.geometry import (FTINY, analytic, bounding_cube, face_setup, triangulate)
from radparse.reader import read_bytes, read_scene

RT = SCENES / "radiance-test"


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def getinfo_cube(oct_bytes: bytes, tmp_path: Path) -> list[str]:
    f = tmp_path / "cube.oct"
    f.write_bytes(oct_bytes)
    out = run(["getinfo", "-d", str(f)]).decode()
    return out.split(":", 1)[1].split()


def fmt(cube) -> list[str]:
    (x, y, z), s = cube
    return ["%.12g" % v for v in (x, y, z, s)]


def rif_inputs(rif: Path) -> list[str]:
    """The oconv inputs rad would use for a .rif: materials, scene, illum
    (rad matches variable names by their first three letters)."""
    text = rif.read_text().replace("\\\n", " ")
    words = {"mat": [], "sce": [], "ill": []}
    for line in text.splitlines():
        if line.lstrip().startswith("#") or "=" not in line:
            continue
        var, val = line.split("=", 1)
        if var.strip()[:3] in words:
            words[var.strip()[:3]] += shlex.split(val)
    return words["mat"] + words["sce"] + words["ill"]


SKY = """skyfunc glow sky_glow
0
0
4 1 1 1 0

sky_glow source sky
0
0
4 0 0 1 180

skyfunc glow ground_glow
0
0
4 1 .8 .5 0

ground_glow source ground
0
0
4 0 0 -1 180
"""


def scene_combos():
    """(id, cwd, inputs) for the shared scenes."""
    combos = [("cornell", SCENES / "cornell-box", ["cornell.rad"]),
              ("cornell_window", SCENES / "cornell-box", ["cornell_window.rad"]),
              ("goldball", SCENES / "goldball", ["examp"])]
    for rif in sorted(RT.glob("*.rif")):
        combos.append((f"rt-{rif.stem}", RT, rif_inputs(rif)))
    room = SCENES / "tutorial-rooms" / "room"
    combos.append(("room", room, ["materials.rad", "room.rad", "objects/Glazing.rad",
                                  "!gendaylit 3 20 10:30EDT -m 75 -o 73.96 -a 40.78 -W 706 162",
                                  "SKY"]))
    pv = SCENES / "pv-row"
    skies = sorted((pv / "skies").glob("*.rad"))
    for k, obj in enumerate(sorted((pv / "objects").glob("*.rad"))):
        if obj.name == "PVmod.rad":
            continue
        combos.append((f"pv-{k}", pv, ["materials/ground.rad", f"skies/{skies[k % len(skies)].name}",
                                       f"!xform < objects/{obj.name}"]))
    return combos


COMBOS = scene_combos()


def _inputs(inputs, tmp_path):
    out = []
    for w in inputs:
        if w == "SKY":
            p = tmp_path / "sky.rad"
            p.write_text(SKY)
            w = str(p)
        out.append(w)
    return out


# ---------------------------------------------------------------------------
# the bounding cube
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("cid,cwd,inputs", COMBOS, ids=[c[0] for c in COMBOS])
def test_cube_matches_oconv(cid, cwd, inputs, tmp_path):
    inputs = _inputs(inputs, tmp_path)
    proc = subprocess.run([str(BIN / "oconv"), *inputs], cwd=cwd, env=env(), capture_output=True)
    assert proc.returncode == 0, proc.stderr.decode()[-200:]
    want = getinfo_cube(proc.stdout, tmp_path)
    scene = read_scene(inputs, cwd=str(cwd))
    got = fmt(bounding_cube(scene, cwd=str(cwd)))
    assert got == want


# ---------------------------------------------------------------------------
# triangulation: coverage against rtrace
# ---------------------------------------------------------------------------

def polygon_vertices(scene, i):
    """The vertices getface uses (the repeated last one dropped)."""
    v = scene.reals(i).reshape(-1, 3)
    if len(v) > 3 and ((v[0] - v[-1]) ** 2).sum() <= FTINY * FTINY:
        v = v[:-1]
    return v


def vector_area(v):
    """|sum v_i x v_i+1| / 2: the area of a (weakly) simple planar outline."""
    return 0.5 * np.linalg.norm(np.cross(v, np.roll(v, -1, axis=0)).sum(axis=0))


def seg_dist(p, a, b):
    """Distance (M,) from 2D points p (M,2) to the segments a-b (E,2): min over edges."""
    ab = b - a
    ap = p[:, None, :] - a[None]
    ll = (ab * ab).sum(-1)
    t = np.clip((ap * ab).sum(-1) / np.where(ll > 0, ll, 1), 0, 1)
    d = ap - t[..., None] * ab
    return np.sqrt((d * d).sum(-1)).min(axis=1)


def in_triangles(p, tri):
    """(M,) bool: 2D points p (M,2) inside (or on) any triangle of tri (K,3,2)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]

    def cr(u, v, q):
        return (v[None, :, 0] - u[None, :, 0]) * (q[:, None, 1] - u[None, :, 1]) - \
               (v[None, :, 1] - u[None, :, 1]) * (q[:, None, 0] - u[None, :, 0])
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    sg = np.sign(area)[None]
    w0, w1, w2 = cr(a, b, p) * sg, cr(b, c, p) * sg, cr(c, a, p) * sg
    return ((w0 >= 0) & (w1 >= 0) & (w2 >= 0) & (sg != 0)).any(axis=1)


def inface6(x, y, v2):
    """Radiance 6's inface (common/face.c 2.18) on 2D points (x, y) against the
    projected vertices v2 (n,2): (inside, decided by an edge tolerance).
    Since 2.18 the edge cases use FABSEQ, an absolute FTINY: a polygon is
    fattened by FTINY around horizontal and vertical edges and by FTINY/L
    (L the edge length) within the bounding box of every other edge."""
    def absq(a, b):
        return np.abs(a - b) <= FTINY
    ncross = np.zeros(len(x), dtype=np.int64)
    edge = np.zeros(len(x), dtype=bool)
    p0 = v2[-1]
    for p1 in v2:
        und = ~edge
        e1 = absq(p0[1], y) & absq(p1[1], y) & ((p0[0] > x) ^ (p1[0] > x))
        edge |= und & e1
        span = ((p0[1] > y) ^ (p1[1] > y)) & ~edge
        tst = (p0[0] > x).astype(int) + (p1[0] > x).astype(int)
        ncross += span & (tst == 2)
        prodA = (p0[1] - y) * (p1[0] - x)
        prodB = (p0[0] - x) * (p1[1] - y)
        one = span & (tst == 1)
        e2 = one & absq(prodA, prodB)
        edge |= e2
        ncross += one & ~e2 & ((p1[1] > p0[1]) ^ (prodA > prodB))
        e3 = span & (tst == 0) & absq(p0[0], x) & absq(p1[0], x)
        edge |= e3
        p0 = p1
    return edge | (ncross & 1).astype(bool), edge


def coverage(scene, objs, tmp_path, nsamp=400, seed=1, tri=None):
    """Cast rays with real rtrace at random points of each polygon's plane
    (and near its vertices); compare with our triangles.

    rtrace's verdicts must equal inface6's (our replica of Radiance's test,
    so checked here against Radiance itself), and our triangles' must equal
    both except where inface6 says inside only through an edge tolerance, or
    within rounding of the outline.  Returns [(obj, bad vs rtrace, bad vs
    ours, samples)]."""
    tri = triangulate(scene, warnings=False, dtype=np.float64) if tri is None else tri
    if not len(objs):
        return [], tri
    rng = np.random.default_rng(seed)
    lines = ["void plastic m 0 0 5 .5 .5 .5 0 0"]
    rays, meta = [], []
    for i in objs:
        r = scene.reals(i)
        lines.append(f"m polygon p{i}\n0\n0\n{len(r)} " + " ".join(repr(float(x)) for x in r))
        k = int(np.searchsorted(tri.polygons, i))
        assert tri.polygons[k] == i
        n, off = tri.normal[k], tri.offset[k]
        # Radiance's ax: the dominant axis, ties to the lower one
        ax = 1 if abs(n[1]) > abs(n[0]) else 0
        if abs(n[2]) > abs(n[ax]):
            ax = 2
        xi, yi = (ax + 1) % 3, (ax + 2) % 3
        v = polygon_vertices(scene, i)
        lo, hi = v.min(0), v.max(0)
        ext = (hi - lo).max()
        pad = 0.1 * ext
        x = rng.uniform(lo[xi] - pad, hi[xi] + pad, nsamp)
        y = rng.uniform(lo[yi] - pad, hi[yi] + pad, nsamp)
        # and points right next to the vertices, where fans and seams meet
        vv = np.repeat(v, 3, axis=0)
        jit = rng.normal(scale=0.02 * ext, size=(len(vv), 2))
        x = np.concatenate([x, vv[:, xi] + jit[:, 0]])
        y = np.concatenate([y, vv[:, yi] + jit[:, 1]])
        p = np.zeros((len(x), 3))
        p[:, xi], p[:, yi] = x, y
        p[:, ax] = (off - n[xi] * x - n[yi] * y) / n[ax]
        h = max(1e-3 * ext, 1e-4)
        org = p + h * n
        rays.append(np.concatenate([org, np.broadcast_to(-n, org.shape)], axis=1))
        meta.append((i, xi, yi, x, y, h, ext, v))
    rad = tmp_path / "polys.rad"
    rad.write_text("\n".join(lines) + "\n")
    octf = tmp_path / "polys.oct"
    octf.write_bytes(run(["oconv", "-w", str(rad)]))
    allrays = np.concatenate(rays)
    out = run(["rtrace", "-h", "-w", "-oLs", str(octf)],
              input="".join("%.17g %.17g %.17g %.17g %.17g %.17g\n" % tuple(r) for r in allrays).encode())
    rows = [ln.split("\t") for ln in out.decode().splitlines()]
    assert len(rows) == len(allrays)
    dist = np.array([float(r[0]) for r in rows])
    name = [r[1] for r in rows]
    results, at = [], 0
    for (i, xi, yi, x, y, h, ext, v), rr in zip(meta, rays):
        m = len(rr)
        nm, dd = name[at:at + m], dist[at:at + m]
        at += m
        hit = np.array([s == f"p{i}" for s in nm])
        # another polygon in the way (or coplanar with it): no verdict
        other = np.array([s not in (f"p{i}", "*") for s in nm]) & (dd < h + 1e-6 * (1 + ext))
        v2 = v[:, [xi, yi]]
        rad_in, via_edge = inface6(x, y, v2)
        ts = tri.vertices[tri.indices[tri.obj == i]].astype(np.float64)
        ours = in_triangles(np.stack([x, y], 1), ts[:, :, [xi, yi]])
        near = seg_dist(np.stack([x, y], 1), v2, np.roll(v2, -1, axis=0)) <= 1e-9 * (ext + np.abs(v).max())
        bad_rt = (hit != rad_in) & ~other & ~near
        bad_ours = (ours != rad_in) & ~(via_edge & ~ours) & ~near
        results.append((i, int(bad_rt.sum()), int(bad_ours.sum()), m))
    return results, tri


def check_coverage(scene, objs, tmp_path, **kw):
    res, tri = coverage(scene, objs, tmp_path, **kw)
    bad = [(scene.describe(i), brt, bo, m) for i, brt, bo, m in res if brt or bo]
    assert not bad, bad
    return tri


def check_area(scene, objs, tri):
    tv = tri.vertices[tri.indices].astype(np.float64)
    ta = 0.5 * np.linalg.norm(np.cross(tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0]), axis=1)
    per = np.bincount(tri.obj, weights=ta, minlength=len(scene))
    for i in objs:
        want = vector_area(polygon_vertices(scene, i))
        assert per[i] == pytest.approx(want, rel=2e-5, abs=1e-9), scene.describe(i)


def even_odd_area(v2):
    """Area of the points of the plane the crossing rule calls inside the
    outline v2 (n,2): slab by slab between the y of the vertices and of the
    edge crossings, where the inside width changes linearly."""
    a, b = v2, np.roll(v2, -1, axis=0)
    ys = set(v2[:, 1].tolist())
    n = len(v2)
    for i in range(n):
        for j in range(i + 1, n):
            d = (b[i] - a[i])[0] * (b[j] - a[j])[1] - (b[i] - a[i])[1] * (b[j] - a[j])[0]
            if d == 0:
                continue
            w = a[j] - a[i]
            t = (w[0] * (b[j] - a[j])[1] - w[1] * (b[j] - a[j])[0]) / d
            u = (w[0] * (b[i] - a[i])[1] - w[1] * (b[i] - a[i])[0]) / d
            if 0 < t < 1 and 0 < u < 1:
                ys.add(a[i][1] + t * (b[i] - a[i])[1])
    ys = sorted(ys)
    area = 0.0
    for y0, y1 in zip(ys[:-1], ys[1:]):
        ym = 0.5 * (y0 + y1)
        xs = sorted(a[k][0] + (ym - a[k][1]) / (b[k][1] - a[k][1]) * (b[k][0] - a[k][0])
                    for k in range(n) if (a[k][1] > ym) != (b[k][1] > ym))
        area += (y1 - y0) * sum(xs[k + 1] - xs[k] for k in range(0, len(xs) - 1, 2))
    return area


def check_even_odd_area(scene, objs, tri):
    """Our triangles' projected area against even_odd_area of the outline."""
    tv = tri.vertices[tri.indices].astype(np.float64)
    for i in objs:
        k = int(np.searchsorted(tri.polygons, i))
        n = tri.normal[k]
        ax = 1 if abs(n[1]) > abs(n[0]) else 0
        if abs(n[2]) > abs(n[ax]):
            ax = 2
        xi, yi = (ax + 1) % 3, (ax + 2) % 3
        t = tv[tri.obj == i][:, :, [xi, yi]]
        got = 0.5 * np.abs((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) -
                           (t[:, 1, 1] - t[:, 0, 1]) * (t[:, 2, 0] - t[:, 0, 0])).sum()
        v = polygon_vertices(scene, i)
        want = even_odd_area(v[:, [xi, yi]])
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12 * (1 + np.abs(v).max()) ** 2), \
            scene.describe(i)


def check_winding(scene, tri):
    """Every triangle's geometric normal agrees with Radiance's polygon normal (triangles whose area
    is rounding noise, as of a collinear outline far from the origin, have no direction to agree on)."""
    tv = tri.vertices[tri.indices].astype(np.float64)
    g = np.cross(tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0])
    scale = np.abs(tv).max() if len(tv) else 1.0
    real = np.linalg.norm(g, axis=1) > 1e-12 * max(scale, 1.0) ** 2
    assert ((g * tri.triangle_normals()).sum(1) > 0)[real].all()


def _rot(axis, ang):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * K @ K


SHAPES = {
    "square": [(0, 0), (1, 0), (1, 1), (0, 1)],
    "hexagon": [(math.cos(a), math.sin(a)) for a in np.arange(6) * math.pi / 3],
    "dart": [(0, 0), (2, 1), (0, 2), (0.5, 1)],
    "dart2": [(0.5, 1), (0, 0), (2, 1), (0, 2)],
    "L": [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)],
    "L2": [(2, 1), (1, 1), (1, 2), (0, 2), (0, 0), (2, 0)],
    "U": [(0, 0), (3, 0), (3, 2), (2, 2), (2, 1), (1, 1), (1, 2), (0, 2)],
    "comb": [(0, 0), (7, 0)] + [p for k in range(3, -1, -1)
                                for p in ((2 * k + 1, 3), (2 * k, 3), (2 * k, 1), (2 * k - 1, 1))][:-1],
    "spiral": [(0, 0), (4, 0), (4, 4), (1, 4), (1, 2), (2, 2), (2, 3), (3, 3), (3, 1), (0, 1)],
    "star10": [((1.0 if k % 2 == 0 else 0.4) * math.cos(k * math.pi / 5),
                (1.0 if k % 2 == 0 else 0.4) * math.sin(k * math.pi / 5)) for k in range(10)],
    "pentagram": [(math.cos(2 * math.pi * k * 2 / 5), math.sin(2 * math.pi * k * 2 / 5)) for k in range(5)],
    "hole": [(0, 0), (4, 0), (4, 4), (0, 4), (0, 0), (1, 1), (1, 3), (3, 3), (3, 1), (1, 1)],
    "hole_same_way": [(0, 0), (4, 0), (4, 4), (0, 4), (0, 0), (1, 1), (3, 1), (3, 3), (1, 3), (1, 1)],
    "two_holes": [(0, 0), (6, 0), (6, 3), (0, 3), (0, 0),
                  (1, 1), (1, 2), (2, 2), (2, 1), (1, 1), (0, 0),
                  (4, 1), (4, 2), (5, 2), (5, 1), (4, 1), (0, 0)],
    "window_wall": [(0, 0), (5, 0), (5, 3), (3.5, 3), (3.5, 1), (1, 1), (1, 2), (3.5, 2), (3.5, 3),
                    (0, 3)],
    "collinear": [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)],
    "repeated": [(0, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 1)],
    "closed": [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)],
    "figure8": [(0, 0), (3, 3), (3, 0), (0, 1)],
    "twice_round": [(0, 0), (1, 0), (1, 1), (0, 1)] * 2,
    "spike": [(0, 0), (2, 0), (3, 0), (2, 0), (2, 1), (0, 1)],
    "zigzag": [(0, 0)] + [(k + 0.5, 2 if k % 2 else 1) for k in range(12)] + [(12, 0)],
    "circle64": [(math.cos(a), math.sin(a)) for a in np.arange(64) * math.pi / 32],
    "crescent64": ([(math.cos(a), math.sin(a)) for a in np.linspace(0, math.pi, 33)] +
                   [(math.cos(a), 0.5 * math.sin(a)) for a in np.linspace(math.pi, 0, 33)[1:-1]]),
}
# whose even-odd region is not the vector area (self-crossing or winding twice)
NOT_SIMPLE = {"pentagram", "hole_same_way", "figure8", "twice_round"}

ORIENT = {
    "z": (np.eye(3), (0, 0, 0)),
    "flip": (_rot((1, 0, 0), math.pi), (0.5, -1, 2)),
    "x": (_rot((0, 1, 0), math.pi / 2), (3, 0.25, -1)),
    "y": (_rot((1, 0, 0), -math.pi / 2), (-2, 7, 0.5)),
    "tie45": (_rot((1, 0, 0), math.pi / 4), (0, 0, 0)),
    "tilt": (_rot((0.3, -0.8, 0.5), 1.1), (12.5, -3.25, 40.0)),
    "far": (_rot((0.6, 0.2, -0.4), 2.3), (2000.0, -1500.0, 300.0)),
    "tiny": (_rot((0.6, -0.2, 0.4), 0.3) * 1e-3, (2.0, -1.5, 0.3)),
}


def handmade_rad() -> str:
    out = ["void plastic m 0 0 5 .5 .5 .5 0 0"]
    for oname, (R, t) in ORIENT.items():
        for k, (sname, pts) in enumerate(SHAPES.items()):
            dx, dy = 15.0 * (k % 5), 15.0 * (k // 5)     # side by side in their plane
            p3 = np.array([(x + dx, y + dy, 0.0) for x, y in pts]) @ R.T + np.asarray(t)
            out.append(f"m polygon {sname}.{oname}\n0\n0\n{3 * len(p3)} " +
                       " ".join(repr(float(c)) for c in p3.ravel()))
    # non-planar quads
    for k, tw in enumerate((1e-4, 0.05, 0.3)):
        q = [(0, 0, -5 - k), (1, 0, -5 - k), (1, 1, tw - 5 - k), (0, 1, -5 - k)]
        out.append(f"m polygon twist{k}\n0\n0\n12 " + " ".join(repr(float(c)) for v in q for c in v))
    return "\n".join(out) + "\n"


def test_handmade_coverage(tmp_path):
    scene = read_bytes(handmade_rad().encode(), "handmade.rad")
    tri = triangulate(scene, warnings=False, dtype=np.float64)
    objs = [int(i) for i in tri.polygons]
    assert tri.nexact > 0 and len(tri.degenerate) == 0
    check_coverage(scene, objs, tmp_path, nsamp=500, tri=tri)
    simple = [i for i in objs if scene.names[i].split(".")[0] not in NOT_SIMPLE
              and not scene.names[i].startswith("twist")]
    check_area(scene, simple, tri)
    check_even_odd_area(scene, objs, tri)
    check_winding(scene, tri)
    # winding twice round: the crossing rule leaves nothing inside
    for i in objs:
        if scene.names[i].startswith("twice_round"):
            assert not (tri.obj == i).any()


GENERATED = [
    "!genbox m box 1 2 3",
    "!genbox m rbox 1 2 3 -r .2",
    "!genbox m bbox 1 2 3 -b .2 -i",
    "!genprism m star 8 1 0 .3 .3 0 1 -.3 .3 -1 0 -.3 -.3 0 -1 .3 -.3 -l 0 0 1",
    "!genprism m cross 10 1 0 .3 .3 0 1 -.3 .3 -1 0 -.3 -.3 0 -1 .3 -.3 .8 -.1 .8 .1 -l 0 0 1",
    "!genprism m ell 6 0 0 2 0 2 1 1 1 1 2 0 2 -l .3 .2 1.5 -r .1",
    "!genprism m comb 8 0 0 3 0 3 2 2 2 2 1 1 1 1 2 0 2 -l 0 0 -1 | xform -rx 30 -ry 20 -t 5 5 5",
    "!genrev m rev 't' '1+.5*sin(3*t)' 12 -s",
    "!gensurf m surf 'cos(2*PI*s)*(1+t)' 'sin(2*PI*s)*(1+t)' 't*t+s' 8 5",
    "!gensurf m surfs '(1+t)*s' 't' '0.3*s*s*t' 6 6 -s",
    "!genworm m worm '2*cos(t)' '2*sin(t)' 't' '.1' 8",
]


def test_generated_coverage(tmp_path):
    (tmp_path / "m.mat").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\n")
    scene = read_scene(["m.mat"] + GENERATED, cwd=str(tmp_path))
    tri = triangulate(scene, warnings=False, dtype=np.float64)
    objs = [int(i) for i in tri.polygons]
    assert len(objs) > 100
    check_coverage(scene, objs, tmp_path, nsamp=60, tri=tri)
    check_area(scene, [i for i in objs if not scene.names[i].startswith("cross")], tri)
    check_even_odd_area(scene, objs, tri)
    check_winding(scene, tri)


SCENE_POLYS = ["cornell", "cornell_window", "goldball", "rt-combined", "room", "pv-0"]


@pytest.mark.parametrize("cid", SCENE_POLYS)
def test_scene_polygons_coverage(cid, tmp_path):
    _, cwd, inputs = next(c for c in COMBOS if c[0] == cid)
    scene = read_scene(_inputs(inputs, tmp_path), cwd=str(cwd))
    tri = triangulate(scene, warnings=False, dtype=np.float64)
    objs = tri.polygons.astype(np.int64)
    rng = np.random.default_rng(7)
    # every polygon that took the exact path, and a sample of the others
    fan_only = np.isin(objs, _exact_objects(scene, tri), invert=True)
    pick = np.concatenate([objs[~fan_only], rng.permutation(objs[fan_only])[:150]])
    assert len(pick), "no polygons"
    check_coverage(scene, [int(i) for i in pick], tmp_path, nsamp=80, tri=tri)
    check_even_odd_area(scene, [int(i) for i in pick], tri)
    check_winding(scene, tri)


def _exact_objects(scene, tri):
    """Polygons whose triangles are not a fan from one vertex (n-2 or fewer
    triangles sharing a vertex): the exact path's."""
    out = []
    for i in tri.polygons:
        t = tri.indices[tri.obj == i]
        if len(t) and not np.all((t == t[0, 0]).any(axis=1)):
            out.append(int(i))
    return np.array(out, dtype=np.int64)


M = "void plastic m 0 0 5 .5 .5 .5 0 0\n"
CUBE_CASES = {
    "sphere": "m sphere s 0 0 4 1 2 3 .5\n",
    "sphere_neg": "m sphere s 0 0 4 1 2 3 -.5\nm bubble b 0 0 4 -1 0.1 0.3 -0.25\n",
    "sphere_tiny": "m sphere s 0 0 4 1 2 3 1e-7\n",
    "cone": "m cone c 0 0 8 0 0 0 1 2 3 .5 .25\n",
    "cone_neg": "m cone c 0 0 8 0.1 0.2 0.3 -1 2 -3 -.5 -.25\nm cup u 0 0 8 1 1 1 1 1 3 -2 0\n",
    "cone_equal": "m cone c 0 0 8 0 0 0 0.3 -1.2 2.5 .7 .7\n",
    "cylinder": "m cylinder c 0 0 7 0 0 0 1 2 3 .5\nm tube t 0 0 7 -1 -1 -1 -1 -1 -5 -.3\n",
    "ring": "m ring r 0 0 8 1 2 3 .3 .4 .5 1 .5\nm ring d 0 0 8 -4 0 0 0 0 1 0 2\n",
    "ring_bad": "m ring r 0 0 8 1 2 3 0 0 1 -1 .5\nm sphere s 0 0 4 0 0 0 .1\n",
    "cone_illegal": "m cone c 0 0 8 0 0 0 0 0 1 -1 1\nm cone z 0 0 8 5 5 5 5 5 5 1 2\nm sphere s 0 0 4 0 0 0 .1\n",
    "polygon_closed": "m polygon p 0 0 15 0 0 0 1 0 0 1 1 0 0 1 0 0 0 -1e-7\n",  # last dropped
    "polygon_zero": "m polygon p 0 0 9 0 0 0 1 0 0 2 0 0\n",
    "triangle_closed": "m polygon p 0 0 12 0 0 0 1 0 0 1 1 0 -1e-7 0 0\n",
    "mixed": "m polygon p 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0\nm sphere s 0 0 4 3 3 3 .5\n"
             "m cone c 0 0 8 -1 -1 -1 -2 -3 -4 .5 .1\nm source sun 0 0 4 0 0 1 .5\n",
    "source_only": "m source sun 0 0 4 0 0 1 .5\n",
    "nothing": "",
    "huge": "m polygon p 0 0 9 2e10 3e10 4e10 2.5e10 3e10 4e10 2e10 3.5e10 4e10\n",
    "huge_neg": "m polygon p 0 0 9 -2e10 -3e10 -4e10 -2.5e10 -3e10 -4e10 -2e10 -3.5e10 -4e10\n",
    "far_small": "m sphere s 0 0 4 123456.789 -98765.4321 5555.5 1e-3\n",
    "void_mod": "void polygon p 0 0 9 0 0 0 1 0 0 0 1 5\n",
}


@pytest.mark.parametrize("case", CUBE_CASES)
def test_cube_cases(case, tmp_path):
    f = tmp_path / "c.rad"
    f.write_text(M + CUBE_CASES[case])
    proc = subprocess.run([str(BIN / "oconv"), "-w", str(f)], env=env(), capture_output=True)
    assert proc.returncode == 0, proc.stderr
    want = getinfo_cube(proc.stdout, tmp_path)
    got = fmt(bounding_cube(read_scene([str(f)])))
    assert got == want


def test_cube_instances_given(tmp_path):
    """volume_bbox supplies an instance's world corners."""
    f = tmp_path / "s.rad"
    f.write_text(M + "m sphere s 0 0 4 0 0 0 1\nvoid instance i 1 x.oct 0 0\n")
    scene = read_scene([str(f)])
    corners = np.array([[5, 6, 7], [8, -9, 10]], float)
    (x, y, z), size = bounding_cube(scene, {2: corners})
    lo = np.minimum(corners.min(0), -1) - 1e-5
    hi = np.maximum(corners.max(0), 1) + 1e-5
    assert size == (hi - lo).max()
    assert (x, y, z) == tuple((hi + lo - size) * .5)


# ---------------------------------------------------------------------------
# analytic primitives against rtrace
# ---------------------------------------------------------------------------

ANALYTIC = [
    # (type, reals, the type Radiance makes of it, or None when dropped)
    ("sphere", [1, 2, 3, .5], "sphere"),
    ("sphere", [1, 2, 3, -.5], "bubble"),
    ("bubble", [0, -1, 2, .75], "bubble"),
    ("bubble", [0, -1, 2, -.75], "sphere"),
    ("sphere", [0, 0, 0, 5e-7], None),
    ("cone", [0, 0, 0, 1, 2, 3, .5, 1.25], "cone"),
    ("cone", [0, 0, 0, 1, 2, 3, 1.25, .5], "cone"),
    ("cone", [.5, .5, 0, -1, 1, 2, 0, .8], "cone"),
    ("cone", [.5, .5, 0, -1, 1, 2, -.8, -.2], "cup"),
    ("cone", [.1, .2, .3, .1, .2, 3.3, -.6, 0], "cup"),
    ("cup", [0, 0, 0, 0, 0, 2, .3, 1], "cup"),
    ("cup", [0, 0, 0, 0, 3, 0, 1, -.3], None),
    ("cup", [0, 0, 0, 2, 0, 0, -1, -.3], "cone"),
    ("cone", [0, 0, 0, 0.3, -1.2, 2.5, .7, .7], "cylinder"),
    ("cup", [0, 0, 0, 0.3, -1.2, 2.5, .7, .7], "tube"),
    ("cone", [0, 0, 0, 0.3, -1.2, 2.5, -.7, -.7], "tube"),
    ("cone", [1, 1, 1, 1, 1, 1, .3, .6], None),
    ("cylinder", [0, 0, 0, 1, 1, 1, .4], "cylinder"),
    ("cylinder", [0, 0, 0, 1, 1, 1, -.4], "tube"),
    ("tube", [0, 0, 0, 0, 0, -2, .4], "tube"),
    ("tube", [0, 0, 0, 0, 0, -2, -.4], "cylinder"),
    ("cylinder", [0, 0, 0, 0, 0, 1, 0], None),
    ("ring", [0, 0, 0, 1, 2, 2, .5, 1], "ring"),
    ("ring", [0, 0, 0, 0, 0, -3, 1, .5], "ring"),
    ("ring", [0, 0, 0, .3, -.2, .9, 0, 1.5], "ring"),
    ("ring", [0, 0, 0, 0, 0, 1, -.5, 1], None),
    ("ring", [0, 0, 0, 0, 0, 1, 1, 1], None),
]


def _analytic_scene(i_case):
    t, reals, _ = ANALYTIC[i_case]
    return (M + f"m {t} obj\n0\n0\n{len(reals)} " + " ".join(repr(float(r)) for r in reals) + "\n")


def _hit_geometric(kind, e, k, o, d):
    """First hit (t, normal) of rays o + t d (N,3) with object k of analytic
    entry e, computed from the parameters' geometric meaning."""
    with np.errstate(all="ignore"):
        return _hit_geometric1(kind, e, k, o, d)


def _hit_geometric1(kind, e, k, o, d):
    N = len(o)
    t = np.full(N, np.inf)
    nrm = np.zeros((N, 3))

    def take(tt, mask_fn):
        for root in tt:            # ascending roots
            ok = np.isfinite(root) & (root > FTINY) & ~np.isfinite(t)
            p = o + root[:, None] * d
            ok &= mask_fn(p)
            t[ok] = root[ok]

    if kind in ("sphere", "bubble"):
        c, r = e["center"][k], e["radius"][k]
        w = o - c
        b = (w * d).sum(1)
        disc = b * b - ((w * w).sum(1) - r * r)
        s = np.sqrt(np.where(disc >= 0, disc, np.nan))
        take([-b - s, -b + s], lambda p: np.ones(N, bool))
        nrm = (o + t[:, None] * d - c) / r * (-1 if kind == "bubble" else 1)
    elif kind == "ring":
        c, n, r0, r1 = e["center"][k], e["normal"][k], e["r0"][k], e["r1"][k]
        dn = d @ n
        tt = ((c - o) @ n) / np.where(dn != 0, dn, np.nan)
        take([tt], lambda p: (((p - c) ** 2).sum(1) >= r0 * r0) & (((p - c) ** 2).sum(1) <= r1 * r1))
        nrm[:] = n
    else:
        p0, p1 = e["p0"][k], e["p1"][k]
        a = (p1 - p0) / np.linalg.norm(p1 - p0)
        al = np.linalg.norm(p1 - p0)
        r0, r1 = (e["radius"][k],) * 2 if "radius" in e else (e["r0"][k], e["r1"][k])
        kk = (r1 - r0) / al
        w = o - p0
        wa, da = w @ a, d @ a
        wp, dp = w - wa[:, None] * a, d - da[:, None] * a
        # |wp + t dp|^2 = (r0 + kk (wa + t da))^2
        A = (dp * dp).sum(1) - kk * kk * da * da
        B = 2 * ((wp * dp).sum(1) - kk * da * (r0 + kk * wa))
        C = (wp * wp).sum(1) - (r0 + kk * wa) ** 2
        disc = B * B - 4 * A * C
        s = np.sqrt(np.where(disc >= 0, disc, np.nan))
        q = np.stack([(-B - s) / (2 * A), (-B + s) / (2 * A)])
        take([q.min(0), q.max(0)], lambda p: ((p - p0) @ a >= 0) & ((p - p0) @ a <= al))
        p = o + t[:, None] * d
        h = (p - p0) @ a
        rad = p - p0 - h[:, None] * a
        rad /= np.linalg.norm(rad, axis=1)[:, None]
        nrm = rad - kk * a
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        if kind in ("cup", "tube"):
            nrm = -nrm
    return t, nrm


def _hit_conexform(kind, e, k, o, d):
    """First hit distance as rt/o_cone.c finds it, through our tm."""
    with np.errstate(all="ignore"):
        return _hit_conexform1(kind, e, k, o, d)


def _hit_conexform1(kind, e, k, o, d):
    tm = e["tm"][k]
    rox = o @ tm[:3, :3] + tm[3, :3]
    rdx = d @ tm[:3, :3]
    N = len(o)
    t = np.full(N, np.inf)
    if kind == "ring":
        tt = -rox[:, 2] / np.where(np.abs(rdx[:, 2]) > FTINY, rdx[:, 2], np.nan)
        b = tt * rdx[:, 0] + rox[:, 0]
        c = tt * rdx[:, 1] + rox[:, 1]
        aa = b * b + c * c
        ok = (tt > FTINY) & (aa >= e["r0"][k] ** 2) & (aa <= e["r1"][k] ** 2)
        t[ok] = tt[ok]
        return t
    if kind in ("cone", "cup"):
        A = rdx[:, 0] ** 2 + rdx[:, 1] ** 2 - rdx[:, 2] ** 2
        B = 2 * (rdx[:, 0] * rox[:, 0] + rdx[:, 1] * rox[:, 1] - rdx[:, 2] * rox[:, 2])
        C = rox[:, 0] ** 2 + rox[:, 1] ** 2 - rox[:, 2] ** 2
        p0 = e["p0"][k]
    else:
        A = rdx[:, 0] ** 2 + rdx[:, 1] ** 2
        B = 2 * (rdx[:, 0] * rox[:, 0] + rdx[:, 1] * rox[:, 1])
        C = rox[:, 0] ** 2 + rox[:, 1] ** 2 - e["radius"][k] ** 2
        p0 = e["p0"][k]
    disc = B * B - 4 * A * C
    s = np.sqrt(np.where(disc >= 0, disc, np.nan))
    q = np.stack([(-B - s) / (2 * A), (-B + s) / (2 * A)])
    for root in (q.min(0), q.max(0)):
        h = ((o + root[:, None] * d) - p0) @ e["axis"][k]
        ok = np.isfinite(root) & (root > FTINY) & ~np.isfinite(t) & (h >= 0) & (h <= e["al"][k])
        t[ok] = root[ok]
    return t


def _rtrace_LN(octf, o, d):
    rays = np.concatenate([o, d], axis=1).astype("<f8").tobytes()
    out = np.frombuffer(run(["rtrace", "-h", "-w", "-fdd", "-oLN", str(octf)], input=rays), "<f8")
    out = out.reshape(-1, 4)
    return out[:, 0], out[:, 1:]


@pytest.mark.parametrize("case", range(len(ANALYTIC)), ids=[f"{c[0]}{c[1]}" for c in ANALYTIC])
def test_analytic_against_rtrace(case, tmp_path):
    t_in, reals, want = ANALYTIC[case]
    text = _analytic_scene(case)
    scene = read_bytes(text.encode(), "a.rad")
    got = analytic(scene, warnings=False)
    if want is None:
        assert not any(len(v["obj"]) for v in got.values())
        return
    assert list(got) == [want]
    e = got[want]
    assert list(e["obj"]) == [1]
    f = tmp_path / "a.rad"
    f.write_text(text)
    octf = tmp_path / "a.oct"
    octf.write_bytes(run(["oconv", "-w", str(f)]))
    # rays from a shell around the object towards points near it
    rng = np.random.default_rng(case)
    v = np.asarray(reals[:3], float)
    cen = v if want in ("sphere", "bubble", "ring") else 0.5 * (e["p0"][0] + e["p1"][0])
    size = 4.0
    n = 400
    u = rng.normal(size=(n, 3))
    o = cen + size * u / np.linalg.norm(u, axis=1)[:, None]
    tgt = cen + rng.uniform(-1.2, 1.2, size=(n, 3))
    # and some from inside (bubbles, tubes, cups are seen from there)
    o[: n // 4] = cen + rng.uniform(-.2, .2, size=(n // 4, 3))
    d = tgt - o
    d /= np.linalg.norm(d, axis=1)[:, None]
    L, N = _rtrace_LN(octf, o, d)
    t, nrm = _hit_geometric(want, e, 0, o, d)
    hit = L < 1e9
    assert (hit == np.isfinite(t)).all()
    assert hit.sum() > n // 10
    np.testing.assert_allclose(L[hit], t[hit], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(N[hit], nrm[hit], atol=1e-6)
    if want not in ("sphere", "bubble"):
        tc = _hit_conexform(want, e, 0, o, d)
        np.testing.assert_allclose(tc[hit], L[hit], rtol=1e-9, atol=1e-9)
        assert not np.isfinite(tc[~hit]).any()


def test_source_against_rtrace(tmp_path):
    text = ("void light bright 0 0 3 100 100 100\n"
            "bright source sun 0 0 4 .3 -.5 .8 2.5\nbright source wide 0 0 4 -1 0 -1 30\n")
    scene = read_bytes(text.encode(), "s.rad")
    src = analytic(scene, warnings=False)["source"]
    f = tmp_path / "s.rad"
    f.write_text(text)
    octf = tmp_path / "s.oct"
    octf.write_bytes(run(["oconv", "-w", str(f)]))
    rng = np.random.default_rng(3)
    dirs, expect = [], []
    for k, nm in enumerate(["sun", "wide"]):
        c = src["direction"][k]
        half = math.acos(1 - src["ss2"][k] / (2 * math.pi))
        assert half == pytest.approx(math.radians(src["angle"][k]) / 2, rel=1e-12)
        perp = np.cross(c, [0.36, 0.48, 0.8])
        perp /= np.linalg.norm(perp)
        for f_ in (0.0, 0.5, 0.98, 1.02, 1.5):
            for _ in range(8):
                rot = _rot(c, rng.uniform(0, 2 * math.pi))
                dvec = math.cos(f_ * half) * c + math.sin(f_ * half) * (rot @ perp)
                dirs.append(dvec)
                expect.append(nm if 2 * math.pi * (1 - dvec @ c) <= src["ss2"][k] else "*")
    dirs = np.array(dirs)
    inp = "".join("0 0 0 %.17g %.17g %.17g\n" % tuple(x) for x in dirs)
    out = run(["rtrace", "-h", "-w", "-os", str(octf)], input=inp.encode()).decode().split()
    assert out == expect


# ---------------------------------------------------------------------------
# random outlines against the inface replica (itself checked against rtrace)
# ---------------------------------------------------------------------------



def _check_outline(pts2, R, t, tmp_rng):
    p3 = np.array([(x, y, 0.0) for x, y in pts2]) @ R.T + np.asarray(t)
    text = M + f"m polygon p\n0\n0\n{p3.size} " + " ".join(repr(float(c)) for c in p3.ravel()) + "\n"
    scene = read_bytes(text.encode(), "h.rad")
    tri = triangulate(scene, warnings=False, dtype=np.float64)
    if not len(tri.polygons):
        assert len(tri.degenerate) == 1 and len(tri) == 0
        return
    n = tri.normal[0]
    ax = 1 if abs(n[1]) > abs(n[0]) else 0
    if abs(n[2]) > abs(n[ax]):
        ax = 2
    xi, yi = (ax + 1) % 3, (ax + 2) % 3
    v = polygon_vertices(scene, 1)
    v2 = v[:, [xi, yi]]
    lo, hi = v2.min(0), v2.max(0)
    ext = (hi - lo).max()
    q = tmp_rng.uniform(lo - 0.1 * ext, hi + 0.1 * ext, size=(600, 2))
    inside, via_edge = inface6(q[:, 0], q[:, 1], v2)
    ts = tri.vertices[tri.indices][:, :, [xi, yi]]
    ours = in_triangles(q, ts) if len(ts) else np.zeros(len(q), bool)
    near = seg_dist(q, v2, np.roll(v2, -1, axis=0)) <= 1e-9 * (ext + np.abs(v).max())
    bad = (ours != inside) & ~(via_edge & ~ours) & ~near
    assert not bad.any(), (pts2, q[bad][:5])
    check_even_odd_area(scene, [1], tri)
    check_winding(scene, tri)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=3, max_size=12),
       st.sampled_from(list(ORIENT)), st.integers(0, 2 ** 31))
def test_random_grid_outlines(pts, orient, seed):
    """Outlines on a 5x5 grid: collinear runs, repeated vertices, seams,
    spikes and self-crossings galore."""
    R, t = ORIENT[orient]
    _check_outline([(float(x), float(y)) for x, y in pts], R, t, np.random.default_rng(seed))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=20),
       st.sampled_from(list(ORIENT)), st.integers(0, 2 ** 31))
def test_random_float_outlines(pts, orient, seed):
    R, t = ORIENT[orient]
    _check_outline(pts, R, t, np.random.default_rng(seed))


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------

BAD_COUNTS = [
    ("polygon", "0 0 0 1 0 0 1 1 0 0"),
    ("polygon", "0 0 0 1 0 0"),
    ("sphere", "0 0 0"),
    ("bubble", "0 0 0 1 2"),
    ("cone", "0 0 0 0 0 1 1"),
    ("cup", "0 0 0 0 0 1 1 2 3"),
    ("cylinder", "0 0 0 0 0 1 1 2"),
    ("tube", "0 0 0 0 0 1"),
    ("ring", "0 0 0 0 0 1 1"),
]


@pytest.mark.parametrize("t,reals", BAD_COUNTS)
def test_bad_argument_count(t, reals, tmp_path):
    n = len(reals.split())
    text = M + "m sphere ok 0 0 4 0 0 0 1\n\n" + f"m {t} bad\n0\n0\n{n} {reals}\n"
    f = tmp_path / "bad.rad"
    f.write_text(text)
    proc = subprocess.run([str(BIN / "oconv"), str(f)], env=env(), capture_output=True)
    assert proc.returncode != 0 and b"bad" in proc.stderr      # real Radiance rejects it too
    scene = read_scene([str(f)])
    for fn in (triangulate if t == "polygon" else analytic, bounding_cube):
        with pytest.raises(RadError) as ei:
            fn(scene)
        assert str(ei.value) == f'{f}:4: {t} "bad": bad number of real arguments'


def test_source_errors():
    for reals, msg in (("3 0 0 1", "bad number of real arguments"),
                       ("4 0 0 0 1", "zero direction"), ("4 0 0 1 0", "zero size")):
        scene = read_bytes((M + f"m source s 0 0 {reals}\n").encode(), "s.rad")
        with pytest.raises(RadError, match=f's.rad:2: source "s": {msg}'):
            analytic(scene)


def _oconv_warnings(text, tmp_path):
    f = tmp_path / "w.rad"
    f.write_text(text)
    proc = subprocess.run([str(BIN / "oconv"), str(f)], env=env(), capture_output=True)
    assert proc.returncode == 0
    return proc.stderr.decode()


def test_degenerate_polygons_one_warning(tmp_path, capsys):
    text = (M + "m polygon good 0 0 9 0 0 0 1 0 0 0 1 0\n"
            "m polygon line 0 0 9 0 0 0 1 0 0 2 0 0\n"
            "m polygon point 0 0 12 1 1 1 1 1 1 1 1 1 1 1 1\n"
            "m polygon bowtie 0 0 12 0 0 0 1 1 0 1 0 0 0 1 0\n"
            "m polygon closed_line 0 0 12 0 0 0 0 0 1 0 0 2 0 0 0\n"
            "m polygon nonplanar 0 0 12 0 0 0 1 0 0 1 1 .2 0 1 0\n")
    real = _oconv_warnings(text, tmp_path)
    scene = read_bytes(text.encode(), "w.rad")
    capsys.readouterr()
    tri = triangulate(scene)
    err = capsys.readouterr().err.splitlines()
    n_zero = real.count("zero area")
    assert n_zero == len(tri.degenerate) == 4
    assert [scene.names[i] for i in tri.degenerate] == ["line", "point", "bowtie", "closed_line"]
    assert err[0] == ('rpict-gpu: warning - 4 degenerate (zero area) polygons dropped '
                      '(first: polygon "line" at w.rad:3)')
    assert real.count("non-planar vertex") == len(tri.nonplanar) == 1
    assert len(err) == 2 and "non-planar" in err[1]
    assert set(tri.obj.tolist()) == {1, 6}
    # without warnings
    triangulate(scene, warnings=False)
    assert capsys.readouterr().err == ""


def test_non_finite(tmp_path):
    for t, reals in (("polygon", "0 0 0 1 0 0 1e999 1 0"), ("sphere", "0 0 0 -1e400"),
                     ("cone", "0 0 0 0 0 1e999 1 2")):
        n = len(reals.split())
        scene = read_bytes((M + f"m {t} x 0 0 {n} {reals}\n").encode(), "nf.rad")
        fns = (triangulate, bounding_cube) if t == "polygon" else (analytic, bounding_cube)
        for fn in fns:
            with pytest.raises(RadError, match=f'nf.rad:2: {t} "x": non-finite real argument'):
                fn(scene)


def test_output_types():
    scene = read_bytes(handmade_rad().encode(), "handmade.rad")
    tri = triangulate(scene, warnings=False)
    assert tri.vertices.dtype == np.float32 and tri.vertices.shape[1] == 3
    assert tri.indices.dtype == np.int32 and tri.indices.shape[1] == 3
    assert tri.obj.dtype == np.int32 and len(tri.obj) == len(tri.indices)
    assert tri.indices.min() >= 0 and tri.indices.max() < len(tri.vertices)
    assert (np.diff(tri.polygons) > 0).all()
    # Radiance's normal and area (getface) for every kept polygon
    for k, i in enumerate(tri.polygons[:50]):
        v = polygon_vertices(scene, int(i))
        norm, area, off, ax, _ = face_setup(v[None])
        assert tri.area[k] == area[0] and (tri.normal[k] == norm[0]).all()
    empty = triangulate(read_bytes(M.encode(), "e.rad"))
    assert empty.vertices.shape == (0, 3) and empty.indices.shape == (0, 3) and len(empty) == 0
