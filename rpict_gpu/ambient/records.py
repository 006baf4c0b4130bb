"""A record from a sampled hemisphere: Radiance's ambcomp.c ``doambient``
after the sampling (``ambHessian``, ``comp_fftri``, ``comp_hessian``,
``comp_gradient``, ``eigenvectors``, ``ambdirgrad`` and the radius rules)
and ambient.c ``makeambient``'s storing, for one record per thread.

The Hessian of the irradiance (Schwarzhaupt, Jensen & Jarosz 2012) is
summed over the triangles of the hemisphere's grid of hit points, each
triangle weighted by the value of its farthest vertex; its eigenvalues give
the radii, rad = (4 / |lambda|)^(1/4), its first eigenvector the record's u
axis.  The edge terms divide by squared cross products of nearly parallel
neighbouring directions, so this part runs in float64, as Radiance does.
"""

from __future__ import annotations

import warp as wp

from .cache import AmbCache
from .hemisphere import AmbQueue, ambdirgrad, hemi_ux, stratum_value

FTINY = 1.0e-6
PI = 3.14159265358979323846
MINADIV = 7
AVGREFL = 0.5


@wp.struct
class EdgeTerms:
    hess: wp.mat33d
    grad: wp.vec3d


@wp.func
def sym(a: wp.vec3d, b: wp.vec3d) -> wp.mat33d:
    """compose_matrix: a b^T + b a^T."""
    return wp.outer(a, b) + wp.outer(b, a)


@wp.func
def edge_terms(p0: wp.vec3d, p1: wp.vec3d, x: wp.vec3d, nrm: wp.vec3d) -> EdgeTerms:
    """comp_fftri, comp_hessian and comp_gradient for the edge p0 -> p1 seen
    from x with normal nrm."""
    r_i = p0 - x
    r_i1 = p1 - x
    e_i = p1 - p0
    rcp = wp.cross(r_i, r_i1)
    rdot_cp = wp.float64(1.0) / wp.dot(rcp, rcp)
    dot_e = wp.dot(e_i, e_i)
    dot_er = wp.dot(e_i, r_i)
    rdot_r = wp.float64(1.0) / wp.dot(r_i, r_i)
    rdot_r1 = wp.float64(1.0) / wp.dot(r_i1, r_i1)
    c = wp.dot(r_i, r_i1) * wp.sqrt(rdot_r * rdot_r1)
    c = wp.clamp(c, wp.float64(-1.0), wp.float64(1.0))
    I1 = wp.acos(c) * wp.sqrt(rdot_cp)
    I2 = (wp.dot(e_i, r_i1) * rdot_r1 - dot_er * rdot_r + dot_e * I1) * wp.float64(0.5) * rdot_cp
    J2 = (wp.float64(0.5) * (rdot_r - rdot_r1) - dot_er * I2) / dot_e
    rI2_eJ2 = r_i * I2 + e_i * J2
    # comp_hessian
    d1 = rdot_r
    d2 = rdot_r1
    d3 = wp.float64(1.0) / dot_e
    d4 = dot_er
    I3 = (wp.dot(e_i, r_i1) * d2 * d2 - d4 * d1 * d1 + wp.float64(3.0) / d3 * I2) / (wp.float64(4.0) * wp.dot(rcp, rcp))
    J3 = wp.float64(0.25) * d3 * (d1 * d1 - d2 * d2) - d4 * d3 * I3
    K3 = d3 * (I2 - I3 / d1 - wp.float64(2.0) * d4 * J3)
    ncp = wp.cross(nrm, e_i)
    nc = wp.dot(nrm, rcp)
    h = sym(ncp, rI2_eJ2) + (sym(r_i, r_i) * I3 + sym(e_i, e_i) * K3 + sym(r_i, e_i) * (wp.float64(2.0) * J3)) \
        * (wp.float64(2.0) * nc)
    h = h - wp.identity(n=3, dtype=wp.float64) * (nc * I2)
    t = EdgeTerms()
    t.hess = h * wp.float64(-1.0 / PI)
    t.grad = (ncp * I1 + rI2_eJ2 * (wp.float64(2.0) * nc)) * wp.float64(0.5 / PI)
    return t


@wp.func
def tri_terms(a: wp.vec3d, b: wp.vec3d, c: wp.vec3d, x: wp.vec3d, nrm: wp.vec3d) -> EdgeTerms:
    """The edge terms of triangle a -> b -> c -> a."""
    t1 = edge_terms(a, b, x, nrm)
    t2 = edge_terms(b, c, x, nrm)
    t3 = edge_terms(c, a, x, nrm)
    t = EdgeTerms()
    t.hess = t1.hess + t2.hess + t3.hess
    t.grad = t1.grad + t2.grad + t3.grad
    return t


@wp.func
def farthest(v0: float, d0: float, v1: float, d1: float, v2: float, d2: float) -> float:
    """back_ambval: the value of the vertex with the smallest 1/distance."""
    if d0 <= d1:
        if d0 <= d2:
            return v0
        return v2
    if d1 <= d2:
        return v1
    return v2


@wp.func
def v3d(v: wp.vec3) -> wp.vec3d:
    return wp.vec3d(wp.float64(v[0]), wp.float64(v[1]), wp.float64(v[2]))


@wp.func
def v3f(v: wp.vec3d) -> wp.vec3:
    return wp.vec3(float(v[0]), float(v[1]), float(v[2]))


@wp.kernel(enable_backward=False)
def make_records(q: AmbQueue, r0: int, offs: wp.array(dtype=int), frame_seed: int, val: wp.array(dtype=wp.vec3),
                 okf: wp.array(dtype=int), xval: wp.array(dtype=wp.vec3), xok: wp.array(dtype=int),
                 hitv: wp.array(dtype=wp.vec3), dinv: wp.array(dtype=float), minarad: float, maxarad: float,
                 level: int, store: AmbCache, count: wp.array(dtype=int), capacity: int):
    """doambient's Hessian, radii and gradients for hemisphere r0 + tid, and
    makeambient's record, appended to ``store`` (none where a sample failed
    or the radius is zero)."""
    lr = wp.tid()
    r = r0 + lr
    n = q.ns[r]
    nn = n * n
    b = offs[lr]
    nok = int(0)
    acol = wp.vec3(0.0)
    for k in range(nn):
        if okf[b + k] != 0:
            nok = nok + 1
            acol = acol + stratum_value(val, xval, xok, b + k)
    if nok < nn or n < MINADIV:
        return                                          # no Hessian: not stored
    wt = q.wt[r]
    mean = (acol[0] + acol[1] + acol[2]) / 3.0
    dn = float(0.0)
    kk = float(1.0)
    use_grad = int(0)
    if mean > FTINY:                                    # normalise: relative gradients
        dn = 0.99 * float(nn) / mean
        kk = 0.01
        use_grad = 1
    onrm = q.onrm[r]
    ux = hemi_ux(onrm, wp.randf(wp.rand_init(frame_seed, r)))     # the frame the samples used
    uy = wp.cross(onrm, ux)
    x = wp.vec3d(0.0)                                   # (hitv is relative to the record's position)
    nd = v3d(onrm)
    hess = wp.mat33d()
    grad = wp.vec3d()
    for i in range(n - 1):
        for j in range(n - 1):
            ka = b + i * n + j
            kb = ka + 1
            kc = ka + n
            kd = kc + 1
            va = wp.dot(stratum_value(val, xval, xok, ka), wp.vec3(1.0 / 3.0)) * dn + kk
            vb = wp.dot(stratum_value(val, xval, xok, kb), wp.vec3(1.0 / 3.0)) * dn + kk
            vc = wp.dot(stratum_value(val, xval, xok, kc), wp.vec3(1.0 / 3.0)) * dn + kk
            vd = wp.dot(stratum_value(val, xval, xok, kd), wp.vec3(1.0 / 3.0)) * dn + kk
            pa = v3d(hitv[ka])
            pb = v3d(hitv[kb])
            pc = v3d(hitv[kc])
            pd = v3d(hitv[kd])
            t = tri_terms(pa, pb, pc, x, nd)            # (A, B, C)
            g = wp.float64(farthest(va, dinv[ka], vb, dinv[kb], vc, dinv[kc]))
            hess = hess + t.hess * g
            grad = grad + t.grad * g
            t = tri_terms(pd, pc, pb, x, nd)            # (D, C, B)
            g = wp.float64(farthest(vd, dinv[kd], vc, dinv[kc], vb, dinv[kb]))
            hess = hess + t.hess * g
            grad = grad + t.grad * g
    # eigenvectors: the Hessian projected on the tangent plane
    u0 = v3d(ux)
    u1 = v3d(uy)
    h00 = wp.dot(u0, hess * u0)
    h01 = wp.dot(u0, hess * u1)
    h10 = wp.dot(u1, hess * u0)
    h11 = wp.dot(u1, hess * u1)
    ra0 = maxarad
    ra1 = maxarad
    bq = -h00 - h11
    cq = h00 * h11 - h01 * h10
    disc = bq * bq - wp.float64(4.0) * cq
    uvx = ux
    uvy = uy
    if disc >= wp.float64(0.0):
        sq = wp.sqrt(disc)
        e0 = wp.abs((-bq + sq) * wp.float64(0.5))
        e1 = wp.abs((-bq - sq) * wp.float64(0.5))
        if e0 > wp.float64(FTINY * FTINY) and e1 > wp.float64(FTINY * FTINY):
            slope1 = e0
            if e0 > e1:
                ra0 = float(wp.sqrt(wp.sqrt(wp.float64(4.0) / e0)))
                ra1 = float(wp.sqrt(wp.sqrt(wp.float64(4.0) / e1)))
                slope1 = e1
            else:
                ra0 = float(wp.sqrt(wp.sqrt(wp.float64(4.0) / e1)))
                ra1 = float(wp.sqrt(wp.sqrt(wp.float64(4.0) / e0)))
            if wp.abs(h01) > wp.float64(FTINY):
                s = (slope1 - h00) / h01
                xm = wp.sqrt(wp.float64(1.0) / (wp.float64(1.0) + s * s))
                bb = u0 * xm + u1 * (s * xm)
                aa2 = u0 * (s * xm) - u1 * xm
                uvx = v3f(aa2)
                uvy = v3f(bb)
    pg0 = float(0.0)
    pg1 = float(0.0)
    dg0 = float(0.0)
    dg1 = float(0.0)
    if use_grad != 0:
        pg0 = float(wp.dot(grad, v3d(uvx)))             # tangential position gradient
        pg1 = float(wp.dot(grad, v3d(uvy)))
        dg = ambdirgrad(val, xval, xok, hitv, b, nn, onrm, uvx, uvy, dn, kk)
        dg0 = dg[0]
        dg1 = dg[1]
        # scale and clamp the radii
        if ra0 * wp.abs(pg0) > 1.0:
            ra0 = 1.0 / wp.abs(pg0)
        if ra1 * wp.abs(pg1) > 1.0:
            ra1 = 1.0 / wp.abs(pg1)
        if ra0 > ra1:
            ra0 = ra1
    if ra0 < minarad:
        ra0 = minarad
        if ra1 < minarad:
            ra1 = minarad
    sc = 1.0 / wp.sqrt(wp.abs(wt))
    ra0 = ra0 * sc
    ra1 = ra1 * sc
    if ra1 > 2.0 * ra0:
        ra1 = 2.0 * ra0
    if ra1 > maxarad:
        ra1 = maxarad
        if ra0 > maxarad:
            ra0 = maxarad
    if use_grad != 0:                                   # cap the gradient
        dcap = pg0 * pg0 * ra0 * ra0 + pg1 * pg1 * ra1 * ra1
        if dcap > 1.0:
            dcap = 1.0 / wp.sqrt(dcap)
            pg0 = pg0 * dcap
            pg1 = pg1 * dcap
    if ra0 <= FTINY:
        return
    if not (wp.isfinite(acol) and wp.isfinite(wp.vec4(pg0, pg1, dg0, dg1)) and wp.isfinite(ra1)):
        return                                          # (ambio.c ambvalOK would refuse it in a file)
    slot = wp.atomic_add(count, 0, 1)
    if slot >= capacity:
        return
    store.pos[slot] = q.pos[r]
    store.ndir[slot] = onrm
    store.udir[slot] = uvx
    store.val[slot] = acol / AVGREFL                    # undo the assumed reflectance: the mean radiance
    store.lvl[slot] = level
    store.weight[slot] = wt
    store.rad[slot] = wp.vec2(ra0, ra1)
    store.gpos[slot] = wp.vec2(pg0, pg1)
    store.gdir[slot] = wp.vec2(dg0, dg1)
