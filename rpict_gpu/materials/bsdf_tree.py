"""Tensor-tree BSDF components on the device (libBSDF's common/bsdf_t.c), read from bsdf_data.py's tables.

- ``tree_leaf``: SDlookupTre, the leaf of a tree that holds a point of its hypercube (no interpolation);
- ``tree_value``: SDqueryTre, the value (RGB, Y) for a pair of directions: its side's swap for transmission, the
  Shirley-Chiu squares (isotropic trees: the incident direction's radius, the outgoing one turned to the incident
  azimuth 180 degrees), the Y tree's value (its position-specific perturbation made when packed), in colour the
  u' and v' trees' chromaticity;
- ``tree_cdf``, ``tree_total``: SDgetTreCDist's distribution for an incident direction (forward, or reversed for
  an anisotropic transmission seen from its other side; none for an isotropic one: libBSDF's "unhandled
  reciprocity") and its cTotal;
- ``tree_psa``: SDqueryTreProjSA, the projected solid angles of a pair's leaf or of a distribution's leaves;
- ``tree_sample``: SDsampTreCDist then SDsampComponent's value: a leaf by the distribution, a point in its
  square (libBSDF walks a Hilbert curve through it: the same distribution), the disk, the side, the turn back.

The four entry points are out of line (CUDA __noinline__): a BSDF's evaluations are inlined at many places of
the render kernels, and a copy of the tree walks at each made NVRTC's work a third larger (the BSDF test room:
PTX 1526 kB without trees, 2023 kB with them inlined; docs/benchmarks.md).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from radparse.bsdf import XYZ_TO_RGB

from ..camera import square2disk
from .bsdf_data import C_KIND, T_FWD, T_REV, T_SIDE, T_U, T_V, T_Y, BsdfTables, comp_int

FTINY = 1.0e-6
PI = 3.14159265358979323846
SD_FREFL, SD_BREFL, SD_FXMIT, SD_BXMIT = 0, 1, 2, 3
XYZ2RGB = wp.constant(wp.mat33(*[float(x) for x in np.asarray(XYZ_TO_RGB).reshape(-1)]))


@wp.func
def disk2square(x: float, y: float) -> wp.vec2:
    """disk2square.c disk2square: the inverse of the concentric map, kept inside the unit square."""
    r = wp.sqrt(x * x + y * y)
    phi = wp.atan2(y, x)
    if phi < -PI / 4.0:
        phi = phi + 2.0 * PI
    a = float(0.0)
    b = float(0.0)
    if phi < PI / 4.0:
        a = r
        b = phi * a / (PI / 4.0)
    elif phi < 3.0 * PI / 4.0:
        b = r
        a = -(phi - PI / 2.0) * b / (PI / 4.0)
    elif phi < 5.0 * PI / 4.0:
        a = -r
        b = (phi - PI) * a / (PI / 4.0)
    else:
        b = -r
        a = -(phi - 3.0 * PI / 2.0) * b / (PI / 4.0)
    top = 1.0 - 1.0e-7
    return wp.vec2(wp.clamp(a * 0.5 + 0.5, 0.0, top), wp.clamp(b * 0.5 + 0.5, 0.0, top))


@wp.struct
class TreeLeaf:
    """A leaf found: its value's place in flts (for a tree of incident cells: its distribution), its width."""
    at: int
    width: float


@wp.func
def tree_leaf(t: BsdfTables, root: int, nd: int, pos: wp.vec4) -> TreeLeaf:
    """SDlookupTre: descend the branches (bit i of a child's index: the upper half of dimension i), then the
    grid's cell (the last dimension fastest)."""
    p = pos
    w = float(1.0)
    k = root
    lg = t.ints[t.i_node + 2 * k]
    while lg < 0:
        w = w * 0.5
        n = int(0)
        for i in range(4):
            if i < nd:
                if p[i] >= 0.5:
                    n = n | (1 << i)
                    p[i] = 2.0 * p[i] - 1.0
                else:
                    p[i] = 2.0 * p[i]
        k = t.ints[t.i_node + 2 * k + 1] + n
        lg = t.ints[t.i_node + 2 * k]
    g = 1 << lg
    idx = int(0)
    for i in range(4):
        if i < nd:
            idx = idx * g + wp.clamp(int(float(g) * p[i]), 0, g - 1)
    leaf = TreeLeaf()
    leaf.at = t.ints[t.i_node + 2 * k + 1] + idx
    leaf.width = w / float(g)
    return leaf


@wp.func
def turn_z(v: wp.vec3, theta: float) -> wp.vec3:
    """spinvector about z."""
    c = wp.cos(theta)
    s = wp.sin(theta)
    return wp.vec3(v[0] * c - v[1] * s, v[1] * c + v[0] * s, v[2])


@wp.struct
class TreePos:
    """SDqueryTre's hypercube position for a pair of directions (ok 0: the pair is not this component's)."""
    pos: wp.vec4
    ok: int


@wp.func
def tree_pos(t: BsdfTables, c: int, vin0: wp.vec3, vout0: wp.vec3) -> TreePos:
    out = TreePos()
    vin = vin0
    vout = vout0
    side = comp_int(t, c, T_SIDE)
    if side == SD_FREFL:
        if vout[2] < 0.0 or vin[2] < 0.0:
            return out
    elif side == SD_BREFL:
        if vout[2] > 0.0 or vin[2] > 0.0:
            return out
    elif side == SD_FXMIT:
        if vout[2] > 0.0:
            if vin[2] > 0.0:
                return out
            vin = vout0
            vout = vin0
        elif vin[2] < 0.0:
            return out
    else:
        if vin[2] > 0.0:
            if vout[2] > 0.0:
                return out
            vin = vout0
            vout = vin0
        elif vout[2] < 0.0:
            return out
    if comp_int(t, c, C_KIND) == 3:
        r = turn_z(vout, -wp.atan2(-vin[1], -vin[0]))
        sq = disk2square(r[0], r[1])
        out.pos = wp.vec4((0.5 - FTINY) - 0.5 * wp.sqrt(vin[0] * vin[0] + vin[1] * vin[1]), sq[0], sq[1], 0.0)
    else:
        a = disk2square(-vin[0], -vin[1])
        b = disk2square(vout[0], vout[1])
        out.pos = wp.vec4(a[0], a[1], b[0], b[1])
    out.ok = 1
    return out


@wp.func(inline=False)
def tree_value(t: BsdfTables, c: int, vin: wp.vec3, vout: wp.vec3) -> wp.vec4:
    """SDgetTreBSDF: (RGB, Y) of the component for the pair (zero where it is not this component's); in colour
    the u' and v' trees' chromaticity, in Radiance's RGB, not clipped (SDevalBSDF's sum is)."""
    q = tree_pos(t, c, vin, vout)
    if q.ok == 0:
        return wp.vec4(0.0)
    nd = comp_int(t, c, C_KIND)
    y = t.flts[t.f_tree + tree_leaf(t, comp_int(t, c, T_Y), nd, q.pos).at]
    ur = comp_int(t, c, T_U)
    if ur < 0:
        return wp.vec4(y, y, y, y)
    u = t.flts[t.f_tree + tree_leaf(t, ur, nd, q.pos).at]
    v = t.flts[t.f_tree + tree_leaf(t, comp_int(t, c, T_V), nd, q.pos).at]
    d = 1.0 / (6.0 * u - 16.0 * v + 12.0)
    cx = 9.0 * u * d
    cy = 4.0 * v * d
    rgb = XYZ2RGB * wp.vec3(cx / cy * y, y, (1.0 - cx - cy) / cy * y)
    return wp.vec4(rgb[0], rgb[1], rgb[2], y)


@wp.struct
class TreeCdf:
    """A distribution found (id -1: none) and whether it is the reversed one."""
    id: int
    rev: int


@wp.func
def tree_cdf(t: BsdfTables, c: int, v: wp.vec3) -> TreeCdf:
    """SDgetTreCDist: the distribution of incident direction v (its cell's)."""
    out = TreeCdf()
    out.id = -1
    side = comp_int(t, c, T_SIDE)
    mode = side
    if side == SD_FREFL:
        if v[2] < 0.0:
            return out
    elif side == SD_BREFL:
        if v[2] > 0.0:
            return out
    elif side == SD_FXMIT:
        if v[2] < 0.0:
            mode = SD_BXMIT
    elif v[2] > 0.0:
        mode = SD_FXMIT
    nd = comp_int(t, c, C_KIND)
    pos = wp.vec4(0.0)
    root = comp_int(t, c, T_FWD)
    if mode != side:
        root = comp_int(t, c, T_REV)
        out.rev = 1
    if root < 0:
        return out                          # isotropic: SDemptyCD
    if nd == 3:
        pos = wp.vec4((0.5 - FTINY) - 0.5 * wp.sqrt(v[0] * v[0] + v[1] * v[1]), 0.0, 0.0, 0.0)
    elif out.rev != 0:
        a = disk2square(v[0], v[1])
        pos = wp.vec4(a[0], a[1], 0.0, 0.0)
    else:
        a = disk2square(-v[0], -v[1])
        pos = wp.vec4(a[0], a[1], 0.0, 0.0)
    out.id = tree_leaf(t, root, nd - 2, pos).at
    return out


@wp.func(inline=False)
def tree_total(t: BsdfTables, c: int, v: wp.vec3) -> float:
    """The distribution's cTotal (its directional-hemispherical part; 0 for none)."""
    cd = tree_cdf(t, c, v)
    if cd.id < 0:
        return 0.0
    return t.flts[t.f_cdf + 3 * cd.id]


@wp.func(inline=False)
def tree_psa(t: BsdfTables, c: int, v1: wp.vec3, v2: wp.vec3, both: int) -> wp.vec2:
    """SDqueryTreProjSA: (min, max) projected solid angle: of the pair's leaf (``both``), else of the smallest and
    the largest leaf of v1's distribution (0 for none)."""
    if both != 0:
        q = tree_pos(t, c, v1, v2)
        if q.ok == 0:
            return wp.vec2(0.0)
        w = tree_leaf(t, comp_int(t, c, T_Y), comp_int(t, c, C_KIND), q.pos).width
        return wp.vec2(PI * w * w)
    cd = tree_cdf(t, c, v1)
    if cd.id < 0:
        return wp.vec2(0.0)
    wmin = t.flts[t.f_cdf + 3 * cd.id + 1]
    wmax = t.flts[t.f_cdf + 3 * cd.id + 2]
    return wp.vec2(PI * wmin * wmin, PI * wmax * wmax)


@wp.struct
class TreeSample:
    """A direction drawn (zero: none), the value there (RGB, Y) and the distribution's cTotal."""
    d: wp.vec3
    value: wp.vec4
    total: float


@wp.func(inline=False)
def tree_sample(t: BsdfTables, c: int, vin: wp.vec3, x: float, r1: float) -> TreeSample:
    """SDsampTreCDist and SDsampComponent's evaluation: the entry whose cumulative share holds x (a binary search),
    the point of its leaf's square at x's place in it and r1, to the disk and the hemisphere of the
    distribution's side, turned back to the incident azimuth for an isotropic tree."""
    out = TreeSample()
    cd = tree_cdf(t, c, vin)
    if cd.id < 0:
        return out
    out.total = t.flts[t.f_cdf + 3 * cd.id]
    if out.total <= 1.0e-6:
        return out
    e0 = t.f_tree + t.ints[t.i_cdf + 2 * cd.id]
    n = t.ints[t.i_cdf + 2 * cd.id + 1]
    lo = int(0)
    hi = n
    i = (hi + lo) >> 1
    while i != lo:
        if x >= t.flts[e0 + 4 * i]:
            lo = i
        else:
            hi = i
        i = (hi + lo) >> 1
    c_lo = t.flts[e0 + 4 * lo]
    c_hi = float(1.0)
    if hi < n:
        c_hi = t.flts[e0 + 4 * hi]
    r0 = float(0.5)
    if c_hi > c_lo:
        r0 = wp.clamp((x - c_lo) / (c_hi - c_lo), 0.0, 1.0)
    w = t.flts[e0 + 4 * lo + 3]
    g = square2disk(t.flts[e0 + 4 * lo + 1] + w * r0, t.flts[e0 + 4 * lo + 2] + w * r1)
    z = wp.sqrt(wp.max(0.0, 1.0 - g[0] * g[0] - g[1] * g[1]))
    side = comp_int(t, c, T_SIDE)
    if cd.rev != 0:
        side = SD_FXMIT
        if comp_int(t, c, T_SIDE) == SD_FXMIT:
            side = SD_BXMIT
    if side == SD_BREFL or side == SD_FXMIT:
        z = -z
    d = wp.vec3(g[0], g[1], z)
    if comp_int(t, c, C_KIND) == 3:
        d = turn_z(d, wp.atan2(-vin[1], -vin[0]))
    out.d = d
    out.value = tree_value(t, c, vin, d)
    return out
