"""Ray intersection on the device.

Triangles (the scene's polygons) are a wp.Mesh; the analytic primitives
(sphere, bubble, cone, cup, cylinder, tube, ring) are kept exact and found
through a wp.Bvh of their bounds, as Radiance's rt/o_sphere.c and
rt/o_cone.c intersect them (here in world space: the nearest root beyond
tmin whose point lies between the end planes).  Distant sources are found
by direction (Radiance's sourcehit).

``intersect`` returns the nearest hit past ``tmin`` and before ``tmax`` as
a :class:`Hit`: the object, the distance, the surface normal as Radiance
defines it (the polygon or ring normal; outward for sphere, cone and
cylinder, inward for bubble, cup and tube) and whether the surface is flat
(SP_FLAT).  Whether the ray hit the back is left to the caller.
``make_intersect`` compiles only the primitive kinds a scene has.
"""

from __future__ import annotations

import warp as wp

from .compile import (PRIM_BUBBLE, PRIM_CONE, PRIM_CUP, PRIM_CYLINDER, PRIM_RING, PRIM_SPHERE, PRIM_TUBE,
                      SceneGPU)

FHUGE = 1.0e10


@wp.struct
class Hit:
    hit: int
    t: float
    obj: int        # top-level object (-1 inside an instance), for light sources
    mat: int        # material row, -1 for void
    normal: wp.vec3
    flat: int       # a polygon or ring (SP_FLAT)
    face: int       # triangle index, -1 for an analytic primitive
    u: float        # barycentric weights of the triangle's corners 0 and 1
    v: float
    inst: int       # the placement (instance or mesh) hit, -1 at the top level (with_inst only)


@wp.func
def quadratic_first(a: float, b: float, c: float, tmin: float, which: int) -> float:
    """Root ``which`` (0 smaller, 1 larger) of a t^2 + b t + c, or -1."""
    disc = b * b - 4.0 * a * c
    if disc < 0.0 or a == 0.0:
        return -1.0
    s = wp.sqrt(disc)
    # numerically stable pair of roots
    q = -0.5 * (b + wp.sign(b) * s)
    if b == 0.0:
        q = -0.5 * s
    r0 = q / a
    r1 = r0
    if q != 0.0:
        r1 = c / q
    lo = wp.min(r0, r1)
    hi = wp.max(r0, r1)
    if which == 0:
        return lo
    return hi


@wp.func
def prim_hit(scene: SceneGPU, i: int, t: float, n: wp.vec3, flat: int) -> Hit:
    """The Hit of analytic primitive i at distance t with normal n."""
    out = Hit()
    out.hit = 1
    out.t = t
    out.obj = scene.prim_obj[i]
    out.mat = scene.prim_mat[i]
    out.normal = n
    out.flat = flat
    out.face = -1
    out.inst = -1
    return out


@wp.func
def hit_sphere(scene: SceneGPU, i: int, org: wp.vec3, d: wp.vec3, tmin: float, tmax: float, h: Hit) -> Hit:
    c = scene.prim_p0[i]
    r = scene.prim_r0[i]
    oc = org - c
    b = wp.dot(oc, d)
    cc = wp.dot(oc, oc) - r * r
    disc = b * b - cc
    if disc < 0.0:
        return h
    s = wp.sqrt(disc)
    t = -b - s
    if t <= tmin:
        t = -b + s
    if t <= tmin or t >= h.t:
        return h
    n = wp.normalize(org + d * t - c)
    if scene.prim_type[i] == PRIM_BUBBLE:
        n = -n
    return prim_hit(scene, i, t, n, 0)


@wp.func
def quadratic_first64(a: wp.float64, b: wp.float64, c: wp.float64, which: int) -> wp.float64:
    """Root ``which`` (0 smaller, 1 larger) of a t^2 + b t + c in double precision, or -1."""
    zero = wp.float64(0.0)
    disc = b * b - wp.float64(4.0) * a * c
    if disc < zero or a == zero:
        return wp.float64(-1.0)
    s = wp.sqrt(disc)
    q = wp.float64(-0.5) * (b + wp.sign(b) * s)       # numerically stable pair of roots
    if b == zero:
        q = wp.float64(-0.5) * s
    r0 = q / a
    r1 = r0
    if q != zero:
        r1 = c / q
    if which == 0:
        return wp.min(r0, r1)
    return wp.max(r0, r1)


@wp.func
def hit_conic(scene: SceneGPU, i: int, org: wp.vec3, d: wp.vec3, tmin: float, h: Hit) -> Hit:
    """Cone, cup, cylinder, tube: o_cone for the side surface.  Solved in double precision, as Radiance
    does: a shallow cone (a genrev band a fraction of a millimetre high) is an ill-conditioned quadratic,
    and in float32 rays slip through the seams of stacked bands."""
    kind = scene.prim_type[i]
    ax = wp.vec3d(scene.prim_axis[i])
    al = wp.float64(scene.prim_al[i])
    r0 = wp.float64(scene.prim_r0[i])
    r1 = wp.float64(scene.prim_r1[i])
    dd = wp.vec3d(d)
    oc = wp.vec3d(org) - wp.vec3d(scene.prim_p0[i])
    dz = wp.dot(dd, ax)
    oz = wp.dot(oc, ax)
    dp = dd - ax * dz
    op = oc - ax * oz
    a = wp.dot(dp, dp)
    b = wp.float64(2.0) * wp.dot(dp, op)
    c = wp.dot(op, op) - r0 * r0
    k = wp.float64(0.0)
    cone = int(kind == PRIM_CONE or kind == PRIM_CUP)
    if cone != 0:
        # radius grows linearly with height: rho(z) = r0 + k z
        k = (r1 - r0) / al
        a = a - k * k * dz * dz
        b = b - wp.float64(2.0) * k * dz * (r0 + k * oz)
        c = wp.dot(op, op) - (r0 + k * oz) * (r0 + k * oz)
    for which in range(2):
        t = quadratic_first64(a, b, c, which)
        if t <= wp.float64(tmin):
            continue
        if t >= wp.float64(h.t):
            break
        z = oz + t * dz
        if z < wp.float64(0.0) or z > al:
            continue
        rho = r0 + k * z
        if cone != 0:
            if rho < wp.float64(0.0):
                continue                 # the other nappe
        q = oc + dd * t - ax * z
        n = q / wp.max(rho, wp.float64(1.0e-12))
        if cone != 0:
            sl = wp.sqrt(al * al + (r1 - r0) * (r1 - r0))
            n = (al * n - (r1 - r0) * ax) / sl
        nf = wp.normalize(wp.vec3(float(n[0]), float(n[1]), float(n[2])))
        if kind == PRIM_CUP or kind == PRIM_TUBE:
            nf = -nf
        return prim_hit(scene, i, float(t), nf, 0)
    return h


@wp.func
def hit_ring(scene: SceneGPU, i: int, org: wp.vec3, d: wp.vec3, tmin: float, h: Hit) -> Hit:
    n = scene.prim_axis[i]
    dn = wp.dot(d, n)
    if dn <= 1.0e-6 and dn >= -1.0e-6:
        return h
    t = wp.dot(scene.prim_p0[i] - org, n) / dn
    if t <= tmin or t >= h.t:
        return h
    q = org + d * t - scene.prim_p0[i]
    r2 = wp.dot(q, q)
    if r2 < scene.prim_r0[i] * scene.prim_r0[i] or r2 > scene.prim_r1[i] * scene.prim_r1[i]:
        return h
    return prim_hit(scene, i, t, n, 1)


def make_intersect(has_mesh: bool, prim_kinds: frozenset, with_inst: bool = False):
    has_prims = bool(prim_kinds)
    has_sph = bool(prim_kinds & {"sphere", "bubble"})
    has_conic = bool(prim_kinds & {"cone", "cup", "cylinder", "tube"})
    has_ring = "ring" in prim_kinds

    @wp.func
    def intersect(scene: SceneGPU, org: wp.vec3, d: wp.vec3, tmin: float, tmax: float) -> Hit:
        h = Hit()
        h.hit = 0
        h.t = tmax
        h.obj = -1
        h.mat = -1
        h.flat = 0
        h.face = -1
        h.inst = -1
        if wp.static(has_mesh):
            q = wp.mesh_query_ray(scene.mesh, org + d * tmin, d, tmax - tmin)
            if q.result:
                h.hit = 1
                h.t = q.t + tmin
                h.obj = scene.tri_obj[q.face]
                h.mat = scene.tri_mat[q.face]
                h.normal = wp.normalize(q.normal)
                h.flat = 1
                h.face = q.face
                h.u = q.u
                h.v = q.v
                if wp.static(with_inst):
                    h.inst = scene.tri_inst[q.face]
        if wp.static(has_prims):
            query = wp.bvh_query_ray(scene.prim_bvh, org, d)
            i = int(0)
            # only the boxes the ray enters before the nearest hit so far (the mesh's, or tmax): a box it
            # enters later holds no nearer surface (a margin of 1e-5 for the float32 slab test)
            while wp.bvh_query_next(query, i, h.t * 1.00001 + 1.0e-6):
                kind = scene.prim_type[i]
                if wp.static(with_inst):
                    t_before = h.t                      # to see whether this primitive is the nearest
                if wp.static(has_sph):
                    if kind == PRIM_SPHERE or kind == PRIM_BUBBLE:
                        h = hit_sphere(scene, i, org, d, tmin, tmax, h)
                if wp.static(has_conic):
                    if kind == PRIM_CONE or kind == PRIM_CUP or kind == PRIM_CYLINDER or kind == PRIM_TUBE:
                        h = hit_conic(scene, i, org, d, tmin, h)
                if wp.static(has_ring):
                    if kind == PRIM_RING:
                        h = hit_ring(scene, i, org, d, tmin, h)
                if wp.static(with_inst):
                    if h.t < t_before:
                        h.inst = scene.prim_inst[i]
        return h

    return intersect


@wp.func
def surface_offset(scene: SceneGPU, p: wp.vec3, t: float) -> float:
    """How far a ray leaving a surface at p (reached over distance t) starts off it, along the normal.
    Radiance leaves from the hit point itself and skips the surface it left (double precision); here
    float32's error in p, about 1e-7 of |p| + t, must be cleared: 1e-5 of it, at least half the scene's
    eps and at most its eps_max (frame.ray_offsets: from the scene's bulk and its cube).  An offset tied
    to the cube alone would lift a room's shadow rays by metres under a ground plane of 1e6 m."""
    s = wp.max(wp.max(wp.abs(p[0]), wp.abs(p[1])), wp.abs(p[2])) + wp.abs(t)
    return wp.clamp(1.0e-5 * s, 0.5 * scene.eps, scene.eps_max)


@wp.func
def cone_solid_angle(d: wp.vec3, s: wp.vec3) -> float:
    """2 pi (1 - d.s), the solid angle of the cone about unit s that reaches unit d, as pi |d - s|^2: the
    same in exact arithmetic, but float32's 1 - d.s near 1 resolves only 3.5e-4 rad, 8% of the sun's
    radius (its disc came out jagged and 0.1 pixel off at 384 pixels for 2 degrees); the difference of two
    nearby unit vectors keeps its digits."""
    e = d - s
    return 3.14159265358979 * wp.dot(e, e)


@wp.func
def distant_hit(scene: SceneGPU, d: wp.vec3) -> int:
    """sourcehit: the first distant source whose disc contains direction d, or -1."""
    for i in range(scene.ndsrc):
        if cone_solid_angle(d, scene.dsrc_dir[i]) <= scene.dsrc_ss2[i]:
            return i
    return -1
