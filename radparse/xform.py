"""Transform arguments to 4x4 matrices, as ``common/xf.c`` does.

Options: ``-t x y z``, ``-rx/-ry/-rz deg``, ``-s f``, ``-mx/-my/-mz`` and
``-i n``.  Matrices use Radiance's row-vector convention: a point ``p``
maps to ``p @ M[:3, :3] + M[3, :3]`` (``multp3``); the transforms of a
group multiply in order (``xfmat = xfmat * m4``).  ``-i n`` ends the current
group, applies it ``icnt`` times (``icnt`` being the previous ``-i`` count, 1
at first) and starts a new group that will be applied ``n`` times: the count
repeats the transforms that *follow* it, as xf() does.

:func:`xf` and :func:`invxf` return (XF, number of arguments used), stopping
at the first argument they cannot take, exactly as the C functions do;
:func:`fullxf` returns both and the count of ``invxf``.
:func:`parse_transform` is what instances and meshes need: every argument
must be used (else RadError "bad transform"), a negative scale is made
positive (``getinstance``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import RadError
from .words import atof, atoi, isfltd, isintd

PI = 3.14159265358979323846
_D2R = PI / 180.

_isintd, _isfltd, _atof, _atoi = isintd, isfltd, atof, atoi


def _badarg(args, i: int, fl: str) -> bool:
    """badarg(ac-i-1, av+i+1, fl) != 0: the arguments after av[i] fit fl?"""
    for k, c in enumerate(fl):
        j = i + 1 + k
        if j >= len(args):
            return True
        if c == "f" and not _isfltd(args[j]):
            return True
        if c == "i" and not _isintd(args[j]):
            return True
    return False


# ---- 4x4 matrices as lists, multiplied as common/mat4.c does --------------
def _ident() -> list[list[float]]:
    return [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def _mult(b, c) -> list[list[float]]:
    """multmat4(a, b, c): a = b x c."""
    return [[b[i][0] * c[0][j] + b[i][1] * c[1][j] + b[i][2] * c[2][j] + b[i][3] * c[3][j]
             for j in range(4)] for i in range(4)]


@dataclass
class XF:
    """Radiance's XF: a 4x4 matrix (row vectors) and its scale factor."""

    xfm: np.ndarray
    sca: float


def _xf(args, inverse: bool) -> tuple[XF, int]:
    args = [str(a) for a in args]
    ac = len(args)
    ret = _ident()
    rsca = 1.0
    icnt = 1
    xfmat = _ident()
    xfsca = 1.0
    sgn = -1.0 if inverse else 1.0
    i = 0
    while i < ac and args[i].startswith("-"):
        a = args[i]
        m4 = _ident()
        c = a[1:2]

        def check(n: int, fl: str) -> bool:     # checkarg: True means "goto done"
            return len(a) > n or _badarg(args, i, fl)

        if c == "t":
            if check(2, "fff"):
                break
            m4[3][0] = sgn * _atof(args[i + 1])
            m4[3][1] = sgn * _atof(args[i + 2])
            m4[3][2] = sgn * _atof(args[i + 3])
            i += 3
        elif c == "r":
            ax = a[2:3]
            if ax not in ("x", "y", "z") or check(3, "f"):
                break
            d = _D2R * _atof(args[i + 1])
            if inverse:
                d = -d
            i += 1
            cs, sn = math.cos(d), math.sin(d)
            if ax == "x":
                m4[1][1] = m4[2][2] = cs
                m4[1][2] = sn
                m4[2][1] = -sn
            elif ax == "y":
                m4[0][0] = m4[2][2] = cs
                m4[2][0] = sn
                m4[0][2] = -sn
            else:
                m4[0][0] = m4[1][1] = cs
                m4[0][1] = sn
                m4[1][0] = -sn
        elif c == "s":
            if check(2, "f"):
                break
            d = _atof(args[i + 1])
            if d == 0.0:
                break
            i += 1
            v = 1.0 / d if inverse else d
            m4[0][0] = m4[1][1] = m4[2][2] = v
            xfsca *= v
        elif c == "m":
            ax = a[2:3]
            if ax not in ("x", "y", "z") or check(3, ""):
                break
            k = "xyz".index(ax)
            m4[k][k] = -1.0
            xfsca *= -1.0
        elif c == "i":
            if check(2, "i"):
                break
            while icnt > 0:
                icnt -= 1
                ret = _mult(xfmat, ret) if inverse else _mult(ret, xfmat)
                rsca *= xfsca
            icnt = _atoi(args[i + 1])
            i += 2
            xfmat = _ident()
            xfsca = 1.0
            continue
        else:
            break
        xfmat = _mult(m4, xfmat) if inverse else _mult(xfmat, m4)
        i += 1
    while icnt > 0:
        icnt -= 1
        ret = _mult(xfmat, ret) if inverse else _mult(ret, xfmat)
        rsca *= xfsca
    return XF(np.array(ret, dtype=np.float64), rsca), i


def xf(args) -> tuple[XF, int]:
    """xf(): the forward transform of ``args`` and how many it used."""
    return _xf(args, False)


def invxf(args) -> tuple[XF, int]:
    """invxf(): the inverse transform of ``args`` and how many it used."""
    return _xf(args, True)


def fullxf(args) -> tuple[XF, XF, int]:
    """fullxf(): forward, backward and the count invxf used."""
    f, _ = xf(args)
    b, n = invxf(args)
    return f, b, n


# ---- applying -------------------------------------------------------------
def multp3(p, m) -> np.ndarray:
    """Points (..., 3) times a 4x4 row-vector matrix, as multp3 does."""
    p = np.asarray(p, dtype=np.float64)
    m = np.asarray(m, dtype=np.float64)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.stack([x * m[0, 0] + y * m[1, 0] + z * m[2, 0] + m[3, 0],
                     x * m[0, 1] + y * m[1, 1] + z * m[2, 1] + m[3, 1],
                     x * m[0, 2] + y * m[1, 2] + z * m[2, 2] + m[3, 2]], axis=-1)


def multv3(v, m) -> np.ndarray:
    """Vectors (..., 3) times the 3x3 part, as multv3 does."""
    v = np.asarray(v, dtype=np.float64)
    m = np.asarray(m, dtype=np.float64)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([x * m[0, 0] + y * m[1, 0] + z * m[2, 0],
                     x * m[0, 1] + y * m[1, 1] + z * m[2, 1],
                     x * m[0, 2] + y * m[1, 2] + z * m[2, 2]], axis=-1)


@dataclass
class Transform:
    """An instance's FULLXF: forward (object to world) and backward."""

    fwd: np.ndarray        # 4x4
    sca: float             # |forward scale|
    inv: np.ndarray        # 4x4
    isca: float            # |backward scale| = 1/sca
    args: tuple[str, ...] = ()
    mirrored: bool = False  # an odd number of mirrors (xf's scale was negative)

    @classmethod
    def identity(cls) -> "Transform":
        return cls(np.eye(4), 1.0, np.eye(4), 1.0)

    def points(self, p) -> np.ndarray:
        return multp3(p, self.fwd)

    def vectors(self, v) -> np.ndarray:
        return multv3(v, self.fwd)

    def normals(self, n) -> np.ndarray:
        """Normals as Radiance transforms them (multv3 by the forward matrix,
        which is a scaled rotation, then normalised)."""
        w = multv3(n, self.fwd)
        ln = np.linalg.norm(w, axis=-1, keepdims=True)
        return np.divide(w, ln, out=np.zeros_like(w), where=ln > 0)

    def radii(self, r) -> np.ndarray:
        return np.asarray(r, dtype=np.float64) * self.sca

    def inv_points(self, p) -> np.ndarray:
        return multp3(p, self.inv)

    def inv_vectors(self, v) -> np.ndarray:
        return multv3(v, self.inv)


def parse_transform(args, where: str | None = None, what: str | None = None) -> Transform:
    """The transform of an instance/mesh's ``sargs[1:]`` (getinstance):
    RadError "bad transform" unless every argument is used."""
    args = tuple(str(a) for a in args)
    f, b, n = fullxf(args)
    if n != len(args):
        bad = args[n] if n < len(args) else ""
        prefix = f"{what}: " if what else ""
        raise RadError(f'{prefix}bad transform (at "{bad}")', where)
    mirrored = f.sca < 0.0
    return Transform(f.xfm, abs(f.sca), b.xfm, abs(b.sca), args, mirrored)
