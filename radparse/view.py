"""Radiance views: options, view files, set-up and primary rays.

A port of Radiance's ``common/image.c`` and ``common/view.h`` (pure Python and
numpy).  The functions keep the C names and follow the C code line by line, so
that the GPU kernel can copy :func:`viewray` later.  Where the real Radiance 6.0a
binaries differ from the (slightly older) published source of
src/common/image.c, the binaries win; those places are marked "6.0a".

Typical use, as rpict does it::

    view = View()                       # Radiance's stdview
    i = 1
    while i < len(args):
        n = parse_view_option(args, i, view)   # -vt?, -vp ..., -vf file
        ...
    setview(view)                       # raises RadError for an illegal view
    pa, x, y = normaspect(viewaspect(view), pa, x, y)
    org, dir, rmax = viewray(view, px, py)      # px, py in [0,1], y up
    header_line = view_string(view)     # "VIEW= -vtv -vp ..."
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field

import numpy as np

from .errors import RadError, RadSystemError, warn
from .words import CSPACE, fskip, wordstring

__all__ = [
    "FTINY",
    "View",
    "VIEW_TYPES",
    "parse_view_option",
    "sscanview",
    "isview",
    "viewfile",
    "setview",
    "viewaspect",
    "normaspect",
    "viewray",
    "pixel_centres",
    "fprintview",
    "view_string",
    "viewopt",
]

FTINY = 1e-6  # common/fvect.h (double build)
PI = math.pi  # rtmath.h: 3.14159265358979323846

VT_PER = "v"  # perspective
VT_PAR = "l"  # parallel
VT_ANG = "a"  # angular fisheye
VT_HEM = "h"  # hemispherical fisheye
VT_PLS = "s"  # planispheric fisheye
VT_CYL = "c"  # cylindrical panorama
VIEW_TYPES = (VT_PER, VT_PAR, VT_CYL, VT_HEM, VT_ANG, VT_PLS)

VIEWSTR = "VIEW="

# Program names that mark a view line in a header (image.c isview; the list is
# that of the 6.0a binaries, which added "rxpiece" and "rvu").  The C code also
# accepts lines that start with its own program name: see isview(progname=...).
PROGNAME = "rpict"
_ALTNAMES = (VIEWSTR, "rpict", "rvu", "rpiece", "rxpiece", "pinterp", "rview")

_CSPACE = CSPACE
_FLTDELIM = " \t\r\n"  # badarg(): isfltd(s, " \t\r\n")
_MAXLINE = 2048  # common/header.c

Vec3 = tuple[float, float, float]


@dataclass
class View:
    """Radiance's VIEW struct (view.h).  Defaults are ``stdview``.

    ``hvec``, ``vvec``, ``hn2`` and ``vn2`` are computed by :func:`setview`
    (which also normalises ``vdir`` and ``vup`` and folds |vdir| into
    ``vdist``, as the C code does).  Change a field after setview and you must
    call setview again, as in C.
    """

    type: str = VT_PER
    vp: Vec3 = (0.0, 0.0, 0.0)
    vdir: Vec3 = (0.0, 1.0, 0.0)
    vup: Vec3 = (0.0, 0.0, 1.0)
    vdist: float = 1.0
    horiz: float = 45.0
    vert: float = 45.0
    hoff: float = 0.0
    voff: float = 0.0
    vfore: float = 0.0
    vaft: float = 0.0
    hvec: Vec3 = field(default=(0.0, 0.0, 0.0))
    vvec: Vec3 = field(default=(0.0, 0.0, 0.0))
    hn2: float = 0.0
    vn2: float = 0.0

    def copy(self) -> "View":
        from dataclasses import replace

        return replace(self)

    @property
    def is_set(self) -> bool:
        """True once setview() has computed hvec/vvec (hn2 > 0 then)."""
        return self.hn2 > 0.0 and self.vn2 > 0.0


# ---------------------------------------------------------------------------
# Number checks of common/words.c and common/badarg.c


_fskip = fskip


def _atof(s: str) -> float | None:
    """badarg 'f' check (isfltd with " \\t\\r\\n") then atof; None if bad."""
    end = _fskip(s)
    if end is None or (end < len(s) and s[end] not in _FLTDELIM):
        return None
    return float(s[:end])


# ---------------------------------------------------------------------------
# Options


_NARGS = {"p": 3, "d": 3, "u": 3, "h": 1, "v": 1, "o": 1, "a": 1, "s": 1, "l": 1}


def _optend(word: str, c: int) -> bool:
    """The check() macro's first half: word ends (or has a space) at c."""
    return len(word) <= c or word[c] in _CSPACE


def _getviewopt(view: View, av: list[str]) -> tuple[int, str | None]:
    """image.c getviewopt.

    Returns (n, why): n is the C return value (-1, or the number of
    arguments used after the option); ``why`` explains a -1 for an option
    word that is well formed but whose values are missing or bad (used for
    strict parsing), else None.
    """
    if not av or len(av[0]) < 2 or av[0][0] != "-" or av[0][1] != "v":
        return -1, None
    w = av[0]
    letter = w[2] if len(w) > 2 else ""
    if letter == "t":  # type
        if len(w) < 4 or w[3] in _CSPACE:
            return -1, "needs a view type letter (v, l, c, h, a or s)"
        if not _optend(w, 4):
            return -1, None
        view.type = w[3]
        return 0, None
    if letter not in _NARGS:
        return -1, None
    if not _optend(w, 3):
        return -1, None
    want = _NARGS[letter]
    vals = []
    for k in range(1, want + 1):
        if k >= len(av) or av[k] is None:
            need = "a number" if want == 1 else f"{want} numbers"
            return -1, f"needs {need}"
        v = _atof(av[k])
        if v is None:
            return -1, f"bad number '{av[k]}'"
        vals.append(v)
    if letter == "p":
        view.vp = (vals[0], vals[1], vals[2])
    elif letter == "d":
        view.vdir = (vals[0], vals[1], vals[2])
        view.vdist = 1.0
    elif letter == "u":
        view.vup = (vals[0], vals[1], vals[2])
    elif letter == "h":
        view.horiz = vals[0]
    elif letter == "v":
        view.vert = vals[0]
    elif letter == "o":
        view.vfore = vals[0]
    elif letter == "a":
        view.vaft = vals[0]
    elif letter == "s":
        view.hoff = vals[0]
    elif letter == "l":
        view.voff = vals[0]
    return want, None


def parse_view_option(args: list[str], i: int, view: View) -> int:
    """Apply the view option at ``args[i]`` to ``view`` (image.c getviewopt,
    plus rpmain.c's ``-vf file``).

    Returns the number of words consumed *including the option itself*
    (``-vtv``: 1, ``-vh 30``: 2, ``-vp x y z``: 4, ``-vf file``: 2), or 0 when
    ``args[i]`` does not start with ``-v`` (not a view option).

    Any other ``-v...`` word that Radiance's getviewopt would refuse (missing
    or bad numbers, unknown letter, trailing characters) raises
    :class:`RadError`; rpict stops there too, with "command line error".
    ``-vf`` reads a view file or picture header (see :func:`viewfile`):
    a missing file or one with no view in it raises RadError.
    """
    if i >= len(args):
        return 0
    w = args[i]
    if not w.startswith("-v"):
        return 0
    if w[2:3] == "f":
        if len(w) != 3:
            raise RadError(f"command line error at '{w}': unknown view option")
        if i + 1 >= len(args):
            raise RadError("command line error at '-vf': missing view file name")
        fname = args[i + 1]
        n = viewfile(fname, view)
        if n <= 0:
            raise RadError(f'bad view file "{fname}": no view found in it')
        return 2
    n, why = _getviewopt(view, args[i:i + 4])
    if n < 0:
        if why is None:
            why = "unknown view option"
        raise RadError(f"command line error at '{w}': {why}")
    return n + 1


def sscanview(view: View, text: str, on_bad=None) -> int:
    """image.c sscanview: apply every view option in ``text``; return the count.

    Words that are not view options are skipped, as in C, and so are view
    options with bad values; ``on_bad(word, why)`` hears of each known option
    word skipped for missing or bad values (:func:`viewfile` warns).
    """
    words = _csplit(text)
    n = len(words)
    k = 0
    nvopts = 0
    while k < n:
        av: list[int] = []  # indices of the (at most 4) gathered words
        while True:  # the C do { } while (*s && ac < 4) loop
            if av or words[k].startswith("-"):
                av.append(k)
            k += 1
            if not (k < n and len(av) < 4):
                break
        na, why = _getviewopt(view, [words[j] for j in av])
        if na >= 0:
            if na + 1 < len(av):
                k = av[na + 1]
            nvopts += 1
        else:
            if on_bad is not None and why is not None:
                on_bad(words[av[0]], why)
            if len(av) > 1:
                k = av[1]
    return nvopts


_csplit = wordstring


def isview(line: str, progname: str | None = None) -> bool:
    """image.c isview: does this header line hold a view?

    True when the first word, less any leading directory, starts with
    ``VIEW=`` or one of the program names rpict, rvu, rpiece, rxpiece,
    pinterp, rview, or with ``progname`` (default: "rpict"; C uses its own
    argv[0]).  The match is a prefix match, as strncmp in C.
    """
    names = list(_ALTNAMES)
    pn = PROGNAME if progname is None else progname
    pn = pn[pn.rfind("/") + 1:]
    names.insert(0, pn)
    end = 0
    while end < len(line) and line[end] not in _CSPACE:
        end += 1
    cp = end
    while cp > 0 and line[cp - 1] != "/":
        cp -= 1
    rest = line[cp:]
    return any(rest.startswith(nm) for nm in names)


def _header_lines(fp):
    """common/header.c getheader: yield (lineno, text) up to the blank line.

    ``fp`` is a binary file.  Lines are read as fgets() with a MAXLINE
    buffer reads them: longer lines come in pieces of MAXLINE-2 characters.
    Nothing is yielded unless the first byte is printable (getheader's
    "messed up" check).  Reading stops at the blank line, so only the header
    of a picture is read.
    """
    carry = fp.read(1)
    if not carry or not (0x20 <= carry[0] <= 0x7E):
        return
    lineno = 1
    while True:
        buf = carry + fp.readline(_MAXLINE - 1 - len(carry))
        carry = b""
        if not buf:
            return  # EOF
        if len(buf) == _MAXLINE - 1 and not buf.endswith(b"\n"):
            carry = buf[-1:]  # ungetc(buf[MAXLINE-2]): prevent false end
            buf = buf[:-1]
        if buf.startswith(b"\n") or buf.startswith(b"\r\n"):
            return  # end of header: C tests buf[buf[0]=='\r'] == '\n'
        yield lineno, buf.decode("latin-1")
        if buf.endswith(b"\n"):
            lineno += 1


def viewfile(path: str, view: View, progname: str | None = None) -> int:
    """image.c viewfile: apply the view lines of a view file or picture header.

    Reads up to the first blank line (the end of a picture header; a view
    file usually has none and is read to its end).  Every line for which
    :func:`isview` is true is scanned with :func:`sscanview`; the return
    value is the number of such lines that held at least one view option
    (0 means "bad view file" to rpict).  ``path`` "-" reads standard input.

    Raises RadSystemError for a file that cannot be read.  A view option with
    missing or bad values is skipped, as Radiance skips it, with a warning
    that names it and its "path:line".
    """
    name = "<stdin>" if path == "-" else os.fspath(path)
    try:
        fp = sys.stdin.buffer if path == "-" else open(path, "rb")
    except OSError as e:
        raise RadSystemError(f'cannot open view file "{name}": {e.strerror or e}') from None
    ok = 0
    try:
        for lineno, line in _header_lines(fp):
            if not isview(line, progname):
                continue
            def skipped(word, why, lineno=lineno):
                warn(f"{name}:{lineno}: bad view option '{word}' skipped, as rpict skips it: {why}")
            if sscanview(view, line, on_bad=skipped) > 0:
                ok += 1
    except OSError as e:
        raise RadSystemError(f'cannot read view file "{name}": {e.strerror or e}') from None
    finally:
        if fp is not sys.stdin.buffer:
            fp.close()
    return ok


# ---------------------------------------------------------------------------
# Set-up


def _normalize3(v: Vec3) -> tuple[Vec3, float]:
    """fvect.c normalize (with its first-order shortcut near unit length)."""
    d = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if d == 0.0:
        return v, 0.0
    if (d <= 1.0 + FTINY) and (d >= 1.0 - FTINY):
        ln = 0.5 + 0.5 * d
        d = 2.0 - ln
    else:
        ln = math.sqrt(d)
        d = 1.0 / ln
    return (v[0] * d, v[1] * d, v[2] * d), ln


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def setview(view: View) -> tuple[Vec3, Vec3, float, float]:
    """image.c setview: check the view and compute its image vectors.

    Normalises ``vdir`` (multiplying ``vdist`` by its old length) and
    ``vup``, stores and returns ``(hvec, vvec, hn2, vn2)``.  For v, l and h
    views hvec and vvec have the lengths of the image plane; for c only
    vvec does (hvec stays unit); for a and s both stay unit.  hn2 and vn2
    are the squares of those lengths.

    Raises RadError with Radiance's message ("illegal horizontal view size",
    "unknown view type", ...) for an illegal view; the view is then left
    unchanged.
    """
    ill_horiz = "illegal horizontal view size"
    ill_vert = "illegal vertical view size"
    v = view
    if (v.vfore < -FTINY) or (v.vaft < -FTINY) or ((v.vaft > FTINY) and (v.vaft <= v.vfore)):
        raise RadError("illegal fore/aft clipping plane")
    if v.vdist <= FTINY:
        raise RadError("illegal view distance")
    vdir, ln = _normalize3(v.vdir)
    vdist = v.vdist * ln
    if vdist == 0.0:
        raise RadError("zero view direction")
    vup, ln = _normalize3(v.vup)
    if ln == 0.0:
        raise RadError("zero view up vector")
    hvec, ln = _normalize3(_cross(vdir, vup))
    if ln == 0.0:
        raise RadError("view up parallel to view direction")
    vvec = _cross(hvec, vdir)
    if v.horiz <= FTINY:
        raise RadError(ill_horiz)
    if v.vert <= FTINY:
        raise RadError(ill_vert)
    t = v.type
    if t == VT_PAR:
        hn, vn = v.horiz, v.vert
    elif t == VT_PER:
        if v.horiz >= 180.0 - FTINY:
            raise RadError(ill_horiz)
        if v.vert >= 180.0 - FTINY:
            raise RadError(ill_vert)
        hn = 2.0 * math.tan(v.horiz * (PI / 360.0))
        vn = 2.0 * math.tan(v.vert * (PI / 360.0))
    elif t == VT_CYL:
        if v.horiz > 360.0 + FTINY:
            raise RadError(ill_horiz)
        if v.vert >= 180.0 - FTINY:
            raise RadError(ill_vert)
        hn = v.horiz * (PI / 180.0)
        vn = 2.0 * math.tan(v.vert * (PI / 360.0))
    elif t == VT_ANG:
        if v.horiz > 360.0 + FTINY:
            raise RadError(ill_horiz)
        if v.vert > 360.0 + FTINY:
            raise RadError(ill_vert)
        hn = v.horiz * (PI / 180.0)
        vn = v.vert * (PI / 180.0)
    elif t == VT_HEM:
        if v.horiz > 180.0 + FTINY:
            raise RadError(ill_horiz)
        if v.vert > 180.0 + FTINY:
            raise RadError(ill_vert)
        hn = 2.0 * math.sin(v.horiz * (PI / 360.0))
        vn = 2.0 * math.sin(v.vert * (PI / 360.0))
    elif t == VT_PLS:
        if v.horiz >= 360.0 - FTINY:
            raise RadError(ill_horiz)
        if v.vert >= 360.0 - FTINY:
            raise RadError(ill_vert)
        hn = 2.0 * math.sin(v.horiz * (PI / 360.0)) / (1.0 + math.cos(v.horiz * (PI / 360.0)))
        vn = 2.0 * math.sin(v.vert * (PI / 360.0)) / (1.0 + math.cos(v.vert * (PI / 360.0)))
    else:
        raise RadError("unknown view type")
    if t != VT_ANG and t != VT_PLS:
        if t != VT_CYL:
            hvec = (hvec[0] * hn, hvec[1] * hn, hvec[2] * hn)
        vvec = (vvec[0] * vn, vvec[1] * vn, vvec[2] * vn)
    v.vdir, v.vdist, v.vup = vdir, vdist, vup
    v.hvec, v.vvec = hvec, vvec
    v.hn2 = hn * hn
    v.vn2 = vn * vn
    return v.hvec, v.vvec, v.hn2, v.vn2


def viewaspect(view: View) -> float:
    """view.h viewaspect: sqrt(vn2/hn2) (the view must be set)."""
    if not view.is_set:
        setview(view)
    return math.sqrt(view.vn2 / view.hn2)


def normaspect(va: float, pa: float, x: int, y: int) -> tuple[float, int, int]:
    """image.c normaspect: fix the pixel aspect or the resolution.

    With ``pa`` <= FTINY the pixel aspect is computed; otherwise x or y is
    reduced so the picture fits the view aspect ``va``.  Returns (pa, x, y).
    """
    if pa <= FTINY:
        pa = va * x / y
    elif va * x > pa * y:
        x = int(y / va * pa + 0.5)
    else:
        y = int(x * va / pa + 0.5)
    return pa, x, y


# ---------------------------------------------------------------------------
# Rays


def _normalize_rows(d: np.ndarray) -> np.ndarray:
    """fvect.c normalize over rows of d (in place); returns the old lengths."""
    dd = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    near = (dd <= 1.0 + FTINY) & (dd >= 1.0 - FTINY)
    with np.errstate(divide="ignore", invalid="ignore"):
        ln = np.where(near, 0.5 + 0.5 * dd, np.sqrt(dd))
        f = np.where(near, 2.0 - ln, 1.0 / ln)
    f = np.where(dd == 0.0, 1.0, f)
    ln = np.where(dd == 0.0, 0.0, ln)
    d *= f[..., None]
    return ln


def _comb(a, va, b, vb, c, vc) -> np.ndarray:
    """a*va + b*vb + c*vc per component, in the C evaluation order."""
    out = np.empty(np.broadcast(a, b, c).shape + (3,))
    for k in range(3):
        out[..., k] = a * va[k] + b * vb[k] + c * vc[k]
    return out


def viewray(view: View, x, y):
    """image.c viewray, vectorised: primary rays for image positions x, y.

    ``x`` and ``y`` (arrays or scalars, broadcast together) are in [0,1]
    across the image, with y = 0 at the *bottom*; the pixel (i, j) centre is
    ((i+.5)/xres, (j+.5)/yres).  Returns ``(org, dir, rmax)``: org and dir
    have shape (..., 3), dir normalised; rmax is the ray's maximum length
    from org (0 for no limit, from -va) or -1 where the position is outside
    the view (fisheyes), where org and dir are zero.  No depth of field
    (jitteraperture) here.  The view must pass setview (called if needed).
    """
    v = view
    if not v.is_set:
        setview(v)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    x, y = np.broadcast_arrays(x, y)
    shape = x.shape
    x = x + (v.hoff - 0.5)  # x += v->hoff - 0.5
    y = y + (v.voff - 0.5)
    vp, vdir, hvec, vvec = v.vp, v.vdir, v.hvec, v.vvec
    aft = v.vaft > FTINY
    rmax = np.zeros(shape)
    ok = np.ones(shape, dtype=bool)
    t = v.type

    if t == VT_PAR:  # parallel view: origins move, direction fixed
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * vdir[k] + x * hvec[k] + y * vvec[k]
        dirs = np.empty(shape + (3,))
        dirs[...] = vdir
        if aft:
            rmax[...] = v.vaft - v.vfore
    elif t == VT_PER:  # perspective: d = vdir + x*hvec + y*vvec
        one = np.ones(shape)
        dirs = _comb(one, vdir, x, hvec, y, vvec)
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * dirs[..., k]  # VSUM before normalize
        ln = _normalize_rows(dirs)
        if aft:
            rmax = (v.vaft - v.vfore) * ln
    elif t == VT_HEM:  # hemispherical fisheye
        z = 1.0 - x * x * v.hn2 - y * y * v.vn2
        ok = z >= 0.0
        z = np.sqrt(np.where(ok, z, 0.0))
        dirs = _comb(z, vdir, x, hvec, y, vvec)
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * dirs[..., k]
        if aft:
            rmax[...] = v.vaft - v.vfore
    elif t == VT_CYL:  # cylindrical panorama: hvec is unit here
        d = x * v.horiz * (PI / 180.0)
        z = np.cos(d)
        xs = np.sin(d)
        dirs = _comb(z, vdir, xs, hvec, y, vvec)
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * dirs[..., k]
        ln = _normalize_rows(dirs)
        if aft:
            rmax = (v.vaft - v.vfore) * ln
    elif t == VT_ANG:  # angular fisheye: unit hvec, vvec
        x = x * ((1.0 / 180.0) * v.horiz)
        y = y * ((1.0 / 180.0) * v.vert)
        d = x * x + y * y
        ok = ~(d > 1.0)
        d = np.sqrt(np.where(ok, d, 0.0))
        z = np.cos(PI * d)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(d <= FTINY, PI, np.sqrt(1.0 - z * z) / d)
        x = x * s
        y = y * s
        dirs = _comb(z, vdir, x, hvec, y, vvec)
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * dirs[..., k]
        if aft:
            rmax[...] = v.vaft - v.vfore
    elif t == VT_PLS:  # planispheric fisheye: unit hvec, vvec
        x = x * math.sqrt(v.hn2)
        y = y * math.sqrt(v.vn2)
        d = x * x + y * y
        z = (1.0 - d) / (1.0 + d)
        x = x * (1.0 + z)
        y = y * (1.0 + z)
        dirs = _comb(z, vdir, x, hvec, y, vvec)
        org = np.empty(shape + (3,))
        for k in range(3):
            org[..., k] = vp[k] + v.vfore * dirs[..., k]
        if aft:
            rmax[...] = v.vaft - v.vfore
    else:
        raise RadError("unknown view type")

    if not ok.all():
        org[~ok] = 0.0
        dirs[~ok] = 0.0
        rmax = np.where(ok, rmax, -1.0)
    return org, dirs, rmax


def pixel_centres(xres: int, yres: int) -> tuple[np.ndarray, np.ndarray]:
    """Image positions of pixel centres (image.c pix2loc, PIXSTANDARD).

    Returns x, y arrays of shape (yres, xres) in picture order: row 0 is the
    top scanline, so y decreases down the rows.
    """
    col = (np.arange(xres) + 0.5) / xres
    row = (yres - 1 - np.arange(yres) + 0.5) / yres
    return np.broadcast_to(col, (yres, xres)).copy(), np.broadcast_to(row[:, None], (yres, xres)).copy()


# ---------------------------------------------------------------------------
# Output


def fprintview(view: View) -> str:
    """image.c fprintview as in the Radiance 6.0a binaries.

    The 6.0a rpict writes -vp and -vd with %.7g and the other values with
    %.5g (the older published image.c uses %.6g throughout).  -vd is
    vdir*vdist.  The string starts with a space.
    """
    v = view
    d = (v.vdir[0] * v.vdist, v.vdir[1] * v.vdist, v.vdir[2] * v.vdist)
    return (
        " -vt%c" % v.type
        + " -vp %.7g %.7g %.7g" % tuple(v.vp)
        + " -vd %.7g %.7g %.7g" % d
        + " -vu %.5g %.5g %.5g" % tuple(v.vup)
        + " -vh %.5g -vv %.5g" % (v.horiz, v.vert)
        + " -vo %.5g -va %.5g" % (v.vfore, v.vaft)
        + " -vs %.5g -vl %.5g" % (v.hoff, v.voff)
    )


def view_string(view: View) -> str:
    """The ``VIEW=`` header line rpict writes (no newline).

    rpict writes it after setview, so -vu is unit and -vd is vdir*vdist;
    call setview first to get exactly rpict's line.
    """
    return VIEWSTR + fprintview(view)


def viewopt(view: View) -> str:
    """image.c viewopt: the minimal option string (only non-default fields,
    %.6g), starting with a space; "" for the default view."""
    s = View()
    v = view
    out = []

    def feq(a, b):
        return abs(a - b) <= FTINY

    def veq(a, b):
        return all(feq(a[k], b[k]) for k in range(3))

    if v.type != s.type:
        out.append(" -vt%c" % v.type)
    if not veq(v.vp, s.vp):
        out.append(" -vp %.6g %.6g %.6g" % tuple(v.vp))
    if not feq(v.vdist, s.vdist) or not veq(v.vdir, s.vdir):
        out.append(" -vd %.6g %.6g %.6g" % tuple(c * v.vdist for c in v.vdir))
    if not veq(v.vup, s.vup):
        out.append(" -vu %.6g %.6g %.6g" % tuple(v.vup))
    for name, a, b in (
        ("vh", v.horiz, s.horiz),
        ("vv", v.vert, s.vert),
        ("vo", v.vfore, s.vfore),
        ("va", v.vaft, s.vaft),
        ("vs", v.hoff, s.hoff),
        ("vl", v.voff, s.voff),
    ):
        if not feq(a, b):
            out.append(" -%s %.6g" % (name, a))
    return "".join(out)


VL_BAD, VL_GOOD, VL_BEHIND, VL_OUTSIDE, VL_BEYOND = 0, 0x1, 0x2, 0x4, 0x8


def viewloc(view: View, p) -> tuple[np.ndarray, int]:
    """image.c viewloc: the image position (x, y in [0,1], and the distance
    in ip[2]) of world point ``p``, with the VL_* flags."""
    v = view
    if not v.is_set:
        setview(v)
    ip = np.zeros(3)
    flags = VL_GOOD
    disp = np.asarray(p, dtype=np.float64) - v.vp
    dot = lambda a, b: float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])  # noqa: E731
    t = v.type
    planar = False
    if t == VT_PAR:
        ip[2] = dot(disp, v.vdir) - v.vfore
        planar = True
    elif t == VT_PER:
        d = dot(disp, v.vdir)
        if v.vaft > FTINY and d >= v.vaft:
            flags |= VL_BEYOND
        ip[2] = math.sqrt(dot(disp, disp))
        if d < -FTINY:
            ip[2] = -ip[2]
            d = -d
        elif d <= FTINY:
            return ip, VL_BAD
        d = 1.0 / d
        disp = disp * d
        if ip[2] < 0.0:
            d = -d
        ip[2] *= 1.0 - v.vfore * d
        planar = True
    elif t == VT_HEM:
        d = math.sqrt(dot(disp, disp))
        if d > 0:
            disp = disp / d
        ip[2] = -d if dot(disp, v.vdir) < 0.0 else d
        ip[2] -= v.vfore
        planar = True
    elif t == VT_CYL:
        d = dot(disp, v.hvec)
        d2 = dot(disp, v.vdir)
        ip[0] = 180.0 / PI * math.atan2(d, d2) / v.horiz + 0.5 - v.hoff
        d2 = d * d + d2 * d2
        if d2 <= FTINY * FTINY:
            return ip, VL_BAD
        if v.vaft > FTINY and d2 >= v.vaft * v.vaft:
            flags |= VL_BEYOND
        d = 1.0 / math.sqrt(d2)
        ip[1] = dot(disp, v.vvec) * d / v.vn2 + 0.5 - v.voff
        ip[2] = math.sqrt(dot(disp, disp)) * (1.0 - v.vfore * d)
    elif t in (VT_ANG, VT_PLS):
        ip[0] = 0.5 - v.hoff
        ip[1] = 0.5 - v.voff
        ln = math.sqrt(dot(disp, disp))
        if ln > 0:
            disp = disp / ln
        ip[2] = ln - v.vfore
        d = dot(disp, v.vdir)
        if d >= 1.0 - FTINY:
            pass
        elif t == VT_ANG:
            if d <= -(1.0 - FTINY):
                ip[0] += 180.0 / v.horiz
            else:
                d = (180.0 / PI) * math.acos(d) / math.sqrt(1.0 - d * d)
                ip[0] += dot(disp, v.hvec) * d / v.horiz
                ip[1] += dot(disp, v.vvec) * d / v.vert
        else:
            if d <= -(1.0 - FTINY):
                return ip, VL_BAD
            ip[0] += dot(disp, v.hvec) / ((1.0 + d) * math.sqrt(v.hn2))
            ip[1] += dot(disp, v.vvec) / ((1.0 + d) * math.sqrt(v.vn2))
    else:
        return ip, VL_BAD
    if planar:
        ip[0] = dot(disp, v.hvec) / v.hn2 + 0.5 - v.hoff
        ip[1] = dot(disp, v.vvec) / v.vn2 + 0.5 - v.voff
    if ip[2] <= 0.0:
        flags |= VL_BEHIND
    elif t not in (VT_PER, VT_CYL):
        if v.vaft > FTINY and ip[2] >= v.vaft - v.vfore:
            flags |= VL_BEYOND
    if (0.0 >= ip[0]) or (ip[0] >= 1.0) or (0.0 >= ip[1]) or (ip[1] >= 1.0):
        flags |= VL_OUTSIDE
    return ip, flags
