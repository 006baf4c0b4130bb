"""The irradiance cache (-aa > 0) on Warp's CPU device: records computed at
given points against the records real Radiance makes there (rtrace -af,
read back with lookamb), the lookup against Radiance's sumambient rules on
hand-built records, k-means, and cached pictures against real rpict."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import warp as wp

import radcompare
from radiance_tools import SCENES as SCENE_DIR, rpict_and_ours, run
from radparse.octree import read_octree
from rpict_gpu.ambient.cache import AmbCache, RecordStore, sumambient
from rpict_gpu.ambient.hemisphere import ambdirgrad
from rpict_gpu.ambient.irradiance import records_at
from rpict_gpu.ambient.kmeans import assign, kmeans
from rpict_gpu.cli import run as rpict_gpu
from rpict_gpu.compile import compile_scene
from rpict_gpu.picture import read_picture
from rpict_gpu.render import OptsGPU, make_kernel

CPU = "cpu"

# a room with a table: records under it and in a corner have Hessian radii below the maximum
TABLE_ROOM = """
void plastic white 0 0 5 .6 .6 .6 0 0
void plastic grey 0 0 5 .3 .3 .3 0 0
void light bright 0 0 3 30 30 30
!genbox white room 6 4 3 -i
!genbox grey table 1.2 .8 .05 | xform -t 2 1.5 .75
grey polygon leg 0 0 12 2 1.5 0  2.05 1.5 0  2.05 1.5 .75  2 1.5 .75
bright polygon panel 0 0 12 2.5 1.5 2.99  2.5 2.5 2.99  3.5 2.5 2.99  3.5 1.5 2.99
"""
POINTS = [(2.1, 1.6), (2.6, 1.9), (2.08, 1.52), (0.05, 0.05)]      # on the floor, normal +z


@pytest.fixture(scope="module")
def table_room(tmp_path_factory):
    d = tmp_path_factory.mktemp("table")
    (d / "s.rad").write_text(TABLE_ROOM)
    (d / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=d))
    return d


def _lookamb(path) -> np.ndarray:
    """lookamb -d: pos, dir, udir, lvl, weight, rad0, rad1, val, gpos, gdir, corral per line."""
    rows = [ln.split() for ln in run(["lookamb", "-d", str(path)]).decode().splitlines()]
    return np.array([[float(v) for v in r] for r in rows if len(r) == 21])


def test_records_match_radiance(table_room):
    """makeambient's record at a point: real rtrace -ab 1 -aa .1 -ad 1024 -as 256 -ar 256 makes one where
    the ray lands; ours at the same point and normal has the same value (3%) and Hessian radii (30%)."""
    opts = ["-ab", "1", "-aa", ".1", "-ad", "1024", "-as", "256", "-ar", "256"]
    # a record's Hessian radii are one noisy estimate, and Radiance's own draw changes with incidental state
    # (the environment's size, the ambient file's name: point 0's major radius came out from 0.81 to the
    # maximum 1.2): the median of seven draws, each rtrace run in a differently padded environment.  The
    # environment is built here, not copied from pytest's, and the files are named relative to the scene's
    # folder: pytest's PYTEST_CURRENT_TEST, xdist worker and temporary folders change from run to run, and
    # with them one record's minor radius (from 0.71 to 0.93)
    draws = []
    for rep in range(7):
        env = {"PATH": os.environ["PATH"], "RAYPATH": os.environ.get("RAYPATH", ""),
               "RPICT_GPU_TEST_PAD": "x" * (37 * rep)}
        theirs = []
        for k, (x, y) in enumerate(POINTS):
            amb = f"p{k}_{rep}.amb"                 # (relative: the temporary folder's name varies too)
            subprocess.run(["rtrace", "-h", *opts, "-af", amb, "s.oct"], env=env, cwd=table_room,
                           input=f"{x} {y} .3 0 0 -1\n".encode(), capture_output=True, check=True)
            rec = _lookamb(table_room / amb)
            assert len(rec) >= 1
            theirs.append(rec[0])
        draws.append(theirs)
    theirs = np.median(np.array(draws), axis=0)
    assert np.allclose(theirs[:, :2], POINTS, atol=1e-4)
    oc = read_octree(str(table_room / "s.oct"), load_tree=False)
    comp = compile_scene(oc.scene, CPU, float(oc.cusize))
    g = OptsGPU()
    g.ds, g.dj, g.dv, g.bv, g.st, g.ss, g.lr, g.lw = .2, 0., 1, 1, .15, 1., -10, 1e-4     # rtrace's defaults
    g.av = wp.vec3(0.0)
    g.ambounce, g.ambdiv, g.ambssamp, g.ambacc, g.cusize = 1, 1024, 256, 0.1, float(comp.cube_size)
    kernels = make_kernel(comp.features | {"ambient", "ambcache"})
    pos = np.array([[x, y, 0.0] for x, y in POINTS], np.float32)
    ours = records_at(comp, g, SimpleNamespace(ar=256, aa=0.1, ad=1024), pos, np.tile([0, 0, 1.0], (4, 1)), 0,
                      CPU, kernels)
    assert len(ours["val"]) == len(POINTS)
    np.testing.assert_allclose(ours["val"][:, 0], theirs[:, 13], rtol=0.03)
    np.testing.assert_allclose(ours["rad"], theirs[:, 11:13], rtol=0.3)
    assert np.all(ours["rad"][:, 0] <= ours["rad"][:, 1]) and np.all(ours["lvl"] == 0)
    assert np.any(theirs[:, 12] < 1.0)                  # some radius below the maximum (1.2): a real test


def _py_sumambient(recs, rop, ron, rn, rweight, al, aa, minarad):
    """Radiance's sumambient (ambient.c) on a list of records, in plain Python."""
    sgn = 1 if np.dot(ron, rn) >= 0 else -1
    maxangle = 10 * math.pi / 180 + aa
    if rweight < 0.6:
        maxangle = (maxangle - math.pi / 2) * rweight ** 0.13 + math.pi / 2
    acol, wsum = np.zeros(3), 0.0
    for r in recs:
        if r["lvl"] > al or (r["lvl"] == al and r["weight"] < 0.9 * rweight):
            continue
        w, u = r["ndir"], r["udir"]
        d = sgn * np.dot(w, ron)
        if d <= 0:
            continue
        dr2 = 2 - 2 * d
        if dr2 >= maxangle ** 2:
            continue
        ck0 = rop - r["pos"]
        d = np.dot(ck0, w)
        if d < -minarad * aa:
            continue
        dt2 = (d / r["rad"][0]) ** 2
        if dt2 >= aa * aa:
            continue
        v = np.cross(w, u)
        dt2 += (np.dot(ck0, u) / r["rad"][0]) ** 2 + (np.dot(ck0, v) / r["rad"][1]) ** 2
        if dt2 >= aa * aa:
            continue
        f = 1 + np.dot(ck0, r["gpos"][0] * u + r["gpos"][1] * v) + np.dot(np.cross(w, rn),
                                                                            r["gdir"][0] * u + r["gdir"][1] * v)
        if f <= 0.05:
            continue
        f = min(f, 20.0)
        wt = (1 - math.sqrt(dr2) / maxangle) * (1 - math.sqrt(dt2) / aa)
        acol += wt * f * r["val"]
        wsum += wt
    return acol, wsum


@wp.kernel
def _lookups(c: AmbCache, rop: wp.array(dtype=wp.vec3), ron: wp.array(dtype=wp.vec3), rn: wp.array(dtype=wp.vec3),
             rw: wp.array(dtype=float), al: wp.array(dtype=int), out: wp.array(dtype=wp.vec4)):
    i = wp.tid()
    out[i] = sumambient(c, rop[i], ron[i], rn[i], rw[i], al[i])


def test_lookup_follows_sumambient():
    """Hand-built records (random radii, axes, gradients, levels, weights) on a floor and a wall, looked up
    at random points near them with random normals, weights and levels: the sums and weights equal
    Radiance's rules computed in Python."""
    rng = np.random.default_rng(7)
    n, aa, minarad = 60, 0.2, 0.01
    recs = []
    for k in range(n):
        wall = k % 3 == 0
        pos = np.array([rng.uniform(0, 2), 0.0, rng.uniform(0, 2)]) if wall else \
            np.array([rng.uniform(0, 2), rng.uniform(0, 2), 0.0])
        w = np.array([0, 1.0, 0]) if wall else np.array([0, 0, 1.0])
        w = w + rng.normal(0, 0.05, 3)
        w /= np.linalg.norm(w)
        u = np.cross(w, rng.normal(size=3))
        u /= np.linalg.norm(u)
        r0 = rng.uniform(0.2, 1.0)
        recs.append({"pos": pos, "ndir": w, "udir": u, "val": rng.uniform(0.1, 1, 3), "lvl": int(rng.integers(0, 3)),
                     "weight": 0.5 ** rng.integers(0, 3), "rad": np.array([r0, r0 * rng.uniform(1, 2)]),
                     "gpos": rng.normal(0, 0.5, 2), "gdir": rng.normal(0, 0.5, 2)})
    store = RecordStore(n, aa, minarad, CPU)
    c = store.cache
    for name in ("pos", "ndir", "udir", "val"):
        getattr(c, name).assign(np.array([r[name] for r in recs], np.float32))
    for name in ("rad", "gpos", "gdir"):
        getattr(c, name).assign(np.array([r[name] for r in recs], np.float32))
    c.weight.assign(np.array([r["weight"] for r in recs], np.float32))
    m = 400
    rop = np.c_[rng.uniform(0, 2, m), rng.uniform(0, 2, m), rng.uniform(-0.01, 0.02, m)]
    ron = np.tile([0, 0, 1.0], (m, 1)) + rng.normal(0, 0.1, (m, 3))
    ron /= np.linalg.norm(ron, axis=1)[:, None]
    rn = ron + rng.normal(0, 0.05, (m, 3))
    rn /= np.linalg.norm(rn, axis=1)[:, None]
    rw = 0.5 ** rng.integers(0, 3, m) * rng.uniform(0.5, 1.0, m)
    al = rng.integers(0, 4, m)
    levels = np.array([r["lvl"] for r in recs])
    # the levels as drawn (0-2), then without level 1 and without level 0: the Bvh's group of a level with
    # no records must not stand for the whole tree
    for remap in ([0, 1, 2], [0, 2, 2], [1, 1, 3]):
        for r, lv in zip(recs, levels):
            r["lvl"] = remap[lv]
        c.lvl.assign(np.array([r["lvl"] for r in recs], np.int32))
        store.rebuild(n)
        out = wp.zeros(m, dtype=wp.vec4, device=CPU)
        arrays = [wp.array(a, dtype=wp.vec3, device=CPU) for a in (rop, ron, rn)]
        wp.launch(_lookups, m, inputs=[c, *arrays, wp.array(rw, dtype=float, device=CPU),
                                       wp.array(al.astype(np.int32), dtype=int, device=CPU), out], device=CPU)
        got = out.numpy()
        covered = 0
        for i in range(m):
            acol, wsum = _py_sumambient(recs, rop[i], ron[i], rn[i], rw[i], al[i], aa, minarad)
            assert got[i, 3] == pytest.approx(wsum, rel=1e-3, abs=1e-5), (remap, i)
            np.testing.assert_allclose(got[i, :3], acol, rtol=1e-3, atol=1e-5)
            covered += wsum > 0
        assert 0.2 * m < covered < m                    # both covered and uncovered points were tried
    for r, lv in zip(recs, levels):
        r["lvl"] = int(lv)
    c.lvl.assign(levels.astype(np.int32))
    store.rebuild(n)
    # at a record's own point and normal (where float32 rounds n.n to just above 1) it covers with weight 1
    own = np.array([r["pos"] for r in recs])
    ownn = np.array([r["ndir"] for r in recs])
    out = wp.zeros(n, dtype=wp.vec4, device=CPU)
    wp.launch(_lookups, n, inputs=[c, wp.array(own, dtype=wp.vec3, device=CPU), wp.array(ownn, dtype=wp.vec3, device=CPU),
                                   wp.array(ownn, dtype=wp.vec3, device=CPU), wp.array(np.full(n, 0.25), dtype=float,
                                                                                        device=CPU),
                                   wp.array(np.full(n, 2, np.int32), dtype=int, device=CPU), out], device=CPU)
    assert np.all(np.isfinite(out.numpy())) and np.all(out.numpy()[:, 3] >= 0.99)


def test_lookups_beyond_every_records_reach_are_counted():
    """-t's "beyond every record's reach": of a deeper level's lookups, those no record covers and none
    within reach (64 minarad) stands in for (cache.nearest_record), which get -av.  A covered point, one
    out of the records' ellipses but near them, one far away and one facing the other way."""
    from rpict_gpu.ambient.irradiance import Points, _beyond_reach
    aa, minarad, n = 0.2, 0.01, 3
    store = RecordStore(n, aa, minarad, CPU)
    c = store.cache
    c.pos.assign(np.array([[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]], np.float32))
    c.ndir.assign(np.tile(np.float32([0, 0, 1]), (n, 1)))
    c.udir.assign(np.tile(np.float32([1, 0, 0]), (n, 1)))
    c.val.assign(np.ones((n, 3), np.float32))
    c.rad.assign(np.full((n, 2), 0.2, np.float32))
    c.lvl.assign(np.ones(n, np.int32))
    c.weight.assign(np.full(n, 0.5, np.float32))
    store.rebuild(n)
    pos = np.float32([[0.01, 0, 0], [0.5, 0, 0], [5, 0, 0], [0.01, 0, 0]])
    nrm = np.float32([[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, -1]])
    for k, far in enumerate((0, 0, 1, 1)):
        pts = Points(pos[k:k + 1], nrm[k:k + 1], np.zeros((1, 3), np.float32), np.ones(1, np.int32))
        assert _beyond_reach(store, pts, 0.5, 1, CPU) == far, k
    assert _beyond_reach(store, Points(pos, nrm, np.zeros((4, 3), np.float32), np.ones(4, np.int32)), 0.5, 1,
                         CPU) == pytest.approx(0.5)


@wp.kernel
def _dirgrad(val: wp.array(dtype=wp.vec3), xval: wp.array(dtype=wp.vec3), xok: wp.array(dtype=int),
             hitv: wp.array(dtype=wp.vec3), nn: int, onrm: wp.vec3, ux: wp.vec3, uy: wp.vec3,
             out: wp.array(dtype=wp.vec2)):
    out[0] = ambdirgrad(val, xval, xok, hitv, 0, nn, onrm, ux, uy, 1.0, 0.0)


def test_rotation_gradient_is_finite_at_the_horizon():
    """ambcomp.c ambdirgrad sums each stratum's value times tan(theta): in doubles no sample reaches the
    horizon, but in float32 a last-row direction can lie in the tangent plane.  With such a
    sample among ordinary ones the gradient stays finite (an infinite one would keep -af from writing the
    record), and with none it is Radiance's sum."""
    rng = np.random.default_rng(3)
    nn = 16
    pos, onrm, ux, uy = np.array([37.0, 8.4, 0.8]), np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    d = rng.normal(size=(nn, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.2
    d /= np.linalg.norm(d, axis=1)[:, None]
    val = rng.uniform(0.5, 2.0, (nn, 3))
    hit = pos + d * rng.uniform(0.5, 3.0, (nn, 1))
    g = val.mean(1) / ((hit - pos) @ onrm)                      # Radiance's sum, in doubles
    want = np.array([-(((hit - pos) @ uy) * g).sum(), (((hit - pos) @ ux) * g).sum()]) / nn
    for horizon in (False, True):
        h = hit.copy()
        if horizon:
            h[5] = pos + 2.0 * np.array([0.6, 0.8, 0.0])            # in the tangent plane
        out = wp.zeros(1, dtype=wp.vec2, device=CPU)
        wp.launch(_dirgrad, 1, inputs=[wp.array(val, dtype=wp.vec3, device=CPU), wp.zeros(nn, dtype=wp.vec3, device=CPU),
                                       wp.zeros(nn, dtype=int, device=CPU), wp.array(h - pos, dtype=wp.vec3, device=CPU),
                                       nn, wp.vec3(*onrm), wp.vec3(*ux), wp.vec3(*uy), out], device=CPU)
        got = out.numpy()[0]
        assert np.isfinite(got).all()
        if not horizon:
            np.testing.assert_allclose(got, want, rtol=2e-4)


def _record_from_hits(centre, hitv, val, dinv, n):
    """make_records on one hand-built hemisphere of n x n strata at ``centre`` (normal +z): how many records
    it stored (0 or 1), and their radii and position gradients."""
    from rpict_gpu.ambient.hemisphere import new_queue
    from rpict_gpu.ambient.irradiance import Points, RecordMaker, _fill_queue
    q = new_queue(1, CPU)
    _fill_queue(q, Points(np.float32([centre]), np.float32([[0, 0, 1]]), np.zeros((1, 3), np.float32),
                          np.ones(1, np.int32)), n, 1.0, 0, CPU)
    h = SimpleNamespace(val=wp.array(val, dtype=wp.vec3, device=CPU),
                        okf=wp.array(np.ones(n * n, np.int32), dtype=int, device=CPU),
                        xval=wp.zeros(n * n, dtype=wp.vec3, device=CPU), xok=wp.zeros(n * n, dtype=int, device=CPU),
                        hitv=wp.array(hitv, dtype=wp.vec3, device=CPU),
                        dinv=wp.array(dinv.astype(np.float32), dtype=float, device=CPU))
    store = RecordStore(4, 0.1, 1e-3, CPU)
    maker = RecordMaker(store, 0, 1e-3, 10.0, CPU)
    maker.launch(q, 0, 1, wp.array(np.int32([0, n * n]), dtype=int, device=CPU), 1, h)
    k = maker.stored()
    return k, store.numpy(k)


def test_record_beside_a_near_wall_far_from_the_origin_is_made():
    """A record 300 m from the origin whose samples toward a wall 1e-5 m away hit it (the rest 1 m away):
    the hits are kept relative to the record's position (ambcomp.c's AMBSAMP.p - rop, in doubles there), so
    the Hessian's triangles keep their shape and the record is made, finite.  As float32 points the same hits
    round onto a few (the wall's neighbourhood is a few ulps across at 300 m) and the record was refused: a
    likely cause of the 37 records the hall's creases lost on the card (docs/benchmarks.md)."""
    n = 7
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    r = np.sqrt((i.ravel() + 0.5) / n)
    phi = 2 * np.pi * (j.ravel() + 0.5) / n
    dirs = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - r * r)], 1)
    toward = dirs[:, 0] > 0.05
    t = np.where(toward, 1e-5 / np.maximum(dirs[:, 0], 1e-9), 1.0)
    hitv = (dirs * t[:, None]).astype(np.float32)
    val = np.where(toward[:, None], 0.2, 1.0) * np.ones((1, 3))
    centre = np.float32([300, 300, 0])
    made, rec = _record_from_hits(centre, hitv, val, 1 / t, n)
    assert made == 1
    assert all(np.isfinite(rec[k]).all() for k in ("val", "rad", "gpos", "gdir"))
    rounded = (centre + hitv).astype(np.float32) - centre           # what float32 hit points would leave
    assert _record_from_hits(centre, rounded, val, 1 / t, n)[0] == 0  # (so the case is a real one)


def test_kmeans_clusters_by_position_and_normal():
    """Points on a floor and on a wall meeting it: with the normal term, no cluster mixes them, and every
    representative is a real member near its cluster's centre."""
    rng = np.random.default_rng(3)
    floor = np.c_[rng.uniform(0, 1, 500), rng.uniform(0, 1, 500), np.zeros(500)]
    wall = np.c_[rng.uniform(0, 1, 500), np.zeros(500), rng.uniform(0, 1, 500)]
    pos = np.r_[floor, wall].astype(np.float32)
    nrm = np.r_[np.tile([0, 0, 1.0], (500, 1)), np.tile([0, 1.0, 0], (500, 1))].astype(np.float32)
    cl = kmeans(wp.array(pos, dtype=wp.vec3, device=CPU), wp.array(nrm, dtype=wp.vec3, device=CPU), 1000, 20,
                1.0, 50, 0.0, CPU)
    assert 10 <= len(cl.chosen) <= 20 and len(set(cl.chosen.tolist())) == len(cl.chosen)
    assert cl.iterations >= 2
    # the representatives spread over both surfaces, in proportion
    on_floor = (cl.chosen < 500).sum()
    assert 5 <= on_floor <= 15
    # every point is nearer (in the metric) to some representative than the farthest point is on average
    rp, rnm = pos[cl.chosen], nrm[cl.chosen]
    d = np.linalg.norm(pos[:, None] - rp[None], axis=2) + np.sqrt(np.maximum(2 - 2 * nrm @ rnm.T, 0))
    assert d.min(axis=1).mean() < 0.3


@pytest.mark.parametrize("alpha", [0.0, 2.0, 1e4])
def test_kmeans_assignment_is_brute_force(alpha):
    """The Bvh search of the centres finds each point's nearest centre in the metric, as a scan of all of
    them does (the lowest index of equal distances), from no guess and from a wrong one alike."""
    rng = np.random.default_rng(7)
    n, k = 3000, 97
    pos = rng.uniform(-1, 4, (n, 3)).astype(np.float32)
    pos[: n // 2, 2] = 0.0                                  # half on a floor
    nrm = rng.normal(size=(n, 3))
    nrm[: n // 2] = [0, 0, 1]
    nrm = (nrm / np.linalg.norm(nrm, axis=1)[:, None]).astype(np.float32)
    cp, cn = pos[::31][:k].copy(), nrm[::31][:k].copy()
    cp[::2] += 0.05                                         # centres off the points
    d = alpha * np.linalg.norm(pos[:, None] - cp[None], axis=2) + np.sqrt(np.maximum(2 - 2 * nrm @ cn.T, 0))
    for guess in (np.full(n, -1), rng.integers(0, k, n)):
        member = wp.array(guess.astype(np.int32), dtype=int, device=CPU)
        dist = wp.zeros(n, dtype=float, device=CPU)
        changed = wp.zeros(1, dtype=int, device=CPU)
        assign(wp.array(pos, dtype=wp.vec3, device=CPU), wp.array(nrm, dtype=wp.vec3, device=CPU), n,
               wp.array(cp, dtype=wp.vec3, device=CPU), wp.array(cn, dtype=wp.vec3, device=CPU), alpha, 0.01,
               member, dist, changed, CPU)
        m = member.numpy()
        # float32's sqrt(2 - 2 n.n') is good to about 4e-4 where the normals nearly agree
        assert np.allclose(dist.numpy(), d.min(axis=1), rtol=1e-5, atol=1e-3)
        assert np.allclose(d[np.arange(n), m], d.min(axis=1), rtol=1e-5, atol=1e-3)
        assert (m == d.argmin(axis=1)).mean() > 0.99         # float32 against float64: near-ties may differ
        assert changed.numpy()[0] == (m != guess).sum()


ROOM = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic grey 0 0 5 .4 .45 .5 .03 .1
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
grey polygon floor_patch 0 0 12 .5 .5 .001  5.5 .5 .001  5.5 5.5 .001  .5 5.5 .001
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
"""
VIEW = ["-vp", "3", ".3", "1.6", "-vd", "0", "1", "-.1", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]


@pytest.mark.parametrize("ab", [1, 2])
def test_cached_room_matches_rpict(ab, tmp_path):
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "48", "-y", "48", "-ab", str(ab), *VIEW]
    radcompare.assert_matches(*rpict_and_ours(args, oct_path, tmp_path, ours_only=["-ac", "1024"]), mean_tol=0.05, per_pixel=False)


def test_cached_cornell_box_matches_rpict(tmp_path):
    where = SCENE_DIR / "cornell-box"
    oct_path = tmp_path / "c.oct"
    oct_path.write_bytes(run(["oconv", "-f", str(where / "cornell.rad")]))
    args = ["-vf", str(where / "cornell.vf"), "-ps", "1", "-pj", "0", "-x", "40", "-y", "40", "-ab", "1"]
    radcompare.assert_matches(*rpict_and_ours(args, oct_path, tmp_path, ours_only=["-ac", "1024"]), mean_tol=0.05, per_pixel=False)


@pytest.mark.parametrize("ab", [1, 2])
def test_cached_instances_scene_matches_rpict(ab, tmp_path):
    """Radiance's own test scene of instances (test/renders inst.rif, all of it): its porsches (frozen
    octree instances: a texfunc-smoothed mixture of metals, and ashik2 replacing the second car's materials)
    lit by its spotlights, glowing bulbs and the light fixture with a brightdata distribution, in its
    diorama."""
    where = SCENE_DIR / "radiance-test"
    oct_path = tmp_path / "inst.oct"
    oct_path.write_bytes(run(["oconv", "-f", "basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                              "porsches.rad", "spotlights.rad", "rect_fixture.rad", "glowbulb.rad"], cwd=where))
    args = ["-vf", str(where / "inside.vf"), "-ps", "1", "-pj", "0", "-x", "48", "-y", "48", "-ab", str(ab)]
    if ab == 2:     # both at -ad 256 -as 64: rpict 5.9 s instead of 17.7 s, its mean within 0.1% of its default's
        args += ["-ad", "256", "-as", "64"]
    out = tmp_path / "ours.hdr"
    import os
    cwd = os.getcwd()
    os.chdir(where)                         # the instances' octree is found relative to the scene
    try:
        assert rpict_gpu(["-w-", *args, "-ac", "256", "-o", str(out), str(oct_path)]) == 0    # (refined)
    finally:
        os.chdir(cwd)
    theirs = read_picture(run(["rpict", *args, "-dt", "0", str(oct_path)], cwd=where)).pixels
    radcompare.assert_matches(read_picture(out).pixels, theirs, mean_tol=0.05, per_pixel=False)


# four panes of glass between a floor and a ceiling: each ray that crosses them splits at every pane, so
# the first bounce's hemisphere rays find several diffuse hits each (the seed queue must make room)
GLASS_STACK = """
void plastic grey 0 0 5 .5 .5 .5 0 0
void glass pane 0 0 3 .9 .9 .9
void light lamp 0 0 3 50 50 50
grey polygon floor 0 0 12  -5 -5 0  5 -5 0  5 5 0  -5 5 0
grey polygon ceiling 0 0 12  -5 -5 3  -5 5 3  5 5 3  5 -5 3
pane polygon g1 0 0 12  -5 -5 .5  5 -5 .5  5 5 .5  -5 5 .5
pane polygon g2 0 0 12  -5 -5 1  5 -5 1  5 5 1  -5 5 1
pane polygon g3 0 0 12  -5 -5 1.5  5 -5 1.5  5 5 1.5  -5 5 1.5
pane polygon g4 0 0 12  -5 -5 2  5 -5 2  5 5 2  -5 5 2
lamp polygon panel 0 0 12  -.2 -.2 2.9  -.2 .2 2.9  .2 .2 2.9  .2 -.2 2.9
"""


def test_cached_stack_of_glass_panes_matches_rpict(tmp_path):
    """-ab 2 through four panes (the level-1 seeds once overflowed their queue: a traceback)."""
    (tmp_path / "s.rad").write_text(GLASS_STACK)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "2", "-ad", "128", "-as", "32", "-vp", "0", "0",
            "2.4", "-vd", "0", "0", "-1", "-vu", "0", "1", "0", "-vh", "60", "-vv", "60"]
    radcompare.assert_matches(*rpict_and_ours(args, oct_path, tmp_path, ours_only=["-ac", "16"]), mean_tol=0.05, per_pixel=False)


def test_cache_statistics_with_t(tmp_path):
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", "-x", "16", "-y", "16", "-ab", "2",
                        "-ac", "64", *VIEW, "s.oct"], cwd=tmp_path, capture_output=True)
    err = p.stderr.decode()
    assert p.returncode == 0
    assert "irradiance cache: 2 levels" in err and "level 0:" in err and "level 1:" in err
    assert "k-means iterations" in err and "final gather:" in err and "records 0" in err
    assert re.search(r"level 1 uncovered: .*; [0-9.]+% beyond every record's reach \(-av\)", err), err[-1500:]


def test_t_counts_the_deeper_levels_lookups(tmp_path):
    """-t's "level 1 lookups" line counts the lookups that level 0's records' hemispheres make at level 1:
    in the closed room with -as 0 every record traces its 8 x 8 strata and all of them but those that hit the
    light panel look up level 1.  Fewer, coarser records (-ac 8, no refinement) leave more of them uncovered
    than level 1 refined to -au whatever its records cost (RPICT_GPU_MISSES_PER_RECORD=0)."""
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    uncovered = []
    for extra in (["-au", "1", "-ac", "8"], ["-ac", "64"]):
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", "-x", "16", "-y", "16", "-ab", "2",
                            "-ad", "64", "-as", "0", *extra, *VIEW, "s.oct"], cwd=tmp_path, capture_output=True,
                           env={**os.environ, "RPICT_GPU_MISSES_PER_RECORD": "0"})
        err = p.stderr.decode()
        assert p.returncode == 0, err[-800:]
        records0 = int(re.search(r"level 0: .* (\d+) records", err).group(1))
        m = re.search(r"level 1 lookups by level 0's records: (\d+), ([0-9.]+)% uncovered .*, ([0-9.]+)% beyond", err)
        assert m, err[-1500:]
        made, unc, lost = int(m.group(1)), float(m.group(2)), float(m.group(3))
        assert 0.9 * 64 * records0 <= made <= 64 * records0, (made, records0)
        assert 0.0 <= lost <= unc <= 100.0
        uncovered.append(unc)
    assert uncovered[0] > 2 * uncovered[1] > 0.0, uncovered


def test_t_leaves_the_picture_unchanged(tmp_path):
    """-t (progress reports, and the lookup counts) changes nothing in the picture, with the cache and without
    it (-aa 0: every pixel's hemispheres): the scanline bands, in whose queues the hemispheres draw their random
    numbers, are the same with and without the reports.  36 rows: -t's 20 reports would make bands of 2."""
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    for cached in (["-ac", "64"], ["-aa", "0"]):
        pics = []
        for t in ([], ["-t", "100"]):
            p = subprocess.run([sys.executable, "-m", "rpict_gpu", *t, "-x", "24", "-y", "36", "-ab", "2",
                                "-ad", "64", "-as", "8", *cached, *VIEW, "s.oct"], cwd=tmp_path, capture_output=True)
            assert p.returncode == 0, p.stderr.decode()[-800:]
            pics.append(read_picture(p.stdout).pixels)
        assert pics[0].shape == pics[1].shape and pics[0].std() > 0
        assert np.array_equal(pics[0], pics[1]), (cached, np.abs(pics[0] - pics[1]).max())


def test_aw_averages_av_with_the_records(tmp_path):
    """-aw 20 -av .3: the constant past the last bounce is pulled toward the records' (log) mean, as in
    rpict; the two differ from the plain -av picture by more than they differ from each other.  rpict's
    average depends on the order it makes records in (each sees those before it), so 8% here."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    base = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "1", "-av", ".3", ".3", ".3", *VIEW]
    ours, theirs = rpict_and_ours([*base, "-aw", "20"], oct_path, tmp_path, ours_only=["-ac", "512"])
    plain, _ = rpict_and_ours(base, oct_path, tmp_path, ours_only=["-ac", "512"])
    radcompare.assert_matches(ours, theirs, mean_tol=0.08, per_pixel=False)
    m_aw, m_plain = radcompare.mean_radiance(ours).mean(), radcompare.mean_radiance(plain).mean()
    assert abs(m_aw - m_plain) > 2 * abs(m_aw - radcompare.mean_radiance(theirs).mean())


def test_az_seeds_from_a_sphere_of_directions(tmp_path):
    """-az 64: record locations from 32 x 64 directions around the eye rather than from the view's
    pixels; the picture still agrees with rpict."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "1", *VIEW]
    radcompare.assert_matches(*rpict_and_ours(args, oct_path, tmp_path, ours_only=["-az", "64", "-ac", "1024"]), mean_tol=0.05, per_pixel=False)
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, "-az", "64", "-ac", "4096",
                        str(oct_path)], capture_output=True)
    # a candidate for each of the 32 x 64 directions (cos theta and phi at cell centres) but those that
    # meet the light panel (1.39 m above the eye; nothing stands between them)
    i, j = np.divmod(np.arange(32 * 64), 64)
    cost = 1 - 2 * (i + 0.5) / 32
    sint, phi = np.sqrt(1 - cost ** 2), 2 * np.pi * (j + 0.5) / 64
    up = cost > 0
    t = (2.99 - 1.6) / cost[up]
    x, y = 3 + t * sint[up] * np.cos(phi[up]), 0.3 + t * sint[up] * np.sin(phi[up])
    on_panel = int(((abs(x - 3) < 0.5) & (abs(y - 3) < 0.5)).sum())
    assert 0 < on_panel < 100
    assert f"level 0: {2048 - on_panel} candidates".encode() in p.stderr, p.stderr.decode()[-800:]


def test_record_store_grows_and_keeps_its_records():
    """RecordStore.reserve (refinement makes more records than the first room): the records and what they
    cover are the same after the store grew."""
    from rpict_gpu.ambient.irradiance import _covered
    store = RecordStore(3, 0.1, 0.01, CPU)
    recs = {"pos": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "ndir": [[0, 0, 1]] * 3, "udir": [[1, 0, 0]] * 3,
            "val": [[1, 2, 3]] * 3, "lvl": [0, 0, 1], "weight": [1.0, 1.0, 0.5], "rad": [[2.0, 3.0]] * 3,
            "gpos": [[0.0, 0.0]] * 3, "gdir": [[0.0, 0.0]] * 3}
    for name, arr in recs.items():
        dst = getattr(store.cache, name)
        dst.assign(np.asarray(arr, dtype=dst.numpy().dtype))
    store.rebuild(3)
    pts = np.array([[0.1, 0, 0], [1.15, 0.1, 0], [0, 1.1, 0], [5, 5, 0]], np.float32)
    nrm = np.tile(np.float32([0, 0, 1]), (4, 1))
    before = [_covered(store, pts, nrm, wt, lv, CPU) for lv, wt in ((0, 1.0), (1, 0.5))]
    assert before[0].tolist() == [1, 1, 0, 0] and before[1].tolist() == [1, 1, 1, 0]
    store.reserve(10)
    assert store.capacity >= 10 and store.count == 3
    for name, arr in store.numpy().items():
        np.testing.assert_array_equal(arr, np.asarray(recs[name], dtype=arr.dtype))
    assert [_covered(store, pts, nrm, wt, lv, CPU).tolist() for lv, wt in ((0, 1.0), (1, 0.5))] == \
        [b.tolist() for b in before]


def test_refinement_covers_an_integrating_sphere(tmp_path):
    """Records of maximum radius inside a closed sphere: 512 per level cover about a fifth of the deeper
    bounces' lookups.  The paper's method (-au 1) left those at -av (0) and lost light; a lookup that misses
    now takes its nearest record's value, so both it and the refined cache (-au, the default) give the
    analytic illuminance, and refinement still adds records where lookups miss.  At this size a deeper record
    would spare fewer lookups a miss than it costs, so by default refinement stops there at once (the
    deeper levels' cost rule); refined to -au whatever the records cost (RPICT_GPU_MISSES_PER_RECORD=0), the
    illuminance is the same."""
    R, r0, L, rho, ab = 1.0, 0.05, 100.0, 0.5, 6
    (tmp_path / "s.rad").write_text(f"void plastic wall 0 0 5 {rho} {rho} {rho} 0 0\n"
                                    f"void light lamp 0 0 3 {L} {L} {L}\n"
                                    f"wall bubble shell 0 0 4 0 0 0 {R}\nlamp sphere bulb 0 0 4 0 0 0 {r0}\n")
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    phi = 4 * np.pi * r0 ** 2 * np.pi * L
    expected = 179.0 * phi / (4 * np.pi * R ** 2) * (1 - rho ** (ab + 1)) / (1 - rho)
    args = ["-i", "-ab", str(ab), "-ad", "256", "-lw", "1e-6", "-lr", "30", "-ps", "1", "-pj", "0", "-x", "12",
            "-y", "12", "-vta", "-vp", ".2", "0", "0", "-vd", "1", "0", "0", "-vh", "120", "-vv", "120", "-ac", "512",
            "-aa", ".1"]

    def illuminance(out):
        return 179.0 * (read_picture(out).pixels.reshape(-1, 3) @ np.array([0.265, 0.670, 0.065])).mean()

    assert rpict_gpu(["-w-", *args, "-au", "1", "-o", str(tmp_path / "plain.hdr"), str(oct_path)]) == 0
    plain = illuminance(tmp_path / "plain.hdr")
    assert abs(plain - expected) <= 0.03 * expected, (plain, expected)
    # the refined caches, with their statistics (-t): the same run tells how refinement went
    for misses, name in (("320", "refined.hdr"), ("0", "to-au.hdr")):
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, "-o", str(tmp_path / name),
                            str(oct_path)], capture_output=True,
                           env={**os.environ, "RPICT_GPU_MISSES_PER_RECORD": misses})
        assert p.returncode == 0, p.stderr.decode()[-800:]
        refined = illuminance(tmp_path / name)
        assert abs(refined - expected) <= 0.03 * expected, (misses, refined, expected)
        stop = (rb"a record would spare fewer than the 320 lookups' misses it costs\); 0.[0-9]+% beyond every "
                rb"record's reach" if misses != "0"
                else rb"-> .*refinement passes; (at most -au uncovered|pass budget spent|every placement point "
                     rb"covered|no record could be made|stalled)")
        assert re.search(rb"level 3 uncovered: [0-9.]+% .*" + stop, p.stderr), p.stderr.decode()[-1500:]


def test_deeper_refinement_where_lookups_would_lose_light(tmp_path):
    """The deeper levels' cost rule: in the room at 32 x 32 a level-1 record would spare fewer lookups a miss
    than it costs, so level 1 is not refined for coverage; but with -ac 16 and -ar 256 (a reach of 64 minarad,
    about 1.5 m) a third of its lookups would find no record within reach and take -av (0), losing light.
    Those are refined: records are placed where the pool's points are beyond reach, and at most 1% of the
    lookups level 0's records make are left beyond reach (21% without that refinement); the picture agrees
    with real rpict's at the same settings."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "2", "-ad", "128", "-as", "8", "-ar", "256", *VIEW]
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, "-ac", "16", "-o",
                        str(tmp_path / "ours.hdr"), str(oct_path)], capture_output=True)
    err = p.stderr.decode()
    assert p.returncode == 0, err[-800:]
    records1 = int(re.search(r"level 1: .* (\d+) records", err).group(1))
    lost = float(re.search(r"level 1 lookups by level 0's records: \d+, [0-9.]+% uncovered .*, ([0-9.]+)% beyond",
                           err).group(1))
    assert records1 > 16 and lost <= 1.0, err[-1500:]
    theirs = read_picture(run(["rpict", *args, "-dt", "0", str(oct_path)])).pixels
    radcompare.assert_matches(read_picture(tmp_path / "ours.hdr").pixels, theirs, mean_tol=0.05, per_pixel=False)


def test_refinement_draws_another_placement_pool(tmp_path, monkeypatch, capsys):
    """Where every point of a placement pool is covered, gaps narrower than its spacing stay uncovered:
    refinement then places records among the next pool's points (the hall's deeper levels have millions of
    candidates, a pool a million).  Pools of 300 points here, one against three: the level-1 lookups
    measured (the same held-out points both times) end less uncovered with three."""
    import rpict_gpu.ambient.irradiance as irr
    from rpict_gpu import cli
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    monkeypatch.setattr(irr, "PLACEMENT_POOL", 300)
    monkeypatch.setattr(irr, "MISSES_PER_RECORD", 0.0)        # (refined to -au whatever the records cost)
    last = {}
    for pools in (1, 3):
        monkeypatch.setattr(irr, "PLACEMENT_POOLS", pools)
        assert cli.run(["-t", "100", "-x", "32", "-y", "32", "-ab", "2", "-ad", "256", "-ac", "64", *VIEW,
                        "-o", str(tmp_path / f"p{pools}.hdr"), str(oct_path)]) == 0
        err = capsys.readouterr().err
        line = re.search(r"level 1 uncovered: (.*)", err)
        assert line, err[-1500:]
        last[pools] = float(re.findall(r"([0-9.]+)%", line.group(1).split(" (")[0])[-1])   # (the last pass's)
        if pools == 3:
            assert "placement pools)" in line.group(1), line.group(0)
    assert last[3] < 0.8 * last[1], last


def test_ambient_file_round_trips_with_radiance(tmp_path):
    """-af: the records rpict-gpu makes are appended to a Radiance ambient file that real lookamb lists
    with the same values; a file real rpict wrote is read (our reader equals lookamb) and used, and the
    picture agrees with rpict's made from the same file; a foreign file stops with one line."""
    from rpict_gpu.ambient.ambfile import read_records
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "1", *VIEW]
    ours_amb = tmp_path / "ours.amb"
    out = tmp_path / "a.hdr"
    assert rpict_gpu(["-w-", *args, "-ac", "256", "-af", str(ours_amb), "-o", str(out), str(oct_path)]) == 0
    listed = _lookamb(ours_amb)
    mine = read_records(str(ours_amb))
    assert 100 < len(listed) == len(mine["val"])
    np.testing.assert_allclose(listed[:, 0:3], mine["pos"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(listed[:, 11:13], mine["rad"], rtol=1e-5)
    np.testing.assert_allclose(listed[:, 13:16], mine["val"], rtol=1e-5)
    np.testing.assert_allclose(listed[:, 3:6], mine["ndir"], atol=2e-4)
    # a file real rpict wrote: read as lookamb reads it, and used
    theirs_amb = tmp_path / "theirs.amb"
    run(["rpict", *args, "-af", str(theirs_amb), str(oct_path)])
    listed = _lookamb(theirs_amb)
    recs = read_records(str(theirs_amb))
    np.testing.assert_allclose(listed[:, 13:16], recs["val"], rtol=1e-5)
    np.testing.assert_allclose(listed[:, 6:9], recs["udir"], atol=2e-4)
    second = read_picture(run(["rpict", *args, "-af", str(theirs_amb), str(oct_path)])).pixels
    recs = read_records(str(theirs_amb))                # rpict's second run added its own records
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, "-af", str(theirs_amb), "-o",
                        str(tmp_path / "b.hdr"), str(oct_path)], capture_output=True)
    assert p.returncode == 0 and f"{len(recs['val'])} records from the ambient file".encode() in p.stderr, \
        p.stderr.decode()[-1500:]
    radcompare.assert_matches(read_picture(tmp_path / "b.hdr").pixels, second, mean_tol=0.05, per_pixel=False)
    (tmp_path / "bad.amb").write_text("#?RADIANCE\nFORMAT=ascii\n\nnot records\n")
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-w-", *args, "-af", str(tmp_path / "bad.amb"),
                        str(oct_path)], capture_output=True)
    err = p.stderr.decode()
    assert p.returncode == 1 and p.stdout == b"" and "Traceback" not in err
    assert [ln for ln in err.splitlines() if ln.startswith("rpict-gpu:")] == \
        [f"rpict-gpu: fatal - {tmp_path / 'bad.amb'}: not a Radiance ambient file (no FORMAT=Radiance_ambval)"]


def test_ambient_file_second_view_builds_what_it_adds(tmp_path):
    """-af shared by two views: the second view builds records, at every level, only where the first
    view's file leaves its seeds uncovered, and its picture agrees with a render of it without a file and
    with real rpict's; the first view again adds few."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-x", "24", "-y", "24", "-ab", "2", "-ac", "256", *VIEW]
    view_b = ["-vd", "-.5", ".87", "-.1"]               # turned 30 degrees: partly what view A saw
    amb = tmp_path / "shared.amb"

    def ours(*extra):
        out = tmp_path / f"p{len(list(tmp_path.glob('p*.hdr')))}.hdr"
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, *extra, "-o", str(out),
                            str(oct_path)], capture_output=True)
        assert p.returncode == 0, p.stderr.decode()[-1500:]
        err = p.stderr.decode()
        new = [int(n) for n in re.findall(r"level \d: \d+ candidates, \d+ locations \(\d+ k-means iterations\), "
                                          r"(\d+) records", err)]
        return read_picture(out).pixels, new, err

    _, first, _ = ours("-af", str(amb))
    _, second, err = ours(*view_b, "-af", str(amb))
    m = re.search(r"(\d+) records from the ambient file \(leaving ([0-9.]+)% of the seeds uncovered\)", err)
    assert m and int(m.group(1)) == sum(first) and 5 < float(m.group(2)) < 95, err[-1500:]
    assert all(0 < n < f for n, f in zip(second, first)), (first, second)    # some, fewer, at both levels
    with_file = read_picture(tmp_path / "p1.hdr").pixels
    alone, _, _ = ours(*view_b)
    radcompare.assert_matches(with_file, alone, mean_tol=0.05, per_pixel=False)
    rargs = [a for k, a in enumerate(args) if a != "-ac" and args[k - 1] != "-ac"]        # (Accelerad's -ac)
    theirs = read_picture(run(["rpict", *rargs, *view_b, "-dt", "0", str(oct_path)], cwd=tmp_path)).pixels
    radcompare.assert_matches(with_file, theirs, mean_tol=0.05, per_pixel=False)                                               # and real rpict
    # view A again: only what its first render left to the final gather (the first render's level-0
    # refinement covers the seeds it places records among, all but those it measures, see _lookup_points)
    _, third, err = ours("-af", str(amb))
    assert f"{sum(first) + sum(second)} records from the ambient file" in err, err[-1500:]
    assert sum(third) < 0.1 * sum(first), (first, second, third)


def test_damaged_ambient_files(tmp_path):
    """Bad -af files (the issue's list): records failing ambvalOK and a partial record left by an
    interrupted writer are left out with a warning each, the render goes on with the good records, and
    the partial tail is cut off before our records are appended, so real lookamb reads the whole file
    and the bytes before it are untouched; a wrong magic number or an unopenable path stops before
    rendering with one line, nothing on stdout and the file unchanged."""
    from rpict_gpu.ambient.ambfile import RECSIZE, pack, read_records, records_start
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "16", "-y", "16", "-ab", "1", *VIEW]
    amb = tmp_path / "real.amb"
    run(["rpict", *args, "-af", str(amb), str(oct_path)])          # real rpict's records
    good = read_records(str(amb))
    n_good = len(good["val"])
    assert n_good > 20
    bad = {k: v[:3].copy() for k, v in good.items()}
    bad["weight"][0] = 0.0                         # ambvalOK: weight in (0, 1]
    bad["rad"][1] = (-1.0, 0.5)                    # radii positive
    bad["val"][2] = (1e12, 0, 0)                   # value below FHUGE
    damaged = amb.read_bytes() + pack(bad) + pack({k: v[:1] for k, v in good.items()}) + b"\x01" * 30
    amb.write_bytes(damaged)
    other_view = ["-vd", "0", "-1", "-.1"]            # looking back: records the file does not have
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", *args, *other_view, "-af", str(amb),
                        "-o", str(tmp_path / "a.hdr"), str(oct_path)], capture_output=True)
    err = p.stderr.decode()
    assert p.returncode == 0, err[-1500:]
    assert f'ignoring 3 bad values in ambient file "{amb}" (corrupted)' in err
    assert f'ignoring a partial record (30 bytes) at the end of ambient file "{amb}"' in err
    assert f"{n_good + 1} records from the ambient file" in err
    assert f'cut off a partial record (30 bytes) at the end of ambient file "{amb}"' in err
    after = amb.read_bytes()
    assert after[:len(damaged) - 30] == damaged[:-30]           # nothing before the tail changed
    assert (len(after) - records_start(after)) % RECSIZE == 0
    notes = []
    assert len(read_records(str(amb), notes)["val"]) > n_good + 1      # this view's records, after the cut
    assert notes == [f'ignoring 3 bad values in ambient file "{amb}" (corrupted)']
    assert len(_lookamb(amb)) == n_good         # real lookamb, as readambval, stops at the first bad record
    assert np.isfinite(read_picture(tmp_path / "a.hdr").pixels).all()
    # a wrong magic number: fatal before rendering, the file as it was
    wrong = tmp_path / "wrong.amb"
    text = amb.read_bytes()
    start = records_start(text)
    wrong.write_bytes(text[:start - 2] + b"\x02\x30" + text[start:])
    before = wrong.read_bytes()
    for path, msg, code in ((wrong, f"rpict-gpu: fatal - {wrong}: bad magic number in ambient file", 1),
                            (tmp_path / "no" / "such.amb", f'rpict-gpu: system - cannot open ambient file '
                                                           f'"{tmp_path / "no" / "such.amb"}"', 2)):
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-w-", *args, "-af", str(path), str(oct_path)],
                           capture_output=True)
        lines = [ln for ln in p.stderr.decode().splitlines() if ln.startswith("rpict-gpu:")]
        assert p.returncode == code and p.stdout == b"" and "Traceback" not in p.stderr.decode()
        assert len(lines) == 1 and lines[0].startswith(msg), lines
    assert wrong.read_bytes() == before


def test_coverage_picture(tmp_path):
    """-ao: a Radiance picture, per pixel the final-gather hemispheres its own paths needed (where no
    record covered the first bounce); it sums to the count -t reports and shrinks with refinement."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-x", "24", "-y", "24", "-ab", "1", "-ac", "32", "-al", "3", *VIEW, str(oct_path)]
    counts = []
    for au, name in (("1", "plain.hdr"), ("0.005", "refined.hdr")):
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-t", "100", "-au", au, "-ao", str(tmp_path / name),
                            *args], capture_output=True)
        assert p.returncode == 0, p.stderr.decode()[-800:]
        import re
        n = int(re.search(rb"final gather: (\d+) hemispheres", p.stderr).group(1))
        pic = read_picture(tmp_path / name).pixels
        assert pic.shape[1] == 24 and pic[..., 0].sum() == pytest.approx(n, rel=0.02)   # RGBE precision
        assert b"(-ao)" in run(["getinfo", str(tmp_path / name)])
        counts.append(n)
    assert counts[0] > 0 and counts[1] < counts[0]


def _append_some(path, seed):
    from rpict_gpu.ambient.ambfile import append_records
    rng = np.random.default_rng(seed)
    n = 50
    w = np.tile([0, 0, 1.0], (n, 1))
    rec = {"pos": rng.uniform(0, 1, (n, 3)), "ndir": w, "udir": np.tile([1.0, 0, 0], (n, 1)),
           "val": rng.uniform(0.1, 1, (n, 3)), "lvl": np.zeros(n, int), "weight": np.ones(n),
           "rad": np.full((n, 2), 0.3), "gpos": np.zeros((n, 2)), "gdir": np.zeros((n, 2))}
    for _ in range(8):
        append_records(path, "rpict-gpu test", rec)


def test_concurrent_ambient_file_writers(tmp_path):
    """Four processes appending to one ambient file at once (under lockf, as Radiance's writers): every
    record arrives whole, and real lookamb reads them all."""
    import multiprocessing as mp
    from rpict_gpu.ambient.ambfile import read_records
    path = str(tmp_path / "shared.amb")
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_append_some, args=(path, k)) for k in range(4)]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
        assert p.exitcode == 0
    assert len(read_records(path)["val"]) == 4 * 8 * 50
    assert len(_lookamb(path)) == 4 * 8 * 50


def test_cached_irradiance_picture_matches_rpict(tmp_path):
    """-i with the cache: the primary surfaces turn Lamb (raytirrad), their ambient read from the records."""
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-ps", "1", "-pj", "0", "-x", "32", "-y", "32", "-ab", "2", "-i", *VIEW]
    radcompare.assert_matches(*rpict_and_ours(args, oct_path, tmp_path, ours_only=["-ac", "1024"]), mean_tol=0.05, per_pixel=False)


def test_t_reports_the_cache_build_and_counts_rays(tmp_path, monkeypatch, capsys):
    """-t N: a line as each stage of the cache's build ends (when N seconds passed: here the clock moves 2 s
    a look), and rpict's report lines count the rays traced, the last one as many as the summary says."""
    from rpict_gpu import cli
    (tmp_path / "s.rad").write_text(ROOM)
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    clock = [1e9]

    def tick():
        clock[0] += 2.0
        return clock[0]
    monkeypatch.setattr(cli.time, "time", tick)
    assert cli.run(["-t", "1", "-x", "16", "-y", "16", "-ab", "2", "-ad", "64", "-ac", "32", *VIEW,
                    "-o", str(tmp_path / "p.hdr"), str(oct_path)]) == 0
    err = capsys.readouterr().err
    stages = re.findall(r"irradiance cache, (\w+(?: \d)?) done: (\d+) rays after", err)
    assert [s for s, _ in stages] == ["seeds", "locations 0", "locations 1", "records 1", "records 0",
                                      "total"], err[-2000:]
    counts = [int(n) for _, n in stages]
    assert counts == sorted(counts) and counts[-1] > 16 * 16
    reports = [int(n) for n in re.findall(r"rpict-gpu: (\d+) rays, [0-9.]+% after", err)]
    total = int(re.search(r"; (\d+) rays in ", err).group(1))
    assert reports and reports[-1] == total > counts[-1]
