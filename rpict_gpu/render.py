"""The render kernel: one thread per pixel, Radiance's ray tree for -ab 0.

At -ab 0 the materials here (plastic, metal, light, glow, void) spawn at
most one child per ray: a mirror ray at a pure specular surface, or one
rough-specular sample (gaussamp).  So Radiance's recursive ray tree is, for
these materials, a single path, followed here by a loop carrying the path's
coefficient (``rcoef`` products), its weight (``rweight``, for -lw and the
source partitioning) and its level (``rlvl``, for -lr).  Branching
materials (trans, glass, dielectric) will need an explicit stack.

``make_kernel(features)`` builds the kernel for a scene's feature set: a
scene without spheres never compiles sphere intersection (``wp.static``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import warp as wp

from .camera import ViewGPU, jitteraperture, viewray
from .compile import (MAT_DIELECTRIC, MAT_GLASS, MAT_GLOW, MAT_ILLUM, MAT_LIGHT, MAT_METAL, MAT_SPOT,
                      MAT_TRANS, SceneGPU)
from .direct import make_direct
from .materials.dielectric import dielectric_split, extinction
from .materials.glass import glass_coefs
from .materials.normal import gaussamp_dir, gaussamp_trans, normal_setup, raynormal
from .trace import FHUGE, distant_hit, make_intersect

FTINY = 1.0e-6
PI = 3.14159265358979323846


stack8x3 = wp.types.matrix(shape=(8, 3), dtype=float)   # pending rays: 8 at most
stack8 = wp.types.vector(length=8, dtype=float)


@wp.struct
class PathResult:
    color: wp.vec3
    depth: float
    nrays: int


@wp.struct
class OptsGPU:
    ds: float       # -ds
    dj: float       # -dj
    dv: int         # -dv
    bv: int         # -bv
    st: float       # -st
    ss: float       # -ss
    lr: int         # -lr
    lw: float       # -lw
    av: wp.vec3     # -av
    pj: float       # -pj
    irrad: int      # -i
    pd: float       # -pd
    seed: int


_kernels: dict = {}


def _intersect_for(features: frozenset):
    prim_kinds = frozenset(features & {"sphere", "bubble", "cone", "cup", "cylinder", "tube", "ring"})
    return make_intersect("mesh" in features, prim_kinds)


def make_source_ray_kernel(features: frozenset):
    """The kernel srcdraw's shadow rays use, for the same feature set."""
    key = ("srcdraw", features)
    if key not in _kernels:
        from .srcdraw import make_shadow_kernel
        from .direct import make_transmit
        _kernels[key] = make_shadow_kernel(_intersect_for(features), "distant" in features,
                                           make_transmit("glass" in features))
    return _kernels[key]


def make_kernel(features: frozenset):
    """The render kernel compiled for ``features`` (cached per feature set)."""
    key = features
    if key in _kernels:
        return _kernels[key]

    has_distant = "distant" in features
    has_sources = "sources" in features
    has_metal = "metal" in features
    has_light = "light" in features or "glow" in features or "spotlight" in features
    has_smooth = "smooth_normals" in features
    has_illum = "illum" in features
    has_glass = "glass" in features
    has_trans = "trans" in features
    has_dielectric = "dielectric" in features
    intersect = _intersect_for(features)
    direct = make_direct(intersect, has_distant, has_glass, has_dielectric)

    @wp.func
    def light_value(scene: SceneGPU, m: int, rod: float, rot: float, spec_desc: int, dv: int,
                    d: wp.vec3) -> wp.vec3:
        """m_light for a ray that hit an emitting surface."""
        kind = scene.mat_kind[m]
        distant_glow = int(kind == MAT_GLOW and scene.mat_maxrad[m] >= -FTINY and rot > scene.mat_maxrad[m])
        if spec_desc != 0 and distant_glow == 0:
            return wp.vec3(0.0)              # badcomponent
        if dv == 0 and distant_glow == 0:
            return wp.vec3(0.0)              # srcignore (-dv-)
        if rod < 0.0:
            return wp.vec3(0.0)              # back side is black
        if kind == MAT_SPOT:                 # black outside the cone (spotout)
            sp = scene.mat_spot[m]
            if sp[3] < 2.0 * PI * (1.0 + wp.dot(wp.vec3(sp[0], sp[1], sp[2]), d)):
                return wp.vec3(0.0)
        return scene.mat_color[m]

    @wp.func
    def trace_path(scene: SceneGPU, opts: OptsGPU, org0: wp.vec3, dir0: wp.vec3, rmax: float,
                   tid: int) -> PathResult:
        """Radiance's value of one primary ray, its first hit distance and
        the number of rays it traced."""
        org = org0
        d = dir0
        coef = wp.vec3(1.0)
        rweight = float(1.0)
        rlvl = int(0)
        spec_desc = int(0)         # crtype has SPECULAR (rough specular ancestor)
        color = wp.vec3(0.0)
        nrays = int(0)
        # -z: raydistance of the primary ray.  Radiance 6 adds a flat
        # mirror's reflected distance (rmt) only for ambient rays, so for a
        # primary ray it is the distance to the first surface that shades it,
        # through any void (raytrans) surfaces before it
        depth = float(-1.0)
        tacc = float(0.0)
        tmax = FHUGE
        limited = int(rmax > 0.0)          # -va: distant sources are beyond it
        if limited != 0:
            tmax = rmax
        # rays still to trace (glass spawns two): an explicit stack
        st_org = stack8x3()
        st_dir = stack8x3()
        st_coef = stack8x3()
        st_w = stack8()
        st_lvl = stack8()
        st_spec = stack8()
        st_cext = stack8x3()
        cext = wp.vec3(0.0)                     # the medium's extinction along this ray
        sp = int(0)
        end_path = int(0)
        for step in range(512):
            if end_path != 0:
                if sp == 0:
                    break
                sp = sp - 1                     # the next pending ray
                org = wp.vec3(st_org[sp, 0], st_org[sp, 1], st_org[sp, 2])
                d = wp.vec3(st_dir[sp, 0], st_dir[sp, 1], st_dir[sp, 2])
                coef = wp.vec3(st_coef[sp, 0], st_coef[sp, 1], st_coef[sp, 2])
                rweight = st_w[sp]
                rlvl = int(st_lvl[sp])
                spec_desc = int(st_spec[sp])
                cext = wp.vec3(st_cext[sp, 0], st_cext[sp, 1], st_cext[sp, 2])
                tmax = FHUGE
                limited = 0
                end_path = 0
            h = intersect(scene, org, d, scene.eps, tmax)
            nrays = nrays + 1
            if wp.static(has_dielectric):
                if wp.max(cext) > 0.0:                  # rayparticipate: absorption on the way
                    if h.hit == 0:
                        end_path = 1
                        continue
                    coef = wp.cw_mul(coef, wp.vec3(wp.exp(-cext[0] * h.t), wp.exp(-cext[1] * h.t),
                                                   wp.exp(-cext[2] * h.t)))
            if h.hit == 0:
                if wp.static(has_distant):
                    i = distant_hit(scene, d)
                    if i >= 0 and limited == 0:
                        m = scene.dsrc_mat[i]
                        if m >= 0:
                            km = scene.mat_kind[m]
                            if km == MAT_LIGHT or km == MAT_GLOW or km == MAT_SPOT:
                                color = color + wp.cw_mul(coef, light_value(scene, m, 1.0, FHUGE,
                                                                            spec_desc, opts.dv, d))
                if depth < 0.0:
                    depth = FHUGE
                end_path = 1
                continue
            p = org + d * h.t
            m = h.mat
            rod = -wp.dot(d, h.normal)
            if m < 0:                                   # void: raytrans
                org = p
                tmax = tmax - h.t
                tacc = tacc + h.t
                continue
            first = int(depth < 0.0)
            if first != 0:
                depth = tacc + h.t
            kind = scene.mat_kind[m]
            if wp.static(has_illum):
                if kind == MAT_ILLUM:
                    if spec_desc != 0 and rod > 0.0:
                        end_path = 1                           # badcomponent: black
                        continue
                    m = scene.mat_alt[m]                # passillum: its alternate material,
                    if m < 0:                           # or raytrans
                        org = p
                        tmax = tmax - h.t
                        if first != 0:
                            tacc = depth
                            depth = -1.0
                        continue
                    kind = scene.mat_kind[m]
            if opts.irrad != 0 and rlvl == 0 and (kind == MAT_GLASS or kind == MAT_TRANS):
                org = p                                 # -i: raytirrad passes transparent materials
                tmax = tmax - h.t
                if first != 0:
                    tacc = depth
                    depth = -1.0
                continue
            if wp.static(has_light):
                if kind == MAT_LIGHT or kind == MAT_GLOW or kind == MAT_SPOT:
                    if rod < 0.0 and opts.bv == 0:      # m_light: raytrans from behind
                        org = p
                        tmax = tmax - h.t
                        if first != 0:
                            tacc = depth
                            depth = -1.0
                        continue
                    color = color + wp.cw_mul(coef, light_value(scene, m, rod, h.t, spec_desc, opts.dv, d))
                    end_path = 1
                    continue
            if wp.static(has_dielectric):
                if kind == MAT_DIELECTRIC:              # m_dielectric
                    dsp = dielectric_split(h.normal, d, scene.mat_spec[m])
                    rw_r = rweight * wp.min(1.0, dsp.refl)
                    if sp < 8 and rw_r >= opts.lw and (opts.lr <= 0 or rlvl + 1 <= opts.lr) \
                            and (opts.lr >= 0 or rlvl + 1 <= -opts.lr):
                        o2 = p + dsp.dnorm * (scene.eps * 10.0)
                        c2 = coef * dsp.refl
                        for j in range(3):
                            st_org[sp, j] = o2[j]
                            st_dir[sp, j] = dsp.rdir[j]
                            st_coef[sp, j] = c2[j]
                            st_cext[sp, j] = cext[j]
                        st_w[sp] = rw_r
                        st_lvl[sp] = float(rlvl + 1)
                        st_spec[sp] = float(spec_desc)
                        sp = sp + 1
                    rw_t = rweight * wp.min(1.0, dsp.trans)
                    if dsp.trans <= 0.0 or rw_t < opts.lw:  # total internal reflection
                        end_path = 1
                        continue
                    coef = coef * dsp.trans               # REFRACTED: the same level
                    rweight = rw_t
                    if dsp.entering != 0:
                        cext = extinction(scene.mat_color[m])
                    else:
                        cext = wp.vec3(0.0)
                    org = p - dsp.dnorm * (scene.eps * 10.0)
                    d = dsp.tdir
                    tmax = FHUGE
                    limited = 0
                    if first != 0:
                        depth = -1.0                      # depth: the first opaque surface (approximate)
                        tacc = tacc + h.t
                    continue
            if wp.static(has_glass):
                if kind == MAT_GLASS:                   # m_glass
                    gn = h.normal
                    if rod <= 0.0 and opts.bv == 0:
                        org = p                         # raytrans
                        tmax = tmax - h.t
                        if first != 0:
                            tacc = depth
                            depth = -1.0
                        continue
                    if rod < 0.0:
                        gn = -gn
                        rod = -rod
                    gc = glass_coefs(scene.mat_color[m], scene.mat_spec[m], rod)
                    # the reflected ray waits on the stack (REFLECTED: one more level)
                    rw_r = rweight * wp.min(1.0, wp.max(gc.refl))
                    if sp < 8 and rw_r >= opts.lw and (opts.lr <= 0 or rlvl + 1 <= opts.lr) \
                            and (opts.lr >= 0 or rlvl + 1 <= -opts.lr):
                        o2 = p + gn * (scene.eps * 10.0)
                        d2 = wp.normalize(d + gn * (2.0 * rod))
                        c2 = wp.cw_mul(coef, gc.refl)
                        for j in range(3):
                            st_org[sp, j] = o2[j]
                            st_dir[sp, j] = d2[j]
                            st_coef[sp, j] = c2[j]
                            st_cext[sp, j] = cext[j]
                        st_w[sp] = rw_r
                        st_lvl[sp] = float(rlvl + 1)
                        st_spec[sp] = float(spec_desc)
                        sp = sp + 1
                    # the transmitted ray goes on, unrefracted (TRANS: same level)
                    rw_t = rweight * wp.min(1.0, wp.max(gc.trans))
                    if wp.max(gc.trans) <= 0.0 or rw_t < opts.lw:
                        end_path = 1
                        continue
                    coef = wp.cw_mul(coef, gc.trans)
                    rweight = rw_t
                    org = p - gn * (scene.eps * 10.0)
                    tmax = FHUGE
                    limited = 0
                    if first != 0:                      # depth: through the pane
                        tacc = depth
                        depth = -1.0
                    continue
            # plastic or metal (m_normal)
            pn = h.normal
            flipped = int(0)
            if rod < 0.0:
                if opts.bv == 0:                        # raytrans
                    org = p
                    tmax = tmax - h.t
                    if first != 0:
                        tacc = depth
                        depth = -1.0
                    continue
                pn = -pn                                # flipsurface
                rod = -rod
                flipped = 1
            tmax = FHUGE
            limited = 0
            # secondary rays leave from just off the surface, on the side the
            # ray came from (float32 cannot repeat Radiance's double hit tests)
            p = p + pn * (scene.eps * 10.0)
            is_metal = int(0)
            if wp.static(has_metal):
                is_metal = int(kind == MAT_METAL)
            mcolor = scene.mat_color[m]
            spec = scene.mat_spec[m]
            rough = scene.mat_rough[m]
            if opts.irrad != 0 and rlvl == 0:
                # -i (raytrace.c raytirrad): a primary ray's material becomes
                # Lamb, plastic (pi, pi, pi) without specular, so the value is
                # the irradiance
                mcolor = wp.vec3(PI)
                spec = 0.0
                rough = 0.0
                is_metal = 0
            snorm = pn                                  # the shading normal, pnorm
            sdot = rod
            hastexture = int(0)
            if wp.static(has_smooth):
                if h.face >= 0 and wp.length_sq(scene.tri_n0[h.face]) > 0.0:
                    # o_mesh: the corner normals interpolated, as a perturbation
                    ni = wp.normalize(h.u * scene.tri_n0[h.face] + h.v * scene.tri_n1[h.face]
                                      + (1.0 - h.u - h.v) * scene.tri_n2[h.face])
                    pert = ni - h.normal
                    if flipped != 0:
                        pert = -pert                    # flipsurface
                    if wp.length_sq(pert) > FTINY * FTINY:
                        rn = raynormal(pn, pert, d, rod)
                        snorm = wp.vec3(rn[0], rn[1], rn[2])
                        sdot = rn[3]
                        hastexture = 1
            a6 = float(0.0)
            a7 = float(0.0)
            if wp.static(has_trans):
                if kind == MAT_TRANS:
                    a6 = scene.mat_trans[m]
                    a7 = scene.mat_tspec[m]
            nd = normal_setup(is_metal, mcolor, spec, rough, snorm, sdot, d, h.flat, opts.st, a6, a7, pn)
            if hastexture != 0 and nd.refl != 0:
                if wp.dot(nd.vrefl, pn) <= FTINY:       # mirror would penetrate
                    nd.vrefl = wp.normalize(d + pn * (2.0 * rod))
            # ambient (-ab 0: the constant -av), multambient
            if nd.rdiff > FTINY:
                ac = nd.mcolor * nd.rdiff
                if nd.rblt != 0:
                    ac = ac + nd.scolor
                color = color + wp.cw_mul(coef, wp.cw_mul(ac, opts.av))
            if wp.static(has_trans):
                if nd.tdiff > FTINY:                    # ambient from the other side
                    at = nd.mcolor * nd.tdiff
                    if nd.tblt != 0:
                        at = nd.mcolor * nd.trans
                    color = color + wp.cw_mul(coef, wp.cw_mul(at, opts.av))
            if wp.static(has_sources):
                if not (nd.pure != 0 and nd.rdiff <= FTINY and nd.tdiff <= FTINY):
                    dres = direct(scene, nd, p, d, rweight, opts.ds, opts.dj, opts.seed + 31 * step, tid,
                                  opts.bv)
                    color = color + wp.cw_mul(coef, wp.vec3(dres[0], dres[1], dres[2]))
                    nrays = nrays + int(dres[3])
            # the one child ray
            child = wp.vec3(0.0)
            if nd.refl != 0 and nd.pure != 0:
                child = nd.vrefl
            elif nd.refl != 0 and nd.rblt == 0:
                rng = wp.rand_init(opts.seed + 977 * step + 5, tid)
                for trial in range(10):
                    child = gaussamp_dir(nd, d, pn, wp.randf(rng), wp.randf(rng), opts.ss)
                    if wp.length_sq(child) > 0.0:
                        break
                spec_desc = 1
            ccoef = nd.scolor
            cinc = int(1)                               # REFLECTED, SPECULAR count toward -lr
            corg = p
            if wp.static(has_trans):
                # trans: the transmitted ray, pure (TRANS) or one sample (SPECULAR)
                tchild = wp.vec3(0.0)
                tinc = int(0)
                if nd.tran != 0 and nd.tblt == 0:
                    if nd.pure != 0:
                        tchild = nd.prdir
                    else:
                        rngt = wp.rand_init(opts.seed + 1499 * step + 7, tid)
                        for trial in range(10):
                            tchild = gaussamp_trans(nd, pn, wp.randf(rngt), wp.randf(rngt), opts.ss)
                            if wp.length_sq(tchild) > 0.0:
                                break
                        tinc = 1
                tcoef = nd.mcolor * nd.tspec
                torg = p - pn * (scene.eps * 20.0)
                if wp.length_sq(tchild) > 0.0:
                    if wp.length_sq(child) == 0.0:      # the only child
                        child = tchild
                        ccoef = tcoef
                        cinc = tinc
                        corg = torg
                        if tinc != 0:
                            spec_desc = 1
                    else:                               # both: the transmitted one waits
                        tw = rweight * wp.min(1.0, wp.max(tcoef))
                        if sp < 8 and tw >= opts.lw and (opts.lr <= 0 or rlvl + tinc <= opts.lr):
                            c2 = wp.cw_mul(coef, tcoef)
                            for j in range(3):
                                st_org[sp, j] = torg[j]
                                st_dir[sp, j] = tchild[j]
                                st_coef[sp, j] = c2[j]
                                st_cext[sp, j] = cext[j]
                            st_w[sp] = tw
                            st_lvl[sp] = float(rlvl + tinc)
                            st_spec[sp] = float(wp.max(spec_desc, tinc))
                            sp = sp + 1
            if wp.length_sq(child) == 0.0:
                end_path = 1
                continue
            # rayorigin: weight, level, -lr, -lw and Russian roulette
            rw = wp.min(1.0, wp.max(ccoef))
            coef = wp.cw_mul(coef, ccoef)
            rweight = rweight * rw
            rlvl = rlvl + cinc
            if opts.lr > 0:
                if rweight < opts.lw or rlvl > opts.lr:
                    end_path = 1
                    continue
            else:
                if opts.lr < 0 and rlvl > -opts.lr:
                    end_path = 1
                    continue
                if rweight < opts.lw:
                    rng2 = wp.rand_init(opts.seed + 3571 * step + 11, tid)
                    if wp.randf(rng2) * opts.lw > rweight:
                        end_path = 1
                        continue
                    coef = coef * (opts.lw / rweight)
                    rweight = opts.lw
            org = corg
            d = child
        res = PathResult()
        res.color = color
        res.depth = depth
        res.nrays = nrays
        return res

    @wp.kernel(enable_backward=False, module="unique")
    def render_kernel(scene: SceneGPU, view: ViewGPU, opts: OptsGPU, width: int, height: int,
                      y0: int, out: wp.array(dtype=wp.vec4), nrays: wp.array(dtype=wp.int64)):
        tid = wp.tid()
        px = tid % width
        row = tid // width + y0              # 0 = top scanline
        rng = wp.rand_init(opts.seed, tid + y0 * width)
        jx = 0.5 + opts.pj * (0.5 - wp.randf(rng))
        jy = 0.5 + opts.pj * (0.5 - wp.randf(rng))
        x = (float(px) + jx) / float(width)
        y = (float(height - 1 - row) + jy) / float(height)
        r = viewray(view, x, y)
        if r.rmax < 0.0:
            out[tid] = wp.vec4(0.0)
            return
        if opts.pd > FTINY:                  # depth of field
            r = jitteraperture(view, r, opts.pd, wp.randf(rng), wp.randf(rng), wp.randf(rng))
        res = trace_path(scene, opts, r.org, r.dir, r.rmax, tid + y0 * width)
        out[tid] = wp.vec4(res.color[0], res.color[1], res.color[2], res.depth)
        wp.atomic_add(nrays, 0, wp.int64(res.nrays))

    _kernels[key] = render_kernel
    return render_kernel




@dataclass
class RenderResult:
    pixels: np.ndarray        # (height, width, 3) float32, row 0 = top
    depth: np.ndarray         # (height, width) float32, first-hit distance
    seconds: float
    rays: int


def render(compiled, view_gpu: ViewGPU, opts: OptsGPU, width: int, height: int, device,
           progress=None) -> RenderResult:
    """Render every pixel (in bands of scanlines, for progress reports)."""
    kernel = make_kernel(compiled.features)
    t0 = time.perf_counter()
    band = max(1, min(height, (1 << 20) // max(width, 1)))
    if progress is not None:                 # about 20 reports over the picture
        band = max(1, min(band, (height + 19) // 20))
    out = wp.empty(band * width, dtype=wp.vec4, device=device)
    counter = wp.zeros(1, dtype=wp.int64, device=device)
    result = np.empty((height, width, 4), dtype=np.float32)
    for y0 in range(0, height, band):
        n = min(band, height - y0)
        wp.launch(kernel, dim=n * width, inputs=[compiled.gpu, view_gpu, opts, width, height, y0, out, counter],
                  device=device)
        result[y0:y0 + n] = out.numpy()[: n * width].reshape(n, width, 4)
        if progress is not None:
            progress(y0 + n, height)
    seconds = time.perf_counter() - t0
    return RenderResult(pixels=np.ascontiguousarray(result[..., :3]), depth=result[..., 3].copy(),
                        seconds=seconds, rays=int(counter.numpy()[0]))
