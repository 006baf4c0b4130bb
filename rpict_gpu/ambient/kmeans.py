"""k-means on the device: the record locations of one level from its
candidate points, as in Jones & Reinhart's parallel irradiance cache.

Points are (position, normal) pairs; the distance is the paper's (Wang et
al. 2009) ``alpha |dp| + sqrt(2 - 2 n.n')``.  Both steps run on the device:
the assignment (each point's nearest centre, counting the points that
changed cluster) and the centroid update (sums by atomics, then means, the
normals renormalised); Accelerad's host-side update was its bottleneck.
The assignment finds what brute force over all centres would (the lowest
index of equal distances) through a wp.Bvh of the centres: the normal term
is never negative, so a centre nearer than one already found lies within
that distance over alpha of the point, and growing boxes search only there.
It stops after ``iterations`` or when at most ``threshold`` of the points
changed.  Each cluster is then represented by its real member nearest the
centre, so records lie on real surfaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

BIG = 1.0e30


@wp.func
def ic_error(alpha: float, p0: wp.vec3, n0: wp.vec3, p1: wp.vec3, n1: wp.vec3) -> float:
    return alpha * wp.length(p1 - p0) + wp.sqrt(wp.max(2.0 - 2.0 * wp.dot(n0, n1), 0.0))


@wp.kernel(enable_backward=False)
def _assign(pos: wp.array(dtype=wp.vec3), nrm: wp.array(dtype=wp.vec3), cpos: wp.array(dtype=wp.vec3),
            cnrm: wp.array(dtype=wp.vec3), centres: wp.uint64, k: int, n: int, alpha: float, r0: float,
            member: wp.array(dtype=int), dist: wp.array(dtype=float), changed: wp.array(dtype=int)):
    i = wp.tid()
    p = pos[i]
    q = nrm[i]
    best = member[i]                        # the last iteration's centre, else one whose start point is near i
    if best < 0:
        best = wp.min(k - 1, int(float(i) * float(k) / float(n)))
    bd = ic_error(alpha, p, q, cpos[best], cnrm[best])
    lim = float(BIG)                        # without a position term, every centre is searched at once
    if alpha > 0.0:
        lim = bd / alpha                    # every nearer centre lies within this of p
    half = wp.min(r0, lim)
    if alpha <= 0.0:
        half = lim
    while True:
        r = wp.vec3(half * 1.0001)
        query = wp.bvh_query_aabb(centres, p - r, p + r)
        c = int(0)
        while wp.bvh_query_next(query, c):
            d = ic_error(alpha, p, q, cpos[c], cnrm[c])
            if d < bd or (d == bd and c < best):
                bd = d
                best = c
        if alpha > 0.0:
            lim = bd / alpha
        if half >= lim:
            break
        half = wp.min(4.0 * half, lim)
    if member[i] != best:
        wp.atomic_add(changed, 0, 1)
        member[i] = best
    dist[i] = bd


@wp.kernel(enable_backward=False)
def _accumulate(pos: wp.array(dtype=wp.vec3), nrm: wp.array(dtype=wp.vec3), member: wp.array(dtype=int),
                spos: wp.array(dtype=wp.vec3), snrm: wp.array(dtype=wp.vec3), cnt: wp.array(dtype=int)):
    i = wp.tid()
    c = member[i]
    wp.atomic_add(spos, c, pos[i])
    wp.atomic_add(snrm, c, nrm[i])
    wp.atomic_add(cnt, c, 1)


@wp.kernel(enable_backward=False)
def _update(spos: wp.array(dtype=wp.vec3), snrm: wp.array(dtype=wp.vec3), cnt: wp.array(dtype=int),
            cpos: wp.array(dtype=wp.vec3), cnrm: wp.array(dtype=wp.vec3)):
    c = wp.tid()
    if cnt[c] > 0:
        cpos[c] = spos[c] / float(cnt[c])
        if wp.length(snrm[c]) > 0.0:
            cnrm[c] = wp.normalize(snrm[c])


@wp.kernel(enable_backward=False)
def _nearest_dist(dist: wp.array(dtype=float), member: wp.array(dtype=int), best: wp.array(dtype=float)):
    i = wp.tid()
    wp.atomic_min(best, member[i], dist[i])


@wp.kernel(enable_backward=False)
def _nearest_index(dist: wp.array(dtype=float), member: wp.array(dtype=int), best: wp.array(dtype=float),
                   chosen: wp.array(dtype=int)):
    i = wp.tid()
    c = member[i]
    if dist[i] <= best[c]:
        chosen[c] = i                       # any of equal distance


@dataclass
class Clustering:
    chosen: np.ndarray          # the point index that represents each non-empty cluster
    iterations: int


def assign(pos: wp.array, nrm: wp.array, n: int, cpos: wp.array, cnrm: wp.array, alpha: float, r0: float,
           member: wp.array, dist: wp.array, changed: wp.array, device):
    """Points [0, n) to their nearest centres (``member``, a start guess or -1, and ``dist`` rewritten),
    adding to ``changed`` the number that moved; ``r0`` is the first search box's half-size."""
    changed.zero_()
    centres = wp.Bvh(cpos, cpos)
    wp.launch(_assign, dim=n, inputs=[pos, nrm, cpos, cnrm, centres.id, len(cpos), n, alpha, r0, member, dist,
                                      changed], device=device)


def kmeans(pos: wp.array, nrm: wp.array, n: int, k: int, alpha: float, iterations: int, threshold: float,
           device) -> Clustering:
    """Cluster points [0, n) of ``pos``/``nrm`` into at most ``k`` clusters."""
    if n <= k:                              # as Accelerad: every point is a record location
        return Clustering(np.arange(n), 0)
    start = (np.arange(k, dtype=np.int64) * n) // k      # initial centres: evenly spread over the points
    host = pos.numpy()[:n]
    extent = float(np.ptp(host, axis=0).max())
    # the first search box's half-size.  The first assignment's guesses are far from the best centres, so
    # it starts small (a box too small costs a few more rounds, each 4x wider; one too large visits every
    # centre in it: extent/sqrt(k) took 6.2 s against 0.09 s for 113534 points and 4096 centres in the daylit
    # tutorial room, its ground 380 m wide); later ones start from the last centre's distance, rarely more
    # than extent/sqrt(k)
    floor = 1e-9 * (1.0 + float(np.abs(host).max()))
    r_first, r_later = max(extent / k, floor), max(extent / math.sqrt(k), floor)
    cpos = wp.zeros(k, dtype=wp.vec3, device=device)
    cnrm = wp.zeros(k, dtype=wp.vec3, device=device)
    wp.copy(cpos, wp.array(host[start], dtype=wp.vec3, device=device))
    wp.copy(cnrm, wp.array(nrm.numpy()[:n][start], dtype=wp.vec3, device=device))
    member = wp.full(n, -1, dtype=int, device=device)
    dist = wp.zeros(n, dtype=float, device=device)
    changed = wp.zeros(1, dtype=int, device=device)
    spos = wp.zeros(k, dtype=wp.vec3, device=device)
    snrm = wp.zeros(k, dtype=wp.vec3, device=device)
    cnt = wp.zeros(k, dtype=int, device=device)
    it = 0
    for it in range(1, max(1, iterations) + 1):
        assign(pos, nrm, n, cpos, cnrm, alpha, r_first if it == 1 else r_later, member, dist, changed, device)
        if it > 1 and int(changed.numpy()[0]) <= threshold * n:
            break
        if it == iterations:
            break
        spos.zero_()
        snrm.zero_()
        cnt.zero_()
        wp.launch(_accumulate, dim=n, inputs=[pos, nrm, member, spos, snrm, cnt], device=device)
        wp.launch(_update, dim=k, inputs=[spos, snrm, cnt, cpos, cnrm], device=device)
    best = wp.full(k, BIG, dtype=float, device=device)
    chosen = wp.full(k, -1, dtype=int, device=device)
    wp.launch(_nearest_dist, dim=n, inputs=[dist, member, best], device=device)
    wp.launch(_nearest_index, dim=n, inputs=[dist, member, best, chosen], device=device)
    ch = chosen.numpy()
    return Clustering(ch[ch >= 0], it)
