"""Direct light from the light sources (rt/source.c direct, rt/srcsamp.c).

For each source, the shading point partitions it as Radiance does
(``flatpart``/``flt_partit`` for polygons: a cell is halved while the point
is nearer to its centre than (2 rweight / ds) times the cell's size; spheres
and distant sources are one cell, ``nopart``).  Each cell gives one sample
(``nextssamp``: the cell centre, jittered by -dj), its solid angle, the
material's coefficient and a shadow ray, which must reach the source itself.

Radiance tests only the brightest samples (-dt, -dc) and estimates the rest
from each source's past hit rate; here every sample's shadow ray is traced,
which is Radiance's estimate with -dt 0: the same expectation, and never
biased by another pixel's history.

The partition tree (at most MAXSPART = 64 leaves, depth 6) is walked depth
first without recursion: a node is the path of halves from the root, and its
cell is recomputed from the path (six steps at most).
"""

from __future__ import annotations

import warp as wp

from .compile import (MAXMISTSRC, MAT_ABSDF, MAT_BRTDF, MAT_BSDF, MAT_DIELECTRIC, MAT_GLASS, MAT_ILLUM, MAT_INTERFACE,
                      MAT_MIRROR, MAT_MIST, MAT_MIX, MAT_PRISM1, MAT_PRISM2, MAT_SPOT, MAT_TRANS, MAT_WGMDF, NO_ALT,
                      SRC_CYL, SRC_DISTANT, SRC_FLAT, SRC_SPHERE, SceneGPU)
from .materials.dielectric import dielectric_split, media, reabsorb
from .materials.glass import glass_coefs
from .materials.prism import make_prism_relay
from .materials.aniso import diraniso
from .materials.ashikhmin import CIE_RGB, dirashik
from .materials.antimatter import shadow_antimatter
from .materials.brdf import dirbrdf, dirfunc_wanted
from .materials.bsdf import BsdfDat
from .materials.normal import NormDat, dirnorm, raynormal, trans_shadow
from .materials.wgmdf import WgmdDat, dirwgmdf
from .medium import MAXSSAMP, NO_MEDIUM, ShadowMedium, extinction_factor, hg_phase, mist_crossing
from .patterns.apply import FuncHit
from .trace import FHUGE, Hit, cone_solid_angle, surface_offset

MAXSPART = 64
MAXRELAY = 8        # mirrors a virtual source's shadow ray is relayed by, at most (-dr)


@wp.struct
class ShadowPath:
    trans: wp.vec3  # what of the target is left (0: blocked or missed)
    p: wp.vec3      # where the ray reached it
    n: wp.vec3      # its normal there
    t: float        # the last segment's length (FHUGE: a distant source)
    d: wp.vec3      # the ray's direction there (dielectrics bend it)
    clip: int       # its antimatter state there (materials/antimatter.py)
    inside: int
    med: ShadowMedium   # and its medium there (a virtual source's next segment starts in it)


@wp.struct
class Cell:
    cu: int     # centre and size in 1/MAXSPART units (srcsamp.c cent[], size[])
    cv: int
    su: int
    sv: int
    leaf: int   # flt_partit: this node is a leaf
    axis: int   # 0 split U, 1 split V


@wp.func
def flat_cell(path: int, depth: int, org: wp.vec3, sloc: wp.vec3, ssu: wp.vec3, ssv: wp.vec3,
              du2_0: float, dv2_0: float, cyl: int) -> Cell:
    """The cell at the end of ``path`` (bit k = upper half at depth k):
    flt_partit for flat sources, cyl_partit (U splits only) for cylinders."""
    c = Cell()
    c.cu = 0
    c.cv = 0
    c.su = MAXSPART
    c.sv = MAXSPART
    mp = int(MAXSPART)
    for k in range(depth + 1):
        fu = float(c.su) / float(MAXSPART)
        fv = float(c.sv) / float(MAXSPART)
        du2 = du2_0 * fu * fu
        dv2 = dv2_0 * fv * fv
        cent = sloc + ssu * (float(c.cu) / float(MAXSPART)) + ssv * (float(c.cv) / float(MAXSPART))
        d2 = wp.length_sq(org - cent)
        if cyl != 0:
            c.leaf = int(mp < 2 or d2 >= du2)
            c.axis = 0
        else:
            c.leaf = int(mp < 2 or (d2 >= du2 and d2 >= dv2))
            c.axis = int(not (du2 > dv2))
        if k == depth or c.leaf != 0:
            return c
        upper = (path >> k) & 1
        if c.axis == 0:
            c.su = c.su >> 1
            if upper != 0:
                c.cu = c.cu + c.su
            else:
                c.cu = c.cu - c.su
        else:
            c.sv = c.sv >> 1
            if upper != 0:
                c.cv = c.cv + c.sv
            else:
                c.cv = c.cv - c.sv
        mp = mp >> 1
    return c


def make_transmit(has_glass: bool, material_pattern, has_patterns: bool, brtd_value=None, has_smooth: bool = False,
                  mix_coefficient=None, raytexture=None, has_mist: bool = False, wgmd_shadow=None,
                  absdf_orientation=None, has_placed: bool = False, bsdf=None):
    """``material_pattern`` (patterns.apply): the scene's patterns, which change glass's and trans's
    transmission where ``has_patterns`` (some glass or trans has them: m_normal's mcolor includes them);
    ``brtd_value`` (patterns.apply make_brtd_func): where the scene has BRTDfunc, whose transmission
    expressions give what shadow rays keep; ``has_smooth``: meshes with normals, whose interpolated normal
    sets glass's coefficients (o_mesh's perturbation); ``raytexture`` (patterns.apply): where some glass
    has a texture, whose perturbed normal sets its coefficients as m_glass's pdot (the shadow ray goes on
    unbent); ``mix_coefficient``: where the scene has mixtures of materials, whose sides' transmissions are
    mixed; ``has_mist``: mist volumes, whose boundaries pass shadow rays (shadow_path changes their medium);
    ``wgmd_shadow`` (materials.wgmdf make_wgmd_hit): where the scene has WGMDfunc, what shadow rays keep;
    ``absdf_orientation`` (patterns.apply make_orientation_func): where the scene has aBSDF, whose up vector sets
    the frame its "through" component (what shadow rays keep) is found in (materials/bsdf.py), turned by an
    instance's transform where ``has_placed`` (the placements' transforms are on the device); ``bsdf``
    (materials.bsdf make_bsdf): the scene's BSDF functions, for aBSDF."""
    has_absdf = absdf_orientation is not None
    bsdf_setup, compute_through = (bsdf.setup, bsdf.through) if has_absdf else (None, None)
    has_brdf = brtd_value is not None
    has_textures = raytexture is not None
    has_mixmat = mix_coefficient is not None
    has_wgmd = wgmd_shadow is not None

    @wp.func
    def transmit_row(scene: SceneGPU, h: Hit, m0: int, o: wp.vec3, d: wp.vec3, bv: int) -> wp.vec4:
        """What a shadow ray keeps passing surface ``h`` of material row m0 that is not its source: (factor, 1)
        for void, another source's illum, mist, trans (its specular transmission), BRTDfunc (its transmission
        expressions), WGMDfunc (its pure transmission) or glass (m_glass's transmission, unrefracted); (0, 0) if
        it is opaque."""
        m = m0
        if m >= 0 and scene.mat_kind[m] == MAT_ILLUM:
            m = scene.mat_alt[m]             # passillum: another source's illum is its alternate
        if m >= 0 and scene.mat_kind[m] == MAT_MIRROR and scene.mat_alt[m] != NO_ALT:
            m = scene.mat_alt[m]             # m_mirror: a shadow ray sees the alternate material
        if m < 0:
            return wp.vec4(1.0, 1.0, 1.0, 1.0)
        kind = scene.mat_kind[m]
        if wp.static(has_mist):
            if kind == MAT_MIST:
                return wp.vec4(1.0, 1.0, 1.0, 1.0)
        if wp.static(has_wgmd):
            if kind == MAT_WGMDF:
                return wgmd_shadow(scene, m, h, o, d, bv)
        shades = int(kind == MAT_TRANS)
        if wp.static(has_brdf):
            if kind == MAT_BRTDF:
                shades = 1
        if wp.static(has_glass):
            if kind == MAT_GLASS:
                shades = 1
        if wp.static(has_absdf):
            if kind == MAT_ABSDF:
                shades = 1
        if shades == 0:
            if kind == MAT_BSDF and ((bv == 0 and wp.dot(d, h.normal) > 0.0) or scene.mat_trans[m] > 0.0):
                return wp.vec4(1.0, 1.0, 1.0, 1.0)   # m_bsdf: a back face under -bv-, or a proxy, is passed
            return wp.vec4(0.0)                  # opaque
        rod = -wp.dot(d, h.normal)
        if bv == 0 and (rod < 0.0 or (kind == MAT_GLASS and rod <= 0.0)) and kind != MAT_BRTDF:
            return wp.vec4(1.0, 1.0, 1.0, 1.0)   # raytrans (m_brdf has no back-face test)
        # the patterns' colour (r->pcol) and, for glass, the normal's perturbation (r->pert): one raytexture
        # call for all three materials (each call site compiles the scene's patterns again)
        pcol = wp.vec3(1.0)
        pert = wp.vec3(0.0)
        if wp.static(has_textures):
            tx = raytexture(scene, m, h.inst, wp.vec2(0.0), d, h.normal, o + d * h.t, h.t, rod)
            pcol = tx.col
            pert = tx.pert
        elif wp.static(has_patterns):
            pcol = material_pattern(scene, m, h.inst, d, h.normal, o + d * h.t, h.t, rod)
        if wp.static(has_absdf):
            if kind == MAT_ABSDF:
                # m_bsdf for a shadow ray at an aBSDF: its through component, straight on (none: blocked)
                up = absdf_orientation(scene, scene.mat_funcrow[m], h.inst, wp.vec2(0.0), d, h.normal, o + d * h.t,
                                       h.t, rod)
                if wp.static(has_placed):
                    if h.inst >= 0:
                        up = wp.transpose(scene.inst_m[h.inst]) * up
                nf = h.normal
                bd = bsdf_setup(scene.bsdf, scene.mat_bsdf[m], wp.vec3(0.0), wp.vec3(0.0), wp.vec3(0.0), pcol,
                                int(rod > 0.0), nf, up, d, 1.0, 1.0)
                bd = compute_through(scene.bsdf, bd)
                return wp.vec4(bd.cthru[0], bd.cthru[1], bd.cthru[2], float(wp.max(bd.cthru) > 0.0))
        if kind == MAT_TRANS:
            t = trans_shadow(wp.cw_mul(scene.mat_color[m], pcol), scene.mat_spec[m], scene.mat_rough[m],
                             scene.mat_trans[m], scene.mat_tspec[m], wp.abs(rod))
            return wp.vec4(t[0], t[1], t[2], float(wp.max(t) > 0.0))
        if wp.static(has_brdf):
            if kind == MAT_BRTDF:
                # m_brdf's transmitted ray for a shadow ray: unperturbed, its expressions at this hit (NxP: the
                # normal turned to the ray; a texture's perturbation of it is not applied here)
                pn = h.normal
                if rod < 0.0:
                    pn = -pn
                t = brtd_value(scene, scene.mat_funcrow[m] + 1, h.inst, wp.vec2(0.0), d, h.normal, o + d * h.t,
                               h.t, rod, pn, wp.abs(rod), pcol)
                return wp.vec4(t[0], t[1], t[2], float(wp.max(t) > 0.0))
        if wp.static(has_glass):                # glass (the only kind left)
            gdot = wp.abs(rod)
            gp = pert
            if wp.static(has_smooth):
                if h.face >= 0 and wp.length_sq(scene.tri_n0[h.face]) > 0.0:
                    ni = wp.normalize(h.u * scene.tri_n0[h.face] + h.v * scene.tri_n1[h.face]
                                      + (1.0 - h.u - h.v) * scene.tri_n2[h.face])
                    gp = gp + ni - h.normal
            if wp.static(has_smooth or has_textures):
                gn = h.normal
                if rod < 0.0:                       # flipsurface
                    gn = -gn
                    gp = -gp
                if wp.length_sq(gp) > 1.0e-12:      # m_glass's pdot, from raynormal
                    gdot = raynormal(gn, gp, d, wp.abs(rod))[3]
            gc = glass_coefs(scene.mat_color[m], scene.mat_spec[m], gdot)
            gc.trans = wp.cw_mul(gc.trans, pcol)    # m_glass: the coefficient times the patterns
            return wp.vec4(gc.trans[0], gc.trans[1], gc.trans[2], 1.0)
        return wp.vec4(0.0)

    @wp.func
    def transmit(scene: SceneGPU, h: Hit, o: wp.vec3, d: wp.vec3, bv: int) -> wp.vec4:
        """transmit_row for the surface's material; a mixture of materials (raymixture) keeps its sides'
        transmissions mixed by its coefficient (a side that is itself a mixture: opaque here).  One call site
        of transmit_row (a loop over the sides)."""
        m = h.mat
        nsides = int(1)
        c = float(1.0)
        if wp.static(has_mixmat):
            if m >= 0 and scene.mat_kind[m] == MAT_MIX:
                uv = wp.vec2(0.0)
                c = mix_coefficient(scene, scene.mat_funcrow[m], h.inst, uv, d, h.normal, o + d * h.t, h.t,
                                    -wp.dot(d, h.normal))
                nsides = 2
        t = wp.vec3(0.0)
        passed = float(0.0)
        for k in range(nsides):
            mk = m
            w = float(1.0)
            if nsides == 2:                     # the foreground, then the background
                mk = scene.mat_alt[m]
                w = c
                if k == 1:
                    mk = scene.mat_alt2[m]
                    w = 1.0 - c
                if w <= 1.0e-6:
                    continue
            f = transmit_row(scene, h, mk, o, d, bv)
            t = t + wp.vec3(f[0], f[1], f[2]) * w
            passed = wp.max(passed, f[3])
        return wp.vec4(t[0], t[1], t[2], passed)

    return transmit


def make_direct(intersect, has_distant: bool, has_glass: bool, has_dielectric: bool, material_pattern,
                has_patterns: bool, has_transmit_patterns: bool, has_aniso: bool = False, brtd_value=None,
                has_smooth: bool = False, has_virtual: bool = False, has_mirror_patterns: bool = False,
                has_clip: bool = False, mix_coefficient=None, has_ashik: bool = False, has_medium: bool = False,
                raytexture=None, dir_function=None, has_mist: bool = False, wgmd_shadow=None, redirect=None,
                bsdf=None, absdf_orientation=None, has_placed: bool = False):
    """``material_pattern`` (patterns.apply): the scene's patterns; ``has_patterns``: some light source has
    them (its shadow rays evaluate them); ``has_transmit_patterns``: some glass, trans, dielectric or interface
    has (they change what shadow rays keep through it); ``has_aniso``: plastic2, metal2 or trans2 (diraniso);
    ``brtd_value``: BRTDfunc's expressions, where the scene has it (dirbrdf, and its shadow rays);
    ``has_virtual``: virtual sources (virtuals.py), relayed by mirrors, which ``has_mirror_patterns``;
    ``has_clip``: antimatter, whose clip sets shadow rays carry (materials/antimatter.py);
    ``mix_coefficient``: mixtures of materials' coefficients, where the scene has them; ``has_ashik``:
    ashik2 (dirashik); ``has_medium``: the global medium of -me, which absorbs shadow rays (medium.py);
    ``raytexture``: where some glass has a texture (make_transmit); ``dir_function`` (patterns.apply
    make_dirfunc_funcs): where some material has a directional function of the source (BRTDfunc's, plasfunc's
    and its kin's: m_brdf.c, whose materials then need dirbrdf); ``has_mist``: mist volumes (m_mist), whose
    boundaries change what shadow rays are absorbed by, and whose sources scatter into rays (source_scatter);
    ``wgmd_shadow``: WGMDfunc's shadow rays, where the scene has it (whose coefficient is dirwgmdf's);
    ``redirect`` (patterns.apply make_redirect_func): where some virtual source is relayed by a prism
    (materials/prism.py), which redirects its shadow rays; ``bsdf`` (materials.bsdf make_bsdf): where the scene
    has BSDF materials, their functions (dir_bsdf);
    ``absdf_orientation``: where the scene has aBSDF, which passes shadow rays (make_transmit, with
    ``has_placed``).  Returns (direct, source_scatter)."""
    has_media = has_dielectric or has_medium
    has_brdf = brtd_value is not None
    has_dirfunc = dir_function is not None
    has_wgmd = wgmd_shadow is not None
    has_prism = redirect is not None
    prism_relay = make_prism_relay(redirect) if has_prism else None
    has_bsdf = bsdf is not None
    dir_bsdf = bsdf.dir_bsdf if has_bsdf else None
    transmit = make_transmit(has_glass, material_pattern, has_transmit_patterns, brtd_value, has_smooth,
                             mix_coefficient, raytexture, has_mist, wgmd_shadow, absdf_orientation, has_placed, bsdf)

    @wp.func
    def shadow_path(scene: SceneGPU, org: wp.vec3, d_in: wp.vec3, src_obj: int, distant: int,
                    bv: int, s: int, clip0: int, inside0: int, smed: ShadowMedium) -> ShadowPath:
        """Where a shadow ray reaches object ``src_obj`` (or, ``distant``, leaves the scene within source
        s's solid angle), and what of it is left: 0 if blocked, else the product of the transmissions of
        what it passes and of the media it crosses (``smed``).  A dielectric refracts it (m_dielectric), so
        it may then miss its source."""
        sp = ShadowPath()
        sp.trans = wp.vec3(0.0)
        o = org
        d = d_in
        t = wp.vec3(1.0)
        med = smed                           # the medium along the way (med.cext: what it absorbs)
        bent = int(0)
        reached = int(0)                     # the source, and where (for its patterns)
        sp.n = -d_in
        sp.p = org
        sp.t = FHUGE
        clip = clip0
        inside = inside0
        for _ in range(16):
            h = intersect(scene, o, d, scene.eps, FHUGE)
            if wp.static(has_media):
                if wp.max(med.cext) > NO_MEDIUM:        # rayparticipate (all the way out on a miss)
                    rot = FHUGE
                    if h.hit != 0:
                        rot = h.t
                    t = wp.cw_mul(t, extinction_factor(med.cext, rot))
            if h.hit == 0:
                if distant != 0 and wp.max(t) > 0.0:
                    if bent == 0 or cone_solid_angle(d, scene.src_loc[s]) <= scene.src_ss2[s]:
                        reached = 1
                        sp.n = -d
                        sp.p = o
                break
            if h.obj == src_obj:
                reached = 1
                sp.n = h.normal
                sp.p = o + d * h.t
                sp.t = h.t
                break
            if wp.static(has_clip):
                if h.mat >= 0:
                    ac = shadow_antimatter(scene, h.mat, -wp.dot(d, h.normal), clip, inside)
                    clip = ac[0]
                    inside = ac[1]
                    if ac[2] == 0:
                        o = o + d * h.t                 # a clipped surface or antimatter: passed
                        continue
                    if ac[2] == 2:
                        return sp                       # the cut's face: opaque here
            if wp.static(has_mist):
                if h.mat >= 0 and scene.mat_kind[h.mat] == MAT_MIST:     # m_mist (medium.py)
                    med, fix = mist_crossing(scene, h.mat, int(wp.dot(d, h.normal) < 0.0), h.t, med)
                    t = wp.cw_mul(t, fix)
                    o = o + d * h.t
                    continue
            if wp.static(has_dielectric):
                if h.mat >= 0 and (scene.mat_kind[h.mat] == MAT_DIELECTRIC or scene.mat_kind[h.mat] == MAT_INTERFACE):
                    dsp = dielectric_split(h.normal, d, scene.mat_spec[h.mat])
                    if dsp.trans <= 0.0:
                        return sp
                    dpat = wp.vec3(1.0)
                    if wp.static(has_transmit_patterns):
                        dpat = material_pattern(scene, h.mat, h.inst, d, h.normal, o + d * h.t, h.t,
                                                -wp.dot(d, h.normal))
                    md = media(int(scene.mat_kind[h.mat] == MAT_INTERFACE), dsp.entering,
                               wp.cw_mul(scene.mat_color[h.mat], dpat), wp.cw_mul(scene.mat_color2[h.mat], dpat),
                               med.cext, smed.outside)
                    t = reabsorb(t, med.cext, md.before, h.t) * dsp.trans
                    med.cext = md.after
                    med.ext = md.after                  # (a medium that does not scatter, for mist after it)
                    med.albedo = wp.vec3(0.0)
                    ph = o + d * h.t
                    o = ph - dsp.dnorm * surface_offset(scene, ph, h.t)
                    d = dsp.tdir
                    bent = 1
                    continue
            f = transmit(scene, h, o, d, bv)
            if f[3] == 0.0:
                return sp                    # opaque
            t = wp.cw_mul(t, wp.vec3(f[0], f[1], f[2]))
            if wp.max(t) <= 0.0:
                return sp
            o = o + d * h.t
        sp.d = d
        sp.med = med
        sp.clip = clip
        sp.inside = inside
        if reached != 0:
            sp.trans = t
        return sp

    @wp.func
    def source_seen(scene: SceneGPU, org: wp.vec3, d_in: wp.vec3, s: int, bv: int, clip0: int,
                    inside0: int, smed: ShadowMedium) -> wp.vec3:
        """What of source s a shadow ray from org in direction d_in sees.  A virtual source's ray must
        reach the relay that made it, where it is reflected (srcvalue, m_mirror: the mirror's colour and
        patterns, its textures ignored) or redirected (m_direct: the prism's coefficient and direction for
        this ray, told the direction of the source it relays) toward the source that one relays, to -dr
        relays."""
        o = org
        d = d_in
        f = wp.vec3(1.0)
        src = s
        clip = clip0
        inside = inside0
        med = smed
        # the segments, each to a mirror and the last to the source: one loop, so that shadow_path and the
        # patterns are compiled once here
        nseg = int(1)
        if wp.static(has_virtual):
            nseg = MAXRELAY + 1 + 0 * s
        for k in range(nseg):
            final = int(1)
            if wp.static(has_virtual):
                final = int(scene.src_next[src] < 0 or k == MAXRELAY)
            distant = int(0)
            if final != 0:
                distant = int(scene.src_kind[src] == SRC_DISTANT)
            sp = shadow_path(scene, o, d, scene.src_obj[src], distant, bv, src, clip, inside, med)
            f = wp.cw_mul(f, sp.trans)
            if wp.max(f) <= 0.0:
                break
            rod = float(1.0)
            if sp.t < FHUGE:
                rod = -wp.dot(sp.d, sp.n)
            pm = scene.src_mat[src]             # the source's own patterns (m_light's raytexture)
            col = wp.vec3(1.0)
            ndir = sp.d + sp.n * (2.0 * rod)    # a mirror's reflection
            if final == 0:
                rm = scene.src_relay_mat[src]
                is_prism = int(0)
                if wp.static(has_prism):
                    if scene.mat_kind[rm] == MAT_PRISM1 or scene.mat_kind[rm] == MAT_PRISM2:
                        is_prism = 1
                        rv = prism_relay(scene, src, sp.p, sp.d, sp.n, sp.t)     # m_direct redirect
                        ndir = wp.vec3(rv[1], rv[2], rv[3])
                        if rv[0] <= 0.0 or wp.length_sq(ndir) <= 0.0:
                            f = wp.vec3(0.0)        # no ray (rayorigin) or a compute error
                            break
                        col = wp.vec3(rv[0])        # (its patterns do not apply)
                        pm = -1
                if is_prism == 0:
                    if rod <= 0.0:
                        f = wp.vec3(0.0)        # the mirror's back is black
                        break
                    pm = rm                     # the mirror's colour and patterns
                    col = scene.mat_color[pm]
            if wp.static(has_patterns or has_mirror_patterns):
                if pm >= 0:
                    col = wp.cw_mul(col, material_pattern(scene, pm, -1, sp.d, sp.n, sp.p, sp.t, rod))
            f = wp.cw_mul(f, col)
            if final != 0:
                break
            d = wp.normalize(ndir)
            o = sp.p
            clip = sp.clip
            inside = sp.inside
            med = sp.med                        # (the medium goes on past the mirror)
            src = scene.src_next[src]
        return f

    @wp.func
    def source_direction(scene: SceneGPU, s: int, org: wp.vec3, cu: int, cv: int, su: int, sv: int, sw: int,
                         np1: int, dj: float, rng: wp.uint32) -> wp.vec4:
        """nextssamp and srcray for the partition (cu, cv; su, sv, sw) of source s seen from org: the direction
        to a sample of it and the sample's solid angle (0: no sample: at or behind it, beyond a glow's reach,
        outside a spotlight's cone)."""
        kind = scene.src_kind[s]
        vu = float(cu) / float(MAXSPART)
        vv = float(cv) / float(MAXSPART)
        vw = float(0.0)
        if dj > 1.0e-6:
            vu = vu + dj * (1.0 - 2.0 * wp.randf(rng)) * float(su) / float(MAXSPART)
            vv = vv + dj * (1.0 - 2.0 * wp.randf(rng)) * float(sv) / float(MAXSPART)
            if kind == SRC_SPHERE or kind == SRC_CYL:
                vw = vw + dj * (1.0 - 2.0 * wp.randf(rng)) * float(sw) / float(MAXSPART)
        # avoid circular aiming failures (spheres, discs, distant sources)
        if scene.src_circ[s] != 0 and (np1 > 1 or dj > 0.7):
            if kind == SRC_DISTANT or kind == SRC_FLAT:
                tu = 1.12837917 * wp.sqrt(1.0 - 0.5 * vv * vv)
                tv = 1.12837917 * wp.sqrt(1.0 - 0.5 * vu * vu)
                vu = vu * tu
                vv = vv * tv
            else:
                m = wp.max(vu * vu, wp.max(vv * vv, vw * vw))
                tot = vu * vu + vv * vv + vw * vw
                tr = float(0.0)
                if tot > 1.0e-12:
                    tr = (1.0 / 0.7236) * wp.sqrt(m / tot)
                vu = vu * tr
                vv = vv * tr
                vw = vw * tr
        d = scene.src_loc[s] + vu * scene.src_su[s] + vv * scene.src_sv[s] + vw * scene.src_sw[s]
        if kind != SRC_DISTANT:
            d = d - org
        dist = wp.length(d)
        if dist == 0.0:
            return wp.vec4(0.0)                 # at the source
        d = d / dist
        dom = float(0.0)
        if kind == SRC_FLAT:
            dom = -wp.dot(scene.src_norm[s], d) * float(su * sv) / float(MAXSPART * MAXSPART)
        elif kind == SRC_CYL:
            ssu = scene.src_su[s]
            a = wp.dot(d, ssu)
            dom = wp.sqrt(wp.max(0.0, 1.0 - a * a / wp.dot(ssu, ssu))) * float(su) / float(MAXSPART)
        else:
            dom = float(su * sv) * float(sw) / float(MAXSPART * MAXSPART * MAXSPART)
        if kind == SRC_DISTANT:
            dom = dom * scene.src_ss2[s]
        else:
            if dom <= 1.0e-4:
                return wp.vec4(0.0)
            dom = dom * scene.src_ss2[s] / (dist * dist)
            if scene.src_maxrad[s] > 0.0 and dist > scene.src_maxrad[s]:
                return wp.vec4(0.0)          # glow: beyond its reach
            sm = scene.src_mat[s]
            if scene.mat_kind[sm] == MAT_SPOT:   # srcray: spotout, then the focal distance
                if scene.mat_spot[sm][3] < cone_solid_angle(scene.src_aim[s], -d):
                    return wp.vec4(0.0)
                dd = dist + scene.mat_flen[sm]
                dom = dom * dist * dist / (dd * dd)
        return wp.vec4(d[0], d[1], d[2], dom)

    @wp.func
    def sample_value(scene: SceneGPU, s: int, nd: NormDat, org: wp.vec3, rdir: wp.vec3,
                     cu: int, cv: int, su: int, sv: int, sw: int, np1: int,
                     dj: float, rng: wp.uint32, bv: int, clip: int, inside: int, off: float,
                     smed: ShadowMedium, fh: FuncHit, wd: WgmdDat, bd: BsdfDat) -> wp.vec4:
        """One source sample (nextssamp), its coefficient and shadow test:
        (value, number of shadow rays traced).  org is off the surface by off, on the ray's side; ``fh`` the
        hit as the material's directional function sees it (row -1: none); ``wd`` a WGMDfunc hit (nd.wgmd)."""
        sd = source_direction(scene, s, org, cu, cv, su, sv, sw, np1, dj, rng)
        dom = sd[3]
        if dom <= 0.0:
            return wp.vec4(0.0)
        d = wp.vec3(sd[0], sd[1], sd[2])
        coef = wp.vec3(0.0)
        own = int(0)                                        # a material with a coefficient of its own
        if wp.static(has_aniso):
            if nd.aniso != 0:
                coef = diraniso(nd, rdir, d, dom)            # plastic2, metal2, trans2
                own = 1
        if wp.static(has_brdf or has_dirfunc):
            if nd.brdf != 0:                                # BRTDfunc, plasfunc and its kin
                fval = wp.vec3(0.0)
                if wp.static(has_dirfunc):
                    if fh.row >= 0 and dirfunc_wanted(nd, d) != 0:
                        fval = dir_function(scene, fh, d, dom)
                coef = dirbrdf(nd, d, dom, fval)
                own = 1
        if wp.static(has_ashik):
            if nd.ashik != 0:
                coef = dirashik(nd, rdir, d, dom)           # ashik2
                own = 1
        if wp.static(has_wgmd):
            if nd.wgmd != 0:
                coef = dirwgmdf(wd, rdir, d, dom, dj)       # WGMDfunc
                own = 1
        if wp.static(has_bsdf):
            if nd.bsdf != 0:
                coef = dir_bsdf(scene.bsdf, bd, d, dom, int(wp.randi(rng)))      # BSDF
                own = 1
        if own == 0:
            coef = dirnorm(nd, rdir, d, dom)                 # plastic, metal, trans
        if wp.max(coef) <= 0.0:
            return wp.vec4(0.0)
        o = org
        if wp.dot(d, nd.ron) < 0.0:          # a TSHADOW ray: it leaves from the other side
            o = org - nd.ron * (2.0 * off)
            if wp.static(has_bsdf):
                if nd.bsdf != 0 and bd.thick != 0.0:     # m_bsdf's dir_btdf: past a proxy's geometry
                    o = org - nd.ron * off - bd.hn * bd.thick
        vis = source_seen(scene, o, d, s, bv, clip, inside, smed)
        v = wp.cw_mul(wp.cw_mul(coef, scene.src_color[s]), vis)
        return wp.vec4(v[0], v[1], v[2], 1.0)

    @wp.func
    def direct(scene: SceneGPU, nd: NormDat, org: wp.vec3, rdir: wp.vec3, rweight: float,
               ds: float, dj: float, seed: int, tid: int, bv: int, clip: int, inside: int, off: float,
               smed: ShadowMedium, fh: FuncHit, wd: WgmdDat, bd: BsdfDat) -> wp.vec4:
        """Direct light at org, a point off the surface by off (trace.surface_offset) on the ray's side:
        (value, number of shadow rays), for a ray of antimatter state (clip, inside) in medium smed, at a hit
        that ``fh`` shows to the material's directional function (and ``wd`` to WGMDfunc's)."""
        total = wp.vec4(0.0)
        for s in range(scene.nsrc):
            kind = scene.src_kind[s]
            sloc = scene.src_loc[s]
            if scene.src_maxrad[s] > 0.0:   # glow proximity (srcskip)
                if wp.length(org - sloc) > scene.src_maxrad[s] + scene.src_rad[s]:
                    continue
            if kind == SRC_FLAT and wp.dot(org - sloc, scene.src_norm[s]) <= 0.0:
                continue                     # behind the source (flatpart)
            cyl = int(kind == SRC_CYL)
            du2_0 = float(0.0)
            dv2_0 = float(0.0)
            single = int(kind == SRC_SPHERE or kind == SRC_DISTANT or ds <= 1.0e-6)
            if cyl != 0:                     # cylpart
                ssu = scene.src_su[s]
                rad2 = 1.365 * wp.length_sq(scene.src_sv[s])
                v = org - sloc
                safe2 = wp.dot(ssu, ssu)
                ax2 = wp.dot(v, ssu)
                ax2 = ax2 * ax2 / safe2
                cent2 = wp.dot(v, v)
                dist2 = cent2 - ax2
                if dist2 <= rad2:
                    continue                 # inside the extended cylinder
                safe2 = safe2 * 4.0 * rweight * rweight / (ds * ds)
                if dist2 <= 4.0 * rad2 or cent2 >= safe2:
                    single = 1
                du2_0 = safe2
            elif single == 0:
                dv2 = 2.0 * rweight / ds
                dv2 = dv2 * dv2
                du2_0 = dv2 * wp.length_sq(scene.src_su[s])
                dv2_0 = dv2 * wp.length_sq(scene.src_sv[s])
            # the partition's leaves, depth first (a source sampled whole: one leaf); one call site of
            # sample_value, which holds the shadow rays and the material's coefficient (compiled once)
            path = int(0)
            depth = int(0)
            nleaf = int(0)
            npart = int(1)
            if single == 0:
                root = flat_cell(0, 0, org, sloc, scene.src_su[s], scene.src_sv[s], du2_0, dv2_0, cyl)
                if root.leaf == 0:
                    npart = 2
            for _ in range(2 * MAXSPART):
                c = Cell()
                c.su = MAXSPART
                c.sv = MAXSPART
                c.leaf = 1
                if single == 0:
                    c = flat_cell(path, depth, org, sloc, scene.src_su[s], scene.src_sv[s], du2_0, dv2_0, cyl)
                if c.leaf == 0:
                    depth = depth + 1        # descend to the lower half
                    continue
                rng = wp.rand_init(seed + 7919 * s + 131 * nleaf + 104729, tid)
                nleaf = nleaf + 1
                total = total + sample_value(scene, s, nd, org, rdir, c.cu, c.cv, c.su, c.sv,
                                             MAXSPART, npart, dj, rng, bv, clip, inside, off, smed, fh, wd, bd)
                if single != 0:
                    break
                # next: climb while we are an upper half, then take the sibling
                while depth > 0 and ((path >> (depth - 1)) & 1) == 1:
                    path = path & ~(1 << (depth - 1))
                    depth = depth - 1
                if depth == 0:
                    break
                path = path | (1 << (depth - 1))
        return total

    @wp.func
    def source_scatter(scene: SceneGPU, org: wp.vec3, d: wp.vec3, rot: float, cext: wp.vec3, albedo: wp.vec3,
                       gecc: float, slights: int, ms: float, dj: float, seed: int, tid: int, bv: int, clip: int,
                       inside: int, smed: ShadowMedium) -> wp.vec3:
        """source.c srcscatter: what the mist sources ``slights`` (bits of mist_src) scatter into the segment
        of length ``rot`` from ``org`` in direction ``d`` of a ray in medium ``cext`` of albedo ``albedo`` and
        eccentricity ``gecc``: at rot / ms points (1 to MAXSSAMP) each, jittered, a sample of the source
        (nopart: the whole source) and its shadow ray (absorbed by ``smed``), weighted by the Henyey-Greenstein
        phase, the sample's solid angle and exp(-cext t) up to the point."""
        total = wp.vec3(0.0)
        if rot >= FHUGE * 0.99 or gecc >= 1.0 - 1.0e-6:
            return total
        nsamps = int(1)
        if ms > 1.0e-6:
            nsamps = wp.clamp(int(rot / ms + 0.5), 1, MAXSSAMP)
        rng = wp.rand_init(seed, tid)
        for k in range(MAXMISTSRC):
            if (slights >> k) & 1 == 0:
                continue
            s = scene.mist_src[k]
            for j in range(nsamps):
                t = rot * (float(j) + wp.randf(rng)) / float(nsamps)
                cv = extinction_factor(cext, t)
                if wp.max(cv) <= 1.0e-6:
                    break                                   # too far away
                pt = org + d * t
                sd = source_direction(scene, s, pt, 0, 0, MAXSPART, MAXSPART, MAXSPART, 1, dj,
                                      wp.rand_init(seed + 7919 * (j + 1) + 104729 * k, tid))
                if sd[3] <= 0.0:
                    continue                                # no path
                sdir = wp.vec3(sd[0], sd[1], sd[2])
                v = wp.cw_mul(scene.src_color[s], source_seen(scene, pt, sdir, s, bv, clip, inside, smed))
                if wp.dot(CIE_RGB, v) <= 1.0e-6:           # bright()
                    continue                                # blocked
                f = hg_phase(gecc, wp.dot(d, sdir)) * sd[3] * rot / (4.0 * 3.14159265358979 * float(nsamps))
                total = total + wp.cw_mul(wp.cw_mul(v * f, wp.cw_mul(cext, albedo)), cv)
        return total

    return direct, source_scatter
