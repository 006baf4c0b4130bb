"""The render kernel: one thread per pixel, Radiance's ray tree.

A ray's value is followed by ``trace_path``: a loop over the rays of the
tree, carrying each ray's coefficient (the product of ``rcoef``), weight
(``rweight``, for -lw and the source partitioning), level (``rlvl``, for
-lr) and ambient depth.  Where a surface spawns more than one ray (glass
and dielectric reflect and transmit, trans reflects and transmits, a
diffuse surface samples its hemisphere besides), the others wait on an
explicit stack of 8 rays (raytree.py) rather than in recursion: a GPU
thread has no deep call stack, and the order in which the rays of a tree
are traced does not change its value, which is a sum of coefficients
times emitted radiance.

Ambient (-ab > 0): a diffuse hit needing one hemisphere sample pushes it on
the stack; one needing n x n > 1 samples requests the hemisphere, which
ambient/hemisphere.py samples as a wavefront after the pixels' launch.

``make_kernel(features)`` builds the kernel for a scene's feature set: a
scene without spheres never compiles sphere intersection, a render without
ambient bounces never compiles hemisphere sampling (``wp.static``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass

import numpy as np
import warp as wp

from .ambient.hemisphere import (AmbQueue, Hemispheres, Overflow, hemi_dir, hemi_divisions, hemi_ux,
                                 make_hemisphere_kernels, new_queue, request_hemisphere)
from .ambient.cache import AmbCache, empty_cache
from .ambient.multambient import cached_ambient
from .camera import ViewGPU, jitteraperture, viewray
from .compile import (MAT_DIELECTRIC, MAT_GLASS, MAT_GLOW, MAT_ILLUM, MAT_INTERFACE, MAT_LIGHT, MAT_METAL,
                      MAT_ASHIK2, MAT_BRTDF, MAT_CLIP, MAT_METAL2, MAT_MIX, MAT_MIRROR, MAT_PLASTIC2, MAT_SPOT, MAT_TRANS, MAT_TRANS2, NO_ALT,
                      MAT_ABSDF, MAT_BSDF, MAT_MFUNC, MAT_MIST, MAT_PFUNC, MAT_PRISM1, MAT_PRISM2, MAT_TFUNC, MAT_WGMDF,
                      SceneGPU)
from .direct import make_direct
from .materials.dielectric import dielectric_split, dielectric_split_textured, media, reabsorb
from .materials.antimatter import antimatter
from .materials.aniso import agaussamp_dir, agaussamp_trans, aniso_setup
from .materials.ashikhmin import ashik_setup, ashiksamp_dir
from .materials.brdf import BRDF_METAL, BRDF_PLASTIC, BRDF_TRANS, brdf2_setup, brdf_setup
from .materials.bsdf import BsdfDat, BsdfSample, bsdf_normdat, make_bsdf
from .materials.glass import glass_coefs
from .materials.normal import NormDat, gaussamp_dir, gaussamp_trans, normal_setup, raynormal
from .materials.wgmdf import (SP_TPURE, WgmdDat, make_wgmd_hit, wgmd_normdat, wgmd_refl_sample,
                              wgmd_trans_sample)
from .medium import (NO_MEDIUM, ShadowMedium, extinction_factor, has_global_medium, medium_state, ray_albedo,
                     ray_gecc, shadow_extinction, spawn_weight, state_mist, state_scatters, state_slights)
from .raytree import (AMB_LOOKUP, AMB_SEEDS, STACK, OptsGPU, ray_row, ray_row_clip, rand_at, rayorigin, row_black,
                      row_cext, row_coef, row_dir, row_org, row_medium, stack_rows, stack_rows_clip)
from .patterns.apply import (make_brtd_func, make_dirfunc_funcs, make_mix_func, make_orientation_func,
                             make_pattern_funcs, make_redirect_func, no_func_hit)
from .patterns.table import program_for
from .trace import FHUGE, Hit, cone_solid_angle, distant_hit, make_intersect, surface_offset

__all__ = ["OptsGPU", "make_kernel", "render", "RenderResult"]

FTINY = 1.0e-6
MIXDEPTH = 4                # mixtures of materials inside mixtures of materials, at most
PI = 3.14159265358979323846


@wp.struct
class PathResult:
    color: wp.vec3
    depth: float
    nrays: int


_kernels: dict = {}


def _intersect_for(features: frozenset):
    prim_kinds = frozenset(features & {"sphere", "bubble", "cone", "cup", "cylinder", "tube", "ring"})
    return make_intersect("mesh" in features, prim_kinds, "pattern_instances" in features)


def _pattern_funcs_for(features: frozenset):
    """(material_pattern, raytexture) of the scene's patterns (rpict_gpu.patterns.apply)."""
    return make_pattern_funcs(*_pattern_flags(features))


def _pattern_flags(features: frozenset) -> tuple:
    """The arguments of patterns.apply's make_*_func for a feature set."""
    return (program_for(features), "pattern_mix" in features, "pattern_instances" in features,
            "pattern_text" in features)


def make_source_ray_kernel(features: frozenset):
    """The kernel srcdraw's shadow rays use, for the same feature set."""
    key = ("srcdraw", features)
    if key not in _kernels:
        from .srcdraw import make_shadow_kernel
        from .direct import make_transmit
        pattern, texture = _pattern_funcs_for(features)
        brtd = make_brtd_func(*_pattern_flags(features)) if "BRTDfunc" in features else None
        wgmd_shadow = None
        if "WGMDfunc" in features:
            wgmd_shadow = make_wgmd_hit(texture, make_brtd_func(*_pattern_flags(features)),
                                        "smooth_normals" in features)[1]
        transmit = make_transmit("glass" in features, pattern, "pattern_transmit" in features, brtd,
                                 "smooth_normals" in features,
                                 make_mix_func(*_pattern_flags(features)) if "mixture" in features else None,
                                 texture if "glass_textures" in features else None, "mist" in features,
                                 wgmd_shadow, make_orientation_func(*_pattern_flags(features))
                                 if "aBSDF" in features else None, "pattern_instances" in features,
                                 make_bsdf("bsdf_tree" in features) if "aBSDF" in features else None)
        _kernels[key] = make_shadow_kernel(_intersect_for(features), "distant" in features, transmit,
                                           pattern, "pattern_sources" in features, "virtual_sources" in features,
                                           "pattern_surfaces" in features, "antimatter" in features,
                                           "mist" in features,
                                           make_redirect_func(*_pattern_flags(features))
                                           if "virtual_sources" in features and features & {"prism1", "prism2"}
                                           else None)
    return _kernels[key]


def make_kernel(features: frozenset) -> list:
    """The kernels for ``features`` (cached per feature set): the pixels'
    kernel, then, with "ambient", the hemisphere kernels.  All are in one
    module: ``wp.load_module(make_kernel(f)[0].module)`` compiles them."""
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
    has_brdf = "BRTDfunc" in features
    has_brdf2 = bool(features & {"plasfunc", "metfunc", "transfunc"})     # m_brdf2 (their data forms too)
    has_dirfunc = "dirfunc" in features                # directional functions of the source (m_brdf.c dirbrdf)
    has_wgmd = "WGMDfunc" in features                  # m_wgmdf (materials/wgmdf.py)
    has_bsdf = "BSDF" in features or "aBSDF" in features    # m_bsdf (materials/bsdf.py)
    has_absdf = "aBSDF" in features
    has_proxy = "bsdf_proxy" in features                # BSDFs with a thickness (m_bsdf's proxies)
    has_placed = "pattern_instances" in features        # placements' transforms on the device (inst_m)
    has_trans = "trans" in features or "trans2" in features or has_brdf or "transfunc" in features or has_wgmd \
        or has_bsdf
    has_aniso = bool(features & {"plastic2", "metal2", "trans2"})
    has_ashik = "ashik2" in features
    has_dielectric = "dielectric" in features or "interface" in features
    has_mist = "mist" in features                      # mist volumes (m_mist: medium.py)
    has_medium = "medium" in features or has_mist      # the global medium of -me, or mist (medium.py)
    has_media = has_dielectric or has_medium           # rays carry an extinction
    has_ambient = "ambient" in features
    has_mirror = "mirror" in features
    has_prism = "prism1" in features or "prism2" in features    # m_direct (materials/prism.py)
    has_clip = "antimatter" in features
    has_mixmat = "mixture" in features                 # mixtures of materials (raymixture)
    has_state = has_clip or has_mixmat                 # stack rows with their state (raytree.ray_row_clip)
    new_row = ray_row_clip if has_state else ray_row
    new_stack = stack_rows_clip if has_state else stack_rows
    has_cache = "ambcache" in features
    has_patterns = "pattern_surfaces" in features       # patterns on what rays hit,
    has_sky_patterns = "pattern_distant" in features     # on distant sources (a gensky sky),
    has_textures = "textures" in features
    has_mesh_uv = "mesh_uv" in features                  # meshes' local coordinates, for Lu and Lv
    material_pattern, raytexture = _pattern_funcs_for(features)
    orientation = make_orientation_func(*_pattern_flags(features))
    brtd_value = make_brtd_func(*_pattern_flags(features))
    mix_coefficient = make_mix_func(*_pattern_flags(features))
    func_hit, dir_function = make_dirfunc_funcs(*_pattern_flags(features))
    wgmd_hit, wgmd_shadow = make_wgmd_hit(raytexture, brtd_value, has_smooth) if has_wgmd else (None, None)
    redirect = make_redirect_func(*_pattern_flags(features))
    # every kernel of a feature set in one module, compiled once (the name is stable across runs)
    module = "rpict_gpu_render_" + hashlib.sha1(",".join(sorted(features)).encode()).hexdigest()[:16]
    # no adjoints: nothing here is differentiated (the module's default would emit one for every function)
    wp.set_module_options({"enable_backward": False}, module=wp.get_module(module))
    extra = os.environ.get("RPICT_GPU_MODULE_OPTIONS")     # for compile-time experiments, e.g. '{"max_unroll": 1}'
    if extra:
        wp.set_module_options(json.loads(extra), module=wp.get_module(module))
    intersect = _intersect_for(features)
    bsdf = make_bsdf("bsdf_tree" in features) if has_bsdf else None        # (tensor trees compiled where used)
    bsdf_setup, compute_through, bsdf_sample = (bsdf.setup, bsdf.through, bsdf.sample) if has_bsdf else (None,) * 3
    direct, source_scatter = make_direct(intersect, has_distant, has_glass, has_dielectric, material_pattern,
                         "pattern_sources" in features, "pattern_transmit" in features, has_aniso,
                         brtd_value if has_brdf else None, has_smooth, "virtual_sources" in features,
                         has_patterns, has_clip, mix_coefficient if has_mixmat else None, has_ashik, has_medium,
                         raytexture if "glass_textures" in features else None,
                         dir_function if has_dirfunc else None, has_mist, wgmd_shadow,
                         redirect if has_prism and "virtual_sources" in features else None, bsdf,
                         orientation if has_absdf else None, has_placed)

    @wp.func
    def shadow_medium(opts: OptsGPU, cext: wp.vec3, mstate: int, alb: wp.vec3) -> ShadowMedium:
        """What the shadow rays of a ray in medium ``cext`` of state ``mstate`` and albedo ``alb`` are absorbed
        by (medium.py)."""
        smed = ShadowMedium()
        smed.cext = cext
        if wp.static(has_medium):
            smed.outside = shadow_extinction(opts.me, opts.ma)
            smed.ext = cext
            smed.albedo = alb
            smed.me = opts.me
            smed.ma = opts.ma
            smed.slights = state_slights(mstate)
            if state_scatters(mstate) != 0:
                smed.cext = shadow_extinction(cext, alb)
        return smed

    @wp.func
    def mist_extinction(scene: SceneGPU, h: Hit, org: wp.vec3, d: wp.vec3, t: float) -> wp.vec3:
        """m_mist's extinction at hit ``h`` of the ray from ``org`` in direction ``d``: its first three reals
        (0 without) times its patterns (``t``: the ray's distance so far)."""
        e = scene.mat_color[h.mat]
        if wp.static(has_patterns):
            e = wp.cw_mul(e, material_pattern(scene, h.mat, h.inst, d, h.normal, org + d * h.t, t,
                                              -wp.dot(d, h.normal)))
        return e

    @wp.func
    def hit_uv(scene: SceneGPU, h: Hit) -> wp.vec2:
        """o_mesh's local coordinates at a mesh hit: its corners' (u, v) interpolated (0 elsewhere)."""
        uv = wp.vec2(0.0)
        if wp.static(has_mesh_uv):
            if h.face >= 0 and h.inst >= 0:
                uv = (h.u * scene.tri_uv0[h.face] + h.v * scene.tri_uv1[h.face]
                      + (1.0 - h.u - h.v) * scene.tri_uv2[h.face])
        return uv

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
            if sp[3] < cone_solid_angle(wp.vec3(sp[0], sp[1], sp[2]), -d):
                return wp.vec3(0.0)
        return scene.mat_color[m]

    # out of line (CUDA __noinline__): the pixel kernel (a pixel's path, or an -az seed's) and the hemisphere
    # kernel call one compiled copy, not three inlined ones (NVRTC's time grows faster than the code it is
    # given: the office's ambient module 19 s -> 6 s; one call per path: docs/benchmarks.md).  (ptxas makes a
    # copy for each kernel, which reads the structure arguments from the kernel's parameters: no copy per
    # call.)  RPICT_GPU_INLINE_PATH=1 inlines it instead, for an A/B of the two on a card (bench/ab_env.sh)
    @wp.func(inline=os.environ.get("RPICT_GPU_INLINE_PATH") == "1")
    def trace_path(scene: SceneGPU, opts: OptsGPU, cache: AmbCache, q: AmbQueue, org0: wp.vec3, dir0: wp.vec3, rmax: float,
                   tid: int, coef0: wp.vec3, w0: float, lvl0: int, black0: int, adepth0: int, base: wp.vec3,
                   pix: int, slot: int, cext0: wp.vec3, mstate0: int) -> PathResult:
        """Radiance's value of one ray (times ``coef0``), its first hit
        distance and the number of rays it traced.  ``base`` is the
        coefficient from the pixel to this ray, for the hemispheres it
        requests (``q``) for pixel ``pix``, from the hemisphere stratum
        ``slot`` (-1 for a pixel's own path).  It starts in the medium of extinction ``cext0`` and medium
        state ``mstate0`` (medium.py: whether it scatters, its mist albedo, its mist sources)."""
        org = org0
        d = dir0
        coef = coef0
        rweight = w0
        rlvl = lvl0
        black_src = black0         # light sources are black (an ambient or rough-specular ancestor)
        adepth = adepth0           # ambient depth (ambient.c rdepth)
        clip = int(0)              # antimatter (m_clip.c): the clipped materials' bits (clipset) and how many
        inside = int(0)            # clipped surfaces the ray passed into less those it passed out of
        mixsel = int(0)            # mixtures of materials: the sides this ray takes at its first hit (MIXSEL)
        color = wp.vec3(0.0)
        nrays = int(0)
        # -z: raydistance of the ray: the distance to the first surface that
        # shades it, through void, glass and dielectric surfaces before it
        # (Radiance 6 adds a flat mirror's reflected distance only for
        # ambient rays)
        depth = float(-1.0)
        tacc = float(0.0)
        tmax = FHUGE
        limited = int(rmax > 0.0)          # -va: distant sources are beyond it
        if limited != 0:
            tmax = rmax
        st = new_stack()                   # rays still to trace: an explicit stack
        cext = wp.vec3(0.0)                # the medium's extinction along this ray
        mstate = int(0)                    # and its medium state (medium.py)
        outside = wp.vec3(0.0)             # the global medium, entered on leaving a dielectric
        if wp.static(has_media):
            cext = cext0
        if wp.static(has_medium):
            mstate = mstate0
            outside = opts.me
        sp = int(0)
        end_path = int(0)
        for step in range(512):
            if end_path != 0:
                if sp == 0:
                    break
                sp = sp - 1                     # the next pending ray
                row = st[sp]
                org = row_org(row)
                d = row_dir(row)
                coef = row_coef(row)
                cext = row_cext(row)
                rweight = row[12]
                rlvl = int(row[13])
                black_src = row_black(row)
                mstate = row_medium(row)
                adepth = int(row[15])
                if wp.static(has_state):
                    clip = int(row[16])
                    inside = int(row[17])
                    mixsel = int(row[18])
                tmax = FHUGE
                limited = 0
                end_path = 0
            coef_in = coef                              # (before this segment's absorption: a mixture's
            h = intersect(scene, org, d, scene.eps, tmax)  # background side traces it again)
            nrays = nrays + 1
            w_spawn = rweight                           # the weight rayorigin starts the rays it spawns from
            insc = wp.vec3(0.0)                         # this segment's in-scatter, added to color
            if wp.static(has_mist):
                if h.hit != 0 and h.mat >= 0 and not (opts.irrad != 0 and rlvl == 0):   # (-i: raytirrad passes it)
                    if scene.mat_kind[h.mat] == MAT_MIST and wp.dot(d, h.normal) > 0.0:
                        # leaving a mist whose sources the ray does not know: it began inside (m_mist's "fix
                        # old"), so this segment was in the mist
                        mbits = scene.mat_slights[h.mat]
                        sl = state_slights(mstate)
                        if mbits != 0 and (sl & mbits) != mbits:
                            cext = cext + mist_extinction(scene, h, org, d, tacc + h.t)
                            mk = state_mist(mstate)
                            if scene.mat_mist[h.mat] >= 0:
                                mk = scene.mat_mist[h.mat]
                            mstate = medium_state(state_scatters(mstate), mk, sl | mbits)
            if wp.static(has_media):
                if wp.max(cext) > NO_MEDIUM:            # rayparticipate, over the segment (all of it on a miss)
                    rot = FHUGE
                    if h.hit != 0:
                        rot = h.t
                    ce = extinction_factor(cext, rot)
                    if wp.static(has_medium):
                        if state_scatters(mstate) != 0:     # ambient in-scatter
                            alb = ray_albedo(mstate, opts.ma, scene.mist_albedo)
                            insc = wp.cw_mul(coef, wp.cw_mul(wp.cw_mul(alb, opts.av), wp.vec3(1.0) - ce))
                            if wp.static(has_mist):     # srcscatter: the mist sources' in-scatter
                                sl = state_slights(mstate)
                                if sl != 0 and h.hit != 0:
                                    g = ray_gecc(mstate, opts.mg, scene.mist_gecc)
                                    insc = insc + wp.cw_mul(coef, source_scatter(
                                        scene, org, d, rot, cext, alb, g, sl, opts.ms, opts.dj,
                                        opts.seed + 4447 * step + 3, tid, opts.bv, clip, inside,
                                        shadow_medium(opts, cext, mstate, alb)))
                            color = color + insc
                    coef = wp.cw_mul(coef, ce)
                    w_spawn = rweight * spawn_weight(cext, rot)
                    if h.hit == 0 and wp.max(ce) <= 0.0:
                        if depth < 0.0:
                            depth = FHUGE
                        end_path = 1
                        continue
            if h.hit == 0:
                if wp.static(has_distant):
                    i = distant_hit(scene, d)
                    if i >= 0 and limited == 0:
                        m = scene.dsrc_mat[i]
                        if m >= 0:
                            km = scene.mat_kind[m]
                            if km == MAT_LIGHT or km == MAT_GLOW or km == MAT_SPOT:
                                lv = light_value(scene, m, 1.0, FHUGE, black_src, opts.dv, d)
                                if wp.static(has_sky_patterns):     # rayclear: P the origin, N = -D, T huge
                                    lv = wp.cw_mul(lv, material_pattern(scene, m, -1, d, -d, org, FHUGE, 1.0))
                                color = color + wp.cw_mul(coef, lv)
                if depth < 0.0:
                    depth = FHUGE
                end_path = 1
                continue
            p = org + d * h.t
            off = surface_offset(scene, p, h.t)         # how far rays leaving this hit start off it
            m = h.mat
            rod = -wp.dot(d, h.normal)
            kind = int(-1)
            passes = int(m < 0)                         # void: raytrans
            if m >= 0:
                kind = scene.mat_kind[m]
            if wp.static(has_clip):
                if m >= 0:
                    clipped = antimatter(scene, m, kind, rod, clip, inside)
                    clip = clipped[0]
                    inside = clipped[1]
                    if clipped[2] == 0:                      # raycont: a clipped surface or antimatter, passed
                        org = p
                        tmax = tmax - h.t
                        tacc = tacc + h.t
                        rweight = w_spawn                   # (raytrans: a TRANS ray)
                        continue
                    if kind == MAT_CLIP:                # leaving the clipped region inside a clipped object:
                        m = scene.mat_alt[m]            # its surface, facing the ray (flipsurface)
                        kind = scene.mat_kind[m]
                        h.normal = -h.normal
                        rod = -rod
            if wp.static(has_mixmat):
                # raymixture: the foreground shaded by this ray (its coefficient and weight times c), the
                # background by the same ray traced again (1 - c), pushed with the sides it is to take
                # (mixsel: the levels decided << 8 | a bit per level, 1 for the background)
                bits = int(0)
                for level in range(MIXDEPTH):
                    if kind != MAT_MIX:
                        break
                    back = int(0)
                    if level < (mixsel >> 8):
                        back = (mixsel >> level) & 1
                    else:
                        c = mix_coefficient(scene, scene.mat_funcrow[m], h.inst, hit_uv(scene, h), d, h.normal, p,
                                            tacc + h.t, rod)
                        if c <= FTINY:
                            back = 1
                        elif c < 1.0 - FTINY:
                            if sp < STACK:
                                st[sp] = new_row(org, d, coef_in * (1.0 - c), cext, mstate, rweight * (1.0 - c),
                                                 rlvl, black_src, adepth, clip, inside,
                                                 ((level + 1) << 8) | bits | (1 << level))
                                sp = sp + 1
                            coef = coef * c
                            coef_in = coef_in * c
                            rweight = rweight * c
                            w_spawn = w_spawn * c
                            color = color - insc * (1.0 - c)    # the background's trace adds its own share
                            insc = insc * c
                    bits = bits | (back << level)
                    if back != 0:
                        m = scene.mat_alt2[m]
                    else:
                        m = scene.mat_alt[m]
                    kind = int(-1)
                    passes = int(m < 0)
                    if m >= 0:
                        kind = scene.mat_kind[m]
                mixsel = 0
            if wp.static(has_illum):
                if kind == MAT_ILLUM:
                    if black_src != 0 and rod > 0.0:
                        end_path = 1                    # badcomponent: black
                        continue
                    m = scene.mat_alt[m]                # passillum: its alternate material,
                    kind = int(-1)                      # or raytrans
                    passes = int(m < 0)
                    if m >= 0:
                        kind = scene.mat_kind[m]
            irrad_hit = int(opts.irrad != 0 and rlvl == 0)     # -i: raytirrad's test, for primary and TRANS rays
            if wp.static(has_mirror):
                if kind == MAT_MIRROR and scene.mat_alt[m] != NO_ALT and irrad_hit == 0 and not (
                        black_src != 0 and rod > 0.0):
                    # m_mirror: every ray but a virtual source's sees the alternate material (or raytrans for
                    # void), except an ambient or rough-specular descendant on the front (no double counting)
                    m = scene.mat_alt[m]
                    kind = int(-1)
                    passes = int(m < 0)
                    if m >= 0:
                        kind = scene.mat_kind[m]
            if irrad_hit != 0 and (kind == MAT_GLASS or kind == MAT_TRANS or kind == MAT_TRANS2
                                   or kind == MAT_DIELECTRIC or kind == MAT_INTERFACE or kind == MAT_MIST
                                   or ((kind == MAT_BRTDF or kind == MAT_WGMDF or kind == MAT_BSDF)
                                       and scene.mat_trans[m] > 0.0)
                                   or kind == MAT_ABSDF):
                passes = 1                              # -i: raytirrad passes transparent materials (istransp)
            if rod <= 0.0 and opts.bv == 0:             # back faces invisible: raytrans
                if rod < 0.0 or kind == MAT_GLASS:
                    # (m_dielectric, m_mirror, m_brdf and m_mist shade both sides whatever -bv says)
                    if kind != MAT_DIELECTRIC and kind != MAT_INTERFACE and kind != MAT_MIRROR and kind != MAT_MIST \
                            and kind != MAT_BRTDF:
                        passes = 1
            bthick = float(0.0)                         # a BSDF proxy's thickness (times its function's scale)
            bup = wp.vec3(0.0)                          # and its up vector, found with it (its length 0: not yet)
            if wp.static(has_proxy):
                if kind == MAT_BSDF and passes == 0 and irrad_hit == 0:
                    tr = scene.mat_funcrow[m] - 1       # (redirect: its row's value, then the up vector's)
                    tv = redirect(scene, tr, h.inst, hit_uv(scene, h), d, h.normal, p, tacc + h.t, rod, wp.vec3(0.0))
                    bthick = tv[0] / scene.pat_sca[tr]  # (fxp->sca: 1 / the inverse's)
                    bup = wp.vec3(tv[1], tv[2], tv[3])  # (through fxp and the instance's transform)
                    if wp.static(has_placed):
                        if h.inst >= 0:                 # (and rox->f.sca)
                            bthick = bthick / scene.inst_sca[h.inst]
                    if wp.abs(bthick) <= FTINY:
                        bthick = 0.0
                    # m_bsdf hides its proxy from all but specular and ambient rays (black_src) on its
                    # thickness's side: they go on (raytrans) to the geometry it stands for
                    if bthick != 0.0 and (black_src == 0 or (bthick > 0.0) != (rod > 0.0)):
                        passes = 1
            if passes != 0:
                org = p
                tmax = tmax - h.t
                tacc = tacc + h.t
                rweight = w_spawn                       # (raytrans: a TRANS ray)
                continue
            pcol = wp.vec3(1.0)                         # raytexture, before flipsurface: the colour factor
            ptex = wp.vec3(0.0)                         # and the normal's perturbation (one call per hit)
            uv = wp.vec2(0.0)
            mpert = wp.vec3(0.0)                        # a mesh's smoothing, part of ptex
            if wp.static(has_patterns or has_aniso or has_brdf or has_brdf2 or has_wgmd):
                uv = hit_uv(scene, h)
            if wp.static(has_patterns):
                tx = raytexture(scene, m, h.inst, uv, d, h.normal, p, tacc + h.t, rod)
                pcol = tx.col
                ptex = tx.pert
            if wp.static(has_smooth):
                if h.face >= 0 and wp.length_sq(scene.tri_n0[h.face]) > 0.0:
                    # o_mesh: the corner normals interpolated, as a perturbation
                    ni = wp.normalize(h.u * scene.tri_n0[h.face] + h.v * scene.tri_n1[h.face]
                                      + (1.0 - h.u - h.v) * scene.tri_n2[h.face])
                    mpert = ni - h.normal
                    ptex = ptex + mpert
            if wp.static(has_mist):
                if kind == MAT_MIST:
                    # m_mist: the ray goes on (TRANS), into the mist with its extinction (times its patterns),
                    # albedo and eccentricity (where it gives them) and sources, or out of it
                    mext = wp.cw_mul(scene.mat_color[m], pcol)
                    mbits = scene.mat_slights[m]
                    mk = state_mist(mstate)
                    sl = state_slights(mstate)
                    if rod > 0.0:
                        cext = cext + mext
                        if scene.mat_mist[m] >= 0:
                            mk = scene.mat_mist[m]
                        sl = sl | mbits
                    else:
                        cext = wp.max(cext - mext, opts.me)
                        if scene.mat_mist[m] >= 0:
                            mk = -1
                        sl = sl & ~mbits
                    mstate = medium_state(state_scatters(mstate), mk, sl)
                    org = p
                    tmax = tmax - h.t
                    tacc = tacc + h.t
                    rweight = w_spawn
                    continue
            if wp.static(has_light):
                if kind == MAT_LIGHT or kind == MAT_GLOW or kind == MAT_SPOT:
                    if depth < 0.0:
                        depth = tacc + h.t
                    lv = wp.cw_mul(light_value(scene, m, rod, h.t, black_src, opts.dv, d), pcol)
                    color = color + wp.cw_mul(coef, lv)
                    end_path = 1
                    continue
            if wp.static(has_mirror):
                if kind == MAT_MIRROR and irrad_hit == 0:     # m_mirror: one mirror ray (REFLECTED), the back black
                    if depth < 0.0:
                        depth = tacc + h.t
                    if rod < 0.0:
                        end_path = 1
                        continue
                    mcol = wp.cw_mul(scene.mat_color[m], pcol)       # its colour times its patterns
                    o = rayorigin(mcol, w_spawn, rlvl + 1, opts, rand_at(opts, 47, step, tid))
                    if o.ok == 0:
                        end_path = 1
                        continue
                    coef = wp.cw_mul(coef, mcol) * o.scale
                    rweight = o.w
                    rlvl = rlvl + 1
                    org = p + h.normal * off
                    mdir = d + h.normal * (2.0 * rod)
                    if wp.static(has_smooth or has_textures):
                        if adepth == 0 and wp.length_sq(ptex) > FTINY * FTINY:      # textures, but not for
                            rn = raynormal(h.normal, ptex, d, rod)                  # ambient descendants
                            tdir = d + wp.vec3(rn[0], rn[1], rn[2]) * (2.0 * rn[3])
                            if wp.dot(tdir, h.normal) > FTINY:                      # unless it would penetrate
                                mdir = tdir
                    d = wp.normalize(mdir)
                    tmax = FHUGE
                    limited = 0
                    continue
            if wp.static(has_prism):
                if (kind == MAT_PRISM1 or kind == MAT_PRISM2) and irrad_hit == 0:
                    # m_direct (materials/prism.py): no shading, one TRANS ray per redirection (prism2: the
                    # first waits on the stack, the second goes on), each with its coefficient and direction
                    nproj = 1 + int(kind == MAT_PRISM2)
                    going = int(0)
                    for k in range(nproj):              # (one call of the expressions)
                        rv = redirect(scene, scene.mat_funcrow[m] + 2 * k, h.inst, wp.vec2(0.0), d, h.normal, p,
                                      tacc + h.t, rod, wp.vec3(0.0))
                        o = rayorigin(wp.vec3(rv[0]), w_spawn, rlvl, opts, rand_at(opts, 53 + k, step, tid))
                        if o.ok == 0:
                            continue
                        ndir = wp.vec3(rv[1], rv[2], rv[3])
                        if wp.length_sq(ndir) <= 0.0:
                            scene.mat_warned[m] = 1     # "compute error" (cli.py warns once)
                            continue
                        ndir = wp.normalize(ndir)
                        norg = p + h.normal * off
                        if wp.dot(ndir, h.normal) < 0.0:
                            norg = p - h.normal * off
                        ncoef = coef * (rv[0] * o.scale)
                        if k < nproj - 1:
                            if sp < STACK:
                                st[sp] = new_row(norg, ndir, ncoef, cext, mstate, o.w, rlvl, black_src, adepth,
                                                 clip, inside, 0)
                                sp = sp + 1
                        else:
                            going = 1
                            coef = ncoef
                            rweight = o.w
                            org = norg
                            d = ndir
                    if going == 0:
                        end_path = 1
                        continue
                    tmax = FHUGE
                    limited = 0
                    tacc = tacc + h.t                   # depth: through it (r->rt = r->rot + nr.rt)
                    continue
            if wp.static(has_dielectric):
                if kind == MAT_DIELECTRIC or kind == MAT_INTERFACE:     # m_dielectric
                    dsp = dielectric_split(h.normal, d, scene.mat_spec[m])
                    if wp.static(has_smooth or has_textures):
                        if wp.length_sq(ptex) > FTINY * FTINY:          # raynormal's perturbed normal
                            rn = raynormal(h.normal, ptex, d, rod)
                            dsp = dielectric_split_textured(h.normal, wp.vec3(rn[0], rn[1], rn[2]), rn[3], d,
                                                            scene.mat_spec[m])
                    is_interface = int(kind == MAT_INTERFACE)
                    md = media(is_interface, dsp.entering, wp.cw_mul(scene.mat_color[m], pcol),
                               wp.cw_mul(scene.mat_color2[m], pcol), cext, outside)  # both media x patterns
                    coef = reabsorb(coef, cext, md.before, h.t)
                    cext = md.before
                    if dsp.entering == 0 or is_interface != 0:
                        color = color - insc            # the segment was in the material's medium: albedo 0
                        mstate = medium_state(0, -1, state_slights(mstate))
                    w_spawn = rweight * spawn_weight(cext, h.t)     # (from the medium m_dielectric says it was)
                    o = rayorigin(wp.vec3(dsp.refl), w_spawn, rlvl + 1, opts, rand_at(opts, 13, step, tid))
                    if sp < STACK and o.ok != 0:        # the reflected ray waits on the stack
                        st[sp] = new_row(p + dsp.dnorm * off, dsp.rdir, coef * (dsp.refl * o.scale),
                                         cext, mstate, o.w, rlvl + 1, black_src, adepth, clip, inside, 0)
                        sp = sp + 1
                    o = rayorigin(wp.vec3(dsp.trans), w_spawn, rlvl, opts, rand_at(opts, 17, step, tid))
                    if dsp.trans <= 0.0 or o.ok == 0:   # total internal reflection
                        end_path = 1
                        continue
                    coef = coef * (dsp.trans * o.scale)  # REFRACTED: the same level
                    rweight = o.w
                    cext = md.after
                    sc = int(0)                         # leaving a dielectric: the global medium again (-ma)
                    if wp.static(has_medium):
                        sc = int(dsp.entering == 0 and is_interface == 0)
                    mstate = medium_state(sc, -1, state_slights(mstate))
                    org = p - dsp.dnorm * off
                    d = dsp.tdir
                    tmax = FHUGE
                    limited = 0
                    tacc = tacc + h.t                   # depth: the first opaque surface (approximate)
                    continue
            if wp.static(has_glass):
                if kind == MAT_GLASS:                   # m_glass
                    gn = h.normal
                    gpert = ptex
                    if rod < 0.0:
                        gn = -gn                        # flipsurface
                        rod = -rod
                        gpert = -gpert
                    gnorm = gn                          # the perturbed normal and its dot product
                    gdot = rod
                    gtdir = d                           # the transmitted direction
                    if wp.static(has_smooth or has_textures):
                        if wp.length_sq(gpert) > FTINY * FTINY:
                            rn = raynormal(gn, gpert, d, rod)
                            gnorm = wp.vec3(rn[0], rn[1], rn[2])
                            gdot = rn[3]
                            if adepth == 0:             # not for ambient descendants
                                tv = d + gpert * (2.0 * (1.0 - scene.mat_spec[m]))
                                if wp.length(tv) > 0.0:
                                    gtdir = wp.normalize(tv)
                    gc = glass_coefs(scene.mat_color[m], scene.mat_spec[m], gdot)
                    gc.trans = wp.cw_mul(gc.trans, pcol)    # patterns change the transmission only
                    # the reflected ray waits on the stack (REFLECTED: one more level)
                    o = rayorigin(gc.refl, w_spawn, rlvl + 1, opts, rand_at(opts, 19, step, tid))
                    if sp < STACK and o.ok != 0:
                        st[sp] = new_row(p + gn * off, wp.normalize(d + gnorm * (2.0 * gdot)),
                                         wp.cw_mul(coef, gc.refl) * o.scale, cext, mstate, o.w, rlvl + 1,
                                         black_src, adepth, clip, inside, 0)
                        sp = sp + 1
                    # the transmitted ray goes on, unrefracted (TRANS: same level)
                    o = rayorigin(gc.trans, w_spawn, rlvl, opts, rand_at(opts, 23, step, tid))
                    if wp.max(gc.trans) <= 0.0 or o.ok == 0:
                        end_path = 1
                        continue
                    coef = wp.cw_mul(coef, gc.trans) * o.scale
                    rweight = o.w
                    org = p - gn * off
                    d = gtdir
                    tmax = FHUGE
                    limited = 0
                    tacc = tacc + h.t                   # depth: through the pane
                    continue
            # plastic, metal or trans (m_normal), or their anisotropic types (m_aniso)
            if depth < 0.0:
                depth = tacc + h.t
            mcolor = wp.cw_mul(scene.mat_color[m], pcol)
            pert = ptex                                 # the normal's perturbation (r->pert)
            pn = h.normal
            flipped = int(0)
            if rod < 0.0:
                pn = -pn                                # flipsurface
                rod = -rod
                flipped = 1
            tmax = FHUGE
            limited = 0
            # secondary rays leave from just off the surface, on the side the
            # ray came from (float32 cannot repeat Radiance's double hit tests)
            p_hit = p
            p = p + pn * off
            is_metal = int(0)
            if wp.static(has_metal):
                is_metal = int(kind == MAT_METAL)
            is_aniso = int(0)
            if wp.static(has_aniso):
                is_aniso = int(kind == MAT_PLASTIC2 or kind == MAT_METAL2 or kind == MAT_TRANS2)
            is_brdf = int(0)
            if wp.static(has_brdf):
                is_brdf = int(kind == MAT_BRTDF)
            is_ashik = int(0)
            if wp.static(has_ashik):
                is_ashik = int(kind == MAT_ASHIK2)
            is_brdf2 = int(0)
            if wp.static(has_brdf2):
                is_brdf2 = int(kind == MAT_PFUNC or kind == MAT_MFUNC or kind == MAT_TFUNC)
            is_wgmd = int(0)
            if wp.static(has_wgmd):
                is_wgmd = int(kind == MAT_WGMDF)
            is_bsdf = int(0)
            if wp.static(has_bsdf):
                is_bsdf = int(kind == MAT_BSDF or kind == MAT_ABSDF)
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
                is_aniso = 0
                is_brdf = 0
                is_ashik = 0
                is_brdf2 = 0
                is_wgmd = 0
                is_bsdf = 0
            snorm = pn                                  # the shading normal, pnorm
            sdot = rod
            hastexture = int(0)
            if wp.static(has_smooth or has_textures):
                if flipped != 0:
                    pert = -pert                        # flipsurface
                if wp.length_sq(pert) > FTINY * FTINY:
                    rn = raynormal(pn, pert, d, rod)
                    snorm = wp.vec3(rn[0], rn[1], rn[2])
                    sdot = rn[3]
                    hastexture = 1
            a6 = float(0.0)
            a7 = float(0.0)
            if wp.static(has_trans):
                if kind == MAT_TRANS or (kind == MAT_TRANS2 and is_aniso != 0):
                    a6 = scene.mat_trans[m]
                    a7 = scene.mat_tspec[m]
            nd = NormDat()
            wd = WgmdDat()
            bd = BsdfDat()
            bs_r = BsdfSample()                         # BSDF: its sampled reflected and transmitted rays
            bs_t = BsdfSample()
            fh = no_func_hit()                          # the hit as a directional function sees it
            uvec = wp.vec3(0.0)
            if wp.static(has_aniso or has_ashik):
                if is_aniso != 0 or is_ashik != 0:      # the orientation, from the flipped surface (one call site)
                    uvec = orientation(scene, scene.mat_funcrow[m], h.inst, uv, d, pn, p_hit, tacc + h.t, rod)
            if wp.static(has_aniso):
                if is_aniso != 0:                       # m_aniso
                    nd = aniso_setup(int(kind == MAT_METAL2), mcolor, spec, rough, scene.mat_vrough[m], a6, a7,
                                     snorm, sdot, d, pn, pert, h.flat, opts.st, uvec)
            if wp.static(has_ashik):
                if is_ashik != 0:                       # m_ashikhmin, oriented as m_aniso
                    nd = ashik_setup(mcolor, scene.mat_color2[m], rough, scene.mat_vrough[m], snorm, sdot, d, pn,
                                     opts.st, uvec)
            if wp.static(has_aniso or has_ashik):
                if nd.badorient != 0:
                    scene.mat_warned[m] = 1             # warned of once after the render (cli.py)
            if wp.static(has_brdf):
                if is_brdf != 0:
                    # m_brdf: the side's diffuse reflectance and the diffuse transmittance times the patterns;
                    # the expressions see the surface as hit (N, Rdot) and the perturbed normal turned to the ray
                    rdc = scene.mat_color[m]
                    if flipped != 0:
                        rdc = scene.mat_color2[m]
                    orod = rod
                    if flipped != 0:
                        orod = -rod
                    fr = scene.mat_funcrow[m]
                    refl = wp.vec3(0.0)                 # the reflection's expressions, then the transmission's
                    trn = wp.vec3(0.0)                  # (a loop: the scene's programs compiled once here)
                    for k in range(fr * 0 + 2):
                        v = brtd_value(scene, fr + k, h.inst, uv, d, h.normal, p_hit, tacc + h.t, orod, snorm, sdot,
                                       pcol)
                        if k == 0:
                            refl = v
                        else:
                            trn = v
                    tdir = d                            # bent by a texture, except for ambient descendants
                    if hastexture != 0 and adepth == 0 and wp.length(d - pert) > 0.0:
                        tdir = wp.normalize(d - pert)
                    nd = brdf_setup(wp.cw_mul(rdc, pcol), wp.cw_mul(scene.mat_color3[m], pcol), refl, trn, snorm,
                                    sdot, d, pn, tdir)
                    if wp.static(has_dirfunc):
                        if scene.mat_dirrow[m] >= 0:
                            fh = func_hit(scene, scene.mat_dirrow[m], h.inst, uv, d, h.normal, p_hit, tacc + h.t,
                                          orod, snorm, sdot, pcol)
            if wp.static(has_brdf2):
                if is_brdf2 != 0:
                    # m_brdf2: no specular rays; its function sees the surface turned to the ray (flipsurface)
                    b = int(BRDF_PLASTIC)
                    if kind == MAT_MFUNC:
                        b = BRDF_METAL
                    elif kind == MAT_TFUNC:
                        b = BRDF_TRANS
                    nd = brdf2_setup(b, mcolor, spec, scene.mat_trans[m], scene.mat_tspec[m], snorm, sdot, pn)
                    fh = func_hit(scene, scene.mat_dirrow[m], h.inst, uv, d, pn, p_hit, tacc + h.t, rod, snorm, sdot,
                                  mcolor)
            if wp.static(has_wgmd):
                if is_wgmd != 0:
                    # m_wgmdf: each component from its own modifier and expressions (the surface as hit)
                    hrod = rod
                    if flipped != 0:
                        hrod = -rod
                    wd = wgmd_hit(scene, m, h.inst, uv, d, h.normal, p_hit, tacc + h.t, hrod, 0, pcol, ptex, mpert,
                                  h.flat, opts.st, int(adepth == 0))
                    nd = wgmd_normdat(wd, pn)
                    if wd.badorient != 0:
                        scene.mat_warned[m] = 1
            if wp.static(has_bsdf):
                if is_bsdf != 0:
                    # m_bsdf: the up vector (its expressions, the surface as hit), the frame about the perturbed
                    # front normal, the specular samples (or their parts below -st, folded into the diffuse)
                    hrod = rod
                    n_front = snorm
                    if flipped != 0:
                        hrod = -rod
                        n_front = -snorm
                    up = bup                            # (a proxy's: found with its thickness)
                    if wp.length_sq(up) == 0.0:
                        up = orientation(scene, scene.mat_funcrow[m], h.inst, uv, d, h.normal, p_hit, tacc + h.t,
                                         hrod)
                        if wp.static(has_placed):
                            if h.inst >= 0:             # m_bsdf: then through the instance's transform (rox)
                                up = wp.transpose(scene.inst_m[h.inst]) * up
                    bd = bsdf_setup(scene.bsdf, scene.mat_bsdf[m], scene.mat_color[m], scene.mat_color2[m],
                                    scene.mat_color3[m], pcol, 1 - flipped, n_front, up, d, rweight, opts.ss)
                    if bd.ok == 0:
                        scene.mat_warned[m] = 1         # "Illegal orientation vector": black
                        end_path = 1
                        continue
                    bd.thick = bthick
                    bd.hn = h.normal
                    thru = float(0.0)
                    if wp.static(has_absdf):
                        if kind == MAT_ABSDF:
                            # aBSDF: its "through" component; a ray of no specular or ambient ancestry (black_src)
                            # goes on straight through with it (TRANS), and the sampled transmission leaves it out
                            bd = compute_through(scene.bsdf, bd)
                            if black_src == 0 and wp.max(bd.cthru) > FTINY:
                                o = rayorigin(bd.cthru, w_spawn, rlvl, opts, rand_at(opts, 59, step, tid))
                                if o.ok != 0 and sp < STACK:
                                    st[sp] = new_row(p_hit - pn * off, d, wp.cw_mul(coef, bd.cthru) * o.scale, cext,
                                                     mstate, o.w, rlvl, black_src, adepth, clip, inside, 0)
                                    sp = sp + 1
                                    thru = 0.265 * bd.cthru[0] + 0.670 * bd.cthru[1] + 0.065 * bd.cthru[2]
                    for k in range(2):                  # reflection, then transmission (one call site)
                        rng_b = wp.rand_init(opts.seed + 1613 * step + 11 + k, tid)
                        bsv = bsdf_sample(scene.bsdf, bd, k, opts.st, thru * float(k), rng_b)
                        if k == 0:
                            bs_r = bsv
                        else:
                            bs_t = bsv
                    nd = bsdf_normdat(bd, bs_r, bs_t, snorm, sdot, pn)
            own_setup = is_aniso + is_brdf + is_ashik + is_brdf2 + is_wgmd + is_bsdf
            if own_setup == 0:
                # m_normal: a perturbed normal is never SP_FLAT (the source's size no longer adds to the roughness)
                nd = normal_setup(is_metal, mcolor, spec, rough, snorm, sdot, d, h.flat * (1 - hastexture), opts.st,
                                  a6, a7, pn, pert)
            if hastexture != 0 and nd.refl != 0 and own_setup == 0:
                if wp.dot(nd.vrefl, pn) <= FTINY:       # mirror would penetrate
                    nd.vrefl = wp.normalize(d + pn * (2.0 * rod))
            # ambient from this side, then (trans) from the other side: multambient
            for side in range(wp.static(2 if has_trans else 1)):
                ac = wp.vec3(0.0)
                sgn = float(1.0)
                if side == 0 and nd.rdiff > FTINY:
                    ac = nd.mcolor * nd.rdiff
                    if nd.rblt != 0:
                        ac = ac + nd.scolor
                if side == 1 and nd.tdiff > FTINY:
                    ac = nd.tcolor * nd.tdiff
                    if nd.tblt != 0:
                        ac = nd.tcolor * nd.trans
                    sgn = -1.0
                anrm = snorm * sgn                      # the hemisphere's (and the records') normal
                if wp.static(has_wgmd):
                    if is_wgmd != 0:                    # WGMDfunc: the diffuse components' own
                        anrm = wd.rd_n
                        if side == 1:
                            anrm = -wd.td_n
                if wp.max(ac) > 0.0:
                    sampled = int(0)
                    if wp.static(has_ambient):
                        # -ai/-ae: the hit object's direct modifier in or out of the list
                        listed_out = int(0)
                        if opts.ambsel != 0:
                            listed_out = opts.amb_skip[h.mat]
                        if adepth < opts.ambounce and opts.ambdiv > 0 and listed_out == 0:
                            onrm = pn * sgn
                            apos = p_hit
                            if wp.static(has_proxy):
                                if side == 1 and is_bsdf != 0:
                                    apos = p_hit + h.normal * bthick    # m_bsdf: the proxy's other side
                            if wp.static(has_cache):
                                a4 = cached_ambient(cache, q, opts, apos, pn, onrm, anrm, ac,
                                                    coef, base, rweight, rlvl, adepth, side, pix, slot, cext,
                                                    mstate)
                                sampled = int(a4[3])
                                if sampled == 1:            # the records' value
                                    color = color + wp.cw_mul(coef, wp.cw_mul(ac, wp.vec3(a4[0], a4[1], a4[2])))
                            else:
                                nw = hemi_divisions(ac, rweight, rweight, opts.ambdiv, opts)
                                n = int(nw[0])
                                if n >= 2:              # a hemisphere of n x n strata, sampled in a wave
                                    request_hemisphere(q, apos, onrm, anrm, ac, wp.cw_mul(base, coef),
                                                       w_spawn, nw[1], n, rlvl, adepth + 1, int(side), pix, slot,
                                                       cext, mstate)
                                    sampled = 1
                                elif n == 1:            # a single sample, followed here
                                    lvl = rlvl + 1 - side   # RAMBIENT counts toward -lr, TAMBIENT not
                                    o = rayorigin(ac, w_spawn, lvl, opts, rand_at(opts, 29 + side, step, tid))
                                    if o.ok != 0 and sp < STACK:
                                        rng = wp.rand_init(opts.seed + 4409 * step + 37 + side, tid)
                                        ux = hemi_ux(onrm, wp.randf(rng))
                                        adir = hemi_dir(onrm, ux, 0, 0, 1, wp.randf(rng), wp.randf(rng))
                                        st[sp] = new_row(apos + onrm * off, adir,
                                                         wp.cw_mul(coef, ac) * o.scale, cext, mstate, o.w, lvl, 1,
                                                         adepth + 1, clip, inside, 0)
                                        sp = sp + 1
                                        sampled = 1
                    if sampled == 0:                    # dumbamb: the constant -av
                        color = color + wp.cw_mul(coef, wp.cw_mul(ac, opts.av))
            if wp.static(has_sources):
                if not (nd.pure != 0 and nd.rdiff <= FTINY and nd.tdiff <= FTINY and fh.row < 0 and is_wgmd == 0) \
                        and opts.ambmode != AMB_SEEDS:
                    smed = shadow_medium(opts, cext, mstate, ray_albedo(mstate, opts.ma, scene.mist_albedo))
                    dres = direct(scene, nd, p, d, rweight, opts.ds, opts.dj, opts.seed + 31 * step, tid,
                                  opts.bv, clip, inside, off, smed, fh, wd, bd)
                    color = color + wp.cw_mul(coef, wp.vec3(dres[0], dres[1], dres[2]))
                    nrays = nrays + int(dres[3])
            # the specular children: reflected (REFLECTED or SPECULAR) and, for trans, transmitted
            child = wp.vec3(0.0)
            child_black = black_src
            if nd.refl != 0 and nd.pure != 0:
                child = nd.vrefl
            wgmd = float(1.0)                           # gaussamp's W-G-M-D factor at -ss above 1.5
            if nd.refl != 0 and nd.pure == 0 and nd.rblt == 0:
                rng = wp.rand_init(opts.seed + 977 * step + 5, tid)
                # -ss above 1.5: rpict takes nstarget samples, each weighted 2 / (1 + rod / (out . N)), and
                # scales their sum by nstarget / ntrials; one trial so weighted (none if it goes below the
                # surface) has the same expectation
                nstarget = int(1)
                if opts.ss > 1.5:
                    nstarget = int(opts.ss * rweight + 0.5)
                    sw = rweight * wp.min(1.0, wp.max(nd.scolor))      # the sample ray's weight
                    if sw <= opts.lw * float(nstarget):
                        nstarget = int(sw / opts.lw)
                ntries = 10
                if nstarget > 1 and is_ashik == 0:
                    ntries = 1
                for trial in range(ntries):
                    r0 = wp.randf(rng)
                    r1 = wp.randf(rng)
                    if is_wgmd != 0:
                        if wp.static(has_wgmd):
                            child = wgmd_refl_sample(wd, d, pn, r0, r1, opts.ss)
                    elif is_ashik != 0:
                        if wp.static(has_ashik):
                            # ashiksamp: the specular colour is the sample's whole coefficient; its
                            # nstarget samples (each 1 / nstarget) average to one accepted sample's value
                            child = ashiksamp_dir(nd, d, pn, r0, r1)
                    elif wp.static(has_aniso):
                        if is_aniso != 0:
                            child = agaussamp_dir(nd, d, pn, r0, r1, opts.ss)
                        else:
                            child = gaussamp_dir(nd, d, pn, r0, r1, opts.ss)
                    else:
                        child = gaussamp_dir(nd, d, pn, r0, r1, opts.ss)
                    if wp.length_sq(child) > 0.0:
                        break
                if nstarget > 1 and wp.length_sq(child) > 0.0 and is_ashik == 0:
                    wgmd = 2.0 / (1.0 + rod / wp.dot(child, pn))
                child_black = 1
            ccoef = nd.scolor * wgmd
            if wp.static(has_bsdf):
                if is_bsdf != 0 and wp.length_sq(bs_r.d) > 0.0:
                    child = bs_r.d                      # sample_sdcomp's RSPECULAR ray
                    child_black = 1
            clvl = rlvl + 1                             # REFLECTED, SPECULAR count toward -lr
            corg = p
            if wp.static(has_trans):
                # trans: the transmitted ray, pure (TRANS) or one sample (SPECULAR)
                tchild = wp.vec3(0.0)
                tinc = int(0)
                tpure = nd.pure                         # (WGMDfunc's two specular parts differ)
                if wp.static(has_wgmd):
                    if is_wgmd != 0:
                        tpure = int((wd.flags & SP_TPURE) != 0)
                if nd.tran != 0 and nd.tblt == 0:
                    if tpure != 0:
                        tchild = nd.prdir
                    else:
                        rngt = wp.rand_init(opts.seed + 1499 * step + 7, tid)
                        for trial in range(10):
                            r0 = wp.randf(rngt)
                            r1 = wp.randf(rngt)
                            if is_wgmd != 0:
                                if wp.static(has_wgmd):
                                    tchild = wgmd_trans_sample(wd, pn, r0, r1, opts.ss)
                            elif wp.static(has_aniso):
                                if is_aniso != 0:
                                    tchild = agaussamp_trans(nd, pn, r0, r1, opts.ss)
                                else:
                                    tchild = gaussamp_trans(nd, pn, r0, r1, opts.ss)
                            else:
                                tchild = gaussamp_trans(nd, pn, r0, r1, opts.ss)
                            if wp.length_sq(tchild) > 0.0:
                                break
                        tinc = 1
                if wp.static(has_bsdf):
                    if is_bsdf != 0 and wp.length_sq(bs_t.d) > 0.0:
                        tchild = bs_t.d                 # its TSPECULAR ray
                        tinc = 1
                tcoef = nd.tscolor
                torg = p_hit - pn * off
                if wp.static(has_proxy):
                    if is_bsdf != 0 and bthick != 0.0:
                        torg = p_hit - h.normal * bthick    # sample_sdcomp: past the proxied geometry
                if wp.length_sq(tchild) > 0.0:
                    tblack = wp.max(black_src, tinc)
                    if wp.length_sq(child) == 0.0:      # the only child
                        child = tchild
                        ccoef = tcoef
                        clvl = rlvl + tinc
                        corg = torg
                        child_black = tblack
                    else:                               # both: the transmitted one waits
                        o = rayorigin(tcoef, w_spawn, rlvl + tinc, opts, rand_at(opts, 41, step, tid))
                        if sp < STACK and o.ok != 0:
                            st[sp] = new_row(torg, tchild, wp.cw_mul(coef, tcoef) * o.scale, cext, mstate, o.w,
                                             rlvl + tinc, tblack, adepth, clip, inside, 0)
                            sp = sp + 1
            if wp.length_sq(child) == 0.0:
                end_path = 1
                continue
            o = rayorigin(ccoef, w_spawn, clvl, opts, rand_at(opts, 43, step, tid))
            if o.ok == 0:
                end_path = 1
                continue
            coef = wp.cw_mul(coef, ccoef) * o.scale
            rweight = o.w
            rlvl = clvl
            black_src = child_black
            org = corg
            d = child
        res = PathResult()
        res.color = color
        res.depth = depth
        res.nrays = nrays
        return res

    @wp.kernel(enable_backward=False, module=module)
    def render_kernel(scene: SceneGPU, view: ViewGPU, lastview: ViewGPU, opts: OptsGPU, cache: AmbCache, q: AmbQueue,
                      width: int, height: int, y0: int, out: wp.array(dtype=wp.vec4), nrays: wp.array(dtype=wp.int64),
                      az: int):
        """One pixel's path per thread; or, with az > 0, Accelerad's -az seeds: one path per direction of
        az/2 x az of equal solid angle around the eye (one kernel, so trace_path is compiled once)."""
        tid = wp.tid()
        one = wp.vec3(1.0)
        org = view.vp
        d = wp.vec3(0.0)
        rmax = float(0.0)
        path = tid                           # the path's random-number stream
        if az > 0:
            i = tid // az
            j = tid % az
            cost = 1.0 - 2.0 * (float(i) + 0.5) / float(az // 2)
            sint = wp.sqrt(wp.max(0.0, 1.0 - cost * cost))
            phi = 2.0 * PI * (float(j) + 0.5) / float(az)
            d = wp.vec3(sint * wp.cos(phi), sint * wp.sin(phi), cost)
        else:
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
            if opts.pm > FTINY:                  # motion blur (rpict's pixvalue): toward the previous view's ray
                lr = viewray(lastview, x, y)
                if lr.rmax >= -FTINY:
                    dd = opts.pm * (0.5 - wp.randf(rng))
                    r.rmax = (1.0 - dd) * r.rmax + dd * lr.rmax
                    r.org = (1.0 - dd) * r.org + dd * lr.org
                    dv = (1.0 - dd) * r.dir + dd * lr.dir
                    if wp.length(dv) == 0.0:
                        out[tid] = wp.vec4(0.0)
                        return
                    r.dir = wp.normalize(dv)
            if opts.pd > FTINY:                  # depth of field
                r = jitteraperture(view, r, opts.pd, wp.randf(rng), wp.randf(rng), wp.randf(rng))
                if r.rmax < 0.0:
                    out[tid] = wp.vec4(0.0)
                    return
            org = r.org
            d = r.dir
            rmax = r.rmax
            path = tid + y0 * width
        # one call site: where trace_path is inlined (RPICT_GPU_INLINE_PATH), one copy in this kernel
        res = trace_path(scene, opts, cache, q, org, d, rmax, path, one, 1.0, 0, 0, 0, one, tid, -1, opts.me,
                         int(has_medium))
        if az == 0:
            out[tid] = wp.vec4(res.color[0], res.color[1], res.color[2], res.depth)
        wp.atomic_add(nrays, 0, wp.int64(res.nrays))

    kernels = [render_kernel]
    if has_ambient:
        kernels.extend(make_hemisphere_kernels(key, trace_path, module))
    _kernels[key] = kernels
    return kernels


@dataclass
class RenderResult:
    pixels: np.ndarray        # (height, width, 3) float32, row 0 = top
    depth: np.ndarray         # (height, width) float32, first-hit distance
    seconds: float
    rays: int
    cache_stats: object = None    # ambient.irradiance.CacheStats with -aa > 0
    gathered: int = 0             # hemispheres sampled for the pixels (-aa 0: all; with the cache: the infill)
    uncovered: np.ndarray | None = None   # (height, width): hemispheres the pixel's own paths asked for
    records: dict | None = None   # with the cache: its records (device frame), for the next frame of -S


def render_features(compiled, opts: OptsGPU) -> frozenset:
    """The feature set of the kernels a render needs: the scene's, whether
    there is a global medium, whether ambient bounces are computed, and whether through the cache."""
    f = compiled.features
    if has_global_medium(opts.me) and "mist" not in f:     # rayparticipate: -me, a global medium (mist
        f = f | {"medium"}                                   # compiles the same code)
    if opts.ambounce > 0 and opts.ambdiv > 0:
        f = f | {"ambient"}
        if opts.ambacc > FTINY:
            f = f | {"ambcache"}
    return f


def render(compiled, view_gpu: ViewGPU, opts: OptsGPU, width: int, height: int, device,
           progress=None, cache_opts=None, view=None, ambfile=None, others=(), keep_records=False,
           first_row: int = 0, lastview: ViewGPU | None = None, processes: int = 1) -> RenderResult:
    """Render every pixel (in bands of scanlines, for progress reports).
    With the cache (-aa > 0), ``cache_opts`` (the command line's options:
    -ac, -an, -at, -ax, -al, -ar, -ab, -ad, -lr, -lw) builds it first
    (``view``, the radparse View, decides the records' placement).
    ``ambfile`` = (path, its records or None, the header's option line, a
    list for append_records' notes or None where the file is read-only):
    -af, whose records are used and to which the new ones are appended.
    ``others``: (compiled scene, device) pairs of further devices: each level's records are made on all of
    them (ambient.irradiance.DeviceShare) and gathered on ``device``, the finished cache is copied to each, and
    the picture's rows are split evenly among all of them, rendered at once.  ``keep_records``: the result
    carries the cache's records (-S: the next frame starts from them).  ``first_row``: the scanlines above it
    (from the top) are not rendered (-r: salvaged from a killed run; their pixels are left for the caller).
    ``lastview``: the previous frame's view, toward whose rays -pm (opts.pm) blurs.  ``processes`` > 1 (-n N
    on the CPU, where ``others`` is empty): each level's records and the picture's rows are split among that
    many forked processes (rpict_gpu.forked)."""
    features = render_features(compiled, opts)
    kernels = make_kernel(features)
    ambient = "ambient" in features
    t0 = time.perf_counter()
    counter = wp.zeros(1, dtype=wp.int64, device=device)
    stats = None
    if "ambcache" in features:
        from .ambient.irradiance import DeviceShare, build_cache
        share = DeviceShare(others, kernels, _opts_on, processes) if (others or processes > 1) else None
        if share is not None:                           # each level's records split too
            for k in kernels:                           # (loaded before any fork: compiled once)
                wp.load_module(k.module, device=device)
        store, stats = build_cache(compiled, view_gpu, opts, cache_opts, width, height, device, kernels, counter,
                                   view=view, preload=None if ambfile is None else ambfile[1], share=share,
                                   on_stage=getattr(progress, "stage", None))
        writes = ambfile is not None and ambfile[3] is not None
        records = store.numpy() if (writes or keep_records) else None
        if writes:                                      # -af: the records made here go to the file
            from .ambient.ambfile import append_records
            rec = dict(records, pos=records["pos"] + compiled.origin)     # world positions in the file
            append_records(ambfile[0], ambfile[2], {k: v[stats.loaded:] for k, v in rec.items()}, ambfile[3])
        if ambfile is not None and ambfile[0] is None:
            stats.loaded_from = "the frames before"       # -S: one cache for the sequence
        cache = store.cache
        if not keep_records:
            records = None
    else:
        store = None
        records = None
        cache = empty_cache(device)
    opts.ambmode = AMB_LOOKUP
    parts = [(compiled, device, cache, opts, counter)]
    if others:                              # the picture split over several devices: the cache copied to each
        from .ambient.cache import copy_store
        kept = []                           # the copies' stores own their Bvhs (the caches hold only their ids)
        for comp_k, dev_k in others:
            store_k = copy_store(store, dev_k) if store is not None else None
            kept.append(store_k)
            cache_k = store_k.cache if store_k is not None else empty_cache(dev_k)
            opts_k = _opts_on(opts, dev_k)
            parts.append((comp_k, dev_k, cache_k, opts_k, wp.zeros(1, dtype=wp.int64, device=dev_k)))
    result = np.full((height, width, 4), np.nan, dtype=np.float32)     # (NaN: not rendered yet)
    uncovered = np.zeros((height, width), np.float32)
    result[:first_row] = 0.0
    bounds = np.linspace(first_row, height, len(parts) + 1).round().astype(int)
    # each device its own rows: at once on distinct CUDA devices (a thread each, the modules loaded first;
    # Warp's launches and copies leave the GIL free), one after another elsewhere (two threads launching
    # on Warp's CPU device at once crash it)
    if processes > 1 and len(parts) == 1:
        gathered = _gather_forked(compiled, view_gpu, opts, cache, kernels, ambient, width, height, first_row,
                                  processes, device, counter, result, uncovered, progress, lastview)
        return RenderResult(pixels=np.ascontiguousarray(result[..., :3]), depth=result[..., 3].copy(),
                            seconds=time.perf_counter() - t0, rays=int(counter.numpy()[0]), cache_stats=stats,
                            gathered=gathered, uncovered=uncovered, records=records)
    jobs = [(part, int(bounds[k]), int(bounds[k + 1])) for k, part in enumerate(parts)]
    devices = [part[1] for part in parts]
    concurrent = len(parts) > 1 and all(d.is_cuda for d in devices) and len(set(map(str, devices))) == len(devices)
    if concurrent:
        for d in devices:
            for k in kernels:
                wp.load_module(k.module, device=d)
    gathered = [0] * len(jobs)

    def do(k):
        (comp_k, dev_k, cache_k, opts_k, counter_k), r0, r1 = jobs[k]
        gathered[k] = _gather_rows(comp_k, view_gpu, opts_k, cache_k, kernels, ambient, width, height, r0, r1, dev_k,
                                   counter_k, result, uncovered,
                                   _share_progress(progress, first_row, r0, r1, height) if k == 0 else None, lastview)
    if not concurrent:
        try:
            for k in range(len(jobs)):
                do(k)
        except KeyboardInterrupt as e:          # a signal: the finished scanlines go with it (rpict leaves them)
            e.finished = finished_rows(result)
            raise
    else:
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(len(jobs)) as pool:
            list(pool.map(do, range(len(jobs))))
    rays = sum(int(part[4].numpy()[0]) for part in parts)
    gathered = sum(gathered)
    seconds = time.perf_counter() - t0
    del store
    return RenderResult(pixels=np.ascontiguousarray(result[..., :3]), depth=result[..., 3].copy(),
                        seconds=seconds, rays=rays, cache_stats=stats, gathered=gathered, uncovered=uncovered,
                        records=records)


def finished_rows(result: np.ndarray) -> np.ndarray:
    """The scanlines rendered so far from the top (their values; of ``result``'s value and distance), as a
    killed rpict's file keeps them; rows not rendered yet hold NaN."""
    undone = np.isnan(result[:, :, 0]).any(axis=1)
    n = int(np.argmax(undone)) if undone.any() else len(result)
    return result[:n, :, :3].copy()


def _opts_on(opts: OptsGPU, device) -> OptsGPU:
    """A copy of the device options whose arrays are on ``device``."""
    o = OptsGPU()
    for name in OptsGPU.vars:
        v = getattr(opts, name)
        if isinstance(v, wp.array):
            v = wp.array(v.numpy(), dtype=v.dtype, device=device)
        setattr(o, name, v)
    return o


def _share_progress(progress, first_row: int, r0: int, r1: int, height: int):
    """The progress of rows [r0, r1), the first share of a split picture, reported as the whole picture's."""
    if progress is None or r1 <= r0 or (r0 == first_row and r1 == height):
        return progress
    return lambda y, h, rays=0: progress(first_row + (y - r0) * (height - first_row) // (r1 - r0), h, rays)


def _gather_forked(compiled, view_gpu, opts, cache, kernels, ambient: bool, width: int, height: int, first_row: int,
                   processes: int, device, counter, result: np.ndarray, uncovered: np.ndarray, progress=None,
                   last_view=None) -> int:
    """_gather_rows with the rows split among ``processes`` forked copies of this one, at once (-n N on the
    CPU); their rows, uncovered counts and rays gathered here.  Returns the hemispheres gathered."""
    from .forked import run_forked
    bounds = np.linspace(first_row, height, processes + 1).round().astype(int)
    for k in kernels:                                   # (loaded before the fork: compiled once)
        wp.load_module(k.module, device=device)

    def task(k):
        r0, r1 = int(bounds[k]), int(bounds[k + 1])

        def rows():
            rays0 = int(counter.numpy()[0])
            made = _gather_rows(compiled, view_gpu, opts, cache, kernels, ambient, width, height, r0, r1, device,
                                counter, result, uncovered,
                                _share_progress(progress, first_row, r0, r1, height) if k == 0 else None, last_view)
            if k == 0:
                return made
            return result[r0:r1].copy(), uncovered[r0:r1].copy(), made, int(counter.numpy()[0]) - rays0
        return rows
    gathered, *theirs = run_forked([task(k) for k in range(processes)])
    for k, (px, unc, made, rays) in enumerate(theirs, 1):
        r0, r1 = int(bounds[k]), int(bounds[k + 1])
        result[r0:r1] = px
        uncovered[r0:r1] = unc
        gathered += made
        counter.assign(counter.numpy() + rays)
    return gathered


def _gather_rows(compiled, view_gpu, opts, cache, kernels, ambient: bool, width: int, height: int, r0: int, r1: int,
                 device, counter, result: np.ndarray, uncovered: np.ndarray, progress=None, last_view=None) -> int:
    """Rows [r0, r1) of the picture on ``device`` (in bands of scanlines), into ``result`` (value and first-hit
    distance) and ``uncovered``; returns the hemispheres gathered (the final gather's infill, with the cache)."""
    rows = r1 - r0
    if rows <= 0:
        return 0
    band = max(1, min(rows, (1 << 20) // max(width, 1)))
    if ambient:                              # a band's hemispheres: about 512 strata per pixel
        band = max(1, min(band, (1 << 16 if device.is_cuda else 1 << 12) // max(width, 1)))
    # about 20 bands over the picture, for progress reports and the scanlines a signal leaves written; not
    # with hemispheres, whose bands are fixed (their random numbers follow the bands' queues)
    if not ambient:
        band = max(1, min(band, (height + 19) // 20))
    out = wp.empty(band * width, dtype=wp.vec4, device=device)
    capacity = 2 * band * width + 64
    hemis = accum = None
    no_queue = None if ambient else new_queue(1, device)       # -ab 0: the kernel's queue argument, unused
    gathered = 0
    budget = (1 << 24) if device.is_cuda else (1 << 20)
    for y0 in range(r0, r1, band):
        n = min(band, r1 - y0)
        for attempt in range(8):
            if ambient and hemis is None:
                hemis = Hemispheres(kernels[1:], device, capacity, budget)
                accum = wp.zeros(band * width, dtype=wp.vec3, device=device)
            q = hemis.queues[0] if ambient else no_queue
            q.count.zero_()
            rays_before = int(counter.numpy()[0]) if ambient else 0
            wp.launch(kernels[0], dim=n * width, inputs=[compiled.gpu, view_gpu, last_view or view_gpu, opts, cache,
                                                       q, width, height, y0, out, counter, 0], device=device)
            if not ambient:
                break
            accum.zero_()
            try:
                nq = min(int(q.count.numpy()[0]), q.capacity)
                own_pix = q.pix.numpy()[:nq][q.parent.numpy()[:nq] < 0] if nq else None
                hemis.run(compiled.gpu, opts, cache, accum, counter, max_waves=opts.ambounce + 1)
                gathered += nq               # (counted once the band went through: not again on a retry)
                if nq:                       # where the pixels' own paths asked (the infill, with the cache)
                    np.add.at(uncovered.reshape(-1), y0 * width + own_pix, 1)
                break
            except Overflow:                 # more hemispheres than room: again, with more room
                counter.assign(np.array([rays_before], dtype=np.int64))
                capacity *= 4
                hemis = None
        band_px = out.numpy()[: n * width].reshape(n, width, 4)
        if ambient:
            band_px[..., :3] += accum.numpy()[: n * width].reshape(n, width, 3)
        result[y0:y0 + n] = band_px
        if progress is not None:
            progress(y0 + n, height, int(counter.numpy()[0]))
    return gathered
