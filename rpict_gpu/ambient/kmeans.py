"""k-means on the device: the record locations of one level from its
candidate points, as in Jones & Reinhart's parallel irradiance cache.

Points are (position, normal) pairs; the distance is the paper's (Wang et
al. 2009) ``alpha |dp| + sqrt(2 - 2 n.n')``.  Both steps run on the device:
the assignment (brute force over the centres, counting the points that
changed cluster) and the centroid update (sums by atomics, then means, the
normals renormalised); Accelerad's host-side update was its bottleneck.
It stops after ``iterations`` or when at most ``threshold`` of the points
changed.  Each cluster is then represented by its real member nearest the
centre, so records lie on real surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

BIG = 1.0e30


@wp.func
def ic_error(alpha: float, p0: wp.vec3, n0: wp.vec3, p1: wp.vec3, n1: wp.vec3) -> float:
    return alpha * wp.length(p1 - p0) + wp.sqrt(wp.max(2.0 - 2.0 * wp.dot(n0, n1), 0.0))


@wp.kernel(enable_backward=False)
def _assign(pos: wp.array(dtype=wp.vec3), nrm: wp.array(dtype=wp.vec3), cpos: wp.array(dtype=wp.vec3),
            cnrm: wp.array(dtype=wp.vec3), k: int, alpha: float, member: wp.array(dtype=int),
            dist: wp.array(dtype=float), changed: wp.array(dtype=int)):
    i = wp.tid()
    p = pos[i]
    n = nrm[i]
    best = int(-1)
    bd = float(BIG)
    for c in range(k):
        d = ic_error(alpha, p, n, cpos[c], cnrm[c])
        if d < bd:
            bd = d
            best = c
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


def kmeans(pos: wp.array, nrm: wp.array, n: int, k: int, alpha: float, iterations: int, threshold: float,
           device) -> Clustering:
    """Cluster points [0, n) of ``pos``/``nrm`` into at most ``k`` clusters."""
    if n <= k:                              # as Accelerad: every point is a record location
        return Clustering(np.arange(n), 0)
    start = (np.arange(k, dtype=np.int64) * n) // k      # initial centres: evenly spread over the points
    cpos = wp.zeros(k, dtype=wp.vec3, device=device)
    cnrm = wp.zeros(k, dtype=wp.vec3, device=device)
    wp.copy(cpos, wp.array(pos.numpy()[:n][start], dtype=wp.vec3, device=device))
    wp.copy(cnrm, wp.array(nrm.numpy()[:n][start], dtype=wp.vec3, device=device))
    member = wp.full(n, -1, dtype=int, device=device)
    dist = wp.zeros(n, dtype=float, device=device)
    changed = wp.zeros(1, dtype=int, device=device)
    spos = wp.zeros(k, dtype=wp.vec3, device=device)
    snrm = wp.zeros(k, dtype=wp.vec3, device=device)
    cnt = wp.zeros(k, dtype=int, device=device)
    it = 0
    for it in range(1, max(1, iterations) + 1):
        changed.zero_()
        wp.launch(_assign, dim=n, inputs=[pos, nrm, cpos, cnrm, k, alpha, member, dist, changed], device=device)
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
