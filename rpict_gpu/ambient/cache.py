"""The irradiance cache's records on the device and their lookup: Radiance's
ambient.c ``sumambient`` and ``extambient``, with the records in a wp.Bvh of
the boxes around their elliptical discs instead of Radiance's octree, one
group of the Bvh per level: a lookup at level al walks the groups of levels
0..al only, the records sumambient's level test can accept (during the build
the deeper levels' records are most of the store, and at the final gather
nine in ten of the boxes around a point are of levels it cannot use).

A record (ambient.h AMBVAL) holds its position, the unperturbed normal of
the side it was sampled on, its u axis (the Hessian's first eigenvector),
level, weight, the anisotropic radii (rad[0] <= rad[1], along u and v), the
relative position and rotation gradients and its value, the mean radiance
(E / pi).  The lookup at a point sums every record that passes sumambient's
tests (level and weight, normal angle, behind, ellipse), each extrapolated
by its gradients and weighted by the hat function.

Two differences from Radiance, both documented in docs/design.md: every
passing record is summed (Radiance's octree walk stops early when the
finer nodes already give a weight of 0.05), and the light-leak test
(corral, plugaleak) is not made.
"""

from __future__ import annotations

import numpy as np
import warp as wp

FTINY = 1.0e-6
PI = 3.14159265358979323846
MINANGLE = 10.0 * PI / 180.0
TALLY_LEVELS = wp.constant(64)          # levels whose lookups AmbCache.tally counts (deeper ones count as the last)
TALLY_COPIES = wp.constant(32)          # copies of the counts, so that a GPU's threads seldom add to one address


@wp.struct
class AmbCache:
    bvh: wp.uint64                      # the records' disc boxes (sumambient), grouped by level
    roots: wp.array(dtype=int)          # the Bvh node of each level's group (-1: no records of that level)
    nlevels: int                        # levels 0 .. nlevels-1 have a group
    centres: wp.uint64                  # the records' positions, as points (nearest_record)
    n: int                              # records
    pos: wp.array(dtype=wp.vec3)
    ndir: wp.array(dtype=wp.vec3)       # the unperturbed normal, turned to the sampled side
    udir: wp.array(dtype=wp.vec3)
    val: wp.array(dtype=wp.vec3)        # mean radiance (E / pi)
    lvl: wp.array(dtype=int)
    weight: wp.array(dtype=float)
    rad: wp.array(dtype=wp.vec2)        # rad[0] <= rad[1]
    gpos: wp.array(dtype=wp.vec2)
    gdir: wp.array(dtype=wp.vec2)
    ambacc: float
    minarad: float
    reach: float                        # how far nearest_record looks (64 minarad, setambres's maxarad ratio)
    tally: wp.array(dtype=wp.int64)     # lookups inside records' hemispheres, by level al (TALLY_LEVELS), in
    #                                     TALLY_COPIES copies: [3 al] made, [3 al + 1] uncovered, [3 al + 2] -av
    tallying: int                       # 1: count them (-t); 0: the lookups add nothing to a shared address


def ambient_radii(cusize: float, ar: int) -> tuple[float, float]:
    """ambient.c setambres: (minarad, maxarad) from the cube size and -ar."""
    if ar <= 0:
        minarad, maxarad = 0.0, cusize * 0.2
    else:
        minarad = cusize / ar
        maxarad = min(64.0 * minarad, cusize * 0.2)
    if minarad <= FTINY:
        minarad = 10.0 * FTINY
    if maxarad <= minarad:
        maxarad = 64.0 * minarad
    return minarad, maxarad


@wp.func
def extambient(c: AmbCache, i: int, pv: wp.vec3, nv: wp.vec3) -> float:
    """The gradient extrapolation factor of record i at pv with normal nv,
    clamped to [0.05, 20] (0 where it reached the lower clamp: skipped)."""
    u = c.udir[i]
    w = c.ndir[i]
    v = wp.cross(w, u)
    gp = c.gpos[i]
    gd = c.gdir[i]
    dd = pv - c.pos[i]
    d = 1.0 + wp.dot(dd, u * gp[0] + v * gp[1])           # translation
    d = d + wp.dot(wp.cross(w, nv), u * gd[0] + v * gd[1])  # rotation
    if d <= 0.05:
        return 0.0
    return wp.min(d, 20.0)


@wp.func
def sumambient(c: AmbCache, rop: wp.vec3, ron: wp.vec3, rn: wp.vec3, rweight: float, al: int) -> wp.vec4:
    """The weighted sum of the records that cover point rop (unperturbed
    normal ron, shading normal rn) for a ray of weight rweight at ambient
    level al: (sum of w val f, sum of w)."""
    acol = wp.vec3(0.0)
    wsum = float(0.0)
    if c.n == 0:
        return wp.vec4(0.0)
    sgn = float(1.0)
    if wp.dot(ron, rn) < 0.0:
        sgn = -1.0
    aa = c.ambacc
    maxangle = MINANGLE + aa
    if rweight < 0.6:                   # Radiance widens it where its node holds usable records
        maxangle = (maxangle - PI / 2.0) * wp.pow(rweight, 0.13) + PI / 2.0
    for g in range(wp.min(al, c.nlevels - 1) + 1):        # ambient level test: levels 0..al
        root = c.roots[g]
        if root < 0:
            continue                                        # (-1 would be the whole Bvh's root)
        query = wp.bvh_query_aabb(c.bvh, rop, rop, root)
        i = int(0)
        while wp.bvh_query_next(query, i):
            if c.lvl[i] == al and c.weight[i] < 0.9 * rweight:
                continue                                    # ambient level test: the weight at level al
            w = c.ndir[i]
            d = sgn * wp.dot(w, ron)                        # direction test, unperturbed normal
            if d <= 0.0:
                continue
            delta_r2 = wp.max(2.0 - 2.0 * d, 0.0)          # (float32: d may round above 1)
            if delta_r2 >= maxangle * maxangle:
                continue
            ck0 = rop - c.pos[i]                            # modified ray behind test
            d = wp.dot(ck0, w)
            if d < -c.minarad * aa:
                continue
            rad = c.rad[i]
            d = d / rad[0]
            delta_t2 = d * d
            if delta_t2 >= aa * aa:
                continue
            u = c.udir[i]                                   # elliptical radii test (Hessian)
            v = wp.cross(w, u)
            du = wp.dot(ck0, u) / rad[0]
            dv = wp.dot(ck0, v) / rad[1]
            delta_t2 = delta_t2 + du * du + dv * dv
            if delta_t2 >= aa * aa:
                continue
            f = extambient(c, i, rop, rn)
            if f <= 0.0:
                continue
            wt = (1.0 - wp.sqrt(delta_r2) / maxangle) * (1.0 - wp.sqrt(delta_t2) / aa)
            acol = acol + c.val[i] * (f * wt)
            wsum = wsum + wt
    return wp.vec4(acol[0], acol[1], acol[2], wsum)


@wp.func
def nearest_record(c: AmbCache, rop: wp.vec3, ron: wp.vec3, rn: wp.vec3, rweight: float, al: int) -> wp.vec4:
    """Where no record covers a point: the value of the nearest record within ``c.reach`` that passes
    sumambient's level, direction and behind tests, (val, 1); (0, 0) if there is none.  Radiance would
    make a record there (makeambient); a level's records are all made beforehand here, so a lookup that
    misses them takes its nearest neighbour's value rather than losing the light (-av)."""
    if c.n == 0:
        return wp.vec4(0.0)
    sgn = float(1.0)
    if wp.dot(ron, rn) < 0.0:
        sgn = -1.0
    maxangle = MINANGLE + c.ambacc
    if rweight < 0.6:
        maxangle = (maxangle - PI / 2.0) * wp.pow(rweight, 0.13) + PI / 2.0
    best = int(-1)
    bestd = c.reach * c.reach
    # a cube growing from minarad * aa (the smallest record's reach) to the reach, doubling: the first one
    # holding an acceptable record no farther than its half-size holds the nearest (every record centred
    # within that distance is in it), so a lookup visits the records near it, not all of those within the
    # reach (16 doublings from aa 0.002 reach 64 minarad).  The cube is tested against the records'
    # centres, not their disc boxes: where records are few their discs are large, and a box test would
    # visit every record whose disc reaches the cube
    half = wp.min(c.minarad * wp.max(c.ambacc, 0.002), c.reach)
    for _ in range(16):
        r = wp.vec3(half)
        query = wp.bvh_query_aabb(c.centres, rop - r, rop + r)
        i = int(0)
        while wp.bvh_query_next(query, i):
            lv = c.lvl[i]
            if lv > al or (lv == al and c.weight[i] < 0.9 * rweight):
                continue
            w = c.ndir[i]
            d = sgn * wp.dot(w, ron)
            if d <= 0.0 or wp.max(2.0 - 2.0 * d, 0.0) >= maxangle * maxangle:
                continue
            ck0 = rop - c.pos[i]
            if wp.dot(ck0, w) < -c.minarad * c.ambacc:
                continue
            d2 = wp.length_sq(ck0)
            if d2 < bestd:
                bestd = d2
                best = i
        if (best >= 0 and bestd <= half * half) or half >= c.reach:
            break
        half = wp.min(2.0 * half, c.reach)
    if best < 0:
        return wp.vec4(0.0)
    v = c.val[best]
    return wp.vec4(v[0], v[1], v[2], 1.0)


# a record's fields in AmbCache, with their types
RECORD_FIELDS = (("pos", wp.vec3), ("ndir", wp.vec3), ("udir", wp.vec3), ("val", wp.vec3), ("lvl", int),
                 ("weight", float), ("rad", wp.vec2), ("gpos", wp.vec2), ("gdir", wp.vec2))


class RecordStore:
    """The records of every level built so far, on the device, with the
    Bvhs of their disc boxes (sumambient) and of their centres
    (nearest_record) rebuilt after each level."""

    def __init__(self, capacity: int, ambacc: float, minarad: float, device):
        self.device = device
        self.capacity = max(capacity, 1)
        self.count = 0
        c = AmbCache()
        for name, dt in RECORD_FIELDS:
            setattr(c, name, wp.zeros(self.capacity, dtype=dt, device=device))
        c.ambacc = float(ambacc)
        c.minarad = float(minarad)
        c.reach = 64.0 * float(minarad)
        c.n = 0
        c.bvh = wp.uint64(0)
        c.centres = wp.uint64(0)
        c.roots = wp.full(1, -1, dtype=int, device=device)
        c.nlevels = 0
        c.tally = wp.zeros(TALLY_COPIES * 3 * TALLY_LEVELS, dtype=wp.int64, device=device)
        c.tallying = 0
        self.cache = c
        self._bvh = self._centres = None
        self.lowers = wp.zeros(self.capacity, dtype=wp.vec3, device=device)
        self.uppers = wp.zeros(self.capacity, dtype=wp.vec3, device=device)

    def reserve(self, capacity: int):
        """Room for at least ``capacity`` records (twice the room, copied over, where there is too little); to
        be called between record passes, when ``count`` records are in the store.  The Bvhs are not rebuilt:
        they hold their own bounds, and the records keep their indices."""
        if capacity <= self.capacity:
            return
        new = max(capacity, 2 * self.capacity)
        c = self.cache
        for name, dt in RECORD_FIELDS:
            grown = wp.zeros(new, dtype=dt, device=self.device)
            wp.copy(grown, getattr(c, name), count=self.capacity)
            setattr(c, name, grown)
        self.lowers = wp.zeros(new, dtype=wp.vec3, device=self.device)
        self.uppers = wp.zeros(new, dtype=wp.vec3, device=self.device)
        self.capacity = new

    def rebuild(self, count: int):
        """Make records [0, count) the cache (their Bvh built)."""
        self.count = count
        c = self.cache
        c.n = count
        if count == 0:
            self._bvh = self._centres = None
            c.bvh = c.centres = wp.uint64(0)
            c.nlevels = 0
            return
        wp.launch(_record_bounds, dim=count, inputs=[c, self.lowers, self.uppers], device=self.device)
        self._bvh = wp.Bvh(self.lowers[:count], self.uppers[:count], groups=c.lvl[:count])
        c.bvh = self._bvh.id
        top = wp.zeros(1, dtype=int, device=self.device)
        wp.launch(_top_level, dim=count, inputs=[c.lvl, top], device=self.device)
        c.nlevels = int(top.numpy()[0]) + 1
        c.roots = wp.empty(c.nlevels, dtype=int, device=self.device)
        wp.launch(_group_roots, dim=c.nlevels, inputs=[c.bvh, c.roots], device=self.device)
        self._centres = wp.Bvh(c.pos[:count], c.pos[:count])
        c.centres = self._centres.id

    def lookups(self) -> np.ndarray:
        """AmbCache.tally on the host: rows (made, uncovered, given -av) of the lookups at each level so far
        (zeros unless ``cache.tallying``)."""
        return self.cache.tally.numpy().reshape(TALLY_COPIES, TALLY_LEVELS, 3).sum(axis=0)

    def numpy(self, count: int | None = None) -> dict:
        """Records [0, count) (the cache's, by default) as host arrays."""
        c = self.cache
        n = self.count if count is None else count
        return {name: getattr(c, name).numpy()[:n] for name, _ in RECORD_FIELDS}


def copy_store(store: RecordStore, device, capacity: int = 0) -> RecordStore:
    """``store``'s records on another device, their Bvh built there (a picture split over devices reads
    the one cache built on the first), with room for ``capacity`` records in all."""
    c = store.cache
    new = RecordStore(max(store.count, capacity, 1), c.ambacc, c.minarad, device)
    for name, arr in store.numpy().items():
        if len(arr):
            wp.copy(getattr(new.cache, name), wp.array(arr, dtype=getattr(c, name).dtype, device=device),
                    count=len(arr))
    new.rebuild(store.count)
    return new


@wp.kernel(enable_backward=False)
def _top_level(lvl: wp.array(dtype=int), top: wp.array(dtype=int)):
    wp.atomic_max(top, 0, lvl[wp.tid()])


@wp.kernel(enable_backward=False)
def _group_roots(bvh: wp.uint64, roots: wp.array(dtype=int)):
    """The Bvh node under which level g's records are (-1 where there are none)."""
    g = wp.tid()
    roots[g] = wp.bvh_get_group_root(bvh, g)


@wp.kernel(enable_backward=False)
def _record_bounds(c: AmbCache, lowers: wp.array(dtype=wp.vec3), uppers: wp.array(dtype=wp.vec3)):
    """The box around record i's disc (and its depth along the normal) where
    the lookup's tests can pass: the ellipse of radii rad * aa."""
    i = wp.tid()
    u = c.udir[i]
    w = c.ndir[i]
    v = wp.cross(w, u)
    r = c.rad[i] * c.ambacc
    ext = wp.vec3(0.0)
    for k in range(3):
        a = u[k] * r[0]
        b = v[k] * r[1]
        e = w[k] * r[0]
        ext[k] = wp.sqrt(a * a + b * b + e * e) * 1.0001 + 1.0e-6
    lowers[i] = c.pos[i] - ext
    uppers[i] = c.pos[i] + ext


def empty_cache(device) -> AmbCache:
    """An AmbCache with no records (for kernels compiled with the cache but
    launched before it exists)."""
    return RecordStore(1, 0.1, 1e-5, device).cache




@wp.func
def tally_lookup(c: AmbCache, al: int, what: int, who: int):
    """Counts a lookup at level al in AmbCache.tally (what: 0 made, 1 uncovered, 2 given -av), in the copy
    of thread ``who``, where the cache is tallying."""
    if c.tallying != 0:
        k = (who & (TALLY_COPIES - 1)) * 3 * TALLY_LEVELS + 3 * wp.min(al, TALLY_LEVELS - 1) + what
        wp.atomic_add(c.tally, k, wp.int64(1))


@wp.kernel(enable_backward=False)
def covered_kernel(c: AmbCache, pos: wp.array(dtype=wp.vec3), nrm: wp.array(dtype=wp.vec3), rweight: float,
                   level: int, out: wp.array(dtype=int)):
    """1 where the records cover point i (normal i) for a lookup at ``level``."""
    i = wp.tid()
    s4 = sumambient(c, pos[i], nrm[i], nrm[i], rweight, level)
    out[i] = int(s4[3] > FTINY)


@wp.kernel(enable_backward=False)
def beyond_reach_kernel(c: AmbCache, pos: wp.array(dtype=wp.vec3), nrm: wp.array(dtype=wp.vec3), rweight: float,
                        level: int, out: wp.array(dtype=int)):
    """1 where a lookup at ``level`` (inside a record's hemisphere) finds no record covering point i and none
    within reach to stand in (nearest_record): the point gets -av."""
    i = wp.tid()
    s4 = sumambient(c, pos[i], nrm[i], nrm[i], rweight, level)
    out[i] = 0
    if s4[3] <= FTINY:
        n4 = nearest_record(c, pos[i], nrm[i], nrm[i], rweight, level)
        if n4[3] <= 0.0:
            out[i] = 1
