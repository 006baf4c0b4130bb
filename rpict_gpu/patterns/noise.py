"""Radiance's noise functions noise3, noise3x, noise3y, noise3z and fnoise3, as rt/noise3.c computes them.

A port of rt/noise3.c: Perlin's improved noise with its permutation table,
the partials as noise3partial's finite differences (EPSILON .0005), and
fnoise3's fractal subdivision seeded by frand's integer hash.  Everything is
computed in double precision, and frand's C ``long`` arithmetic in 64 bits
with its wraparound, so the results agree with Radiance's to float32's
precision; the arguments and the result are float32, as the patterns are.
"""

from __future__ import annotations

import warp as wp

# noise3.c permutation[256]
_PERMUTATION = (
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69, 142, 8, 99, 37,
    240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219, 203, 117, 35, 11, 32, 57, 177,
    33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146,
    158, 231, 83, 111, 229, 122, 60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25,
    63, 161, 1, 216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100,
    109, 198, 173, 186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153,
    101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246,
    97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192,
    214, 31, 181, 199, 106, 157, 184, 84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114,
    67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215, 61, 156, 180)
assert len(_PERMUTATION) == 256

# The table is a static array in the generated C++/CUDA (a native snippet), read as data: a Warp vector
# constant is rebuilt in local memory at each use (the sm_90 PTX had 64 stores per lookup with the table
# packed four bytes to a word; this has one ld.global.nc.u8).
_TABLE = ", ".join(str(v) for v in _PERMUTATION)

_vec3d = wp.types.vector(length=3, dtype=wp.float64)
_vec3l = wp.types.vector(length=3, dtype=wp.int64)
_vec8d = wp.types.vector(length=8, dtype=wp.float64)


@wp.func
def _eps() -> wp.float64:
    """noise3.c EPSILON (.0005, exactly the double nearest it: a float32 literal is not)."""
    return wp.float64(1.0) / wp.float64(2000.0)


@wp.func_native(f"static const unsigned char permutation[256] = {{{_TABLE}}};\nreturn permutation[i & 0xff];\n")
def _p(i: int) -> int:
    """noise3.c p(i): permutation[i & 0xff]."""
    ...


@wp.func
def _fade(t: wp.float64) -> wp.float64:
    """noise3.c fade()."""
    return t * t * t * (t * (t * wp.float64(6.0) - wp.float64(15.0)) + wp.float64(10.0))


@wp.func
def _lerp(t: wp.float64, a: wp.float64, b: wp.float64) -> wp.float64:
    """noise3.c lerp()."""
    return a + t * (b - a)


@wp.func
def _grad(hash: int, x: wp.float64, y: wp.float64, z: wp.float64) -> wp.float64:
    """noise3.c grad(): the low 4 bits of the hash pick one of 12 gradient directions."""
    h = hash & 15
    u = y
    if h < 8:
        u = x
    v = z
    if h < 4:
        v = y
    elif h == 12 or h == 14:
        v = x
    if (h & 1) != 0:
        u = -u
    if (h & 2) != 0:
        v = -v
    return u + v


@wp.func
def _cell(x: wp.float64) -> int:
    """noise3.c perlin_noise's (int)x-(x<0): truncation, less one for any negative x (an integer too)."""
    c = int(x)
    if x < wp.float64(0.0):
        c = c - 1
    return c


@wp.func
def _perlin_noise(x0: wp.float64, y0: wp.float64, z0: wp.float64) -> wp.float64:
    """noise3.c perlin_noise(): Perlin's improved noise (Computer Graphics 35(3), 2002)."""
    X = _cell(x0)
    Y = _cell(y0)
    Z = _cell(z0)
    x = x0 - wp.float64(X)
    y = y0 - wp.float64(Y)
    z = z0 - wp.float64(Z)
    X = X & 255
    Y = Y & 255
    Z = Z & 255
    u = _fade(x)
    v = _fade(y)
    w = _fade(z)
    A = _p(X) + Y
    AA = _p(A) + Z
    AB = _p(A + 1) + Z
    B = _p(X + 1) + Y
    BA = _p(B) + Z
    BB = _p(B + 1) + Z
    one = wp.float64(1.0)
    return _lerp(w, _lerp(v, _lerp(u, _grad(_p(AA), x, y, z),
                                   _grad(_p(BA), x - one, y, z)),
                          _lerp(u, _grad(_p(AB), x, y - one, z),
                                _grad(_p(BB), x - one, y - one, z))),
                 _lerp(v, _lerp(u, _grad(_p(AA + 1), x, y, z - one),
                                _grad(_p(BA + 1), x - one, y, z - one)),
                       _lerp(u, _grad(_p(AB + 1), x, y - one, z - one),
                             _grad(_p(BB + 1), x - one, y - one, z - one))))


@wp.func
def _frand(s0: wp.int64) -> wp.float64:
    """noise3.c frand(): C long arithmetic, done unsigned for its defined wraparound (the same bits)."""
    s = wp.uint64(s0)
    s = (s << wp.uint64(13)) ^ s
    r = (s * (s * s * wp.uint64(15731) + wp.uint64(789221)) + wp.uint64(1376312589)) & wp.uint64(0x7FFFFFFF)
    return wp.float64(1.0) - wp.float64(r) / wp.float64(1073741824.0)


@wp.func
def _frand3(v: _vec3l) -> wp.float64:
    """noise3.c frand3(x,y,z): frand(17*x + 23*y + 29*z)."""
    return _frand(wp.int64(17) * v[0] + wp.int64(23) * v[1] + wp.int64(29) * v[2])


@wp.func
def _fnoise3(x: _vec3d) -> wp.float64:
    """noise3.c fnoise3(): the fractal noise, subdividing the cube of side 1 that holds x down to 1/2000."""
    eps = _eps()
    s = wp.int64(2000)                       # (long)(1.0/EPSILON)
    t = _vec3l()
    beg = _vec3l()
    v = _vec3l()
    for i in range(3):                       # get starting cube
        t[i] = wp.int64(wp.float64(s) * x[i])
        beg[i] = wp.int64(wp.float64(s) * wp.floor(x[i]))
    fval = _vec8d()
    for j in range(8):
        for i in range(3):
            v[i] = beg[i]
            if (j & (1 << i)) != 0:
                v[i] = v[i] + s
        fval[j] = _frand3(v)
    fc = wp.float64(0.0)
    for j in range(8):
        fc = fc + fval[j]
    fc = fc * wp.float64(0.125)
    s = s >> wp.int64(1)
    while s != wp.int64(0):                  # compute fractal
        ds = wp.float64(s) * eps
        branch = int(0)
        for i in range(3):                   # do center
            v[i] = beg[i] + s
            if t[i] > v[i]:
                branch = branch | (1 << i)
        fc = fc + ds * _frand3(v)
        fval[~branch & 7] = fc
        for i in range(3):                   # do faces
            if (branch & (1 << i)) != 0:
                v[i] = v[i] + s
            else:
                v[i] = v[i] - s
            fc = wp.float64(0.0)
            for j in range(8):
                if (~(j ^ branch) & (1 << i)) != 0:
                    fc = fc + fval[j]
            fc = wp.float64(0.25) * fc + ds * _frand3(v)
            fval[~(branch ^ (1 << i)) & 7] = fc
            v[i] = beg[i] + s
        for i in range(3):                   # do edges
            j1 = (i + 1) % 3
            j2 = (i + 2) % 3
            if (branch & (1 << j1)) != 0:
                v[j1] = v[j1] + s
            else:
                v[j1] = v[j1] - s
            if (branch & (1 << j2)) != 0:
                v[j2] = v[j2] + s
            else:
                v[j2] = v[j2] - s
            fc = fval[branch & ~(1 << i)]
            fc = fc + fval[branch | (1 << i)]
            fc = wp.float64(0.5) * fc + ds * _frand3(v)
            fval[branch ^ (1 << i)] = fc
            v[j1] = beg[j1] + s
            v[j2] = beg[j2] + s
        for i in range(3):                   # new cube
            if (branch & (1 << i)) != 0:
                beg[i] = beg[i] + s
        fc = wp.float64(0.0)
        for j in range(8):
            fc = fc + fval[j]
        fc = fc * wp.float64(0.125)
        s = s >> wp.int64(1)
    return fc


@wp.func
def cal_noise3(x: float, y: float, z: float) -> float:
    """noise3.c noise3(x, 3): the noise value."""
    return float(_perlin_noise(wp.float64(x), wp.float64(y), wp.float64(z)))


@wp.func
def cal_noise3x(x: float, y: float, z: float) -> float:
    """noise3.c noise3partial(f3, x, 0): (f(x) - f(x - EPSILON, y, z)) / EPSILON."""
    xd = wp.float64(x)
    yd = wp.float64(y)
    zd = wp.float64(z)
    eps = _eps()
    return float((_perlin_noise(xd, yd, zd) - _perlin_noise(xd - eps, yd, zd)) / eps)


@wp.func
def cal_noise3y(x: float, y: float, z: float) -> float:
    """noise3.c noise3partial(f3, x, 1)."""
    xd = wp.float64(x)
    yd = wp.float64(y)
    zd = wp.float64(z)
    eps = _eps()
    return float((_perlin_noise(xd, yd, zd) - _perlin_noise(xd, yd - eps, zd)) / eps)


@wp.func
def cal_noise3z(x: float, y: float, z: float) -> float:
    """noise3.c noise3partial(f3, x, 2)."""
    xd = wp.float64(x)
    yd = wp.float64(y)
    zd = wp.float64(z)
    eps = _eps()
    return float((_perlin_noise(xd, yd, zd) - _perlin_noise(xd, yd, zd - eps)) / eps)


@wp.func
def cal_fnoise3(x: float, y: float, z: float) -> float:
    """noise3.c fnoise3()."""
    return float(_fnoise3(_vec3d(wp.float64(x), wp.float64(y), wp.float64(z))))
