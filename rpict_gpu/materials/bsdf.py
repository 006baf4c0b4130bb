"""BSDF: materials whose scattering is a Klems matrix or a tensor tree from an XML file (rt/m_bsdf.c, common/bsdf.c,
bsdf_m.c).

The files are read by radparse/bsdf.py; ``bsdf_tables`` (bsdf_data.py) puts every file a scene uses on the device
(``BsdfTables``): each matrix's values (with libBSDF's position-specific perturbation), the cumulative
distributions sampling reads (for an incident patch, and for an outgoing one: libBSDF's reciprocity), and the
angle bases.  On the device, as libBSDF:

- ``patch_index``/``patch_dir``: fo_getndx and fo_getvec, a matrix's incident and outgoing sides by the sign
  flips of fi/bi/fo/bo_getndx;
- ``bsdf_eval`` (SDevalBSDF), ``bsdf_size`` (SDsizeBSDF), ``comp_total`` (a matrix's part of SDdirectHemi),
  ``comp_sample`` (SDsampComponent);
- ``bsdf_setup``: m_bsdf's hit (its frame from the normal and the up vector, the view direction in it, the
  diffuse parts), ``bsdf_sample``: sample_sdf's specular ray or the part below -st it folds into the diffuse,
  ``bsdf_normdat``: the renderer's shared flow for the ambient and the sampled rays, ``dir_bsdf``:
  direct_specular_OK and dir_bsdf for a light source;
- ``compute_through`` (aBSDF): the BTDF's peak about the straight-through direction, which view rays follow
  straight on and shadow rays keep (direct.py make_transmit).

Shadow rays stop at a BSDF surface (m_bsdf: only aBSDF and proxies pass them).  A BSDF's thickness (a proxy) is
the renderer's (render.py: which rays it hides from, where its transmitted samples, its far side's ambient and its
shadow rays start).  In colour (CIE-X, CIE-Z data) each value has its RGB beside its Y (radparse.bsdf: libBSDF's
dithered chromaticities), sums and samples clipped to the gamut as cvt_sdcolor's ccy2rgb does them.  A component
may instead be a tensor tree (C_KIND 3 or 4): comp_value, comp_total, comp_sample and bsdf_size then ask
bsdf_tree.py.  The functions that may so ask, and all that call them, are made by ``make_bsdf(has_tree)``, the
tree branches compiled only for a scene with tree files.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from .bsdf_data import (C_BINC, C_BOUT, C_FINC, C_FOUT, C_FWD0, C_KIND, C_NINC, C_NOUT, C_REV0, C_RGB0, C_TOT0,
                        C_VAL0, BsdfTables, bsdf_tables, comp_int, comp_maxhemi, comp_minpsa, file_comps, file_lamb,
                        lamb_rgb)
from .bsdf_tree import tree_psa, tree_sample, tree_total, tree_value
from .normal import NormDat

__all__ = ["BsdfTables", "bsdf_tables"]

FTINY = 1.0e-6
PI = 3.14159265358979323846


@wp.func
def flip(code: int) -> wp.vec3:
    """The sign flips of fi_getndx, bi_getndx, fo_getndx, bo_getndx (codes 0 to 3) to a front exiting direction."""
    if code == 0:
        return wp.vec3(-1.0, -1.0, 1.0)
    if code == 1:
        return wp.vec3(-1.0, -1.0, -1.0)
    if code == 2:
        return wp.vec3(1.0, 1.0, 1.0)
    return wp.vec3(1.0, 1.0, -1.0)


@wp.func
def lat_tmin(t: BsdfTables, la: int) -> float:
    return t.flts[t.f_lat + 2 * la]


@wp.func
def lat_nphis(t: BsdfTables, la: int) -> int:
    return t.ints[t.i_lat + 2 * la]


@wp.func
def lat_first(t: BsdfTables, la: int) -> int:
    return t.ints[t.i_lat + 2 * la + 1]


@wp.func
def patch_lat(t: BsdfTables, b: int, ndx: int) -> int:
    return t.ints[t.i_plat + t.ints[t.i_basis + 3 * b + 2] + ndx]


@wp.func
def patch_index(t: BsdfTables, b: int, v: wp.vec3) -> int:
    """fo_getndx: the patch of basis b a front exiting direction is in (-1 behind or along the surface)."""
    if v[2] < 0.0 or v[2] > 1.00001:
        return -1
    pol = wp.acos(wp.clamp(v[2], -1.0, 1.0)) * (180.0 / PI)
    azi = wp.atan2(v[1], v[0]) * (180.0 / PI)
    if azi < 0.0:
        azi = azi + 360.0
    l0 = t.ints[t.i_basis + 3 * b]
    nl = t.ints[t.i_basis + 3 * b + 1]
    if lat_tmin(t, l0 + nl) <= pol:
        return -1
    li = int(0)
    while li + 1 < nl and lat_tmin(t, l0 + li + 1) <= pol:
        li = li + 1
    n = lat_nphis(t, l0 + li)
    k = int(azi / 360.0 * float(n) + 0.5)
    if k >= n:
        k = 0
    return lat_first(t, l0 + li) + k


@wp.func
def patch_ohm(t: BsdfTables, b: int, ndx: int) -> float:
    """io_getohm: a patch's projected solid angle (-1 for no patch)."""
    if ndx < 0:
        return -1.0
    return t.flts[t.f_lat + 2 * patch_lat(t, b, ndx) + 1]


@wp.func
def patch_dir(t: BsdfTables, b: int, ndx: int, r0: float, r1: float) -> wp.vec3:
    """fo_getvec: a direction in patch ndx, uniform in projected solid angle for uniform r0, r1."""
    la = patch_lat(t, b, ndx)
    c0 = wp.cos(lat_tmin(t, la) * (PI / 180.0))
    c1 = wp.cos(lat_tmin(t, la + 1) * (PI / 180.0))
    cz = wp.sqrt((1.0 - r0) * c0 * c0 + r0 * c1 * c1)
    azi = 2.0 * PI * (float(ndx - lat_first(t, la)) + r1 - 0.5) / float(lat_nphis(t, la))
    sz = wp.sqrt(wp.max(0.0, 1.0 - cz * cz))
    return wp.vec3(wp.cos(azi) * sz, wp.sin(azi) * sz, cz)


@wp.func
def inc_index(t: BsdfTables, c: int, v: wp.vec3) -> int:
    return patch_index(t, comp_int(t, c, C_BINC), wp.cw_mul(v, flip(comp_int(t, c, C_FINC))))


@wp.func
def out_index(t: BsdfTables, c: int, v: wp.vec3) -> int:
    return patch_index(t, comp_int(t, c, C_BOUT), wp.cw_mul(v, flip(comp_int(t, c, C_FOUT))))


@wp.func
def clip_rgb(rgb: wp.vec3, y: float) -> wp.vec3:
    """cie_rgb's clipgamut (lower only): black for a negative Y, else negative channels drawn toward the grey of
    the same Y."""
    if y < 0.0:
        return wp.vec3(0.0)
    vv = float(1.0)
    for i in range(3):
        if rgb[i] < 0.0:
            vv = wp.min(vv, (0.0 - y) / (rgb[i] - y))
    return wp.vec3(y) + (rgb - wp.vec3(y)) * vv


@wp.func
def comp_element(t: BsdfTables, c: int, k: int) -> wp.vec4:
    """Matrix value k (o * ninc + i) as (RGB, Y)."""
    j = comp_int(t, c, C_RGB0) + 3 * k
    return wp.vec4(t.flts[j], t.flts[j + 1], t.flts[j + 2], t.flts[comp_int(t, c, C_VAL0) + k])


@wp.func
def side_comps(t: BsdfTables, f: int, front: int) -> wp.vec2i:
    """The reflection and transmission matrices seen from one side: rf and tf (else tb) in front, rb and tb
    (else tf) behind."""
    cc = file_comps(t, f)
    if front != 0:
        tc = cc[2]
        if tc < 0:
            tc = cc[3]
        return wp.vec2i(cc[0], tc)
    tc = cc[3]
    if tc < 0:
        tc = cc[2]
    return wp.vec2i(cc[1], tc)


@wp.func
def comp_dist(t: BsdfTables, c: int, vin: wp.vec3) -> wp.vec4i:
    """SDgetMtxCDist: (start of the cumulative distribution in cdf, its length, reversed, the fixed patch) for an
    incident direction: its incident patch's, else (reciprocity) its outgoing patch's; length 0 for none."""
    i = inc_index(t, c, vin)
    if i >= 0:
        return wp.vec4i(comp_int(t, c, C_FWD0) + i * (comp_int(t, c, C_NOUT) + 1), comp_int(t, c, C_NOUT), 0, i)
    o = out_index(t, c, vin)
    if o >= 0:
        return wp.vec4i(comp_int(t, c, C_REV0) + o * (comp_int(t, c, C_NINC) + 1), comp_int(t, c, C_NINC), 1, o)
    return wp.vec4i(0, 0, 0, 0)


@wp.struct
class BsdfSample:
    """A sampled direction (zero: none) and its coefficient."""
    d: wp.vec3
    coef: wp.vec3


@wp.struct
class BsdfDat:
    """m_bsdf's BSDFDAT at a hit: the file, the local frame (x, y, z: the front normal), the view direction
    in it, sqrt of the projected solid angles there, the diffuse parts (times the patterns) and the patterns."""
    f: int
    x: wp.vec3
    y: wp.vec3
    z: wp.vec3
    vray: wp.vec3
    sr_min: float
    sr_max: float
    rdiff: wp.vec3
    tdiff: wp.vec3
    pcol: wp.vec3
    pnorm: wp.vec3      # the perturbed normal toward the ray
    cthru: wp.vec3      # aBSDF: the "through" component (times the patterns; 0 for BSDF) and its surround
    cthru_surr: wp.vec3
    rweight: float
    ss: float           # -ss
    thick: float        # a proxy's thickness (0: none), along the surface's normal as hit, hn
    hn: wp.vec3
    front: int          # the ray hit the front
    ok: int             # 0: an illegal orientation (m_bsdf returns black)


@wp.func
def to_local(bd: BsdfDat, v: wp.vec3) -> wp.vec3:
    """SDmapDir with toloc."""
    return wp.normalize(wp.vec3(wp.dot(bd.x, v), wp.dot(bd.y, v), wp.dot(bd.z, v)))


@wp.func
def to_world(bd: BsdfDat, v: wp.vec3) -> wp.vec3:
    """SDmapDir with fromloc (toloc is orthonormal)."""
    return wp.normalize(bd.x * v[0] + bd.y * v[1] + bd.z * v[2])


@wp.func
def bsdf_jitter(bd: BsdfDat, sr_psa: float, ss: float, r0: float, r1: float) -> wp.vec3:
    """bsdf_jitter: the view direction moved within sr_psa (times -ss below 1)."""
    s = sr_psa
    if ss < 1.0:
        s = s * ss
    if s <= FTINY:
        return bd.vray
    return wp.normalize(bd.vray + wp.vec3(s * (0.5 - r0), s * (0.5 - r1), 0.0))


@wp.func
def check_offset(i: int) -> wp.vec2:
    """compute_through's dir2check[i]: the centre, then rings at 0.6, 1.2 and 1.8 (four along the axes, four
    diagonal) and the axes at 2.4."""
    if i == 0:
        return wp.vec2(0.0)
    k = (i - 1) // 8
    j = (i - 1) % 8
    r = 0.6 * float(k + 1)
    if j == 0:
        return wp.vec2(-r, 0.0)
    if j == 1:
        return wp.vec2(0.0, r)
    if j == 2:
        return wp.vec2(0.0, -r)
    if j == 3:
        return wp.vec2(r, 0.0)
    if j == 4:
        return wp.vec2(-r, r)
    if j == 5:
        return wp.vec2(-r, -r)
    if j == 6:
        return wp.vec2(r, r)
    return wp.vec2(r, -r)


NDIR2CHECK = 29
vec29 = wp.types.vector(length=NDIR2CHECK, dtype=float)


@wp.func
def through_dir(bd: BsdfDat, i: int, srchrad: float) -> wp.vec3:
    o = check_offset(i)
    return wp.normalize(wp.vec3(-bd.vray[0] + o[0] * srchrad, -bd.vray[1] + o[1] * srchrad, -bd.vray[2]))


@wp.func
def bsdf_normdat(bd: BsdfDat, refl: BsdfSample, trans: BsdfSample, snorm: wp.vec3, sdot: float,
                 pn: wp.vec3) -> NormDat:
    """The renderer's shared flow for a BSDF hit: the ambient from this side (the diffuse reflection and the
    reflection's part below -st, which gets no pattern) and from the other (the diffuse transmission and the
    transmission's part below -st, times the patterns), about the perturbed normal; the sampled rays'
    coefficients (``refl``, ``trans``: bsdf_sample's); dir_bsdf for the light sources."""
    nd = NormDat()
    nd.bsdf = 1
    nd.mcolor = bd.rdiff
    nd.tcolor = bd.tdiff
    if wp.length_sq(refl.d) == 0.0:
        nd.mcolor = nd.mcolor + refl.coef
    else:
        nd.scolor = refl.coef
    if wp.length_sq(trans.d) == 0.0:
        nd.tcolor = nd.tcolor + wp.cw_mul(bd.pcol, trans.coef)
    else:
        nd.tscolor = wp.cw_mul(bd.pcol, trans.coef)
    nd.rdiff = 1.0
    nd.tdiff = 1.0
    nd.pnorm = snorm
    nd.pdot = sdot
    nd.ron = pn
    return nd


class BsdfFuncs:
    """The BSDF functions the renderer calls, compiled for a scene with or without tensor trees (``make_bsdf``):
    setup (bsdf_setup), through (compute_through), sample (bsdf_sample), dir_bsdf."""

    def __init__(self, setup, through, sample, dir_bsdf):
        self.setup, self.through, self.sample, self.dir_bsdf = setup, through, sample, dir_bsdf


_made: dict = {}


def make_bsdf(has_tree: bool) -> BsdfFuncs:
    """m_bsdf's functions, with the tensor-tree branches of comp_value, comp_total, comp_sample and bsdf_size
    (bsdf_tree.py) only where ``has_tree`` (a scene's files have trees: they make the render module a fifth
    larger)."""
    if has_tree in _made:
        return _made[has_tree]

    @wp.func
    def comp_value(t: BsdfTables, c: int, vin: wp.vec3, vout: wp.vec3) -> wp.vec4:
        """SDgetMtxBSDF: the matrix's value (RGB, Y) for this pair of directions, or for the pair reversed (a tensor
        tree's: SDgetTreBSDF)."""
        if wp.static(has_tree):
            if comp_int(t, c, C_KIND) != 0:
                return tree_value(t, c, vin, vout)
        i = inc_index(t, c, vin)
        o = out_index(t, c, vout)
        if i < 0 and o < 0:
            i = inc_index(t, c, vout)
            o = out_index(t, c, vin)
        if i < 0 or o < 0:
            return wp.vec4(0.0)
        return comp_element(t, c, o * comp_int(t, c, C_NINC) + i)

    @wp.func
    def bsdf_eval(t: BsdfTables, f: int, vin: wp.vec3, vout: wp.vec3) -> wp.vec4:
        """SDevalBSDF: the Lambertian part over pi plus the matrix of the pair's sides, as (RGB, Y) (the sum of their
        colours: SDevalBSDF's mix of chromaticities weighted by Y, then cvt_sdcolor)."""
        inf = int(vin[2] > 0.0)
        outf = int(vout[2] > 0.0)
        lamb = file_lamb(t, f)
        sc = side_comps(t, f, inf)
        k = int(3)
        c = sc[1]
        if inf != 0 and outf != 0:
            k = 0
            c = sc[0]
        elif inf == 0 and outf == 0:
            k = 1
            c = sc[0]
        elif inf != 0:
            k = 2
        lc = lamb_rgb(t, f, k) / PI
        v = wp.vec4(lc[0], lc[1], lc[2], lamb[k] / PI)
        if c >= 0:
            v = v + comp_value(t, c, vin, vout)
        rgb = clip_rgb(wp.vec3(v[0], v[1], v[2]), v[3])
        return wp.vec4(rgb[0], rgb[1], rgb[2], v[3])

    @wp.func
    def bsdf_size(t: BsdfTables, f: int, v1: wp.vec3, v2: wp.vec3, both: int) -> wp.vec2:
        """SDsizeBSDF: (min, max) projected solid angle of the patches the directions fall in, over the matrices of
        v1's side (``both``: of the pair v1, v2 only, reflection or transmission; else v2 is v1); pi for all
        diffuse."""
        sc = side_comps(t, f, int(v1[2] > 0.0))
        lo = float(10.0)
        hi = float(0.0)
        found = int(0)
        for k in range(2):
            c = sc[k]
            if both != 0:
                if (v1[2] > 0.0) != (v2[2] > 0.0):
                    if k == 0:
                        c = -1
                elif k == 1:
                    c = -1
            if c < 0:
                continue
            found = 1
            if wp.static(has_tree):
                if comp_int(t, c, C_KIND) != 0:     # SDqueryTreProjSA
                    p = tree_psa(t, c, v1, v2, both)
                    hi = wp.max(hi, p[1])
                    if p[0] > 0.0 and p[0] < lo:
                        lo = p[0]
                    continue
            out_psa = patch_ohm(t, comp_int(t, c, C_BOUT), out_index(t, c, v1))     # SDqueryMtxProjSA
            inc_psa = patch_ohm(t, comp_int(t, c, C_BINC), inc_index(t, c, v2))
            if both != 0 and out_psa <= 0.0 and inc_psa <= 0.0:
                inc_psa = patch_ohm(t, comp_int(t, c, C_BOUT), out_index(t, c, v2))
                out_psa = patch_ohm(t, comp_int(t, c, C_BINC), inc_index(t, c, v1))
            hi = wp.max(hi, wp.max(inc_psa, out_psa))
            if inc_psa > 0.0 and inc_psa < lo:
                lo = inc_psa
            if out_psa > 0.0 and out_psa < lo:
                lo = out_psa
        if found == 0:
            return wp.vec2(PI, PI)
        if both == 0 and lo > hi:
            lo = hi
        return wp.vec2(lo, hi)

    @wp.func
    def comp_total(t: BsdfTables, c: int, vin: wp.vec3) -> float:
        """The distribution's total for an incident direction (cTotal: its directional-hemispherical part)."""
        if wp.static(has_tree):
            if comp_int(t, c, C_KIND) != 0:
                return tree_total(t, c, vin)
        i = inc_index(t, c, vin)
        if i >= 0:
            return t.flts[comp_int(t, c, C_TOT0) + i]
        o = out_index(t, c, vin)
        if o >= 0:
            return t.flts[comp_int(t, c, C_TOT0) + comp_int(t, c, C_NINC) + o]
        return 0.0

    @wp.func
    def comp_sample(t: BsdfTables, c: int, vin: wp.vec3, x: float, r1: float) -> BsdfSample:
        """SDsampComponent: a direction drawn from the matrix's distribution for incident vin (SDsampMtxCDist's
        search, then a point in the patch) and its value: cTotal in the colour of the matrix's value there (coef 0:
        nothing to sample)."""
        out = BsdfSample()
        if wp.static(has_tree):
            if comp_int(t, c, C_KIND) != 0:
                ts = tree_sample(t, c, vin, x, r1)
                if ts.total <= 1.0e-6:
                    return out
                out.d = ts.d
                out.coef = wp.vec3(ts.total)
                if ts.value[3] > 0.0:
                    out.coef = clip_rgb(wp.vec3(ts.value[0], ts.value[1], ts.value[2]) * (ts.total / ts.value[3]),
                                        ts.total)
                return out
        cd = comp_dist(t, c, vin)
        tot = comp_total(t, c, vin)
        if cd[1] == 0 or tot <= 1.0e-6:
            return out
        lo = int(0)
        hi = cd[1]
        i = (hi + lo) >> 1
        while i != lo:
            if x >= t.flts[cd[0] + i]:
                lo = i
            else:
                hi = i
            i = (hi + lo) >> 1
        span = t.flts[cd[0] + hi] - t.flts[cd[0] + lo]
        r0 = float(0.5)
        if span > 0.0:
            r0 = wp.clamp((x - t.flts[cd[0] + lo]) / span, 0.0, 1.0)
        b = comp_int(t, c, C_BOUT)
        fl = comp_int(t, c, C_FOUT)
        if cd[2] != 0:
            b = comp_int(t, c, C_BINC)
            fl = comp_int(t, c, C_FINC)
        out.d = wp.cw_mul(patch_dir(t, b, lo, r0, r1), flip(fl))
        k = lo * comp_int(t, c, C_NINC) + cd[3]                 # the value sampled (o, i)
        if cd[2] != 0:
            k = cd[3] * comp_int(t, c, C_NINC) + lo
        e = comp_element(t, c, k)
        out.coef = wp.vec3(tot)
        if e[3] > 0.0:
            out.coef = clip_rgb(wp.vec3(e[0], e[1], e[2]) * (tot / e[3]), tot)
        return out

    @wp.func
    def bsdf_setup(t: BsdfTables, f: int, extra: wp.vec3, extra_back: wp.vec3, extra_t: wp.vec3, pcol: wp.vec3,
                   front: int, n_front: wp.vec3, up: wp.vec3, d: wp.vec3, rweight: float, ss: float) -> BsdfDat:
        """m_bsdf's set-up: the diffuse parts (the file's Lambertian ones plus the material's reals, times the
        patterns), the frame (SDcompXform: z the perturbed front normal ``n_front``, x = up x z), the view
        direction and the patch sizes there (SDsizeBSDF)."""
        bd = BsdfDat()
        bd.f = f
        if front != 0:
            bd.rdiff = lamb_rgb(t, f, 0) + extra
            bd.tdiff = lamb_rgb(t, f, 2) + extra_t
        else:
            bd.rdiff = lamb_rgb(t, f, 1) + extra_back
            bd.tdiff = lamb_rgb(t, f, 3) + extra_t
        bd.rdiff = wp.cw_mul(bd.rdiff, pcol)
        bd.tdiff = wp.cw_mul(bd.tdiff, pcol)
        bd.pcol = pcol
        bd.front = front
        bd.rweight = rweight
        bd.ss = ss
        bd.z = n_front
        xv = wp.cross(up, n_front)
        bd.ok = int(wp.length(xv) > 0.0)
        if bd.ok == 0:
            return bd
        bd.x = wp.normalize(xv)
        bd.y = wp.cross(bd.z, bd.x)
        bd.vray = to_local(bd, -d)
        sz = bsdf_size(t, f, bd.vray, bd.vray, 0)
        bd.sr_min = wp.sqrt(sz[0])
        bd.sr_max = wp.sqrt(sz[1])
        bd.pnorm = n_front
        if front == 0:
            bd.pnorm = -n_front
        return bd

    @wp.func
    def compute_through(t: BsdfTables, bd: BsdfDat) -> BsdfDat:
        """m_bsdf.c compute_through (aBSDF): the BTDF about the direction straight through, at 29 directions within
        a few patches of it; the largest values, where their patches are small (not over 1.5 minProjSA) and
        within a factor 8 of the peak's mean, are the peak, the rest its surround (their solid-angle weighted
        average BTDF); with enough surround (0.2 of the peak's solid angle) and a peak above 0.05% once the
        diffuse part is taken out, cthru is the peak's BTDF times its solid angle and cthru_surr the surround's,
        both times the patterns."""
        out = bd
        out.cthru = wp.vec3(0.0)
        out.cthru_surr = wp.vec3(0.0)
        c = side_comps(t, bd.f, bd.front)[1]
        if c < 0 or bd.ok == 0:
            return out
        if 0.265 * bd.pcol[0] + 0.670 * bd.pcol[1] + 0.065 * bd.pcol[2] <= FTINY:
            return out                              # the pattern is black here
        minpsa = comp_minpsa(t, c)
        srchrad = wp.sqrt(minpsa)
        vy = vec29()
        for i in range(NDIR2CHECK):
            vy[i] = bsdf_eval(t, bd.f, bd.vray, through_dir(bd, i, srchrad))[3]
        used = vec29()
        vpeak = wp.vec3(0.0)
        vsurr = wp.vec3(0.0)
        vypeak = float(0.0)
        tomsum = float(0.0)
        tomsurr = float(0.0)
        ns = int(0)
        last = float(-1.0)
        for n in range(NDIR2CHECK):                 # in descending order (qsort), the lowest index first on ties
            best = int(-1)
            for i in range(NDIR2CHECK):
                if used[i] == 0.0 and (best < 0 or vy[i] > vy[best]):
                    best = i
            used[best] = 1.0
            v = vy[best]
            if n == 0 and v <= FTINY:
                return out                          # zero BTDF here
            if n > 0 and v == last:
                continue                            # a duplicate sample
            last = v
            tdir = through_dir(bd, best, srchrad)
            e = bsdf_eval(t, bd.f, bd.vray, tdir)
            vcol = wp.vec3(e[0], e[1], e[2])
            tomega = bsdf_size(t, bd.f, bd.vray, tdir, 1)[0]
            if tomega > 1.5 * minpsa or vypeak > 8.0 * v * float(ns):
                if n == 0:
                    return out                      # no peak
                vsurr = vsurr + vcol * tomega
                tomsurr = tomsurr + tomega
                continue
            vpeak = vpeak + vcol * tomega
            tomsum = tomsum + tomega
            vypeak = vypeak + v
            ns = ns + 1
        if tomsurr < 0.2 * tomsum:
            return out                              # insufficient surround
        vsurr = vsurr / tomsurr
        btdiff = lamb_rgb(t, bd.f, 3) / PI
        if bd.vray[2] > 0.0:
            btdiff = lamb_rgb(t, bd.f, 2) / PI
        vpeak = wp.max(wp.vec3(0.0), vpeak - btdiff * tomsum)
        vsurr = wp.max(wp.vec3(0.0), vsurr - btdiff)
        if 0.265 * vpeak[0] + 0.670 * vpeak[1] + 0.065 * vpeak[2] < 0.0005:
            return out                              # under 0.05% specular
        out.cthru = wp.cw_mul(bd.pcol, vpeak)
        out.cthru_surr = wp.cw_mul(bd.pcol, vsurr)
        return out

    @wp.func
    def bsdf_sample(t: BsdfTables, bd: BsdfDat, xmit: int, st: float, thru: float, rng: wp.uint32) -> BsdfSample:
        """sample_sdf for reflection (xmit 0) or transmission: with the matrix's directional-hemispherical part b
        (less ``thru``, the brightness of a through ray already sent) above -st, one sampled direction (world) and
        its coefficient (cTotal in the sample's colour; times the patterns for transmission, by the caller), none
        where a through ray was sent and the sample falls within a patch of the view direction; below -st, the part
        folded into the diffuse (a zero direction and grey b: "no color from BSDF"; the caller applies the patterns
        for transmission)."""
        out = BsdfSample()
        sc = side_comps(t, bd.f, bd.front)
        c = sc[xmit]
        if c < 0:
            return out
        b = float(0.0)
        r0 = wp.randf(rng)
        r1 = wp.randf(rng)
        if comp_maxhemi(t, c) - thru > FTINY:
            b = wp.max(0.0, comp_total(t, c, bsdf_jitter(bd, bd.sr_max, bd.ss, r0, r1)) - thru)      # SDdirectHemi
        if b <= st + FTINY:
            if b > FTINY:
                out.coef = wp.vec3(b)
            return out
        r2 = wp.randf(rng)
        r3 = wp.randf(rng)
        vinc = bsdf_jitter(bd, bd.sr_min, bd.ss, r2, r3)
        s = comp_sample(t, c, vinc, wp.randf(rng), wp.randf(rng))
        if 0.265 * s.coef[0] + 0.670 * s.coef[1] + 0.065 * s.coef[2] <= FTINY:
            return out
        if thru > 0.0:                              # exclude the view sample (the through ray has it)
            dx = vinc[0] + s.d[0]
            dy = vinc[1] + s.d[1]
            if dx * dx + dy * dy <= bd.sr_min * bd.sr_min:
                return out
        out.d = to_world(bd, s.d)
        out.coef = s.coef
        return out

    @wp.func
    def dir_bsdf(t: BsdfTables, bd: BsdfDat, ldir: wp.vec3, omega: float, seed: int) -> wp.vec3:
        """dir_bsdf: the coefficient of a light source in direction ldir of solid angle omega: the diffuse parts,
        then direct_specular_OK's average of the BSDF over jittered view directions less its diffuse part."""
        out = wp.vec3(0.0)
        ldot = wp.dot(bd.pnorm, ldir)
        if ldot >= -FTINY and ldot <= FTINY:
            return out
        if ldot > 0.0:
            out = bd.rdiff * (ldot * omega / PI)
        else:
            out = bd.tdiff * (-ldot * omega / PI)
        if bd.ok == 0:
            return out
        vsrc = to_local(bd, ldir)
        sc = side_comps(t, bd.f, int(bd.vray[2] > 0.0))
        lamb = file_lamb(t, bd.f)
        case = int(vsrc[2] > 0.0) * 2 + int(bd.vray[2] > 0.0)
        c = sc[1]
        k = int(2)                                  # the Lambertian part of the pair's sides
        if case == 3 or case == 0:
            c = sc[0]
            k = 0
            if case == 0:
                k = 1
        elif case == 2:
            k = 3
        lv = lamb[k]
        if (vsrc[2] > 0.0) != (bd.vray[2] > 0.0) and wp.max(bd.cthru) > FTINY:
            # over-counting: a source along the through direction is the through component's (its shadow rays pass
            # the aBSDF); the surround's BTDF here instead
            dx = vsrc[0] + bd.vray[0]
            dy = vsrc[1] + bd.vray[1]
            tom = omega * wp.abs(vsrc[2])
            mp = comp_minpsa(t, side_comps(t, bd.f, bd.front)[1])
            if dx * dx + dy * dy <= (2.5 * 4.0 / PI) * (tom + mp + 2.0 * wp.sqrt(tom * mp)):
                if ldot < 0.0:                      # (dir_bsdf then applies the patterns again, as rpict)
                    return out + wp.cw_mul(bd.cthru_surr, bd.pcol) * (-ldot * omega)
                return out + bd.cthru_surr * (ldot * omega)
        if c < 0:
            return out                              # all diffuse
        diffy = float(0.0)
        cdiff = wp.vec3(0.0)
        if lv > FTINY:
            diffy = lv / PI
            cdiff = lamb_rgb(t, bd.f, k) / PI
        ss = bd.ss
        rng = wp.rand_init(seed, 7919)
        tomega = bsdf_size(t, bd.f, bd.vray, vsrc, 1)[0]
        tsr = wp.sqrt(tomega)
        nsamp = int(1)
        if tsr > 0.0:
            nsamp = wp.max(1, int(4.0 * ss * bd.rweight + 0.5))
        acc = wp.vec3(0.0)
        scnt = int(0)
        for _ in range(nsamp):
            vjit = bsdf_jitter(bd, tsr, ss, wp.randf(rng), wp.randf(rng))
            v = bsdf_eval(t, bd.f, vjit, vsrc)
            if v[3] - diffy <= FTINY:
                scnt = scnt + 1
                continue
            if bsdf_size(t, bd.f, vjit, vsrc, 1)[0] < 0.12 * tomega:
                continue                            # not safe to include
            acc = acc + wp.vec3(v[0], v[1], v[2])
            scnt = scnt + 1
        if scnt == 0:
            return out
        sv = wp.max(wp.vec3(0.0), acc / float(scnt) - cdiff)
        if ldot < 0.0:
            sv = wp.cw_mul(sv, bd.pcol) * (-ldot * omega)
        else:
            sv = sv * (ldot * omega)
        return out + sv

    _made[has_tree] = BsdfFuncs(bsdf_setup, compute_through, bsdf_sample, dir_bsdf)
    return _made[has_tree]
