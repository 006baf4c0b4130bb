"""The device frame: where float32 coordinates are measured from, how far rays start off surfaces, and the
splitting of triangles that reach far beyond the rest of the scene.

Radiance computes in double; the device in float32, whose error at a point is about 1e-7 of its distance
from the frame's origin, and whose error in a ray's hit on a triangle grows with the triangle's size.  Real
models hold a few surfaces much larger than the rest (ground planes and sky boxes of 1e4 to 1e6 m around a
room) and sit at survey coordinates.  So everything here is measured against the scene's bulk, where most
of its surfaces are (the median of its points), rather than against its bounding cube, which those few
surfaces decide:

* the frame's origin is the world's, or the bulk's centre where the bulk lies far from the world's origin;
* the smallest ray offset is 1e-6 of the bulk's scale (at most of the cube's size), the largest 1e-5 of the
  cube's (trace.surface_offset takes 1e-5 of the point's own scale between the two);
* a flat triangle more than REACH times larger than its distance from the bulk is cut in two along its
  longest edge, again and again, so that a ray that starts near the bulk meets only triangles of its own
  scale (an ordinary room's are not cut).  A cut leaves the neighbour across the edge whole: the new corner,
  rounded to float32, may lie 1e-7 of its distance off that neighbour's edge, a crack far narrower than
  any ray's spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FLOAT32_REACH = 1e18        # beyond this (in the frame) a triangle's edge products overflow float32
REACH = 16.0                # a triangle is cut where it is larger than this times its distance from the bulk


@dataclass
class Bulk:
    """Where most of the scene is: the per-axis median of its points (``centre``), the median of their
    distances from it (the largest coordinate difference: ``size``), and the tenth percentile of those
    (``fine``: the scale of the scene's small things, which a few huge surfaces cannot raise even where they
    hold half of a small scene's points)."""
    centre: np.ndarray
    size: float
    fine: float

    @staticmethod
    def of(points: np.ndarray, cube_size: float) -> "Bulk":
        cube = max(float(cube_size), 1e-30)
        if not len(points):
            return Bulk(np.zeros(3), cube, cube)
        centre = np.median(points, axis=0)
        dist = np.max(np.abs(points - centre), axis=1)
        size, fine = (float(x) for x in np.percentile(dist, [50.0, 10.0]))
        size = size if size > 0.0 else cube           # (points that coincide: a sphere's centre alone)
        return Bulk(centre, size, fine if fine > 0.0 else size)


def device_origin(bulk: Bulk) -> np.ndarray:
    """The frame's origin (float64): the world's where the bulk lies within four times its size of it
    (its exact zeros then decide rays that start on a surface, such as an eye in a room's corner, as
    Radiance's doubles do); else the bulk's centre rounded to a power of two near its size, so that
    coordinates written with few digits stay exact after the move."""
    if float(np.max(np.abs(bulk.centre))) <= 4.0 * bulk.size:
        return np.zeros(3)
    q = 2.0 ** math.floor(math.log2(bulk.size))
    return np.round(bulk.centre / q) * q


def ray_offsets(cube_size: float, bulk: Bulk) -> tuple[float, float]:
    """(eps, eps_max): the least and the most a ray starts off a surface (trace.surface_offset)."""
    return 1e-6 * min(float(cube_size), 64.0 * bulk.fine), 1e-5 * float(cube_size)


def split_far_reaching(vertices: np.ndarray, indices: np.ndarray, per_triangle: dict, splittable: np.ndarray,
                       bulk: Bulk, max_triangles: int = 4_000_000) -> tuple[np.ndarray, np.ndarray, dict]:
    """Triangles cut along their longest edge until each is at most REACH times as large as its distance from
    the bulk (and its fine scale): (vertices, indices, per_triangle) with the pieces, each piece keeping its triangle's
    per_triangle rows (material, object...) and winding.  Only ``splittable`` triangles (flat, without
    per-corner normals or uv) are cut."""
    allv = np.asarray(vertices, np.float64)
    nv = len(allv)
    I = np.array(indices, np.int64)
    rows = np.arange(len(I))                        # each triangle's row in per_triangle
    active = np.flatnonzero(np.asarray(splittable, bool))    # the triangles that may still need a cut
    for _ in range(512):
        tri = I[active]
        a, b, c = allv[tri[:, 0]], allv[tri[:, 1]], allv[tri[:, 2]]
        edges = np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                          np.linalg.norm(a - c, axis=1)], axis=1)
        lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
        dist = np.linalg.norm(np.maximum(np.maximum(lo - bulk.centre, bulk.centre - hi), 0.0), axis=1)
        need = edges.max(axis=1) > REACH * np.maximum(dist, bulk.fine)
        cut = active[need]
        if not len(cut) or len(I) + len(cut) > max_triangles:
            break
        k = edges[need].argmax(axis=1)              # rotate each so that its longest edge is its first
        tri = tri[need]
        tri = np.where((k == 0)[:, None], tri, np.where((k == 1)[:, None], tri[:, [1, 2, 0]], tri[:, [2, 0, 1]]))
        m = nv + np.arange(len(cut))
        nv += len(cut)
        allv = np.concatenate([allv, 0.5 * (allv[tri[:, 0]] + allv[tri[:, 1]])])
        I[cut] = np.stack([tri[:, 0], m, tri[:, 2]], axis=1)
        active = np.concatenate([cut, len(I) + np.arange(len(cut))])     # only the pieces can need more
        I = np.concatenate([I, np.stack([m, tri[:, 1], tri[:, 2]], axis=1)])
        rows = np.concatenate([rows, rows[cut]])
    return allv, I, {k: v[rows] for k, v in per_triangle.items()}


def beyond_reach(vertices: np.ndarray, indices: np.ndarray, tri_obj: np.ndarray) -> np.ndarray:
    """The objects with a triangle corner farther than FLOAT32_REACH from the frame's origin."""
    far = np.max(np.abs(vertices), axis=1) > FLOAT32_REACH
    if not far.any():
        return np.zeros(0, np.int64)
    return np.unique(tri_obj[far[indices].any(axis=1)])
