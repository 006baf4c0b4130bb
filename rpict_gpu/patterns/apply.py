"""Where patterns meet the renderer: ``material_pattern`` multiplies a material's colour by its patterns.

rt/func.c ``setfunc``/``chanvalue``: each pattern sees the ray in its own
function space (the inverse of its transform arguments): directions and the
normal by the matrix over its scale, the point by the full transform,
distances times the scale.  A pattern whose value is not finite is skipped,
as p_bfunc skips one whose evaluation set errno.
"""

from __future__ import annotations

import warp as wp

from ..compile import SceneGPU
from .builtins import PatRay


def make_pattern_apply(program):
    """``material_pattern(scene, m, d, n, p, t, rod)`` for the generated ``program`` (None: no patterns)."""
    return make_pattern_funcs(program)[0]


def make_pattern_funcs(program):
    """(material_pattern, material_texture) for the generated ``program``: a material's colour factor, and its
    normal perturbation in world space (t_func.c: the texfuncs' values through their forward transforms)."""
    if program is None:
        @wp.func
        def material_pattern(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                             rod: float) -> wp.vec3:
            return wp.vec3(1.0)

        @wp.func
        def material_texture(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                             rod: float) -> wp.vec3:
            return wp.vec3(0.0)

        return material_pattern, material_texture

    @wp.func
    def pattern_ray(scene: SceneGPU, r: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float, rod: float) -> PatRay:
        M = scene.pat_m[r]
        s = scene.pat_sca[r]
        pr = PatRay()
        pr.d = (M * d) / s
        pr.n = (M * n) / s
        pr.p = M * p + scene.pat_t[r]
        pr.t = t * s
        pr.ts = t * s
        pr.rod = wp.clamp(rod, -1.0, 1.0)
        pr.sca = s
        pr.org = scene.pat_t[r]
        pr.i = wp.vec3(M[0, 0], M[1, 0], M[2, 0]) / s     # xfm[0] / sca: the first row of xfm
        pr.j = wp.vec3(M[0, 1], M[1, 1], M[2, 1]) / s
        pr.k = wp.vec3(M[0, 2], M[1, 2], M[2, 2]) / s
        pr.uv = wp.vec2(0.0)
        pr.data = scene.pat_data[r]
        return pr

    @wp.func
    def material_pattern(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                         rod: float) -> wp.vec3:
        c = wp.vec3(1.0)
        if m < 0:
            return c
        first = scene.mat_pat_start[m]
        for k in range(first, first + scene.mat_pat_count[m]):
            r = scene.pat_chain[k]
            if scene.pat_texture[r] == 0:
                v = program(scene.pat_prog[r], pattern_ray(scene, r, d, n, p, t, rod), scene.pat_args,
                            scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)
                if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                    c = wp.cw_mul(c, v)
        return c

    @wp.func
    def material_texture(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                         rod: float) -> wp.vec3:
        pert = wp.vec3(0.0)
        if m < 0:
            return pert
        first = scene.mat_pat_start[m]
        for k in range(first, first + scene.mat_pat_count[m]):
            r = scene.pat_chain[k]
            if scene.pat_texture[r] != 0:
                v = program(scene.pat_prog[r], pattern_ray(scene, r, d, n, p, t, rod), scene.pat_args,
                            scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)
                if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                    pert = pert + scene.pat_fm[r] * v      # disp . fxp.xfm / fxp.sca
        return pert

    return material_pattern, material_texture
