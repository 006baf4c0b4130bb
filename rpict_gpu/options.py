"""rpict's command line: options, defaults, ``-defaults`` and the header line.

A port of the option handling of Radiance 6.0a's ``rt/rpmain.c`` (main),
``rt/renderopts.c`` (getrenderopt, print_rdefaults), ``rt/pmapopt.c``
(getPmapRenderOpt, printPmapDefaults) and ``common/image.c`` (getviewopt,
through :mod:`radparse.view`), checked against the real ``rpict`` binary of
the pyradiance wheel (which says "RADIANCE 6.0a").  Where that binary and
Radiance's older published source (src/rt, src/common of the LBNL-ETA/Radiance
repository) differ, the binary wins:

* booleans take only ``-X`` (toggle), ``-X+``/``-X1`` (on), ``-X-``/``-X0``
  (off); ``-Xy``, ``-Xt``, ``-Xn``, ``-Xf`` are command-line errors (as in
  Radiance master since 2026-01).  As in C, only the character right after the
  option name is looked at: ``-dv-xyz`` is ``-dv-``;
* ``-pRGB``, ``-pXYZ``, ``-pc`` (8 chromaticities), ``-cs``, ``-cw``, ``-e expr``
  and ``-f file.cal`` exist; ``-defaults`` prints ``-pRGB``/``-pXYZ``/``-pc``
  and, only when ``-cs`` > 3, ``-cs``/``-cw``;
* photon-map options ``-ap file [bwidth [maxbwidth]]`` (which also makes an
  ``-ab`` of 0 *at that point* 1) and ``-am radius`` (a C float);
  ``-defaults`` ends with ``-am``;
* string values swallow the next word whatever it is (``-o -defaults``
  names the output "-defaults"); ``@file``/``$VAR`` are expanded only in
  option position (``-af @x`` is the file "@x"); with ``-e errfile`` rpict
  sends the errors found after its option loop to that file.

Typical use::

    opts, view, octree = parse_args(sys.argv[1:])
    if opts.action == "defaults":
        print_defaults(opts, view, sys.stdout)
    ...
    warn_unhonoured(opts, SUPPORTED)        # once per option the renderer ignores
    header = header_args(sys.argv[1:])      # "rpict -ab 2 -vf v.vf ..."

Extensions (options real rpict refuses):

* Accelerad's GPU options, with Accelerad's names and defaults (from
  github:nljones/Accelerad ``src/rt/renderopts.c``, branch ``combined``):
  ``-g``/``-g+``/``-g-`` (use the GPU), ``-gv n`` (verbosity), ``-al``, ``-ag``,
  ``-az``, ``-ay``, ``-ac``, ``-an``, ``-at``, ``-ax``.  ``-defaults`` prints the
  lines Accelerad prints for them (``-g``, ``-al``, ``-ag``, ``-az``, ``-ac``,
  ``-an``, ``-at``, ``-ax``; not ``-ay``/``-gv``, as in Accelerad) in a block of
  their own, after a "# Accelerad ..." line, after everything rpict prints.
* ``-n nproc`` (rxpict's and rtpict's process count): the picture split over the first nproc visible
  CUDA devices (cli._more_devices), or on the CPU over nproc processes (cli._cpu_processes).

Values are converted as C does: ``atoi`` (wrapping to a 32-bit int, as glibc's
``(int)strtol``), ``atof``; colours (``-av``, ``-me``, ``-ma``), primaries and
wavelengths are C ``float``s and are stored rounded to float32 so that
``-defaults`` prints what rpict prints.
"""

from __future__ import annotations

import os
import struct
import sys
from dataclasses import dataclass, field
from typing import IO, Iterable

from radparse.errors import RadError
from radparse.expandarg import expandarg, wordstring
from radparse.view import View, parse_view_option, setview
from radparse.words import CSPACE, DELIM, atof, atoi, fskip, isfltd, isintd, iskip, isprint

__all__ = [
    "UsageError",
    "RenderOptions",
    "parse_args",
    "print_defaults",
    "defaults_text",
    "header_args",
    "printargs",
    "fputword",
    "unhonoured",
    "warn_unhonoured",
    "STDPRIMS",
    "XYZPRIMS",
    "RPICT_OPTIONS",
    "VIEW_OPTIONS",
    "ACCELERAD_OPTIONS",
    "EXTRA_OPTIONS",
]

PROGNAME = "rpict"

# ---------------------------------------------------------------------------
# Errors


class UsageError(RadError):
    """A command line that rpict refuses.

    ``message`` is rpict's own text (what follows "rpict: fatal - "), e.g.
    ``command line error at '-x'``; ``reason`` says more where we know more
    (e.g. "needs an integer, got 'abc'"); ``severity`` is rpict's error class
    word, "fatal" (USER error) or "system" (SYSTEM error, e.g. a file that
    cannot be read).  ``str(e)`` is the message, then ": reason" if any.
    """

    def __init__(self, message: str, reason: str | None = None, severity: str = "fatal"):
        self.reason = reason
        self.severity = severity
        super().__init__(message)
        self.args = (message,)

    def __str__(self) -> str:
        return f"{self.message}: {self.reason}" if self.reason else self.message


# ---------------------------------------------------------------------------
# C conversions (common/words.c, badarg.c, atoi, float)

_CSPACE = CSPACE
_DELIM = DELIM


def _f32(x: float) -> float:
    """The C float nearest x (as a Python float)."""
    try:
        return struct.unpack("f", struct.pack("f", x))[0]
    except OverflowError:
        return float("inf") if x > 0 else float("-inf")


_iskip, _fskip, _isintd, _isfltd, _isprint, _atoi, _atof = iskip, fskip, isintd, isfltd, isprint, atoi, atof


def _isstr(s: str) -> bool:
    """badarg 's': something printable after leading white space, and only
    printable or white-space characters."""
    k = 0
    while k < len(s) and s[k] in _CSPACE:
        k += 1
    if k >= len(s) or not _isprint(s[k]):
        return False
    return all(_isprint(c) or c in _CSPACE for c in s[k:])


_KIND = {"i": "an integer", "f": "a number", "s": "a string"}


def _badarg(args: list[str], i: int, fl: str) -> str | None:
    """badarg(ac-1, av+1, fl) for the option at args[i]: None when the words
    after it fit ``fl``, else why not."""
    for k, c in enumerate(fl, start=1):
        if i + k >= len(args):
            return "missing argument" + ("s" if len(fl) > 1 else "") + f" ({len(fl)} expected)"
        s = args[i + k]
        ok = _isintd(s) if c == "i" else _isfltd(s) if c == "f" else _isstr(s)
        if not ok:
            return f"argument {k} should be {_KIND[c]}, not '{s}'"
    return None


# ---------------------------------------------------------------------------
# Colour primaries (common/spec_rgb.c)

#: stdprims: the nominal CRT primaries with an equal-energy white, as floats.
STDPRIMS = tuple(_f32(v) for v in (0.640, 0.330, 0.290, 0.600, 0.150, 0.060, 1.0 / 3.0, 1.0 / 3.0))
#: xyzprims (flags XYZ output).
XYZPRIMS = tuple(_f32(v) for v in (1, 0, 0, 1, 0, 0, 1.0 / 3.0, 1.0 / 3.0))

_CEPS = 1e-4


def _ceq(a: float, b: float) -> bool:
    return a <= b + _CEPS and b <= a + _CEPS


def colorprims_ok(pr: tuple[float, ...]) -> int:
    """colorprimsOK: 1 for reasonable primaries, -1 for XYZ ones, 0 if bad."""
    p = [(pr[2 * k], pr[2 * k + 1]) for k in range(4)]
    wx, wy = p[3]
    if wx <= _CEPS or wx >= 1.0 - _CEPS or wy <= _CEPS or wy >= 1.0 - _CEPS:
        return 0
    if all(_ceq(p[i][0], float(i == 0)) and _ceq(p[i][1], float(i == 1)) for i in range(3)):
        return -1
    for i in range(3):
        x, y = p[i]
        if x <= -2.0 or y <= -2.0 or x >= 3.0 or y >= 3.0 or x + y <= -2.0 or x + y >= 3.0:
            return 0
    for i in range(4):
        for j in range(i + 1, 4):
            if _ceq(p[i][0], p[j][0]) and _ceq(p[i][1], p[j][1]):
                return 0
    return 1


# ---------------------------------------------------------------------------
# The options

Color = tuple[float, float, float]

#: Photon-map limits (rt/pmaptype.h NUM_PMAP_TYPES; pmapparm.c defaultGather).
NUM_PMAP_TYPES = 6
DEFAULT_GATHER = 40
AMBLLEN = 512  # rt/ambient.h: maximum -ai/-ae list length
MAXCSAMP = 24  # common/color.h: most spectral samples


@dataclass
class RenderOptions:
    """Every rpict 6.0a option, with rpict's defaults (rt/rpict.c), plus
    Accelerad's GPU options with Accelerad's defaults.

    Field names follow the option letters (``as_`` for ``-as``).
    ``explicit`` holds the names ("-ab", "-vp", "-pRGB", ...) of the options
    given on the command line, ``explicit_order`` the same in order of first
    appearance (see :func:`unhonoured`).
    """

    # -- pixels and picture (rpmain.c, rpict.c)
    x: int = 512  # -x: maximum horizontal resolution
    y: int = 512  # -y: maximum vertical resolution
    pa: float = 1.0  # -pa: pixel aspect ratio (0: computed)
    pj: float = 0.67  # -pj: pixel jitter
    ps: int = 4  # -ps: pixel sample spacing
    pt: float = 0.05  # -pt: pixel threshold
    pm: float = 0.0  # -pm: pixel motion blur
    pd: float = 0.0  # -pd: pixel depth-of-field (aperture)
    out_prims: str = "RGB"  # -pRGB, -pXYZ or "custom" (-pc)
    pc: tuple[float, ...] = STDPRIMS  # the -pc chromaticities (rx ry gx gy bx by wx wy)
    # -- render options shared with rtrace (renderopts.c)
    i: bool = False  # -i: irradiance calculation
    u: bool = False  # -u: uncorrelated Monte Carlo sampling
    bv: bool = True  # -bv: back face visibility
    dt: float = 0.05  # -dt: direct threshold
    dc: float = 0.5  # -dc: direct certainty
    dj: float = 0.0  # -dj: direct jitter
    ds: float = 0.25  # -ds: direct sampling (source subdivision ratio)
    dr: int = 1  # -dr: direct relays
    dp: int = 512  # -dp: direct pretest density
    dv: bool = True  # -dv: direct visibility
    ss: float = 1.0  # -ss: specular sampling
    st: float = 0.15  # -st: specular threshold
    av: Color = (0.0, 0.0, 0.0)  # -av: ambient value (float32)
    aw: int = 0  # -aw: ambient value weight
    ab: int = 0  # -ab: ambient bounces
    aa: float = 0.2  # -aa: ambient accuracy
    ar: int = 64  # -ar: ambient resolution
    ad: int = 512  # -ad: ambient divisions
    as_: int = 128  # -as: ambient super-samples
    af: str | None = None  # -af: ambient file
    ambincl: int = -1  # 1 after -ai/-aI, 0 after -ae/-aE, -1: no list
    amblist: list[str] = field(default_factory=list)  # -ai/-ae/-aI/-aE modifier names
    me: Color = (0.0, 0.0, 0.0)  # -me: mist extinction coefficient (float32)
    ma: Color = (0.0, 0.0, 0.0)  # -ma: mist scattering albedo (float32)
    mg: float = 0.0  # -mg: mist scattering eccentricity
    ms: float = 0.0  # -ms: mist sampling distance
    lr: int = 7  # -lr: limit reflection (<= 0: Russian roulette)
    lw: float = 1e-4  # -lw: limit weight
    cs: int = 3  # -cs: number of spectral samples
    cw: tuple[float, float] = (780.0, 380.0)  # WLPART[0], WLPART[3] (-cw a b sets (a, b))
    cal: list[tuple[str, str]] = field(default_factory=list)  # ("e", expr) / ("f", file) in order
    # -- photon map (pmapopt.c)
    ap: list[tuple[str, int, int]] = field(default_factory=list)  # (file, min, max bandwidth)
    am: float = 0.0  # -am: max photon search radius (float32)
    # -- rpict-specific (rpmain.c)
    t: int = 0  # -t: seconds between reports
    w: bool = True  # -w: warnings
    e: str | None = None  # -e file: error file
    o: str | None = None  # -o: output file (may hold %d)
    z: str | None = None  # -z: depth file
    r: str | None = None  # -r / -ro: recover file
    S: int = 0  # -S: sequence start frame (views from stdin)
    persist: int = 0  # 0, 1 for -P, 2 for -PP
    persist_file: str | None = None  # -P / -PP file
    # -- extensions
    n: int = 1  # -n: number of processes (rxpict/rtpict; not real rpict): CUDA devices to split the picture over
    g: bool = True  # Accelerad -g: GPU acceleration (use_optix = 1u)
    gv: int = 0  # Accelerad -gv: OptiX verbosity
    al: int = 0  # Accelerad -al: ambient sample spacing (0: all pixels)
    ag: int = -1  # Accelerad -ag: ambient infill divisions (-1: none)
    az: int = 0  # Accelerad -az: ambient grid density (0: view-dependent seeding)
    ay: int = 16  # Accelerad -ay: ambient seeds per thread
    ac: int = 4096  # Accelerad -ac: ambient k-means clusters
    an: int = 100  # Accelerad -an: ambient k-means iterations
    at: float = 0.05  # Accelerad -at: ambient k-means threshold
    ax: float = 1.0  # Accelerad -ax: ambient k-means weighting factor
    au: float = 0.005  # rpict-gpu -au: the cache's uncovered fraction to refine down to (1: no refinement)
    ao: str | None = None  # rpict-gpu -ao: a picture of where the first bounce found no record
    # -- bookkeeping
    action: str | None = None  # "defaults", "version" or "features": stop and do that
    features_args: list[str] = field(default_factory=list)  # words after -features
    warnings: list[str] = field(default_factory=list)  # parse-time warnings (printed if -w)
    explicit: set[str] = field(default_factory=set)
    explicit_order: list[str] = field(default_factory=list)
    args: list[str] = field(default_factory=list)  # the expanded arguments (no argv[0])
    noptargs: int = 0  # args[:noptargs] are the options (what the header shows)

    # convenience ------------------------------------------------------
    @property
    def primaries(self) -> tuple[float, ...]:
        """The output primaries: STDPRIMS, XYZPRIMS or the -pc values."""
        return {"RGB": STDPRIMS, "XYZ": XYZPRIMS}.get(self.out_prims, self.pc)

    @property
    def wavelengths(self) -> tuple[float, float]:
        """(shortest, longest) wavelength in nm, as setspectrsamp orders them."""
        a, b = self.cw
        return (min(a, b), max(a, b))

    def mark(self, name: str) -> None:
        if name not in self.explicit:
            self.explicit.add(name)
            self.explicit_order.append(name)


#: Options of real rpict 6.0a (names as recorded in RenderOptions.explicit).
RPICT_OPTIONS = frozenset(
    "-x -y -pa -pj -ps -pt -pm -pd -pRGB -pXYZ -pc -i -u -bv -dt -dc -dj -ds -dr -dp -dv "
    "-ss -st -av -aw -ab -aa -ar -ad -as -af -ai -ae -aI -aE -me -ma -mg -ms -lr -lw -cs -cw "
    "-e -e_expr -f -ap -am -t -w -o -z -r -ro -S -P -PP".split()
)
#: View options (radparse.view), recorded as "-vt", "-vp", ...
VIEW_OPTIONS = frozenset("-vt -vp -vd -vu -vh -vv -vo -va -vs -vl -vf".split())
#: Accelerad's GPU options.
ACCELERAD_OPTIONS = frozenset("-g -gv -al -ag -az -ay -ac -an -at -ax".split())
#: Other options real rpict does not have.
EXTRA_OPTIONS = frozenset({"-n", "-au", "-ao"})


# ---------------------------------------------------------------------------
# Parsing


def _bool_value(word: str, olen: int, cur: bool) -> bool | None:
    """The check_bool macro: the new value, or None for a bad suffix."""
    c = word[olen] if len(word) > olen else ""
    if c == "":
        return not cur
    if c in "+1":
        return True
    if c in "-0":
        return False
    return None


def _find_rlib(fname: str) -> str | None:
    """getpath(fname, getrlibpath(), R_OK) (common/getpath.c)."""
    if not fname:
        return None
    if os.path.isabs(fname) or fname[0] == ".":
        return fname if os.access(fname, os.R_OK) else None
    if fname[0] == "~":
        p = os.path.expanduser(fname)
        return p if not p.startswith("~") and os.access(p, os.R_OK) else None
    sp = os.environ.get("RAYPATH")
    if sp is None:
        sp = ":/usr/local/lib/ray"
    dirs = sp.split(os.pathsep)
    if len(dirs) > 1 and dirs[-1] == "":
        dirs.pop()
    for d in dirs:
        cand = d + ("" if not d or d.endswith("/") else "/") + fname
        if os.access(cand, os.R_OK):
            return cand
    return None


class _Bad(Exception):
    """Internal: the option at args[i] is bad (goes to rpict's badopt)."""

    def __init__(self, reason: str | None = None):
        self.reason = reason


def _getrenderopt(o: RenderOptions, args: list[str], i: int, reason: list[str]) -> int:
    """renderopts.c getrenderopt (+ Accelerad's options + getPmapRenderOpt).

    Returns -1 (not taken) or the number of words used after the option.
    Raises UsageError where C calls error(USER/SYSTEM, ...).  Why a known
    option was refused is appended to ``reason``.
    """
    w = args[i]
    if len(w) < 2 or w[0] != "-":
        return -1
    c1 = w[1]
    c2 = w[2] if len(w) > 2 else ""

    def check(ol: int, fl: str) -> bool:
        if len(w) > ol:
            reason.append(f"unknown option '{w}'")
            return False
        why = _badarg(args, i, fl)
        if why:
            reason.append(why)
            return False
        return True

    def boolopt(olen: int, attr: str, name: str) -> int:
        v = _bool_value(w, olen, getattr(o, attr))
        if v is None:
            reason.append("a boolean option ends in nothing (toggle), +, 1, - or 0")
            return -1
        setattr(o, attr, v)
        o.mark(name)
        return 0

    def num(ol: int, fl: str, attr: str, name: str) -> int:
        if not check(ol, fl):
            return -1
        vals = [_atoi(args[i + k]) if f == "i" else _atof(args[i + k]) for k, f in enumerate(fl, 1)]
        setattr(o, attr, vals[0] if len(vals) == 1 else tuple(vals))
        o.mark(name)
        return len(fl)

    def color(attr: str, name: str) -> int:
        if not check(3, "fff"):
            return -1
        setattr(o, attr, tuple(_f32(_atof(args[i + k])) for k in (1, 2, 3)))
        o.mark(name)
        return 3

    if c1 == "u":
        return boolopt(2, "u", "-u")
    if c1 == "b":
        if c2 == "v":
            return boolopt(3, "bv", "-bv")
    elif c1 == "g":  # Accelerad (RTX build): -g[+-01], -gv n, -g n (deprecated)
        if c2 == "v":
            return num(3, "i", "gv", "-gv")
        if len(w) > 2 or _badarg(args, i, "i"):
            return boolopt(2, "g", "-g")
        if o.w:
            o.warnings.append("stack size (-g) is depricated. Use -g- to disable GPU acceleration")
        o.g = _atoi(args[i + 1]) > 0
        o.mark("-g")
        return 1
    elif c1 == "d":
        table = {"t": ("f", "dt"), "c": ("f", "dc"), "j": ("f", "dj"), "r": ("i", "dr"),
                 "p": ("i", "dp"), "s": ("f", "ds")}
        if c2 == "v":
            return boolopt(3, "dv", "-dv")
        if c2 in table:
            fl, attr = table[c2]
            return num(3, fl, attr, "-" + attr)
    elif c1 == "s":
        if c2 in ("t", "s"):
            return num(3, "f", "s" + c2, "-s" + c2)
    elif c1 == "l":
        if c2 == "r":
            return num(3, "i", "lr", "-lr")
        if c2 == "w":
            return num(3, "f", "lw", "-lw")
    elif c1 == "i":
        return boolopt(2, "i", "-i")
    elif c1 == "a":
        if c2 == "v":
            return color("av", "-av")
        table = {"w": ("i", "aw"), "a": ("f", "aa"), "r": ("i", "ar"), "d": ("i", "ad"),
                 "s": ("i", "as_"), "b": ("i", "ab"),
                 # Accelerad
                 "l": ("i", "al"), "g": ("i", "ag"), "z": ("i", "az"), "y": ("i", "ay"),
                 "c": ("i", "ac"), "n": ("i", "an"), "t": ("f", "at"), "x": ("f", "ax"),
                 # rpict-gpu's own
                 "u": ("f", "au")}
        if c2 in table:
            fl, attr = table[c2]
            n = num(3, fl, attr, "-a" + c2)
            if n >= 0 and c2 == "c" and o.ac < 1:
                raise UsageError(f"irradiance cache size (ac) must be positive (currently {o.ac})")
            return n
        if c2 in ("i", "I", "e", "E"):
            if not check(3, "s"):
                return -1
            incl = 1 if c2 in "iI" else 0
            if o.ambincl != incl:
                o.ambincl = incl
                o.amblist = []
            if c2 in "IE":
                path = _find_rlib(args[i + 1])
                words = None
                if path is not None:
                    try:
                        with open(path, "rb") as fp:
                            words = wordstring(fp.read().decode("latin-1"))
                    except OSError:
                        words = None
                if words is None:
                    what = "include" if incl else "exclude"
                    raise UsageError(f'cannot open ambient {what} file "{args[i + 1]}"',
                                     "not found in RAYPATH", severity="system")
                o.amblist.extend(words[: max(0, AMBLLEN - 1 - len(o.amblist))])
            else:
                o.amblist.append(args[i + 1])
            o.mark("-a" + c2)
            return 1
        if c2 == "f":
            if not check(3, "s"):
                return -1
            o.af = args[i + 1]
            o.mark("-af")
            return 1
        if c2 == "o":                   # rpict-gpu's own: the cache's coverage picture
            if not check(3, "s"):
                return -1
            o.ao = args[i + 1]
            o.mark("-ao")
            return 1
    elif c1 == "m":
        if c2 == "e":
            return color("me", "-me")
        if c2 == "a":
            return color("ma", "-ma")
        if c2 in ("g", "s"):
            return num(3, "f", "m" + c2, "-m" + c2)
    elif c1 == "f":  # .cal file: loadfunc() must find it
        if not check(2, "s"):
            return -1
        if _find_rlib(args[i + 1]) is None:
            raise UsageError(f'cannot find function file "{args[i + 1]}"',
                             "not found in RAYPATH", severity="system")
        o.cal.append(("f", args[i + 1]))
        o.mark("-f")
        return 1
    elif c1 == "e":  # .cal expression; anything else is rpict's error file
        if not check(2, "s"):
            return -1
        if "=" in args[i + 1] or ":" in args[i + 1]:
            o.cal.append(("e", args[i + 1]))
            o.mark("-e_expr")
            return 1
    elif c1 == "c":  # spectral sampling (MAXCSAMP > 3)
        if c2 == "s":
            return num(3, "i", "cs", "-cs")
        if c2 == "w":
            n = num(3, "ff", "cw", "-cw")
            if n >= 0:
                o.cw = (_f32(o.cw[0]), _f32(o.cw[1]))
            return n
    return _getpmapopt(o, args, i, reason)


def _getpmapopt(o: RenderOptions, args: list[str], i: int, reason: list[str]) -> int:
    """pmapopt.c getPmapRenderOpt: -ap file [bwidth [maxbwidth]], -am r."""
    w = args[i]
    if len(w) < 3 or w[1] != "a":
        return -1

    def check(ol: int, fl: str) -> bool:
        return len(w) <= ol and _badarg(args, i, fl) is None

    if w[2] == "p":
        reason.append("-ap needs a file name, then optionally 1 <= bwidth < maxbwidth")
        o.ab += o.ab == 0  # "Asking for photon map, ergo ambounce != 0"
        if not check(3, "s"):
            return -1
        if len(o.ap) >= NUM_PMAP_TYPES:
            raise UsageError("too many photon maps")
        o.mark("-ap")
        fname = args[i + 1]
        if not check(3, "si"):
            o.ap.append((fname, DEFAULT_GATHER, DEFAULT_GATHER))
            if o.w:
                o.warnings.append(f"missing photon lookup bandwidth, defaulting to {DEFAULT_GATHER}")
            return 1
        mn = _atoi(args[i + 2])
        if not mn:
            return -1
        if check(3, "sii"):
            mx = _atoi(args[i + 3])
            if mn >= mx:
                return -1
            o.ap.append((fname, mn, mx))
            return 3
        o.ap.append((fname, mn, mn))
        return 2
    if w[2] == "m":
        # maxDistFix is a float: (maxDistFix = atof(av[1])) <= 0 compares it
        if not check(3, "f") or _f32(_atof(args[i + 1])) <= 0:
            raise UsageError("invalid max photon search radius")
        o.am = _f32(_atof(args[i + 1]))
        o.mark("-am")
        return 1
    return -1


def _rpictopt(o: RenderOptions, args: list[str], i: int) -> int:
    """rpmain.c's own switch (view files aside).  Returns the words used
    after the option; raises _Bad for badopt."""
    w = args[i]
    c1 = w[1] if len(w) > 1 else ""
    c2 = w[2] if len(w) > 2 else ""

    def check(ol: int, fl: str) -> None:
        if len(w) > ol:
            raise _Bad(f"unknown option '{w}'")
        why = _badarg(args, i, fl)
        if why:
            raise _Bad(why)

    def num(ol: int, fl: str, attr: str, name: str) -> int:
        check(ol, fl)
        setattr(o, attr, _atoi(args[i + 1]) if fl == "i" else _atof(args[i + 1]))
        o.mark(name)
        return 1

    def string(ol: int, attr: str, name: str) -> int:
        check(ol, "s")
        setattr(o, attr, args[i + 1])
        o.mark(name)
        return 1

    if c1 == "p":
        if c2 == "s":
            return num(3, "i", "ps", "-ps")
        if c2 in ("t", "j", "a", "m", "d"):
            return num(3, "f", "p" + c2, "-p" + c2)
        if c2 == "R":
            if w[2:] != "RGB":
                raise _Bad(f"unknown option '{w}'")
            o.out_prims = "RGB"
            o.mark("-pRGB")
            return 0
        if c2 == "X":
            if w[2:] != "XYZ":
                raise _Bad(f"unknown option '{w}'")
            o.out_prims = "XYZ"
            o.mark("-pXYZ")
            return 0
        if c2 == "c":
            check(3, "ffffffff")
            prims = tuple(_f32(_atof(args[i + k])) for k in range(1, 9))
            if any(abs(prims[k] - STDPRIMS[k]) > 0.001 for k in range(8)):
                if not colorprims_ok(prims):
                    raise UsageError("illegal primary chromaticities")
                o.out_prims = "custom"
                o.pc = prims
            else:
                o.out_prims = "RGB"
            o.mark("-pc")
            return 8
        raise _Bad(f"unknown option '{w}'")
    if c1 == "x":
        return num(2, "i", "x", "-x")
    if c1 == "y":
        return num(2, "i", "y", "-y")
    if c1 == "S":
        return num(2, "i", "S", "-S")
    if c1 == "n":  # extension: rxpict's process count
        return num(2, "i", "n", "-n")
    if c1 == "o":
        return string(2, "o", "-o")
    if c1 == "z":
        return string(2, "z", "-z")
    if c1 == "r":
        if c2 == "o":
            check(3, "s")
            o.o = args[i + 1]
            o.r = args[i + 1]
            o.mark("-ro")
            return 1
        return string(2, "r", "-r")
    if c1 == "P":
        if c2 == "P":
            check(3, "s")
            o.persist = 2
            o.mark("-PP")
        else:
            check(2, "s")
            o.persist = 1
            o.mark("-P")
        o.persist_file = args[i + 1]
        return 1
    if c1 == "t":
        return num(2, "i", "t", "-t")
    if c1 == "w":
        v = _bool_value(w, 2, o.w)
        if v is None:
            raise _Bad(f"unknown option '{w}'")
        o.w = v
        o.mark("-w")
        return 0
    if c1 == "e":
        return string(2, "e", "-e")
    raise _Bad(None)


def _cmd_error(word: str, reason: str | None = None) -> UsageError:
    return UsageError(f"command line error at '{word}'", reason)


def _viewopt(view: View, o: RenderOptions, args: list[str], i: int) -> int:
    """getviewopt + rpict's -vf: words used after the option, or -1."""
    w = args[i]
    if not w.startswith("-v"):
        return -1
    if w[2:3] == "f" and len(w) == 3:
        why = _badarg(args, i, "s")
        if why:
            raise _cmd_error(w, why)
    try:
        n = parse_view_option(args, i, view)
    except RadError as e:
        if e.message.startswith("command line error"):
            raise _cmd_error(w, e.message.partition(": ")[2] or None) from None
        sev = "system" if e.message.startswith("cannot") else "fatal"
        msg = e.message
        if msg.startswith(("cannot open view file", "bad view file")):
            msg, _, why = msg.partition(": ")
            raise UsageError(msg, why or e.where, severity=sev) from None
        raise UsageError(msg, e.where, severity=sev) from None
    if n <= 0:
        return -1
    name = "-vf" if w[2] == "f" else w[:3]
    o.mark(name)
    return n - 1


_MAXEXPAND = 64


def parse_args(argv: Iterable[str]) -> tuple[RenderOptions, View, str | None]:
    """Parse rpict's arguments (``argv`` without the program name).

    Returns ``(options, view, octree)``; ``octree`` is None when absent (rpict
    then reads the octree from stdin).  Follows rpmain.c's main: each word in
    option position is expanded first (``@file``, ``$VAR``; words consumed as
    option values are not), then offered to getrenderopt, getviewopt and
    rpict's own switch; the first word not starting with '-' is the octree and
    must be the last word.

    ``-defaults``/``-help``, ``-version`` and (as the first word) ``-features``
    stop the parse and set ``options.action``; the view is then left as
    given (rpict prints it before setview).  Otherwise setview is called on
    the view, as rpict does after its option loop.

    Raises :class:`UsageError` for anything rpict refuses, with rpict's
    message ("command line error at '-x'", "cannot expand '@f'", "illegal
    horizontal view size", "missing octree argument", ...).
    """
    o = RenderOptions()
    view = View()
    args = list(argv)
    if args and args[0] == "-features":
        o.action = "features"
        o.features_args = args[1:]
        o.args = args
        return o, view, None
    i = 0
    while i < len(args):
        depth = 0
        while True:  # while ((rval = expandarg(&argc, &argv, i)) > 0)
            word = args[i]
            try:
                args, did = expandarg(args, i)
            except RadError as e:
                why = e.message
                if why.startswith("cannot expand"):
                    why = why.partition("': ")[2] or None
                raise UsageError(f"cannot expand '{word}'", why, severity="system") from None
            if not did:
                break
            depth += 1
            if depth > _MAXEXPAND:
                raise UsageError(f"cannot expand '{word}'", "expansion nested too deeply",
                                 severity="system")
            if i >= len(args):
                break
        if i >= len(args) or not args[i].startswith("-"):
            break
        w = args[i]
        if w == "-version":
            o.action = "version"
            break
        if w in ("-defaults", "-help"):
            o.action = "defaults"
            break
        why: list[str] = []
        n = _getrenderopt(o, args, i, why)
        if n < 0:
            n = _viewopt(view, o, args, i)
        if n < 0:
            try:
                n = _rpictopt(o, args, i)
            except _Bad as b:
                raise _cmd_error(w, b.reason or (why[0] if why else "unknown option")) from None
        i += n + 1
    o.args = args
    o.noptargs = min(i, len(args))
    if o.action is not None:
        return o, view, None
    # setspectrsamp(CNDX, WLPART) <= 0: "unsupported spectral sampling"
    lo, hi = min(o.cw), max(o.cw)
    if o.cs < 3 or hi - lo < 50.0 or lo >= 469.0 or hi <= 607.0:
        raise UsageError("unsupported spectral sampling")
    o.cw = (hi, lo)
    o.cs = min(o.cs, MAXCSAMP)
    try:
        setview(view)
    except RadError as e:
        raise UsageError(e.message) from None
    if i >= len(args):
        octree = None
    elif i == len(args) - 1:
        octree = args[i]
    else:
        raise _cmd_error(args[i], "the octree must be the last argument")
    if o.S > 0 and octree is None:
        raise UsageError("missing octree argument")
    if o.persist:
        if o.r is not None:
            raise UsageError("persist option used with recover file")
        if o.S <= 0:
            raise UsageError("persist option only for sequences")
    return o, view, octree


# ---------------------------------------------------------------------------
# Unhonoured options


def _norm(name: str) -> str:
    return name if name.startswith("-") else "-" + name


def unhonoured(opts: RenderOptions, supported: Iterable[str]) -> list[str]:
    """The options given on the command line that are not in ``supported``
    (names as "-ab" or "ab"; the view options are "-vt", "-vp", ..., "-vf";
    "-e_expr" is ``-e`` with an expression, "-e" the error file), in order
    of first appearance, each once."""
    sup = {_norm(s) for s in supported}
    return [n for n in opts.explicit_order if n not in sup]


def warn_unhonoured(opts: RenderOptions, supported: Iterable[str], file: IO[str] | None = None,
                    progname: str = "rpict-gpu") -> list[str]:
    """Print ``<progname>: warning - option -X is not yet honoured (ignored)``
    once per unhonoured option (nothing with -w-); returns the list."""
    bad = unhonoured(opts, supported)
    if opts.w and bad:
        fp = sys.stderr if file is None else file
        for name in bad:
            shown = "-e (expression)" if name == "-e_expr" else name
            fp.write(f"{progname}: warning - option {shown} is not yet honoured (ignored)\n")
        fp.flush()
    return bad


# ---------------------------------------------------------------------------
# -defaults

_VIEWNAMES = {"v": "perspective", "l": "parallel", "h": "hemispherical", "a": "angular",
              "c": "cylindrical", "s": "planisphere"}


def defaults_text(opts: RenderOptions, view: View, accelerad: bool = True) -> str:
    """What :func:`print_defaults` prints, as a string."""
    o, v = opts, view
    L = []
    a = L.append
    a("-vt%s\t\t\t\t# view type %s\n" % (v.type, _VIEWNAMES.get(v.type, "unknown")))
    a("-vp %f %f %f\t# view point\n" % tuple(v.vp))
    a("-vd %f %f %f\t# view direction\n" % tuple(v.vdir))
    a("-vu %f %f %f\t# view up\n" % tuple(v.vup))
    a("-vh %f\t\t\t# view horizontal size\n" % v.horiz)
    a("-vv %f\t\t\t# view vertical size\n" % v.vert)
    a("-vo %f\t\t\t# view fore clipping plane\n" % v.vfore)
    a("-va %f\t\t\t# view aft clipping plane\n" % v.vaft)
    a("-vs %f\t\t\t# view shift\n" % v.hoff)
    a("-vl %f\t\t\t# view lift\n" % v.voff)
    a("-x  %-9d\t\t\t# x resolution\n" % o.x)
    a("-y  %-9d\t\t\t# y resolution\n" % o.y)
    if o.out_prims == "RGB":
        a("-pRGB\t\t\t\t# standard RGB color output\n")
    elif o.out_prims == "XYZ":
        a("-pXYZ\t\t\t\t# CIE XYZ color output\n")
    else:
        a("-pc %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f\t# output color primaries and white point\n"
          % tuple(o.pc))
    a("-pa %f\t\t\t# pixel aspect ratio\n" % o.pa)
    a("-pj %f\t\t\t# pixel jitter\n" % o.pj)
    a("-pm %f\t\t\t# pixel motion\n" % o.pm)
    a("-pd %f\t\t\t# pixel depth-of-field\n" % o.pd)
    a("-ps %-9d\t\t\t# pixel sample\n" % o.ps)
    a("-pt %f\t\t\t# pixel threshold\n" % o.pt)
    a("-t  %-9d\t\t\t# time between reports\n" % o.t)
    a("-w+\t\t\t\t# warning messages on\n" if o.w else "-w-\t\t\t\t# warning messages off\n")
    # print_rdefaults
    a("-i+\t\t\t\t# irradiance calculation on\n" if o.i else "-i-\t\t\t\t# irradiance calculation off\n")
    a("-u+\t\t\t\t# uncorrelated Monte Carlo sampling\n" if o.u
      else "-u-\t\t\t\t# correlated quasi-Monte Carlo sampling\n")
    a("-bv+\t\t\t\t# back face visibility on\n" if o.bv else "-bv-\t\t\t\t# back face visibility off\n")
    a("-dt %f\t\t\t# direct threshold\n" % o.dt)
    a("-dc %f\t\t\t# direct certainty\n" % o.dc)
    a("-dj %f\t\t\t# direct jitter\n" % o.dj)
    a("-ds %f\t\t\t# direct sampling\n" % o.ds)
    a("-dr %-9d\t\t\t# direct relays\n" % o.dr)
    a("-dp %-9d\t\t\t# direct pretest density\n" % o.dp)
    a("-dv+\t\t\t\t# direct visibility on\n" if o.dv else "-dv-\t\t\t\t# direct visibility off\n")
    a("-ss %f\t\t\t# specular sampling\n" % o.ss)
    a("-st %f\t\t\t# specular threshold\n" % o.st)
    a("-av %f %f %f\t# ambient value\n" % tuple(o.av))
    a("-aw %-9d\t\t\t# ambient value weight\n" % o.aw)
    a("-ab %-9d\t\t\t# ambient bounces\n" % o.ab)
    a("-aa %f\t\t\t# ambient accuracy\n" % o.aa)
    a("-ar %-9d\t\t\t# ambient resolution\n" % o.ar)
    a("-ad %-9d\t\t\t# ambient divisions\n" % o.ad)
    a("-as %-9d\t\t\t# ambient super-samples\n" % o.as_)
    a("-me %.2e %.2e %.2e\t# mist extinction coefficient\n" % tuple(o.me))
    a("-ma %f %f %f\t# mist scattering albedo\n" % tuple(o.ma))
    a("-mg %f\t\t\t# mist scattering eccentricity\n" % o.mg)
    a("-ms %f\t\t\t# mist sampling distance\n" % o.ms)
    if o.cs > 3:
        a("-cs %-2d\t\t\t\t# number of spectral bins\n" % o.cs)
        a("-cw %3.0f %3.0f\t\t\t# wavelength limits (nm)\n" % (o.cw[1], o.cw[0]))
    a("-lr %-9d\t\t\t# limit reflection%s\n" % (o.lr, " (Russian roulette)" if o.lr <= 0 else ""))
    a("-lw %.2e\t\t\t# limit weight\n" % o.lw)
    a("-am %.1f\t\t\t\t# max photon search radius\n" % o.am)  # printPmapDefaults
    if accelerad:
        # Accelerad's print_rdefaults lines (src/rt/renderopts.c), after rpict's
        a("# Accelerad GPU options (not in rpict):\n")
        a("-g+\t\t\t\t# GPU acceleration on\n" if o.g else "-g-\t\t\t\t# GPU acceleration off\n")
        a("-al %-9d\t\t\t# ambient sample spacing (GPU only)\n" % o.al)
        a("-ag %-9d\t\t\t# ambient infill divisions (GPU only)\n" % o.ag)
        a("-az %-9d\t\t\t# ambient grid density (GPU only)\n" % o.az)
        a("-ac %-9d\t\t\t# ambient k-means clusters (GPU only)\n" % o.ac)
        a("-an %-9d\t\t\t# ambient k-means iterations (GPU only)\n" % o.an)
        a("-at %f\t\t\t# ambient k-means threshold (GPU only)\n" % o.at)
        a("-ax %f\t\t\t# ambient k-means weighting factor (GPU only)\n" % o.ax)
        a("# rpict-gpu options (not in rpict or Accelerad):\n")
        a("-au %f\t\t\t# ambient uncovered fraction refined down to\n" % o.au)
    return "".join(L)


def print_defaults(opts: RenderOptions, view: View, file: IO[str] | None = None,
                   accelerad: bool = True) -> None:
    """Print what ``rpict -defaults`` prints for these settings (rpmain.c
    printdefaults + print_rdefaults + printPmapDefaults), then, unless
    ``accelerad`` is false, a block of Accelerad's GPU options that starts
    with a "# Accelerad ..." comment line."""
    fp = sys.stdout if file is None else file
    fp.write(defaults_text(opts, view, accelerad))


# ---------------------------------------------------------------------------
# Header line


def fputword(s: str) -> str:
    """common/fputword.c (3.11): the word, quoted if it holds white space, is
    empty, or has a quote after its first character that is not its last."""
    hasspace = False
    quote = ""
    for k, ch in enumerate(s):
        if ch in _CSPACE:
            hasspace = True
        elif k > 0 and ch == '"' and k + 1 < len(s):
            quote = "'"
        elif k > 0 and ch == "'" and k + 1 < len(s):
            quote = '"'
    if not s or hasspace or quote:
        q = quote or '"'
        return q + s + q
    return s


def printargs(words: Iterable[str], progname: str = PROGNAME) -> str:
    """common/fixargv0.c printargs: progname and the words, each through
    fputword, separated by spaces (no newline)."""
    return " ".join(fputword(w) for w in [progname, *words])


def header_args(argv: Iterable[str], progname: str = PROGNAME) -> str:
    """The command line as rpict writes it into the picture header
    (``printargs(i, argv, stdout)``): ``progname`` and the *expanded* option
    words, up to but not including the octree, quoted by fputword; no
    newline.  ``argv`` is without the program name, as for parse_args.
    """
    opts, _, _ = parse_args(argv)
    return printargs(opts.args[: opts.noptargs], progname)
