"""What generated pattern code calls: the ray's values in function space, and calcomp's library functions.

``PatRay`` holds rt/func.c's channels for one pattern: the ray direction,
surface normal and hit point already carried into the pattern's function
space (the inverse of its transform arguments), the distances scaled.
"""

from __future__ import annotations

import warp as wp

PI = 3.14159265358979323846
FTINY = 1e-7


@wp.struct
class PatRay:
    d: wp.vec3          # Dx Dy Dz
    n: wp.vec3          # Nx Ny Nz (the surface normal as given, not flipped)
    p: wp.vec3          # Px Py Pz
    t: float            # T
    ts: float           # Ts
    rod: float          # Rdot
    sca: float          # S
    org: wp.vec3        # Tx Ty Tz
    i: wp.vec3          # Ix Iy Iz
    j: wp.vec3
    k: wp.vec3
    uv: wp.vec2         # Lu Lv
    pn: wp.vec3         # NxP NyP NzP, RdotP, CrP CgP CbP: BRTDfunc's perturbed normal, its dot product and the
    pdot: float         # material's colour (m_brdf.c setbrdfunc; for other rows the normal, Rdot and 1)
    mcol: wp.vec3
    data: wp.vec3i      # the pattern's data arrays (brightdata: 1, colordata: red, green, blue)
    l: wp.vec3          # a directional function's arguments (m_brdf.c dirbrdf): the direction to the light
    omega: float        # source in function space and its solid angle (0 for other rows)


@wp.struct
class PatData:
    """Every data array of a scene's data patterns (radparse.data), flattened."""

    nd: wp.array(dtype=wp.int32)          # per array: its number of dimensions,
    dim0: wp.array(dtype=wp.int32)        # its first dimension's row in dim_*,
    val0: wp.array(dtype=wp.int32)        # its first value in values
    dim_org: wp.array(dtype=float)
    dim_siz: wp.array(dtype=float)
    dim_ne: wp.array(dtype=wp.int32)
    dim_p0: wp.array(dtype=wp.int32)      # its first given point in pts, -1 for even spacing
    pts: wp.array(dtype=float)
    values: wp.array(dtype=float)
    overflow: wp.array(dtype=wp.int32)    # evaluations of a recursion deeper than calcgen unrolled it


@wp.func
def cal_overflow(count: wp.array(dtype=wp.int32)) -> float:
    """A recursion deeper than calcgen unrolled it: counted, for the caller to report; its value 0."""
    wp.atomic_add(count, 0, 1)
    return 0.0


vec5 = wp.types.vector(length=5, dtype=float)
vec5i = wp.types.vector(length=5, dtype=wp.int32)


@wp.func
def data_axis(dat: PatData, k: int, x0: float) -> wp.vec3:
    """data_interp for one dimension: (i, c0, c1), extrapolating one division, then tapering harmonically."""
    ne = dat.dim_ne[k]
    i = int(0)
    x = float(0.0)
    p0 = dat.dim_p0[k]
    if p0 < 0:                                   # evenly spaced points
        x = (x0 - dat.dim_org[k]) / dat.dim_siz[k] * float(ne - 1)
        i = int(x)                               # C truncation
        if i < 0:
            i = 0
        elif i > ne - 2:
            i = ne - 2
    else:                                        # given points: data.c's bisection
        lower = int(0)
        upper = ne
        if dat.dim_siz[k] <= 0.0:
            lower = ne
            upper = 0
        for _ in range(64):
            i = (lower + upper) >> 1
            if x0 >= dat.pts[p0 + i]:
                lower = i
            else:
                upper = i
            if i == ((lower + upper) >> 1):
                break
        if i > ne - 2:
            i = ne - 2
        x = float(i) + (x0 - dat.pts[p0 + i]) / (dat.pts[p0 + i + 1] - dat.pts[p0 + i])
    fi = float(i)
    c0 = fi + 1.0 - x
    c1 = x - fi
    if x > fi + 2.0:
        c0 = 1.0 / (fi - 1.0 - x)
        c1 = -2.0 * c0
    elif x < fi - 1.0:
        c1 = 1.0 / (x - fi)
        c0 = -2.0 * c1
    return wp.vec3(fi, c0, c1)


@wp.func
def cal_data(dat: PatData, a: int, x0: float, x1: float, x2: float, x3: float, x4: float) -> float:
    """common/data.c datavalue: multilinear interpolation of data array ``a`` (the recursion of
    data_interp as a sum over the corners of the cell)."""
    nd = dat.nd[a]
    d0 = dat.dim0[a]
    xs = vec5(x0, x1, x2, x3, x4)
    ii = vec5i()
    c0 = vec5()
    c1 = vec5()
    stride = vec5i()
    for k in range(nd):
        ax = data_axis(dat, d0 + k, xs[k])
        ii[k] = int(ax[0])
        c0[k] = ax[1]
        c1[k] = ax[2]
    s = int(1)
    for kk in range(nd):
        k = nd - 1 - kk
        stride[k] = s
        s = s * dat.dim_ne[d0 + k]
    total = float(0.0)
    for corner in range(1 << nd):
        w = float(1.0)
        idx = dat.val0[a]
        for k in range(nd):
            if (corner >> k) & 1 != 0:
                w = w * c1[k]
                idx = idx + (ii[k] + 1) * stride[k]
            else:
                w = w * c0[k]
                idx = idx + ii[k] * stride[k]
        total = total + w * dat.values[idx]
    return total


@wp.func
def cal_pow(a: float, b: float) -> float:
    """calexpr.c epow (an illegal power is NaN here: the pattern is skipped, as errno makes Radiance skip it)."""
    if a < 0.0 and b != wp.floor(b):
        return wp.sqrt(-1.0 - a * a)     # NaN
    return wp.pow(a, b)


@wp.func
def cal_rand(x0: float) -> float:
    """calfunc.c l_rand, in double precision as Radiance computes it."""
    # the constants as float32 pairs (hi + lo): a literal is float32 in Warp, and 1e5 / x amplifies the error
    e = wp.float64(2.7182817459106445) + wp.float64(8.254839656274271e-08)
    q = wp.float64(0.7853981852531433) + wp.float64(-2.1855695919725804e-08)
    x = wp.float64(x0)
    x = x * (wp.float64(1.0) / (wp.float64(1.0) + x * x) + e)
    x = x + (q - wp.floor(x))
    x = wp.float64(1e5) / x
    return float(x - wp.floor(x))


@wp.func
def cal_arg(args: wp.array(dtype=float), a0: int, na: int, x: float) -> float:
    """rt/func.c l_arg for an index known only at run time (past the end: NaN, Radiance's error)."""
    n = int(wp.floor(x + 0.5))
    if n < 1:
        return float(na)
    if n > na:
        return wp.sqrt(-1.0 - x * x)
    return args[a0 + n - 1]


@wp.func
def cal_source_theta(pr: PatRay) -> float:
    """rt/func.c l_source_angle, polar angle in degrees."""
    dz = pr.d[2]
    if dz >= 1.0:
        return 0.0
    if dz <= -1.0:
        return 180.0
    return 180.0 / PI * wp.acos(dz)


@wp.func
def cal_source_phi(pr: PatRay, sym: float) -> float:
    """rt/func.c l_source_angle, azimuth in degrees with 90 / 180 / 360 symmetry."""
    angle = 180.0 / PI * wp.atan2(-pr.d[1], -pr.d[0])
    if angle < 0.0:
        angle = angle + 360.0
    s = int(wp.floor(sym + 0.5))
    if s == 90:
        if angle >= 180.0:
            angle = angle - 180.0
        if angle >= 90.0:
            angle = 180.0 - angle
        return angle
    if s == 180:
        if angle >= 180.0:
            angle = 360.0 - angle
        return angle
    if s == 360:
        return angle
    return wp.sqrt(-1.0 - sym * sym)      # "bad argument"


@wp.func
def cal_source_corr(pr: PatRay, args: wp.array(dtype=float), a0: int, na: int, adj0: float, kind: float) -> float:
    """rt/func.c l_source_corr: the photometric correction of source.cal."""
    adj = adj0
    if na > 1:
        adj = adj * args[a0]
    if adj <= 0.0:
        return 0.0
    c = int(wp.floor(kind + 0.5))
    if c == 0:
        return adj
    if c == 1:
        return adj / pr.rod
    if c == 2 and na >= 4:
        return adj / (wp.abs(pr.d[0]) * args[a0 + 2] * args[a0 + 3] + wp.abs(pr.d[1]) * args[a0 + 1] * args[a0 + 3]
                      + wp.abs(pr.d[2]) * args[a0 + 1] * args[a0 + 2])
    if c == 3 and na >= 4:
        ts = pr.ts
        d = wp.abs(pr.p[0] - pr.d[0] * ts) - args[a0 + 1] * 0.5
        den = wp.max(d, 0.0) * args[a0 + 2] * args[a0 + 3]
        d = wp.abs(pr.p[1] - pr.d[1] * ts) - args[a0 + 2] * 0.5
        den = den + wp.max(d, 0.0) * args[a0 + 1] * args[a0 + 3]
        d = wp.abs(pr.p[2] - pr.d[2] * ts) - args[a0 + 3] * 0.5
        den = den + wp.max(d, 0.0) * args[a0 + 1] * args[a0 + 2]
        return adj * ts / den
    if c == 4 and na >= 3:
        d = pr.d[2]
        if d >= 1.0:
            d = 1.0 - FTINY
        den = args[a0 + 1] * args[a0 + 2] * wp.sqrt(1.0 - d * d) + 0.25 * PI * args[a0 + 1] * args[a0 + 1] * wp.abs(d)
        return adj / den
    return wp.sqrt(-1.0 - adj * adj)     # an illegal kind, or missing arguments
