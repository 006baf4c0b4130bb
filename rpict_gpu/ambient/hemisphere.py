"""Hemisphere sampling at diffuse hits, as Radiance's rt/ambcomp.c
(``samp_hemi``, ``ambsample``, ``getambdiffs``, ``ambsupersamp``,
``ambdirgrad``) and ambient.c ``multambient`` without the cache (-aa 0).

On the GPU the hemisphere is a wavefront, not a loop inside one thread: a
path that meets a diffuse surface needing n x n > 1 samples *requests* a
hemisphere (an entry of an :class:`AmbQueue`); then one thread per stratum
traces the sample rays, one thread per request decides the super-samples
(-as) from the strata's differences, a second launch traces those, and one
thread per request sums the strata and adds the result, times the path's
coefficient, to its pixel.  A hemisphere of a single sample (all the deeper
levels at -aa 0, where the ray weight is small) is followed inside the
path's own thread instead (see render.py), which is exact: Radiance neither
super-samples nor takes gradients there.

A sample path may itself request a hemisphere of n > 1 (where the
coefficient is above 1, as -i's, or with unusual -ad/-lw): those wait in a
second queue for the next wave, and their values go straight to the pixel,
weighted as their stratum's running mean weights them; the parent's
super-sampling does not see them (a difference in noise only).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..compile import SceneGPU
from .cache import AmbCache
from ..raytree import OptsGPU, rayorigin
from ..camera import square2disk
from ..trace import surface_offset

FTINY = 1.0e-6
FHUGE = 1.0e10
PI = 3.14159265358979323846
MINADIV = 7                     # ambcomp.c: minimum divisions with the cache
AVGREFL = 0.5                   # ambient.h
RAMBIENT = 0                    # request types: front (RAMBIENT, counts toward -lr) or back (TAMBIENT)
TAMBIENT = 1


@wp.struct
class AmbQueue:
    """Hemispheres waiting to be sampled (struct of arrays)."""
    pos: wp.array(dtype=wp.vec3)        # the hit point (rop)
    onrm: wp.array(dtype=wp.vec3)       # the sampled side's normal (ambcomp.c onrm)
    nrm: wp.array(dtype=wp.vec3)        # the shading (perturbed) normal on that side
    ac: wp.array(dtype=wp.vec3)         # the material's coefficient (multambient's aval)
    coef: wp.array(dtype=wp.vec3)       # the path's coefficient from the pixel
    rweight: wp.array(dtype=float)      # the ray's weight
    wt: wp.array(dtype=float)           # samp_hemi's wt after the -aa 0 clamp
    ns: wp.array(dtype=int)             # divisions per axis
    rlvl: wp.array(dtype=int)           # the ray's level
    adepth: wp.array(dtype=int)         # the samples' ambient depth (rdepth + 1)
    atyp: wp.array(dtype=int)           # RAMBIENT or TAMBIENT
    pix: wp.array(dtype=int)            # the pixel it adds to
    parent: wp.array(dtype=int)         # the stratum slot of the sample path that asked (-1: a pixel's path)
    cext: wp.array(dtype=wp.vec3)       # the medium the sample rays start in (the asking ray's r->cext)
    scat: wp.array(dtype=int)           # and its medium state (medium.py: scatters, mist albedo, mist sources)
    count: wp.array(dtype=int)          # entries written (may exceed capacity: then rerun bigger)
    capacity: int


def new_queue(capacity: int, device) -> AmbQueue:
    q = AmbQueue()
    for name, dt in (("pos", wp.vec3), ("onrm", wp.vec3), ("nrm", wp.vec3), ("ac", wp.vec3),
                     ("coef", wp.vec3), ("rweight", float), ("wt", float), ("ns", int), ("rlvl", int),
                     ("adepth", int), ("atyp", int), ("pix", int), ("parent", int), ("cext", wp.vec3),
                     ("scat", int)):
        setattr(q, name, wp.empty(capacity, dtype=dt, device=device))
    q.count = wp.zeros(1, dtype=int, device=device)
    q.capacity = capacity
    return q


@wp.func
def hemi_divisions(ac: wp.vec3, wt_in: float, rweight: float, ad: int, opts: OptsGPU) -> wp.vec2:
    """samp_hemi: the divisions per axis (0 if insignificant) and the weight
    used for them, clamped at -aa 0 so that the samples survive -lw."""
    d = wp.max(ac)                                      # sintens
    if d <= FTINY:
        return wp.vec2(0.0, 0.0)
    wt = wt_in
    if opts.ambacc <= FTINY:
        d = d * 0.8 * rweight / (float(ad) * opts.lw + 1.0e-20)
        if wt > d:
            wt = d                                      # avoid ray termination
    n = int(wp.sqrt(float(ad) * wt) + 0.5)
    nmin = 1
    if opts.ambacc > FTINY:
        nmin = MINADIV
    return wp.vec2(float(wp.max(n, nmin)), wt)


@wp.func
def hemi_ux(onrm: wp.vec3, u: float) -> wp.vec3:
    """A tangent axis at a random azimuth (getperpendicular, randomized)."""
    a = wp.vec3(1.0, 0.0, 0.0)
    if wp.abs(onrm[0]) > 0.6:
        a = wp.vec3(0.0, 1.0, 0.0)
    t1 = wp.normalize(wp.cross(a, onrm))
    t2 = wp.cross(onrm, t1)
    phi = 2.0 * PI * u
    return t1 * wp.cos(phi) + t2 * wp.sin(phi)


@wp.func
def hemi_dir(onrm: wp.vec3, ux: wp.vec3, i: int, j: int, n: int, s0: float, s1: float) -> wp.vec3:
    """ambsample: stratum (i, j) of n x n, jittered by (s0, s1), mapped to the
    disk (square2disk) and lifted to the cosine-weighted hemisphere."""
    uy = wp.cross(onrm, ux)
    spt = square2disk((float(j) + s1) / float(n), (float(i) + s0) / float(n))
    zd = wp.sqrt(wp.max(0.0, 1.0 - spt[0] * spt[0] - spt[1] * spt[1]))
    return wp.normalize(ux * spt[0] + uy * spt[1] + onrm * zd)


@wp.func
def request_hemisphere(q: AmbQueue, pos: wp.vec3, onrm: wp.vec3, nrm: wp.vec3, ac: wp.vec3, coef: wp.vec3,
                       rweight: float, wt: float, ns: int, rlvl: int, adepth: int, atyp: int, pix: int,
                       parent: int, cext: wp.vec3, scat: int):
    slot = wp.atomic_add(q.count, 0, 1)
    if slot < q.capacity:
        q.pos[slot] = pos
        q.onrm[slot] = onrm
        q.nrm[slot] = nrm
        q.ac[slot] = ac
        q.coef[slot] = coef
        q.rweight[slot] = rweight
        q.wt[slot] = wt
        q.ns[slot] = ns
        q.rlvl[slot] = rlvl
        q.adepth[slot] = adepth
        q.atyp[slot] = atyp
        q.pix[slot] = pix
        q.parent[slot] = parent
        q.cext[slot] = cext
        q.scat[slot] = scat


@wp.func
def pbright(c: wp.vec3) -> float:
    """Radiance's bright(): CIE Y of an RGB colour."""
    return 0.265074126 * c[0] + 0.670114631 * c[1] + 0.064811243 * c[2]


@wp.func
def find_interval(offs: wp.array(dtype=int), n: int, k: int) -> int:
    """The i in [0, n) with offs[i] <= k < offs[i + 1]."""
    lo = int(0)
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if offs[mid] <= k:
            lo = mid
        else:
            hi = mid
    return lo


@wp.struct
class HemiRay:
    """A stratum's sample ray, before it is traced (ambsample up to its rayvalue)."""
    ok: int             # 0: rayorigin refused it (-lw, -lr)
    org: wp.vec3
    dir: wp.vec3
    coef: wp.vec3       # its coefficient (the hemisphere's, over n x n, times rayorigin's scale)
    w: float            # its weight
    lvl: int            # its reflection level


@wp.func
def stratum_value(val: wp.array(dtype=wp.vec3), xval: wp.array(dtype=wp.vec3), xok: wp.array(dtype=int),
                  k: int) -> wp.vec3:
    """A stratum's value: the running mean of its first sample and its super-samples."""
    return (val[k] + xval[k]) / float(1 + xok[k])


@wp.func
def ambdirgrad(val: wp.array(dtype=wp.vec3), xval: wp.array(dtype=wp.vec3), xok: wp.array(dtype=int),
               hitv: wp.array(dtype=wp.vec3), b: int, nn: int, onrm: wp.vec3, ux: wp.vec3,
               uy: wp.vec3, dn: float, kk: float) -> wp.vec2:
    """ambcomp.c ambdirgrad: the rotation gradient along (ux, uy) from the
    strata's values normalised as v' = mean(v) dn + kk (hitv: each stratum's hit relative to the centre)."""
    dg0 = float(0.0)
    dg1 = float(0.0)
    for k in range(nn):
        v = stratum_value(val, xval, xok, b + k)
        vn = (v[0] + v[1] + v[2]) / 3.0 * dn + kk
        vd = hitv[b + k]
        # brightness over cosine, the cosine kept above 1e-4: Radiance's doubles never reach the horizon, but
        # in float32 a last-row stratum's direction (square2disk radius rounding to 1) can lie
        # in the tangent plane, and the gradient (and the -af record) would be infinite
        g = vn / wp.max(wp.dot(onrm, vd), 1.0e-4 * wp.length(vd))
        dg0 = dg0 - wp.dot(uy, vd) * g
        dg1 = dg1 + wp.dot(ux, vd) * g
    return wp.vec2(dg0, dg1) / float(nn)


class Overflow(Exception):
    """A hemisphere queue was too small: the caller renders again with a bigger one."""


_kernels: dict = {}


def make_hemisphere_kernels(key, trace_path, module):
    """The kernels of the hemisphere wavefront for the render kernel ``key``,
    whose ``trace_path`` gives the value of one ray."""
    if key in _kernels:
        return _kernels[key]

    @wp.func
    def hemi_ray(scene: SceneGPU, opts: OptsGPU, q: AmbQueue, r: int, i: int, j: int, ux: wp.vec3,
                 rng: wp.uint32) -> HemiRay:
        """ambsample up to its rayvalue: the ray of stratum (i, j) of hemisphere r.  (The kernel traces it
        itself: trace_path is out of line, and called from inside another function it would get copies of its
        structure arguments on the thread's stack, 8 kB of local memory; docs/design.md.)"""
        h = HemiRay()
        n = q.ns[r]
        onrm = q.onrm[r]
        acoef = q.ac[r] / float(n * n)
        lvl = q.rlvl[r]
        if q.atyp[r] == RAMBIENT:
            lvl = lvl + 1                                # RAMBIENT is a reflection (RAYREFL)
        # with the cache the sample's weight is its parent's times AVGREFL, whatever the surface
        o = rayorigin(acoef, q.rweight[r], lvl, opts, wp.randf(rng))
        if opts.ambacc > FTINY:
            o = rayorigin(wp.vec3(AVGREFL), q.rweight[r], lvl, opts, wp.randf(rng))
        s0 = wp.randf(rng)
        s1 = wp.randf(rng)
        if o.ok == 0:
            return h
        h.ok = 1
        h.dir = hemi_dir(onrm, ux, i, j, n, s0, s1)
        h.org = q.pos[r] + onrm * surface_offset(scene, q.pos[r], 0.0)
        h.coef = acoef * o.scale
        h.w = o.w
        h.lvl = lvl
        return h

    @wp.func
    def frame_of(q: AmbQueue, r: int, frame_seed: int) -> wp.vec3:
        rng = wp.rand_init(frame_seed, r)
        return hemi_ux(q.onrm[r], wp.randf(rng))

    @wp.kernel(enable_backward=False, module=module)
    def sample_kernel(scene: SceneGPU, opts: OptsGPU, cache: AmbCache, q: AmbQueue, qn: AmbQueue, r0: int, nreq: int,
                      offs: wp.array(dtype=int), nslots: int, xoffs: wp.array(dtype=int), frame_seed: int,
                      val: wp.array(dtype=wp.vec3), dinv: wp.array(dtype=float), hitv: wp.array(dtype=wp.vec3),
                      okf: wp.array(dtype=int), xval: wp.array(dtype=wp.vec3), xok: wp.array(dtype=int),
                      nrays: wp.array(dtype=wp.int64), extra: int):
        """One stratum sample per thread: the strata themselves (extra 0), or ambsupersamp's super-samples
        (extra 1, thread t of the slots xoffs gives), added to their stratum.  One kernel for both, so that
        trace_path is compiled once for the hemispheres."""
        t = wp.tid()
        k = t
        if extra != 0:
            k = find_interval(xoffs, nslots, t)         # the stratum's slot
        lr = find_interval(offs, nreq, k)
        r = r0 + lr
        n = q.ns[r]
        local = k - offs[lr]
        rng = wp.rand_init(opts.seed, t)
        h = hemi_ray(scene, opts, q, r, local // n, local % n, frame_of(q, r, frame_seed), rng)
        color = wp.vec3(0.0)
        zd = FHUGE
        traced = 0
        if h.ok != 0:
            res = trace_path(scene, opts, cache, qn, h.org, h.dir, 0.0, t, h.coef, h.w, h.lvl, 1, q.adepth[r],
                             q.coef[r], q.pix[r], k, q.cext[r], q.scat[r])
            color = res.color
            if res.depth > 0.0:
                zd = res.depth
            traced = res.nrays
        if extra != 0:
            if h.ok != 0:
                wp.atomic_add(xval, k, color)
                wp.atomic_add(xok, k, 1)
                wp.atomic_max(dinv, k, 1.0 / zd)
                wp.atomic_add(nrays, 0, wp.int64(traced))
            return
        okf[k] = h.ok
        val[k] = color
        dinv[k] = 0.0
        if h.ok != 0:
            dinv[k] = 1.0 / zd
            # the hit relative to the hemisphere's centre (AMBSAMP.p - rop): a near hit keeps float32's digits,
            # which the absolute point loses (two strata's hits 6e-5 m away could round to one point)
            hitv[k] = h.dir * wp.min(zd, 10.0 * opts.cusize + 1000.0)
            wp.atomic_add(nrays, 0, wp.int64(traced))

    @wp.kernel(enable_backward=False, module=module)
    def supersample_alloc(opts: OptsGPU, q: AmbQueue, r0: int, offs: wp.array(dtype=int),
                          val: wp.array(dtype=wp.vec3), okf: wp.array(dtype=int), e1: wp.array(dtype=float),
                          e2: wp.array(dtype=float), xcnt: wp.array(dtype=int)):
        """ambsupersamp's allocation of -as super-samples over the strata
        (getambdiffs: squared neighbour differences, corrected for the
        number of neighbours and blurred)."""
        lr = wp.tid()
        r = r0 + lr
        n = q.ns[r]
        b = offs[lr]
        nn = n * n
        for k in range(nn):
            xcnt[b + k] = 0
        nok = int(0)
        for k in range(nn):
            nok = nok + okf[b + k]
        if nok < nn or nok <= MINADIV * MINADIV:
            return
        cnt = int(float(opts.ambssamp) * q.wt[r] + 0.5)
        if cnt < 4 * n:
            return
        normf = 1.0 / (pbright(q.ac[r] / float(nn)) + FTINY)
        for k in range(nn):
            e1[b + k] = 0.0
            e2[b + k] = 0.0
        for i in range(n):
            for j in range(n):
                k = b + i * n + j
                bv = pbright(val[k])
                if i > 0:                                # from above
                    b1 = pbright(val[k - n])
                    d2 = bv - b1
                    d2 = d2 * d2 * normf / (bv + b1 + FTINY)
                    e2[k] = e2[k] + d2
                    e2[k - n] = e2[k - n] + d2
                if j > 0:                                # from behind
                    b1 = pbright(val[k - 1])
                    d2 = bv - b1
                    d2 = d2 * d2 * normf / (bv + b1 + FTINY)
                    e2[k] = e2[k] + d2
                    e2[k - 1] = e2[k - 1] + d2
                    if i > 0:                            # diagonal
                        b1 = pbright(val[k - n - 1])
                        d2 = bv - b1
                        d2 = d2 * d2 * normf / (bv + b1 + FTINY)
                        e2[k] = e2[k] + d2
                        e2[k - n - 1] = e2[k - n - 1] + d2
        # correct for the number of neighbours
        e2[b] = e2[b] * 2.0
        e2[b + n - 1] = e2[b + n - 1] * 2.0
        e2[b + (n - 1) * n] = e2[b + (n - 1) * n] * 2.0
        e2[b + nn - 1] = e2[b + nn - 1] * 2.0
        for i in range(1, n - 1):
            e2[b + i * n] = e2[b + i * n] * 1.2
            e2[b + i * n + n - 1] = e2[b + i * n + n - 1] * 1.2
            e2[b + i] = e2[b + i] * 1.2
            e2[b + (n - 1) * n + i] = e2[b + (n - 1) * n + i] * 1.2
        # blur the final map to reduce bias
        for i in range(n - 1):
            for j in range(n - 1):
                k = b + i * n + j
                e1[k] = e1[k] + 0.5 * e2[k] + 0.125 * (e2[k + 1] + e2[k + n])
                e1[k + 1] = e1[k + 1] + 0.125 * e2[k]
                e1[k + n] = e1[k + n] + 0.125 * e2[k]
        e2rem = float(0.0)
        for k in range(nn):
            e2rem = e2rem + e1[b + k]
        rng = wp.rand_init(opts.seed + 104729, r)
        for k in range(nn):
            if e2rem <= FTINY or cnt <= 0:
                break
            m = int(e1[b + k] / e2rem * float(cnt) + wp.randf(rng))
            m = wp.min(m, cnt)
            xcnt[b + k] = m
            cnt = cnt - m
            e2rem = e2rem - e1[b + k]

    @wp.kernel(enable_backward=False, module=module)
    def finish_kernel(opts: OptsGPU, q: AmbQueue, r0: int, offs: wp.array(dtype=int), frame_seed: int,
                      val: wp.array(dtype=wp.vec3), okf: wp.array(dtype=int), xval: wp.array(dtype=wp.vec3),
                      xok: wp.array(dtype=int), hitv: wp.array(dtype=wp.vec3), accum: wp.array(dtype=wp.vec3)):
        """doambient's sum of the strata and multambient's result, times the
        path's coefficient, added to the pixel."""
        lr = wp.tid()
        r = r0 + lr
        n = q.ns[r]
        nn = n * n
        b = offs[lr]
        acol = wp.vec3(0.0)
        nok = int(0)
        for k in range(nn):
            if okf[b + k] != 0:
                acol = acol + stratum_value(val, xval, xok, b + k)
                nok = nok + 1
        if nok == 0:                                    # utter failure: dumbamb
            wp.atomic_add(accum, q.pix[r], wp.cw_mul(q.coef[r], wp.cw_mul(q.ac[r], opts.av)))
            return
        onrm = q.onrm[r]
        nrm = q.nrm[r]
        mean = (acol[0] + acol[1] + acol[2]) / 3.0
        if nok == nn and n >= MINADIV and wp.dot(nrm, onrm) < 0.9999 and mean > FTINY:
            # a perturbed normal: the rotation gradient (ambdirgrad) extrapolates to it
            ux = frame_of(q, r, frame_seed)
            uy = wp.cross(onrm, ux)
            dg = ambdirgrad(val, xval, xok, hitv, b, nn, onrm, ux, uy, 0.99 * float(nn) / mean, 0.01)
            f = 1.0 + wp.dot(wp.cross(onrm, nrm), ux * dg[0] + uy * dg[1])
            if f >= 0.05:
                acol = acol * f
        wp.atomic_add(accum, q.pix[r], wp.cw_mul(q.coef[r], acol))

    @wp.kernel(enable_backward=False, module=module)
    def share_nested(qn: AmbQueue, first: int, xok: wp.array(dtype=int)):
        """A hemisphere asked for by a stratum's samples counts 1 / (1 + its
        super-samples), as the stratum's own value does (a running mean)."""
        i = first + wp.tid()
        k = qn.parent[i]
        if k >= 0:
            qn.coef[i] = qn.coef[i] / float(1 + xok[k])

    # (strata, allocation, super-samples, finish, share): one kernel samples both strata and super-samples
    _kernels[key] = (sample_kernel, supersample_alloc, sample_kernel, finish_kernel, share_nested)
    return _kernels[key]


class Hemispheres:
    """Samples every requested hemisphere of a band, wave by wave, adding
    the results to ``accum`` (one colour per pixel of the band)."""

    def __init__(self, kernels, device, capacity: int, slot_budget: int):
        self.sample, self.alloc, self.super, self.finish, self.share = kernels[:5]
        self.device = device
        self.capacity = capacity
        self.budget = slot_budget
        self.queues = [new_queue(capacity, device), new_queue(capacity, device)]
        self._slots = 0
        self.launches = 0

    def _slot_arrays(self, n: int):
        if n > self._slots:
            dev = self.device
            self._slots = max(n, 1024)
            s = self._slots
            self.val = wp.empty(s, dtype=wp.vec3, device=dev)
            self.dinv = wp.empty(s, dtype=float, device=dev)
            self.hitv = wp.empty(s, dtype=wp.vec3, device=dev)
            self.okf = wp.empty(s, dtype=int, device=dev)
            self.xval = wp.empty(s, dtype=wp.vec3, device=dev)
            self.xok = wp.empty(s, dtype=int, device=dev)
            self.xcnt = wp.empty(s, dtype=int, device=dev)
            self.e1 = wp.empty(s, dtype=float, device=dev)
            self.e2 = wp.empty(s, dtype=float, device=dev)

    def run(self, scene, opts: OptsGPU, cache, accum, nrays, max_waves: int, records=None):
        """Sample the hemispheres of queue 0 (and those they ask for); add the
        results to ``accum``, or, with ``records`` (a RecordMaker), make
        them into cache records."""
        q, qn = self.queues
        base_seed = opts.seed
        for wave in range(max_waves + 1):
            nreq = int(q.count.numpy()[0])
            if nreq == 0:
                break
            if nreq > q.capacity:
                raise Overflow
            qn.count.zero_()
            ns = q.ns.numpy()[:nreq].astype(np.int64)
            slots = ns * ns
            a = 0
            while a < nreq:
                # requests [a, b) whose strata fit the budget (at least one)
                csum = np.cumsum(slots[a:])
                b = a + max(1, int(np.searchsorted(csum, self.budget, side="right")))
                self._chunk(scene, opts, cache, q, qn, a, b, slots[a:b], accum, nrays, base_seed, records)
                a = b
            if int(qn.count.numpy()[0]) > qn.capacity:
                raise Overflow
            q, qn = qn, q
        opts.seed = base_seed

    def _chunk(self, scene, opts, cache, q, qn, a, b, slots, accum, nrays, base_seed, records):
        dev = self.device
        nreq = b - a
        offs_np = np.zeros(nreq + 1, dtype=np.int32)
        np.cumsum(slots, out=offs_np[1:])
        total = int(offs_np[-1])
        self._slot_arrays(total)
        offs = wp.array(offs_np, dtype=int, device=dev)
        nested0 = int(qn.count.numpy()[0])
        self.launches += 1
        frame_seed = base_seed * 7919 + 17 * self.launches + 3
        opts.seed = base_seed + 1000003 * self.launches
        wp.launch(self.sample, dim=total, inputs=[scene, opts, cache, q, qn, a, nreq, offs, 0, offs, frame_seed,
                                                  self.val, self.dinv, self.hitv, self.okf, self.xval, self.xok,
                                                  nrays, 0], device=dev)
        self.xval.zero_()
        self.xok.zero_()
        wp.launch(self.alloc, dim=nreq, inputs=[opts, q, a, offs, self.val, self.okf, self.e1, self.e2,
                                                self.xcnt], device=dev)
        xcnt = self.xcnt.numpy()[:total]
        nextra = int(xcnt.sum())
        if nextra:
            xoffs_np = np.zeros(total + 1, dtype=np.int32)
            np.cumsum(xcnt, out=xoffs_np[1:])
            xoffs = wp.array(xoffs_np, dtype=int, device=dev)
            self.launches += 1
            opts.seed = base_seed + 1000003 * self.launches
            wp.launch(self.super, dim=nextra, inputs=[scene, opts, cache, q, qn, a, nreq, offs, total, xoffs,
                                                      frame_seed, self.val, self.dinv, self.hitv, self.okf, self.xval,
                                                      self.xok, nrays, 1], device=dev)
        nested1 = min(int(qn.count.numpy()[0]), qn.capacity)
        if nextra and nested1 > nested0:
            wp.launch(self.share, dim=nested1 - nested0, inputs=[qn, nested0, self.xok], device=dev)
        if records is not None:
            records.launch(q, a, nreq, offs, frame_seed, self)
        else:
            wp.launch(self.finish, dim=nreq, inputs=[opts, q, a, offs, frame_seed, self.val, self.okf, self.xval,
                                                     self.xok, self.hitv, accum], device=dev)
