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
from .text import text_value


@wp.struct
class Texture:
    """raytexture's result: the colour factor (r->pcol) and the normal's perturbation (r->pert)."""

    col: wp.vec3
    pert: wp.vec3


@wp.struct
class FuncHit:
    """A hit as a material's directional function sees it (m_brdf.c setbrdfunc): the function's pattern row
    (-1: the material has none) and the ray in its function space; ``dir_function`` adds the light source."""

    row: int
    pr: PatRay


@wp.func
def no_func_hit() -> FuncHit:
    fh = FuncHit()
    fh.row = -1
    return fh


@wp.func
def no_texture() -> Texture:
    """Nothing changed: colour factor 1, no perturbation."""
    out = Texture()
    out.col = wp.vec3(1.0)
    out.pert = wp.vec3(0.0)
    return out


_funcs: dict = {}


def make_pattern_funcs(program, mix: bool = False, placed: bool = False, text: bool = False):
    """(material_pattern, raytexture) for the generated ``program`` (None: no patterns), made once per program
    (``mix``: the scene has mixtures, whose rows are followed by their foreground's and background's;
    ``placed``: patterns inside instances and meshes, seen in their placement's coordinates, ``inst``;
    ``text``: text patterns, whose rows name a pattern of patterns.text rather than a program):
    ``material_pattern(scene, m, inst, d, n, p, t, rod)`` is a material's colour factor, ``raytexture`` both its
    colour factor and its normal's perturbation in world space (t_func.c: the textures' values through their
    forward transforms), from one pass over its chain."""
    got = _funcs.get((id(program), mix, placed, text))
    if got is not None and got[0] is program:
        return got[1]
    if program is None:
        @wp.func
        def raytexture(scene: SceneGPU, m: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                       t: float, rod: float) -> Texture:
            return no_texture()

        @wp.func
        def orientation(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                        t: float, rod: float) -> wp.vec3:
            return wp.vec3(0.0)

        @wp.func
        def brtd_value(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                       t: float, rod: float, pnorm: wp.vec3, pdot: float, mcol: wp.vec3) -> wp.vec3:
            return wp.vec3(0.0)

        @wp.func
        def mix_coefficient(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                            t: float, rod: float) -> float:
            return 1.0

        @wp.func
        def func_hit(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                     t: float, rod: float, pnorm: wp.vec3, pdot: float, mcol: wp.vec3) -> FuncHit:
            return no_func_hit()

        @wp.func
        def dir_function(scene: SceneGPU, fh: FuncHit, ldir: wp.vec3, omega: float) -> wp.vec3:
            return wp.vec3(0.0)

        @wp.func
        def redirect(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                     rod: float, ldir: wp.vec3) -> wp.vec4:
            return wp.vec4(0.0)
    else:
        @wp.func
        def pattern_ray(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                        t: float, rod: float) -> PatRay:
            M = scene.pat_m[r]
            s = scene.pat_sca[r]
            T = scene.pat_t[r]
            if wp.static(placed):
                if inst >= 0:                   # setfunc: the placement's world-to-object transform first
                    T = M * scene.inst_t[inst] + scene.pat_t0[r]
                    M = M * scene.inst_m[inst]
                    s = s * scene.inst_sca[inst]
            pr = PatRay()
            pr.d = (M * d) / s
            pr.n = (M * n) / s
            pr.p = M * p + T
            pr.t = t * s
            pr.ts = t * s
            pr.rod = wp.clamp(rod, -1.0, 1.0)
            pr.sca = s
            pr.org = T
            pr.i = wp.vec3(M[0, 0], M[1, 0], M[2, 0]) / s     # xfm[0] / sca: the first row of xfm
            pr.j = wp.vec3(M[0, 1], M[1, 1], M[2, 1]) / s
            pr.k = wp.vec3(M[0, 2], M[1, 2], M[2, 2]) / s
            pr.uv = uv
            pr.pn = pr.n
            pr.pdot = pr.rod
            pr.mcol = wp.vec3(1.0)
            pr.data = scene.pat_data[r]
            return pr

        @wp.func
        def row_value(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                      t: float, rod: float) -> wp.vec3:
            """Row r's program evaluated for this ray, in its function space (a text pattern's value)."""
            if wp.static(text):
                k = scene.pat_text[r]
                if k >= 0:
                    return text_value(scene.text, k, pattern_ray(scene, r, inst, uv, d, n, p, t, rod).p,
                                      scene.pat_args, scene.pat_arg0[r])
            return program(scene.pat_prog[r], pattern_ray(scene, r, inst, uv, d, n, p, t, rod), scene.pat_args,
                           scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)

        @wp.func
        def orientation(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                        t: float, rod: float) -> wp.vec3:
            """An anisotropic material's orientation vector (aniso.c getacoords): row r's three values through
            its forward transform (fxp alone: unlike a texture's, not back through an instance's)."""
            return scene.pat_fm[r] * row_value(scene, r, inst, uv, d, n, p, t, rod)

        @wp.func
        def brtd_value(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                       t: float, rod: float, pnorm: wp.vec3, pdot: float, mcol: wp.vec3) -> wp.vec3:
            """BRTDfunc's reflection (row r) or transmission (the row after) for this ray (m_brdf.c, with
            setbrdfunc's NxP, RdotP and CrP from ``pnorm``, ``pdot`` and ``mcol``); 0 where not finite (rpict:
            a "compute error" warning, no ray)."""
            pr = pattern_ray(scene, r, inst, uv, d, n, p, t, rod)
            pr.pn = pr.i * pnorm[0] + pr.j * pnorm[1] + pr.k * pnorm[2]      # in function space, as N (M v / sca)
            pr.pdot = wp.clamp(pdot, -1.0, 1.0)
            pr.mcol = mcol
            v = program(scene.pat_prog[r], pr, scene.pat_args, scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)
            if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                return v
            return wp.vec3(0.0)

        @wp.func
        def func_hit(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                     t: float, rod: float, pnorm: wp.vec3, pdot: float, mcol: wp.vec3) -> FuncHit:
            """The hit as directional function row r sees it: the ray (N and Rdot from ``n`` and ``rod``), with
            setbrdfunc's NxP, RdotP and CrP from ``pnorm``, ``pdot`` and ``mcol``."""
            fh = FuncHit()
            fh.row = r
            fh.pr = pattern_ray(scene, r, inst, uv, d, n, p, t, rod)
            fh.pr.pn = fh.pr.i * pnorm[0] + fh.pr.j * pnorm[1] + fh.pr.k * pnorm[2]
            fh.pr.pdot = wp.clamp(pdot, -1.0, 1.0)
            fh.pr.mcol = mcol
            return fh

        @wp.func
        def dir_function(scene: SceneGPU, fh: FuncHit, ldir: wp.vec3, omega: float) -> wp.vec3:
            """m_brdf.c dirbrdf: the directional function(s) of a light source in direction ``ldir`` (world
            space) of solid angle ``omega``; 0 where not finite (rpict: a "compute error" warning)."""
            pr = fh.pr
            pr.l = pr.i * ldir[0] + pr.j * ldir[1] + pr.k * ldir[2]     # ldir . xfm / sca
            pr.omega = omega
            r = fh.row
            v = program(scene.pat_prog[r], pr, scene.pat_args, scene.pat_arg0[r], scene.pat_nargs[r], scene.pdat)
            if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                return v
            return wp.vec3(0.0)

        @wp.func
        def redirect(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                     rod: float, ldir: wp.vec3) -> wp.vec4:
            """m_direct.c redirect: a prism's coefficient (row r) and the direction (row r + 1, through its forward
            transform and an instance's, not normalized) of its redirection of this ray, with DxA DyA DzA the
            direction ``ldir`` (world space) to the source a shadow ray is relayed toward (0 for other rays);
            all 0 where not finite (no ray; rpict also warns of a "compute error", as the renderer does only for a
            zero direction).  One program call (a loop).  (Also a BSDF proxy's thickness, row r, before its up
            vector.)"""
            pr = pattern_ray(scene, r, inst, uv, d, n, p, t, rod)
            pr.l = pr.i * ldir[0] + pr.j * ldir[1] + pr.k * ldir[2]     # nsdir . xfm / sca
            coef = float(0.0)
            w = wp.vec3(0.0)
            for k in range(2):
                v = program(scene.pat_prog[r + k], pr, scene.pat_args, scene.pat_arg0[r + k],
                            scene.pat_nargs[r + k], scene.pdat)
                if k == 0:
                    coef = v[0]
                else:
                    w = v
            w = scene.pat_fm[r + 1] * w                                 # . fxp->xfm
            if wp.static(placed):
                if inst >= 0:                                           # then . rox->f.xfm
                    w = wp.transpose(scene.inst_m[inst]) * w
            if wp.isfinite(coef) and wp.isfinite(w[0]) and wp.isfinite(w[1]) and wp.isfinite(w[2]):
                return wp.vec4(coef, w[0], w[1], w[2])
            return wp.vec4(0.0)

        @wp.func
        def mix_coefficient(scene: SceneGPU, r: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                            t: float, rod: float) -> float:
            """A mixture's coefficient (row r) for this ray, bounded to [0, 1] as raymixture does; 0 (the
            background) where it is not finite."""
            v = row_value(scene, r, inst, uv, d, n, p, t, rod)
            if wp.isfinite(v[0]):
                return wp.clamp(v[0], 0.0, 1.0)
            return 0.0

        @wp.func
        def apply_row(scene: SceneGPU, r: int, out: Texture, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3,
                      p: wp.vec3, t: float, rod: float) -> Texture:
            """One pattern or texture row applied to ``out`` (skipped where its value is not finite)."""
            v = row_value(scene, r, inst, uv, d, n, p, t, rod)
            res = Texture()
            res.col = out.col
            res.pert = out.pert
            if wp.isfinite(v[0]) and wp.isfinite(v[1]) and wp.isfinite(v[2]):
                if scene.pat_texture[r] == 1:
                    w = scene.pat_fm[r] * v                       # disp . fxp.xfm / fxp.sca
                    if wp.static(placed):
                        if inst >= 0:                             # then . rox->f.xfm / rox->f.sca
                            w = wp.transpose(scene.inst_m[inst]) * w / scene.inst_sca[inst]
                    res.pert = out.pert + w
                else:
                    res.col = wp.cw_mul(out.col, v)
            return res

        @wp.func
        def raytexture(scene: SceneGPU, m: int, inst: int, uv: wp.vec2, d: wp.vec3, n: wp.vec3, p: wp.vec3,
                       t: float, rod: float) -> Texture:
            out = no_texture()
            if m < 0:
                return out
            k = int(scene.mat_pat_start[m])
            end = k + scene.mat_pat_count[m]
            while k < end:
                r = scene.pat_chain[k]
                k += 1
                if wp.static(mix):
                    if scene.pat_texture[r] == 2:
                        nf = scene.pat_nfore[r]
                        nb = scene.pat_nback[r]
                        # raymixture: the foreground's and background's colour factors and perturbations mixed
                        # by the coefficient, bounded to [0, 1] (mx_func: skipped on a compute error)
                        v = row_value(scene, r, inst, uv, d, n, p, t, rod)
                        if wp.isfinite(v[0]):
                            c = wp.clamp(v[0], 0.0, 1.0)
                            fore = no_texture()
                            back = no_texture()
                            for j in range(k, k + nf + nb):     # one loop over both sides' rows (one call
                                cur = back                      # of apply_row: the programs compiled once)
                                if j < k + nf:
                                    cur = fore
                                cur = apply_row(scene, scene.pat_chain[j], cur, inst, uv, d, n, p, t, rod)
                                if j < k + nf:
                                    fore = cur
                                else:
                                    back = cur
                            out.col = wp.cw_mul(out.col, c * fore.col + (1.0 - c) * back.col)
                            out.pert = out.pert + c * fore.pert + (1.0 - c) * back.pert
                        k += nf + nb
                        continue
                out = apply_row(scene, r, out, inst, uv, d, n, p, t, rod)
            return out

    @wp.func
    def material_pattern(scene: SceneGPU, m: int, inst: int, d: wp.vec3, n: wp.vec3, p: wp.vec3, t: float,
                         rod: float) -> wp.vec3:
        return raytexture(scene, m, inst, wp.vec2(0.0), d, n, p, t, rod).col

    _funcs[(id(program), mix, placed, text)] = (program, (material_pattern, raytexture), orientation, brtd_value,
                                                mix_coefficient, (func_hit, dir_function), redirect)
    return material_pattern, raytexture


def make_orientation_func(program, mix: bool = False, placed: bool = False, text: bool = False):
    """``orientation(scene, r, inst, uv, d, n, p, t, rod)``: the orientation vector of plastic2, metal2 and
    trans2, from their pattern row r (patterns.table.ORIENTATION), for the same program as make_pattern_funcs."""
    make_pattern_funcs(program, mix, placed, text)
    return _funcs[(id(program), mix, placed, text)][2]


def make_mix_func(program, mix: bool = False, placed: bool = False, text: bool = False):
    """``mix_coefficient(scene, r, inst, uv, d, n, p, t, rod)``: a mixture of materials' coefficient from its
    pattern row r, for the same program as make_pattern_funcs."""
    make_pattern_funcs(program, mix, placed, text)
    return _funcs[(id(program), mix, placed, text)][4]


def make_brtd_func(program, mix: bool = False, placed: bool = False, text: bool = False):
    """``brtd_value(scene, r, inst, uv, d, n, p, t, rod, pnorm, pdot, mcol)``: BRTDfunc's specular reflection
    or transmission from its pattern rows (patterns.table.BRTD_REFLECTION, BRTD_TRANSMISSION)."""
    make_pattern_funcs(program, mix, placed, text)
    return _funcs[(id(program), mix, placed, text)][3]


def make_dirfunc_funcs(program, mix: bool = False, placed: bool = False, text: bool = False):
    """(``func_hit(scene, r, inst, uv, d, n, p, t, rod, pnorm, pdot, mcol)``, ``dir_function(scene, fh, ldir,
    omega)``): a material's directional function of the light source (BRTDfunc's, plasfunc's and the others' of
    m_brdf.c, patterns.table.BRTD_DIRECTIONAL, BRDF_FUNC, BRDF_DATA), set up once per hit, then per source
    sample, for the same program as make_pattern_funcs."""
    make_pattern_funcs(program, mix, placed, text)
    return _funcs[(id(program), mix, placed, text)][5]


def make_redirect_func(program, mix: bool = False, placed: bool = False, text: bool = False):
    """``redirect(scene, r, inst, uv, d, n, p, t, rod, ldir)``: a prism's redirection of a ray, (coefficient,
    direction), from its pattern rows r and r + 1 (patterns.table.PRISM1, PRISM2; a BSDF's thickness and up
    vector the same way), for the same program as make_pattern_funcs."""
    make_pattern_funcs(program, mix, placed, text)
    return _funcs[(id(program), mix, placed, text)][6]
