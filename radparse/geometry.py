"""Geometry for the renderer: polygons as triangles, the analytic primitives
as Radiance sets them up, and oconv's bounding cube (pure Python + numpy).

``triangulate(scene) -> Triangles``
    Every ``polygon`` as triangles whose union is exactly the set of points
    Radiance's ``inface`` (``common/face.c``) calls inside: the crossing-number
    (even-odd) rule in the 2D projection that drops the dominant axis of the
    polygon's normal.  Polygons are set up as ``getface`` does (a last vertex
    within FTINY of the first is dropped when there are more than 3; the
    normal is the normalised fan sum of (v1-v0)x(vi-v0), with Radiance's
    ``normalize``; the offset is the mean of n.v), and zero-area polygons are
    dropped (oconv never puts them in the tree and rpict can never hit them).

    * Fast path, vectorised over all polygons with the same vertex count: a
      fan from vertex k is exact when every wedge (vk, vk+m, vk+m+1) turns the
      polygon's way and the wedges sweep less than a full turn (the polygon is
      then star-shaped from vk and simple).  Vertex 0 is tried first, then the
      others, which takes convex polygons and most concave ones (darts, L, T
      and U shapes) without a Python loop.
    * Exact path, for the rest (seams cut to holes, spirals, self-crossing
      outlines, long concave outlines): a trapezoidal decomposition of the
      projected polygon.  The distinct y values of the vertices and of the
      points where edges cross split the plane into slabs; in each slab the
      edges crossing it are sorted by x and paired, which is the crossing rule
      itself; trapezoids continuing between the same two edges are merged.
      Segmented numpy over all such polygons at once.

    The triangles keep the winding that makes their geometric normal agree
    with Radiance's polygon normal.  A vertex more than about 1e-10 (relative)
    off the polygon's plane (a non-planar polygon) is moved onto the plane
    along the dropped axis, which keeps its 2D projection: rays then hit the
    triangles where Radiance's ``o_face`` hits the plane, inside exactly when
    ``inface`` says so.  Planar polygons keep their vertices as given, so
    neighbours that share vertices stay watertight (the exact path adds
    vertices on edges, i.e. T-junctions, only for the polygons it takes).

    Not reproduced: since face.c 2.18 (2024, in Radiance 6) inface's three
    edge cases compare with FABSEQ, an *absolute* FTINY = 1e-6, so Radiance
    also calls inside the points within 1e-6 of a horizontal or vertical
    edge (in the projection) and, within the bounding box of any other edge,
    those within 1e-6/L of it (L the edge's length).  Big polygons grow by a
    hair; a polygon of 1e-3 units nearly fills its edges' bounding boxes.
    Also the even-odd rule means a hole whose outline runs the same way as
    the outer one (common in exported walls with window cut-outs) is still a
    hole, while getface's area (``Triangles.area``, Radiance's f->area) then
    counts it twice.

``analytic(scene) -> dict``
    Spheres, bubbles, cones, cups, cylinders, tubes, rings and sources with
    the parameters Radiance computes (``rt/sphere.c``, ``common/cone.c``
    ``getcone`` and ``conexform``, ``rt/srcsupp.c`` ``ssetsrc``), type
    changes included (negative radii, equal cone radii), never tessellated.

``bounding_cube(scene, volume_bbox=None) -> (origin, size)``
    The cube oconv makes (``ot/oconv.c`` and ``ot/bbox.c`` ``add2bbox``),
    bit for bit: what ``getinfo -d`` prints for oconv's octree of the same
    scene.  Includes oconv's quirks: the box starts at +-FHUGE, so a
    coordinate beyond 1e10 never lowers bbmin (or raises bbmax); zero-area
    polygons count, illegal cones do not; no surfaces give ((0,0,0), 0).

Radiance's arithmetic is reproduced in the same order of operations (no
numpy reductions that reorder sums) so that normals, offsets and the cube are
the doubles Radiance computes.  The real Radiance 6 binaries (pyradiance's)
are built with -ffast-math, and where that changed the result, we follow the
binary: ``normalize`` sums x*x + (y*y + z*z), and oconv's cube arithmetic is
reassociated (see :func:`_cube`).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from .errors import RadError, warn
from .otypes import (OBJ_BUBBLE, OBJ_CONE, OBJ_CUP, OBJ_CYLINDER, OBJ_FACE, OBJ_INSTANCE,
                     OBJ_MESH, OBJ_RING, OBJ_SOURCE, OBJ_SPHERE, OBJ_TUBE, OTYPES)
from .scene import Scene

__all__ = ["FTINY", "FHUGE", "OMARGIN", "Triangles", "triangulate", "analytic",
           "bounding_cube", "face_setup", "ConeSetup", "cone_setup", "conexform"]

FTINY = 1e-6                 # fvect.h (double precision build)
FHUGE = 1e10
OMARGIN = 10 * FTINY         # oconv.c: margin around the global cube
VERTEPS = 1e-5               # face.c: allowed vertex error for "non-planar vertex"
_LIFT_TOL = 1e-10            # relative distance from the plane that makes us move a vertex
_CHUNK = 1 << 14             # polygons per vectorised chunk: small arrays that malloc reuses
_PAIR_CHUNK = 1 << 22        # edge pairs per chunk in the crossing search
_MAX_ROT = 32                # try fans from every vertex up to this many vertices
_WEDGE_EPS = 1e-13           # fan wedges smaller than this (relative) have no area


# ---------------------------------------------------------------------------
# Radiance arithmetic, vectorised
# ---------------------------------------------------------------------------

def _normalize(vx, vy, vz):
    """Radiance's ``normalize`` on component arrays: (ux, uy, uz, len).
    len is 0 (and the vector left as is) for a zero vector; lengths within
    FTINY of 1 use Radiance's first-order approximation.  The arithmetic is
    that of the real (fast-math) binaries: d = x*x + (y*y + z*z) and
    len = (d + 1)*.5 near 1, which gcc made of DOT and .5 + .5*d."""
    d = vx * vx + (vy * vy + vz * vz)
    near = (d <= 1.0 + FTINY) & (d >= 1.0 - FTINY)
    zero = d == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ln = np.where(near, (d + 1.0) * 0.5, np.sqrt(d))
        sc = np.where(near, 2.0 - ln, 1.0 / ln)
    sc = np.where(zero, 1.0, sc)
    ln = np.where(zero, 0.0, ln)
    return vx * sc, vy * sc, vz * sc, ln


def _first(scene: Scene, objs: np.ndarray) -> str:
    i = int(objs[0])
    return f"{scene.describe(i)} at {scene.where(i)}"


def _summary(scene: Scene, objs, what: str) -> None:
    """One warning for many objects: how many, and the first one."""
    objs = np.sort(np.asarray(objs, dtype=np.int64))
    if len(objs):
        n = len(objs)
        warn(f"{n} {what} (first: {_first(scene, objs)})")


def _arg_error(scene: Scene, i: int, what: str = "bad number of real arguments"):
    raise RadError(f"{scene.describe(i)}: {what}", scene.where(i))


_finite_cache: list = [None, None]      # (weakref to the fargs last checked, its non-finite positions)


def _check_finite(scene: Scene, types) -> None:
    """RadError for the first object of one of ``types`` with a non-finite real
    argument (reals like 1e999 overflow to infinity when read)."""
    fa = scene.fargs
    if _finite_cache[0] is not None and _finite_cache[0]() is fa:
        bad = _finite_cache[1]
    else:
        bad = np.zeros(0, np.int64) if np.isfinite(fa).all() else np.flatnonzero(~np.isfinite(fa))
        _finite_cache[:] = [weakref.ref(fa), bad]
    if not len(bad):
        return
    objs = np.searchsorted(scene.fstart, bad, side="right") - 1
    objs = objs[np.isin(scene.otype[objs], list(types))]
    if len(objs):
        _arg_error(scene, int(objs.min()), "non-finite real argument")


def _objects(scene: Scene, types) -> np.ndarray:
    return np.flatnonzero(np.isin(scene.otype, list(types))).astype(np.int64)


def _nreals(scene: Scene, idx: np.ndarray) -> np.ndarray:
    fs = scene.fstart
    return fs[idx + 1] - fs[idx]


def _gather(fa: np.ndarray, starts: np.ndarray, n: int) -> np.ndarray:
    """(len(starts), n) array of fa[start:start+n]: rows of a strided view of
    ``fa``, so no (P, n) index array is built."""
    if len(fa) < n:
        return np.zeros((0, n), dtype=fa.dtype)
    view = np.lib.stride_tricks.as_strided(fa, shape=(len(fa) - n + 1, n),
                                           strides=(fa.strides[0], fa.strides[0]), writeable=False)
    return view[starts]


# ---------------------------------------------------------------------------
# Polygons
# ---------------------------------------------------------------------------

def _polygon_counts(scene: Scene):
    """Object indices of the polygons, start of their reals and their vertex
    count as getface uses it (repeated last vertex dropped); RadError on a
    bad argument count or a non-finite coordinate."""
    idx = _objects(scene, (OBJ_FACE,))
    nf = _nreals(scene, idx)
    bad = (nf < 9) | (nf % 3 != 0)
    if bad.any():
        _arg_error(scene, int(idx[bad][0]))
    _check_finite(scene, (OBJ_FACE,))
    starts = scene.fstart[idx]
    nv = nf // 3
    fa = scene.fargs
    # getface: if (nv > 3 && dist2(VERTEX(f,0), VERTEX(f,nv-1)) <= FTINY*FTINY) nv--;
    last = starts + 3 * (nv - 1)
    cand = np.flatnonzero((nv > 3) & (np.abs(fa[starts] - fa[last]) <= FTINY))
    if len(cand):
        v0 = _gather(fa, starts[cand], 3)
        vl = _gather(fa, last[cand], 3)
        dx, dy, dz = v0[:, 0] - vl[:, 0], v0[:, 1] - vl[:, 1], v0[:, 2] - vl[:, 2]
        d2 = dx * dx + dy * dy + dz * dz
        nv[cand[d2 <= FTINY * FTINY]] -= 1
    return idx, starts, nv


class _Block:
    """getface on a block of P polygons of n vertices, component-major:
    ``x``, ``y``, ``z`` are (n, P) contiguous arrays of the vertices."""

    def __init__(self, W: np.ndarray):
        P, n, _ = W.shape
        self.P, self.n = P, n
        Wt = np.ascontiguousarray(W.transpose(2, 1, 0))
        x, y, z = Wt[0], Wt[1], Wt[2]
        dx, dy, dz = x[1:] - x[0], y[1:] - y[0], z[1:] - z[0]
        ax_, ay_, az_ = dx[:-1], dy[:-1], dz[:-1]
        bx_, by_, bz_ = dx[1:], dy[1:], dz[1:]
        # fcross(v3, v1, v2) for each wedge (v0, vi, vi+1)
        cx = ay_ * bz_ - az_ * by_
        cy = az_ * bx_ - ax_ * bz_
        cz = ax_ * by_ - ay_ * bx_
        nx, ny, nz = cx[0].copy(), cy[0].copy(), cz[0].copy()
        for k in range(1, n - 2):           # in order, as the C loop sums
            nx += cx[k]
            ny += cy[k]
            nz += cz[k]
        nx, ny, nz, ln = _normalize(nx, ny, nz)
        self.area = ln * 0.5
        zero = self.area == 0.0
        # offset: the mean of n.v, and Radiance's "non-planar vertex" test
        d1 = nx * x + ny * y + nz * z             # (n, P)
        off = d1[0].copy()
        if n > 3:
            smalloff = np.abs(off) <= VERTEPS
            badvert = np.zeros(P, dtype=bool)
            with np.errstate(divide="ignore", invalid="ignore"):
                for i in range(1, n):
                    badvert |= np.where(smalloff, np.abs(d1[i] - off / i) > VERTEPS,
                                        np.abs(1.0 - d1[i] * i / off) > VERTEPS)
                    off += d1[i]
            self.nonplanar = badvert & ~zero
        else:
            for i in range(1, n):
                off += d1[i]
            self.nonplanar = np.zeros(P, dtype=bool)
        off /= float(n)
        anx, any_, anz = np.abs(nx), np.abs(ny), np.abs(nz)
        ax = (any_ > anx).astype(np.int8)
        ax[anz > np.where(ax == 1, any_, anx)] = 2
        off[zero] = 0.0
        ax[zero] = 0
        self.norm = np.stack([nx, ny, nz], axis=1)
        self.off, self.ax, self.zero = off, ax, zero
        self.x, self.y, self.z, self.d1 = x, y, z, d1
        self.c = (cx, cy, cz)
        self.d = (dx, dy, dz)
        self.nax = np.where(ax == 0, nx, np.where(ax == 1, ny, nz))

    def star0(self):
        """Rows whose fan from vertex 0 covers the polygon exactly (see
        _star_fans), and the mask (n-2, P) of their non-degenerate wedges."""
        n, ax = self.n, self.ax[None]
        cx, cy, cz = self.c
        c = np.where(ax == 0, cx, np.where(ax == 1, cy, cz))
        c *= np.where(self.nax > 0, 1.0, -1.0)
        # a wedge of rounding-error area counts as zero area (no triangle)
        tiny = _WEDGE_EPS * c.sum(axis=0)
        pos = c > tiny
        ok = pos.all(axis=0)
        odd = np.flatnonzero(~ok)
        if len(odd):            # zero-area wedges along one ray are fine
            dx, dy, dz = (d[:, odd] for d in self.d)
            a2 = ax[:, odd]
            px, py, pz = dx[:-1] * dx[1:], dy[:-1] * dy[1:], dz[:-1] * dz[1:]
            dd = np.where(a2 == 0, py + pz, np.where(a2 == 1, pz + px, px + py))
            ok[odd] = (pos[:, odd] | ((np.abs(c[:, odd]) <= tiny[odd]) & (dd > 0))).all(axis=0)
        if n > 4:
            rows = np.flatnonzero(ok)
            dx, dy, dz = (d[:, rows] for d in self.d)
            a2 = ax[:, rows]
            px, py, pz = dx[:-1] * dx[1:], dy[:-1] * dy[1:], dz[:-1] * dz[1:]
            dd = np.where(a2 == 0, py + pz, np.where(a2 == 1, pz + px, px + py))
            sweep = np.arctan2(c[:, rows], dd).sum(axis=0)
            ok[rows] = sweep < 2 * math.pi - 1e-9
        return ok, pos

    def lift(self, W: np.ndarray) -> None:
        """Move vertices that are off the polygon's plane onto it along the
        dropped axis (in place in W (P,n,3)); their projection is kept."""
        if self.n == 3:                # a triangle is on its plane
            return
        dist = self.d1 - self.off
        scale = np.maximum(np.maximum(np.abs(self.x).max(axis=0), np.abs(self.y).max(axis=0)),
                           np.abs(self.z).max(axis=0))
        far = np.abs(dist) > _LIFT_TOL * scale
        if not far.any():
            return
        rows = np.flatnonzero(far.any(axis=0))
        for a in range(3):
            r = rows[self.ax[rows] == a]
            if len(r):
                W[r, :, a] -= np.where(far[:, r], dist[:, r] / self.nax[r], 0.0).T


def face_setup(W: np.ndarray):
    """getface on a block of polygons with the same vertex count.

    ``W`` is (P, n, 3) float64.  Returns (norm (P,3), area (P,), offset (P,),
    ax (P,) int, nonplanar (P,) bool) with Radiance's arithmetic: area is 0
    for a degenerate polygon (its normal is then (0,0,0))."""
    b = _Block(W)
    return b.norm, b.area, b.off, b.ax.astype(np.int64), b.nonplanar


def _proj(W: np.ndarray, ax: np.ndarray):
    """The 2D coordinates inface uses: x = p[(ax+1)%3], y = p[(ax+2)%3]."""
    a = ax[:, None]
    w0, w1, w2 = W[..., 0], W[..., 1], W[..., 2]
    X = np.where(a == 2, w0, np.where(a == 0, w1, w2))
    Y = np.where(a == 2, w1, np.where(a == 0, w2, w0))
    return X, Y


def _star_fans(X: np.ndarray, Y: np.ndarray, s: np.ndarray, first: int = 0):
    """For each polygon (rows of X, Y (P, n); s = +-1 its orientation in
    2D), the first vertex k >= first from which the fan covers exactly the
    polygon, or -1, and the mask of the fan's non-degenerate triangles.

    The fan from vk is exact when each wedge (vk, vk+m, vk+m+1) turns the
    polygon's way (or is a zero-area wedge along one ray) and the wedges
    together sweep less than a full turn: the polygon is then star-shaped
    from vk, and simple.  n-2 < 3 wedges of less than pi always do."""
    P, n = X.shape
    root = np.full(P, -1, dtype=np.int64)
    tri_ok = np.zeros((P, n - 2), dtype=bool)
    todo = np.arange(P)
    for k in range(first, n if n <= _MAX_ROT else min(n, 1)):
        if not len(todo):
            break
        order = (k + np.arange(1, n)) % n
        ux = X[np.ix_(todo, order)] - X[todo, k:k + 1]
        uy = Y[np.ix_(todo, order)] - Y[todo, k:k + 1]
        c = (ux[:, :-1] * uy[:, 1:] - uy[:, :-1] * ux[:, 1:]) * s[todo, None]
        dd = ux[:, :-1] * ux[:, 1:] + uy[:, :-1] * uy[:, 1:]
        tiny = _WEDGE_EPS * np.abs(c.sum(axis=1, keepdims=True))
        pos = c > tiny
        ok = (pos | ((np.abs(c) <= tiny) & (dd > 0))).all(axis=1)
        if n > 4:
            ok &= np.arctan2(c, dd).sum(axis=1) < 2 * math.pi - 1e-9
        good = todo[ok]
        root[good] = k
        tri_ok[good] = pos[ok]
        todo = todo[~ok]
    return root, tri_ok


@dataclass
class Triangles:
    """Polygons as triangles.

    ``vertices`` (V,3) float32 (or the dtype asked for), ``indices`` (T,3) int32, ``obj`` (T,) int32:
    the scene object index of the polygon each triangle comes from.
    Per kept polygon, sorted by object index: ``polygons`` (P,) int32,
    ``normal`` (P,3), ``offset`` (P,) and ``area`` (P,) float64 as Radiance's
    getface computes them.  ``degenerate``: object indices of the zero-area
    polygons dropped; ``nonplanar``: those Radiance warns about (their
    vertices were moved onto the plane); ``nexact``: polygons that took the
    exact (trapezoid) path."""

    vertices: np.ndarray
    indices: np.ndarray
    obj: np.ndarray
    polygons: np.ndarray
    normal: np.ndarray
    offset: np.ndarray
    area: np.ndarray
    degenerate: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    nonplanar: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    nexact: int = 0

    def __len__(self) -> int:
        return len(self.indices)

    def poly_index(self) -> np.ndarray:
        """For each triangle, the row of its polygon in ``polygons``."""
        return np.searchsorted(self.polygons, self.obj)

    def triangle_normals(self) -> np.ndarray:
        """Radiance's polygon normal for each triangle (T,3) float64."""
        return self.normal[self.poly_index()]

    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.vertices, self.indices, self.obj, self.polygons,
                                      self.normal, self.offset, self.area))


def triangulate(scene: Scene, *, warnings: bool = True, dtype=np.float32) -> Triangles:
    """All ``polygon`` objects of ``scene`` as triangles (see the module
    docstring).  RadError for a bad number of real arguments (fewer than 9
    or not a multiple of 3) or a non-finite coordinate; one summary warning
    for the zero-area polygons dropped and one for non-planar ones.
    ``dtype`` is that of the vertices (float64 keeps them exact)."""
    fa = scene.fargs
    idx, starts, nv = _polygon_counts(scene)
    if int(nv.sum()) >= 2 ** 31:
        raise RadError(f"too many polygon vertices ({int(nv.sum())}) for int32 triangle indices")

    vert_parts: list[np.ndarray] = []
    tri_parts: list[np.ndarray] = []
    obj_parts: list[np.ndarray] = []
    # per polygon, in object order (idx is ascending): filled chunk by chunk
    p_norm = np.zeros((len(idx), 3))
    p_off = np.zeros(len(idx))
    p_area = np.zeros(len(idx))
    degenerate: list[np.ndarray] = []
    nonplanar: list[np.ndarray] = []
    slow: list[tuple] = []
    nvert = 0

    order = np.argsort(nv, kind="stable")
    nvs = nv[order]
    bounds = np.flatnonzero(np.diff(nvs)) + 1
    for grp in np.split(order, bounds):
        if not len(grp):
            continue
        n = int(nv[grp[0]])
        for c0 in range(0, len(grp), _CHUNK):
            sel = grp[c0:c0 + _CHUNK]
            objs = idx[sel]
            W = _gather(fa, starts[sel], 3 * n).reshape(-1, n, 3)
            blk = _Block(W)
            zero = blk.zero
            if zero.any():
                degenerate.append(objs[zero])
            if blk.nonplanar.any():
                nonplanar.append(objs[blk.nonplanar])
            blk.lift(W)
            keep = ~zero
            p_norm[sel] = blk.norm
            p_off[sel] = blk.off
            p_area[sel] = blk.area
            ok0, pos0 = blk.star0()
            ok0 &= keep
            root = np.where(ok0, 0, -1)
            tri_ok = pos0.T                      # (P, n-2)
            rest = np.flatnonzero(keep & ~ok0)
            if len(rest):
                Wr = W[rest]
                X, Y = _proj(Wr, blk.ax[rest].astype(np.int64))
                sr = np.where(blk.nax[rest] > 0, 1.0, -1.0)
                r_root, r_ok = _star_fans(X, Y, sr, first=1)
                fanr = r_root >= 0
                root[rest[fanr]] = r_root[fanr]
                tri_ok = tri_ok.copy()
                tri_ok[rest[fanr]] = r_ok[fanr]
                nf = ~fanr
                if nf.any():
                    slow.append((Wr[nf], X[nf], Y[nf], sr[nf], objs[rest[nf]]))
            fan = root >= 0
            if not fan.any():
                continue
            # fan triangles (vk, vk+m, vk+m+1) of a star-shaped polygon turn
            # its way, so they already face along its normal
            allfan = bool(fan.all())
            Wf = W if allfan else W[fan]
            rootf, okf, objf = (root, tri_ok, objs) if allfan else (root[fan], tri_ok[fan], objs[fan])
            Pf = len(Wf)
            m = np.arange(1, n - 1)
            base = nvert + n * np.arange(Pf, dtype=np.int64)
            if not rootf.any():
                loc = np.stack([np.zeros(n - 2, np.int64), m, m + 1], axis=1)[None] + base[:, None, None]
            else:
                loc = np.stack([np.broadcast_to(rootf[:, None], (Pf, n - 2)),
                                (rootf[:, None] + m) % n, (rootf[:, None] + m + 1) % n], axis=2)
                loc += base[:, None, None]
            if okf.all():
                tri_parts.append(loc.reshape(-1, 3).astype(np.int32))
                obj_parts.append(np.repeat(objf, n - 2).astype(np.int32))
            else:
                tri_parts.append(loc[okf].astype(np.int32))
                obj_parts.append(np.broadcast_to(objf[:, None], okf.shape)[okf].astype(np.int32))
            vert_parts.append(Wf.reshape(-1, 3).astype(dtype))
            nvert += Pf * n

    nexact = 0
    if slow:
        sW = [t[0] for t in slow]
        verts, tris, tobj = _exact_triangulate(sW, [t[1] for t in slow], [t[2] for t in slow],
                                                np.concatenate([t[3] for t in slow]),
                                                np.concatenate([t[4] for t in slow]))
        nexact = sum(len(w) for w in sW)
        if nvert + len(verts) >= 2 ** 31:
            raise RadError(f"too many polygon vertices ({nvert + len(verts)}) for int32 triangle indices")
        vert_parts.append(verts.astype(dtype))
        tri_parts.append((tris + nvert).astype(np.int32))
        obj_parts.append(tobj.astype(np.int32))
        nvert += len(verts)

    def cat(parts, shape, dtype):
        if not parts:
            return np.zeros(shape, dtype)
        return (parts[0] if len(parts) == 1 else np.concatenate(parts)).astype(dtype, copy=False)

    vertices = cat(vert_parts, (0, 3), dtype).reshape(-1, 3)
    indices = cat(tri_parts, (0, 3), np.int32).reshape(-1, 3)
    tobj = cat(obj_parts, (0,), np.int32)
    kept = p_area != 0.0
    deg = np.sort(cat(degenerate, (0,), np.int64))
    npl = np.sort(cat(nonplanar, (0,), np.int64))
    if warnings:
        _summary(scene, deg, "degenerate (zero area) polygons dropped")
        _summary(scene, npl, "polygons with a non-planar vertex")
    return Triangles(vertices=vertices, indices=indices, obj=tobj,
                     polygons=idx[kept].astype(np.int32), normal=p_norm[kept],
                     offset=p_off[kept], area=p_area[kept],
                     degenerate=deg, nonplanar=npl, nexact=nexact)


# ---------------------------------------------------------------------------
# The exact path: trapezoidal decomposition of the even-odd region
# ---------------------------------------------------------------------------

def _exact_triangulate(Ws, Xs, Ys, s, objs):
    """Triangles covering exactly the even-odd region of each projected
    polygon.  Ws/Xs/Ys: lists of (P_i, n_i, 3)/(P_i, n_i) blocks; s: (P,)
    2D orientation of each polygon (+1 when its normal's dominant component
    is positive); objs: (P,) object indices.  Returns (vertices (V,3)
    float64, triangles (T,3) int64 local to these vertices, obj (T,))."""
    # flatten polygons into one vertex list with polygon ids
    V3 = np.concatenate([w.reshape(-1, 3) for w in Ws])
    X = np.concatenate([x.reshape(-1) for x in Xs])
    Y = np.concatenate([y.reshape(-1) for y in Ys])
    counts = np.concatenate([np.full(w.shape[0], w.shape[1], dtype=np.int64) for w in Ws])
    P = len(counts)
    pid = np.repeat(np.arange(P), counts)
    # drop vertices equal (in 2D) to the one before them: zero-length edges
    # never count in inface's crossing test
    start = np.zeros(P + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    prev = np.arange(len(X)) - 1
    prev[start[:-1]] = start[1:] - 1
    keep = (X != X[prev]) | (Y != Y[prev])
    # a polygon whose vertices are all equal would lose them all; it has no area
    V3, X, Y, pid = V3[keep], X[keep], Y[keep], pid[keep]
    counts = np.bincount(pid, minlength=P)
    start = np.zeros(P + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    NV = len(X)
    nxt = np.arange(NV) + 1
    nxt[start[1:][counts > 0] - 1] = start[:-1][counts > 0]
    # edges: vertex j -> nxt[j]
    ea, eb = np.arange(NV), nxt
    Ax, Ay, Bx, By = X[ea], Y[ea], X[eb], Y[eb]

    # ---- crossings between edges of the same polygon
    cross_p, cross_y = _crossings(pid, start, Ax, Ay, Bx, By)

    # ---- levels: distinct y per polygon (vertices and crossings)
    lp = np.concatenate([pid, cross_p])
    ly = np.concatenate([Y, cross_y])
    lo = np.lexsort((ly, lp))
    sp, sy = lp[lo], ly[lo]
    new = np.ones(len(sp), dtype=bool)
    new[1:] = (sp[1:] != sp[:-1]) | (sy[1:] != sy[:-1])
    lid_sorted = np.cumsum(new) - 1
    lev_y = sy[new]
    lid = np.empty(len(lp), dtype=np.int64)
    lid[lo] = lid_sorted
    vlid = lid[:NV]                    # level of each vertex

    # ---- active (slab, edge) pairs
    la, lb = vlid[ea], vlid[eb]
    klo = np.minimum(la, lb)
    khi = np.maximum(la, lb)
    span = khi - klo                   # 0 for horizontal edges
    act_e = np.repeat(np.arange(NV), span)
    first = np.repeat(np.cumsum(span) - span, span)
    act_k = klo[act_e] + (np.arange(len(act_e)) - first)
    ym = 0.5 * (lev_y[act_k] + lev_y[act_k + 1])
    ax_, ay_, bx_, by_ = Ax[act_e], Ay[act_e], Bx[act_e], By[act_e]
    xm = ax_ + (ym - ay_) / (by_ - ay_) * (bx_ - ax_)
    o = np.lexsort((xm, act_k))
    act_e, act_k = act_e[o], act_k[o]
    # each slab holds an even number of edges: pair them in x order
    L, R, K = act_e[0::2], act_e[1::2], act_k[0::2]

    # ---- merge trapezoids that continue between the same two edges
    o = np.lexsort((K, R, L))
    L, R, K = L[o], R[o], K[o]
    brk = np.ones(len(L), dtype=bool)
    brk[1:] = (L[1:] != L[:-1]) | (R[1:] != R[:-1]) | (K[1:] != K[:-1] + 1)
    run = np.flatnonzero(brk)
    runend = np.append(run[1:], len(L)) - 1
    L, R, k0, k1 = L[run], R[run], K[run], K[runend] + 1

    # ---- corner points: (edge, level) -> original vertex or a new point
    pe = np.concatenate([L, R, R, L])
    pk = np.concatenate([k0, k0, k1, k1])
    at_a = pk == la[pe]
    at_b = ~at_a & (pk == lb[pe])
    inner = ~(at_a | at_b)
    pt = np.where(at_a, ea[pe], eb[pe])
    PX, PY, allpts = X, Y, V3
    if inner.any():
        key = pe[inner] * np.int64(len(lev_y) + 1) + pk[inner]
        ukey, inv = np.unique(key, return_inverse=True)
        ue = ukey // (len(lev_y) + 1)
        uk = ukey % (len(lev_y) + 1)
        t = (lev_y[uk] - Ay[ue]) / (By[ue] - Ay[ue])
        A3, B3 = V3[ea[ue]], V3[eb[ue]]
        pt[inner] = NV + inv
        allpts = np.concatenate([V3, A3 + t[:, None] * (B3 - A3)])
        PX = np.concatenate([X, Ax[ue] + t * (Bx[ue] - Ax[ue])])
        PY = np.concatenate([Y, lev_y[uk]])
    nt = len(L)
    a, b, c, d = pt[:nt], pt[nt:2 * nt], pt[2 * nt:3 * nt], pt[3 * nt:]
    tp = pid[L]
    tris = np.concatenate([np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)])
    tpol = np.concatenate([tp, tp])
    # keep triangles of positive area: this drops the zero-width ends of
    # trapezoids and the slivers of rounding where two edges cross
    ta, tb, tc = tris[:, 0], tris[:, 1], tris[:, 2]
    area2 = (PX[tb] - PX[ta]) * (PY[tc] - PY[ta]) - (PY[tb] - PY[ta]) * (PX[tc] - PX[ta])
    big = np.maximum.reduceat(np.maximum(np.abs(X), np.abs(Y)), start[:-1][counts > 0])
    xlo = np.minimum.reduceat(X, start[:-1][counts > 0])
    xhi = np.maximum.reduceat(X, start[:-1][counts > 0])
    ylo = np.minimum.reduceat(Y, start[:-1][counts > 0])
    yhi = np.maximum.reduceat(Y, start[:-1][counts > 0])
    ext = np.zeros(P)
    mag = np.zeros(P)
    ext[counts > 0] = np.maximum(xhi - xlo, yhi - ylo)
    mag[counts > 0] = big
    thr = 64 * np.finfo(np.float64).eps * ext * (ext + mag)
    keep = area2 > thr[tpol]
    tris, tpol = tris[keep], tpol[keep]
    flip = s[tpol] < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    o = np.argsort(tpol, kind="stable")
    return allpts, tris[o], objs[tpol[o]]


def _crossings(pid, start, Ax, Ay, Bx, By):
    """(polygon, y) of every proper crossing between two edges of the same
    polygon (touching at a vertex is not a crossing: vertices are levels)."""
    NE = len(Ax)
    ends = start[1:][pid]                       # one past the polygon's last edge
    npair = ends - np.arange(NE) - 1            # partners j > i in the same polygon
    cum = np.cumsum(npair)
    out_p, out_y = [np.zeros(0, np.int64)], [np.zeros(0)]
    lo_y, hi_y = np.minimum(Ay, By), np.maximum(Ay, By)
    lo_x, hi_x = np.minimum(Ax, Bx), np.maximum(Ax, Bx)
    i0 = 0
    while i0 < NE:
        base = cum[i0 - 1] if i0 else 0
        i1 = int(np.searchsorted(cum, base + _PAIR_CHUNK, side="right"))
        i1 = max(i1, i0 + 1)
        i1 = min(i1, NE)
        cnt = npair[i0:i1]
        tot = int(cnt.sum())
        if tot:
            ii = np.repeat(np.arange(i0, i1), cnt)
            off = np.repeat(np.cumsum(cnt) - cnt, cnt)
            jj = ii + 1 + (np.arange(tot) - off)
            m = ((lo_y[ii] < hi_y[jj]) & (lo_y[jj] < hi_y[ii]) &
                 (lo_x[ii] <= hi_x[jj]) & (lo_x[jj] <= hi_x[ii]))
            ii, jj = ii[m], jj[m]
            dxi, dyi = Bx[ii] - Ax[ii], By[ii] - Ay[ii]
            dxj, dyj = Bx[jj] - Ax[jj], By[jj] - Ay[jj]
            o1 = dxi * (Ay[jj] - Ay[ii]) - dyi * (Ax[jj] - Ax[ii])
            o2 = dxi * (By[jj] - Ay[ii]) - dyi * (Bx[jj] - Ax[ii])
            o3 = dxj * (Ay[ii] - Ay[jj]) - dyj * (Ax[ii] - Ax[jj])
            o4 = dxj * (By[ii] - Ay[jj]) - dyj * (Bx[ii] - Ax[jj])
            prop = (((o1 > 0) & (o2 < 0)) | ((o1 < 0) & (o2 > 0))) & \
                   (((o3 > 0) & (o4 < 0)) | ((o3 < 0) & (o4 > 0)))
            if prop.any():
                ii, o3, o4 = ii[prop], o3[prop], o4[prop]
                t = o3 / (o3 - o4)
                y = Ay[ii] + t * (By[ii] - Ay[ii])
                # keep the crossing strictly inside both edges' y ranges
                jj = jj[prop]
                ok = (y > np.maximum(lo_y[ii], lo_y[jj])) & (y < np.minimum(hi_y[ii], hi_y[jj]))
                out_p.append(pid[ii[ok]])
                out_y.append(y[ok])
        i0 = i1
    return np.concatenate(out_p), np.concatenate(out_y)


# ---------------------------------------------------------------------------
# Cones, spheres, sources
# ---------------------------------------------------------------------------

_CONE_TYPES = (OBJ_CONE, OBJ_CUP, OBJ_CYLINDER, OBJ_TUBE, OBJ_RING)


@dataclass
class ConeSetup:
    """getcone for a set of cone-like objects (arrays over them).  ``otype`` is
    the type after Radiance's changes; ``valid`` False where getcone returns
    NULL (illegal radii, unknown orientation: never in the octree)."""

    obj: np.ndarray
    otype: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    r0: np.ndarray
    r1: np.ndarray
    ad: np.ndarray
    al: np.ndarray
    sl: np.ndarray
    same_r: np.ndarray      # co->r0 == co->r1 (the same argument: cylinder, tube)
    same_p: np.ndarray      # co->p0 == co->p1 (ring)
    valid: np.ndarray
    flipped: np.ndarray     # negative radius/radii turned the type inside out
    illegal: np.ndarray     # "illegal radii"
    noorient: np.ndarray    # "unknown orientation"


def cone_setup(scene: Scene, idx: np.ndarray | None = None) -> ConeSetup:
    """Radiance's getcone on every cone, cup, cylinder, tube and ring (or on
    the objects ``idx``).  RadError for a bad argument count (7 for
    cylinder/tube, 8 for cone/cup/ring)."""
    if idx is None:
        idx = _objects(scene, _CONE_TYPES)
    idx = np.asarray(idx, dtype=np.int64)
    ot = scene.otype[idx].astype(np.int64)
    nf = _nreals(scene, idx)
    cyl = (ot == OBJ_CYLINDER) | (ot == OBJ_TUBE)
    bad = np.where(cyl, nf != 7, nf != 8)
    if bad.any():
        _arg_error(scene, int(idx[bad][0]))
    _check_finite(scene, _CONE_TYPES)
    fa = scene.fargs
    st = scene.fstart[idx]
    N = len(idx)
    ca = np.zeros((N, 8))
    if N:
        ca[:, :7] = _gather(fa, st, 7)
        c8 = ~cyl
        ca[c8, 7] = fa[st[c8] + 7]
    ring = ot == OBJ_RING
    otype = ot.copy()
    illegal = np.zeros(N, dtype=bool)
    flipped = np.zeros(N, dtype=bool)
    # cylinders and tubes
    r = ca[:, 6]
    neg = cyl & (r < -FTINY)
    flipped |= neg
    otype[neg] = np.where(otype[neg] == OBJ_CYLINDER, OBJ_TUBE, OBJ_CYLINDER)
    ca[neg, 6] = -ca[neg, 6]
    illegal |= cyl & ~neg & (r <= FTINY)
    # cones, cups and rings
    sg0 = np.where(ca[:, 6] < -FTINY, -1, np.where(ca[:, 6] > FTINY, 1, 0))
    sg1 = np.where(ca[:, 7] < -FTINY, -1, np.where(ca[:, 7] > FTINY, 1, 0))
    cn = ~cyl
    illegal |= cn & (sg0 + sg1 == 0)
    anyneg = cn & ~illegal & ((sg0 < 0) | (sg1 < 0))
    illegal |= anyneg & ring
    fl = anyneg & ~ring
    flipped |= fl
    otype[fl] = np.where(otype[fl] == OBJ_CONE, OBJ_CUP, OBJ_CONE)
    live = cn & ~illegal
    ca[live, 6] = ca[live, 6] * sg0[live]
    ca[live, 7] = ca[live, 7] * sg1[live]
    up = live & (ca[:, 7] - ca[:, 6] > FTINY)
    down = live & ~up & (ca[:, 6] - ca[:, 7] > FTINY)
    eq = live & ~up & ~down
    illegal |= eq & ring
    toc = eq & ~ring
    otype[toc] = np.where(otype[toc] == OBJ_CONE, OBJ_CYLINDER, OBJ_TUBE)
    # indices p0, p1, r0, r1 as getcone sets them
    ip0 = np.zeros(N, dtype=np.int64)
    ip1 = np.full(N, 3, dtype=np.int64)
    ir0 = np.full(N, 6, dtype=np.int64)
    ir1 = np.where(cyl | toc, 6, 7)
    ip0[down & ~ring] = 3
    ip1[down & ~ring] = 0
    ip1[ring] = 0
    ir0[down] = 7
    ir1[down] = 6
    rows = np.arange(N)
    p0 = np.stack([ca[rows, ip0 + k] for k in range(3)], axis=1) if N else np.zeros((0, 3))
    p1 = np.stack([ca[rows, ip1 + k] for k in range(3)], axis=1) if N else np.zeros((0, 3))
    r0 = ca[rows, ir0]
    r1 = ca[rows, ir1]
    # axis
    adv = np.where(ring[:, None], ca[:, 3:6], p1 - p0)
    ux, uy, uz, al = _normalize(adv[:, 0], adv[:, 1], adv[:, 2])
    ad = np.stack([ux, uy, uz], axis=1)
    noorient = ~illegal & (al == 0.0)
    valid = ~illegal & ~noorient
    conish = (otype == OBJ_CONE) | (otype == OBJ_CUP)
    dr = ca[:, 7] - ca[:, 6]
    sl = np.where(ring, r1 - r0, np.where(conish, np.sqrt(dr * dr + al * al), al))
    al = np.where(ring, 0.0, al)
    return ConeSetup(obj=idx, otype=otype, p0=p0, p1=p1, r0=r0, r1=r1, ad=ad, al=al, sl=sl,
                     same_r=ir0 == ir1, same_p=ip0 == ip1, valid=valid, flipped=flipped & valid,
                     illegal=illegal, noorient=noorient)


def _mult44(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """multmat4 on stacks of 4x4 matrices, summing in Radiance's order."""
    C = np.empty_like(A)
    for i in range(4):
        for j in range(4):
            C[:, i, j] = (A[:, i, 0] * B[:, 0, j] + A[:, i, 1] * B[:, 1, j]
                          + A[:, i, 2] * B[:, 2, j] + A[:, i, 3] * B[:, 3, j])
    return C


def conexform(cs: ConeSetup) -> np.ndarray:
    """Radiance's conexform: the (N,4,4) matrices taking world points (row
    vectors, ``p' = p.M`` plus row 3) into each cone's normalised space
    (meaningless where ``cs.valid`` is False)."""
    with np.errstate(all="ignore"):
        return _conexform(cs)


def _conexform(cs: ConeSetup) -> np.ndarray:
    N = len(cs.obj)
    tm = np.tile(np.eye(4), (N, 1, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(cs.same_r, 0.0, cs.r0 / (cs.r1 - cs.r0))
    for i in range(3):
        tm[:, 3, i] = d * (cs.p1[:, i] - cs.p0[:, i]) - cs.p0[:, i]
    m4 = np.tile(np.eye(4), (N, 1, 1))
    a0, a1, a2 = cs.ad[:, 0], cs.ad[:, 1], cs.ad[:, 2]
    dd = a1 * a1 + a2 * a2
    small = dd <= FTINY * FTINY
    with np.errstate(divide="ignore", invalid="ignore"):
        ds = np.sqrt(dd)
        m4[:, 0, 0] = np.where(small, 0.0, ds)
        m4[:, 1, 0] = np.where(small, 0.0, -a0 * a1 / ds)
        m4[:, 2, 0] = np.where(small, -a0, -a0 * a2 / ds)
        m4[:, 1, 1] = np.where(small, 1.0, a2 / ds)
        m4[:, 2, 1] = np.where(small, 0.0, -a1 / ds)
        m4[:, 0, 2] = a0
        m4[:, 1, 2] = np.where(small, 0.0, a1)
        m4[:, 2, 2] = np.where(small, 0.0, a2)
    tm = _mult44(tm, m4)
    sc = ~cs.same_p & ~cs.same_r
    if sc.any():
        m4 = np.tile(np.eye(4), (int(sc.sum()), 1, 1))
        m4[:, 2, 2] = (cs.r1[sc] - cs.r0[sc]) / cs.al[sc]
        tm[sc] = _mult44(tm[sc], m4)
    return tm


def _sphere_setup(scene: Scene):
    idx = _objects(scene, (OBJ_SPHERE, OBJ_BUBBLE))
    nf = _nreals(scene, idx)
    if (nf != 4).any():
        _arg_error(scene, int(idx[nf != 4][0]))
    _check_finite(scene, (OBJ_SPHERE, OBJ_BUBBLE))
    a = _gather(scene.fargs, scene.fstart[idx], 4)
    return idx, a


def analytic(scene: Scene, *, warnings: bool = True) -> dict[str, dict[str, np.ndarray]]:
    """The analytic surfaces of ``scene`` with Radiance's setup, by final type.

    Returns ``{type: {name: array}}`` for the types present among
    sphere, bubble, cone, cup, cylinder, tube, ring, source; every entry has
    ``obj`` (object indices, int32, ascending).

    - sphere/bubble: ``center`` (N,3), ``radius`` (N,) > 0.  A negative radius
      swaps sphere and bubble (rt/sphere.c); |r| <= FTINY is dropped (oconv
      warns "zero radius" and leaves it out of the octree).
    - cone/cup: ``p0``, ``p1`` (N,3) with r0 < r1 (endpoints swapped when the
      radii were reversed), ``r0``, ``r1``, ``axis`` (unit p1-p0), ``al`` (axis
      length), ``sl`` (side length), ``tm`` (N,4,4) conexform.  Negative radii
      swap cone and cup; equal radii make a cylinder/tube.
    - cylinder/tube: ``p0``, ``p1``, ``radius``, ``axis``, ``al``, ``tm``.
    - ring: ``center``, ``normal`` (unit), ``r0`` < ``r1``, ``tm``.
    - source: ``direction`` (unit, Radiance's normalize), ``angle`` (the full
      angle in degrees, as given), ``ss2`` (solid angle 2pi(1-cos(angle/2))),
      ``srad`` (sqrt(ss2/pi)); a ray hits it when 2pi(1-dir.d) <= ss2.

    Illegal cones (illegal radii, zero axis) are dropped with a summary
    warning, as oconv drops them.  RadError for bad argument counts,
    non-finite values and sources of zero direction or size."""
    out: dict[str, dict[str, np.ndarray]] = {}
    # spheres
    idx, a = _sphere_setup(scene)
    if len(idx):
        ot = scene.otype[idx].astype(np.int64)
        r = a[:, 3].copy()
        neg = r < -FTINY
        ot[neg] = np.where(ot[neg] == OBJ_SPHERE, OBJ_BUBBLE, OBJ_SPHERE)
        r[neg] = -r[neg]
        zero = ~neg & (r <= FTINY)
        if warnings:
            _summary(scene, idx[neg], "spheres/bubbles with a negative radius turned inside out")
            _summary(scene, idx[zero], "spheres/bubbles of zero radius dropped")
        for t in (OBJ_SPHERE, OBJ_BUBBLE):
            m = (ot == t) & ~zero
            if m.any():
                out[OTYPES[t]] = dict(obj=idx[m].astype(np.int32), center=a[m, :3].copy(),
                                      radius=r[m])
    # cones
    cs = cone_setup(scene)
    if len(cs.obj):
        if warnings:
            _summary(scene, cs.obj[cs.flipped], "cones/cylinders with negative radii turned inside out")
            _summary(scene, cs.obj[cs.illegal], "cones/cylinders/rings with illegal radii dropped")
            _summary(scene, cs.obj[cs.noorient], "cones/cylinders/rings of unknown orientation dropped")
        tm = conexform(cs)
        for t in _CONE_TYPES:
            m = (cs.otype == t) & cs.valid
            if not m.any():
                continue
            e = dict(obj=cs.obj[m].astype(np.int32))
            if t == OBJ_RING:
                e.update(center=cs.p0[m], normal=cs.ad[m], r0=cs.r0[m], r1=cs.r1[m])
            elif t in (OBJ_CYLINDER, OBJ_TUBE):
                e.update(p0=cs.p0[m], p1=cs.p1[m], radius=cs.r0[m], axis=cs.ad[m], al=cs.al[m])
            else:
                e.update(p0=cs.p0[m], p1=cs.p1[m], r0=cs.r0[m], r1=cs.r1[m], axis=cs.ad[m],
                         al=cs.al[m], sl=cs.sl[m])
            e["tm"] = tm[m]
            out[OTYPES[t]] = e
    # sources
    idx = _objects(scene, (OBJ_SOURCE,))
    if len(idx):
        nf = _nreals(scene, idx)
        if (nf != 4).any():
            _arg_error(scene, int(idx[nf != 4][0]))
        _check_finite(scene, (OBJ_SOURCE,))
        a = _gather(scene.fargs, scene.fstart[idx], 4)
        ux, uy, uz, ln = _normalize(a[:, 0], a[:, 1], a[:, 2])
        if (ln == 0.0).any():
            _arg_error(scene, int(idx[ln == 0.0][0]), "zero direction")
        theta = math.pi / 180.0 / 2.0 * a[:, 3]
        if (theta <= FTINY).any():
            _arg_error(scene, int(idx[theta <= FTINY][0]), "zero size")
        ss2 = 2.0 * math.pi * (1.0 - np.cos(theta))
        out["source"] = dict(obj=idx.astype(np.int32), direction=np.stack([ux, uy, uz], axis=1),
                             angle=a[:, 3].copy(), ss2=ss2, srad=np.sqrt(ss2 / math.pi))
    return out


# ---------------------------------------------------------------------------
# oconv's bounding cube
# ---------------------------------------------------------------------------

def _volume_points(volume_bbox, i: int) -> np.ndarray:
    b = volume_bbox[i] if isinstance(volume_bbox, dict) else volume_bbox(i)
    if hasattr(b, "bbox_min"):                 # a radparse.instance.Instance
        b = (b.bbox_min, b.bbox_max)
    return np.asarray(b, dtype=np.float64).reshape(-1, 3)


def _default_volume_bbox(scene: Scene, cwd: str | None):
    """The world bounds of the instances and meshes, from radparse.instance."""
    from .instance import resolve_instances  # noqa: PLC0415
    return {inst.index: inst for inst in resolve_instances(scene, cwd=cwd)}


def bounding_cube(scene: Scene, volume_bbox=None, *, cwd: str | None = None
                  ) -> tuple[tuple[float, float, float], float]:
    """The bounding cube oconv computes for ``scene`` read from .rad files:
    ``((x, y, z), size)``, the doubles whose ``%.12g`` is what ``getinfo -d``
    prints.

    As ``ot/bbox.c`` ``add2bbox``: polygons by their vertices (after the
    repeated-last-vertex rule; zero-area ones count), spheres and bubbles by
    centre +- r along each axis, cones, cups, cylinders, tubes and rings by
    their end circles (illegal ones not at all), instances and meshes by the
    8 corners of their octree/mesh cube transformed to the world, which
    ``volume_bbox`` supplies: a dict or callable from object index to those
    corners (any (k,3) points, or (min, max), or a radparse.instance.Instance);
    by default :func:`radparse.instance.resolve_instances` finds them (octree
    and mesh files through RAYPATH, relative to ``cwd``).  Sources and modifiers do not
    count.  Then the box is padded by OMARGIN, its largest extent is the
    size, and the cube is centred on it.  A scene with no surfaces gives
    ((0, 0, 0), 0), as oconv writes it."""
    fa = scene.fargs
    bbmin = np.full(3, FHUGE)
    bbmax = np.full(3, -FHUGE)

    def points(px, py, pz):
        for k, p in enumerate((px, py, pz)):
            if len(p):
                bbmin[k] = min(bbmin[k], p.min())
                bbmax[k] = max(bbmax[k], p.max())

    # polygons
    idx, starts, nv = _polygon_counts(scene)
    if len(idx):
        order = np.argsort(nv, kind="stable")
        for grp in np.split(order, np.flatnonzero(np.diff(nv[order])) + 1):
            n = int(nv[grp[0]])
            for c0 in range(0, len(grp), _CHUNK * 4):
                W = _gather(fa, starts[grp[c0:c0 + _CHUNK * 4]], 3 * n).reshape(-1, 3)
                points(W[:, 0], W[:, 1], W[:, 2])
    # spheres: v = centre; v[i] -= r; add; v[i] += 2r; add
    idx, a = _sphere_setup(scene)
    if len(idx):
        c, r = a[:, :3], a[:, 3:4]
        lo = c - r
        hi = lo + 2.0 * r
        points(*[np.concatenate([c[:, k], lo[:, k], hi[:, k]]) for k in range(3)])
    # cones: circle2bbox of the end circles
    cs = cone_setup(scene)
    if len(cs.obj):
        v = cs.valid
        ad = cs.ad[v]
        rr = np.sqrt(1.0 - ad * ad)
        notring = cs.otype[v] != OBJ_RING
        for cent, rad, q in ((cs.p0[v][notring], cs.r0[v][notring], rr[notring]),
                             (cs.p1[v], cs.r1[v], rr)):
            if len(cent):
                bbmax[:] = np.maximum(bbmax, (cent + q * rad[:, None]).max(axis=0))
                bbmin[:] = np.minimum(bbmin, (cent - q * rad[:, None]).min(axis=0))
    # instances and meshes
    vidx = _objects(scene, (OBJ_INSTANCE, OBJ_MESH))
    if len(vidx):
        if volume_bbox is None:
            volume_bbox = _default_volume_bbox(scene, cwd)
        for i in vidx:
            p = _volume_points(volume_bbox, int(i))
            if not np.isfinite(p).all():
                _arg_error(scene, int(i), "non-finite bounds")
            points(p[:, 0], p[:, 1], p[:, 2])
    # set the cube as oconv.c does
    return _cube(bbmin, bbmax)


def _cube(bbmin, bbmax) -> tuple[tuple[float, float, float], float]:
    """oconv's cube around a bounding box, in the arithmetic of the real
    oconv binary: Radiance 6 is built with -ffast-math, and gcc reassociated
    oconv.c's

        bbmin -= OMARGIN; bbmax += OMARGIN; cusize = max extent;
        cuorg = (bbmax + bbmin - cusize) * .5

    for z into  extent = ((bbmax + OMARGIN) - bbmin) + OMARGIN  and
    cuorg = ((bbmax + bbmin) - cusize) * .5  (the margins cancelled), while x
    and y keep the padded values.  The results differ from the source's in
    the last bit, which shows in getinfo's %.12g now and then."""
    org = [0.0, 0.0, 0.0]
    size = 0.0
    if float(bbmin[0]) <= float(bbmax[0]):
        lo = [float(v) for v in bbmin]
        hi = [float(v) for v in bbmax]
        ext = [(hi[0] + OMARGIN) - (lo[0] - OMARGIN), (hi[1] + OMARGIN) - (lo[1] - OMARGIN),
               ((hi[2] + OMARGIN) - lo[2]) + OMARGIN]
        for k in range(3):
            if ext[k] > size:
                size = ext[k]
        org = [((hi[0] + OMARGIN) + (lo[0] - OMARGIN) - size) * .5,
               ((hi[1] + OMARGIN) + (lo[1] - OMARGIN) - size) * .5,
               ((hi[2] + lo[2]) - size) * .5]
    return (org[0], org[1], org[2]), size
