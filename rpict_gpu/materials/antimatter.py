"""Antimatter (rt/m_clip.c): surfaces that cut holes in the materials they
name.  A ray that enters an antimatter volume (hits its surface from the
front) adds those materials to its clip set, one that leaves removes them,
and a ray passes every surface of a material in its set (raytrace.c raycont).
Where a ray leaves the volume while inside a clipped object (it passed into
more of the clipped surfaces than out of them), the antimatter surface is
shaded, facing the ray, as its first argument's material, so the cut shows
that material's face.

A ray's transmitted continuation takes the set as the surface left it, its
shadow, reflected and ambient children the set it arrived with (raytrace.c
rayorigin: RAYREFL rays inherit ``clipset``, others ``newcset``).

Each ray carries its clip set as bits (one per clipped material row, at most
compile.MAXCLIP) and one count of the clipped surfaces it passed into less
those it passed out of; its children inherit both, except the hemisphere
rays made for the ambient cache, which start with none.  (Radiance counts
the passages per antimatter's own set; one count serves all here, which is
the same where the clipped sets do not overlap in space.)"""

from __future__ import annotations

import warp as wp

from ..compile import MAT_CLIP, SceneGPU


@wp.func
def antimatter(scene: SceneGPU, m: int, kind: int, rod: float, clip: int, inside: int) -> wp.vec3i:
    """A hit on material row m (kind ``kind``, rod = -D.N) for a ray with clip set ``clip``:
    (its new clip set, its new count, 1 to shade the hit, 0 to pass it: raytrans)."""
    if (clip & scene.mat_clip[m]) != 0:             # raycont: a clipped surface
        if rod > 0.0:
            return wp.vec3i(clip, inside + 1, 0)
        return wp.vec3i(clip, inside - 1, 0)
    if kind != MAT_CLIP:
        return wp.vec3i(clip, inside, 1)
    mask = scene.mat_clipmask[m]
    c = clip & ~mask
    if rod > 0.0:                                   # entering the clipped region
        c = clip | mask
    if scene.mat_alt[m] >= 0 and inside > 0:
        # shaded as its first material (flipped): its children are shadow, reflected and ambient rays,
        # which rayorigin gives the set as it was before this surface (RAYREFL: ro->clipset)
        return wp.vec3i(clip, inside, 1)
    return wp.vec3i(c, inside, 0)                   # raytrans: the ray goes on with the new set (newcset)


@wp.func
def shadow_antimatter(scene: SceneGPU, m: int, rod: float, clip: int, inside: int) -> wp.vec3i:
    """A shadow ray's hit on material row m: (its new clip set, its new count, 0 to pass it, 1 for what the
    material does to shadow rays, 2 where it meets a cut's face, which is opaque to it)."""
    kind = scene.mat_kind[m]
    a = antimatter(scene, m, kind, rod, clip, inside)
    if a[2] != 0 and kind == MAT_CLIP:
        return wp.vec3i(a[0], a[1], 2)
    return a
