"""Where patterns meet the renderer: ``raytexture`` gives a hit's colour factor and normal perturbation
(its patterns multiply, its textures add), ``material_pattern`` the colour factor alone.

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


@wp.struct
class Texture:
    """raytexture's result: the colour factor (r->pcol) and the normal's perturbation (r->pert)."""

    col: wp.vec3
    pert: wp.vec3


@wp.func
def no_texture() -> Texture:
    """Nothing changed: colour factor 1, no perturbation."""
    out = Texture()
    out.col = wp.vec3(1.0)
    out.pert = wp.vec3(0.0)
    return out


_funcs: dict = {}


def make_pattern_funcs(program):
    """(material_pattern, raytexture) for the generated ``program`` (None: no patterns), made once per program:
    ``material_pattern(scene, m, d, n, p, t, rod)`` is a material's colour factor, ``raytexture`` both its
    colour factor and its normal's perturbation in world space (t_func.c: the textures' values through their
    forward transforms), from one pass over its chain."""
    got = _funcs.get(id(program))
    if got is not None and got[0] is program:
        return got[1]
    if program is None:
        @wp.func
        def raytexture(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                       rod: float) -> Texture:
            return no_texture()
    else:
        @wp.func
        def pattern_ray(scene: SceneGPU, r: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                        rod: float) -> PatRay:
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
        def raytexture(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                       rod: float) -> Texture:
            out = no_texture()
            if m < 0:
                return out
            first = scene.mat_pat_start[m]
            for k in range(first, first + scene.mat_pat_count[m]):
                r = scene.pat_chain[k]
                v = program(scene.pat_prog[r], pattern_ray(scene, r, d, n, p, t, rod), scene.pat_args,
                            scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)
                if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                    if scene.pat_texture[r] != 0:
                        out.pert = out.pert + scene.pat_fm[r] * v     # disp . fxp.xfm / fxp.sca
                    else:
                        out.col = wp.cw_mul(out.col, v)
            return out

    @wp.func
    def material_pattern(scene: SceneGPU, m: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                         rod: float) -> wp.vec3:
        return raytexture(scene, m, d, n, p, t, rod).col

    _funcs[id(program)] = (program, (material_pattern, raytexture))
    return material_pattern, raytexture
