"""Ray intersection on the device: the scene's triangles (a wp.Mesh) and its
spheres and bubbles (exact, through a wp.Bvh of their bounds), plus the
distant sources found by direction (Radiance's sourcehit).

``intersect`` returns the nearest hit past ``tmin`` and before ``tmax`` as
a :class:`Hit`: the object, the distance and the surface normal as Radiance
defines it (the polygon normal; outward for spheres, inward for bubbles).
Whether the ray hit the back is left to the caller (rod = -dir . normal).
The kernel factory passes ``has_mesh``/``has_sphere`` so that what a scene
does not use is not compiled.
"""

from __future__ import annotations

import warp as wp

from .compile import SceneGPU

FHUGE = 1.0e10


@wp.struct
class Hit:
    hit: int
    t: float
    obj: int
    normal: wp.vec3
    flat: int       # a polygon (SP_FLAT)


@wp.func
def sphere_t(c: wp.vec3, radius: float, org: wp.vec3, d: wp.vec3, tmin: float) -> float:
    """Nearest root of |org + t d - c| = r beyond tmin, or -1 (rt/o_sphere.c)."""
    oc = org - c
    b = wp.dot(oc, d)
    cc = wp.dot(oc, oc) - radius * radius
    disc = b * b - cc
    if disc < 0.0:
        return -1.0
    s = wp.sqrt(disc)
    t0 = -b - s
    if t0 > tmin:
        return t0
    t1 = -b + s
    if t1 > tmin:
        return t1
    return -1.0


def make_intersect(has_mesh: bool, has_sphere: bool):
    @wp.func
    def intersect(scene: SceneGPU, org: wp.vec3, d: wp.vec3, tmin: float, tmax: float) -> Hit:
        h = Hit()
        h.hit = 0
        h.t = tmax
        h.obj = -1
        if wp.static(has_mesh):
            q = wp.mesh_query_ray(scene.mesh, org + d * tmin, d, tmax - tmin)
            if q.result:
                h.hit = 1
                h.t = q.t + tmin
                h.obj = scene.tri_obj[q.face]
                h.normal = wp.normalize(q.normal)
                h.flat = 1
        if wp.static(has_sphere):
            query = wp.bvh_query_ray(scene.sph_bvh, org, d)
            i = int(0)
            while wp.bvh_query_next(query, i):
                t = sphere_t(scene.sph_center[i], scene.sph_radius[i], org, d, tmin)
                # ties go to the later object, as Radiance's rayreject
                if t > 0.0 and (t < h.t or (t == h.t and scene.sph_obj[i] > h.obj)):
                    h.hit = 1
                    h.t = t
                    h.obj = scene.sph_obj[i]
                    n = wp.normalize(org + d * t - scene.sph_center[i])
                    if scene.sph_inside[i] != 0:
                        n = -n
                    h.normal = n
                    h.flat = 0
        return h

    return intersect


@wp.func
def distant_hit(scene: SceneGPU, d: wp.vec3) -> int:
    """sourcehit: the first distant source whose disc contains direction d, or -1."""
    for i in range(scene.ndsrc):
        if 2.0 * 3.14159265358979 * (1.0 - wp.dot(d, scene.dsrc_dir[i])) <= scene.dsrc_ss2[i]:
            return i
    return -1
