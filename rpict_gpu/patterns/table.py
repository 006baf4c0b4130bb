"""A scene's patterns and textures (PATTERN_TYPES) compiled to one generated Warp module.

Each pattern object is a row: its program (the compiled expressions of its
string arguments; patterns that compile to the same code share one), its
real arguments, and its function-space transform (rt/func.c ``getfunc``:
the inverse of the transform arguments).  Each material row has the chain of
pattern rows that ``raytexture`` and ``rayshade`` would apply to it; a
pattern multiplies the material's colour (p_func.c, p_data.c), a texture
adds to its normal's perturbation (t_func.c, t_data.c).  A mixture's row
(mx_func.c, mx_data.c) gives the coefficient; in a chain it is followed by
its foreground's and its background's rows (``mixlen`` long), which
raytexture mixes by it as raymixture does.

The generated module is written to the kernel cache folder under a name
that is the hash of its source, so an unchanged scene reuses its compiled
kernels, and imported; ``pattern_program(prog, ...)`` dispatches on the
program number.  A scene without patterns generates nothing.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys

import numpy as np

from radparse import otypes as ot
from radparse.calc import Definitions, context_of, parse_expression, ray_definitions
from radparse.errors import RadError, RadSystemError
from radparse.xform import invxf, xf

from .calcgen import CalcCompiler, argument_text, emit_function

# getfunc's layout of each type's string arguments: expressions first (nexpr) or function names then data
# files (ndata); ff the function file; min the fewest string arguments (p_func.c, p_data.c)
# texture: a texfunc, whose value perturbs the normal (t_func.c) rather than multiplying the colour;
# mix: a mixture (mx_func.c, mx_data.c), whose first two string arguments name its foreground and background
# modifiers and whose value (the first of the three) is the coefficient; the layout is of the arguments after those
PATTERN_TYPES = {"brightfunc": dict(nexpr=1, ff=1, min=2), "colorfunc": dict(nexpr=3, ff=3, min=4),
                 "brightdata": dict(ndata=1, ff=2, min=4), "colordata": dict(ndata=3, ff=6, min=8),
                 "texfunc": dict(nexpr=3, ff=3, min=4, texture=True), "colorpict": dict(ndata=3, ff=4, min=7, pict=True),
                 "texdata": dict(ndata=3, ff=6, min=8, texture=True, three_args=True),
                 "mixfunc": dict(nexpr=1, ff=1, min=2, mix=True), "mixdata": dict(ndata=1, ff=2, min=4, mix=True),
                 "mixpict": dict(ndata=1, ff=2, min=5, pict=True, mix=True),
                 # text patterns (text.c): laid out by patterns.text, whose value replaces a program's
                 "brighttext": dict(text=True), "colortext": dict(text=True), "mixtext": dict(text=True, mix=True)}

# a material's own expressions, rows of their own that no chain applies (first: the first expression):
# plastic2, metal2 and trans2's orientation vector (aniso.c getacoords: getfunc(m, 3, 0x7, 1)); BRTDfunc's
# specular reflection and its specular transmission (m_brdf.c: getfunc(m, 9, 0x3f, 0), six expressions)
ORIENTATION = dict(nexpr=3, ff=3, min=4, name="orientation")
BRTD_REFLECTION = dict(nexpr=3, ff=9, min=10, name="reflection")
BRTD_TRANSMISSION = dict(nexpr=3, first=3, ff=9, min=10, name="transmission")
# WGMDfunc's (m_wgmdf.c: getfunc(m, 12, 0xEEE, 1)): the specular reflection's coefficient, u and v roughness; the
# specular transmission's; the orientation vector
WGMD_REFLECTION = dict(nexpr=3, first=1, ff=12, min=13, name="wgmd reflection")
WGMD_TRANSMISSION = dict(nexpr=3, first=5, ff=12, min=13, name="wgmd transmission")
WGMD_ORIENTATION = dict(nexpr=3, first=9, ff=12, min=13, name="wgmd orientation")
# prism1's and prism2's (m_direct.c getdfunc: getfunc(m, 4, 0xf, 1), getfunc(m, 8, 0xff, 1)): for each of their
# one or two redirections, the coefficient, then the direction dx dy dz
PRISM1 = (dict(nexpr=1, ff=4, min=5, name="prism coefficient 1"),
          dict(nexpr=3, first=1, ff=4, min=5, name="prism direction 1"))
PRISM2 = (dict(nexpr=1, ff=8, min=9, name="prism coefficient 1"),
          dict(nexpr=3, first=1, ff=8, min=9, name="prism direction 1"),
          dict(nexpr=1, first=4, ff=8, min=9, name="prism coefficient 2"),
          dict(nexpr=3, first=5, ff=8, min=9, name="prism direction 2"))
# BSDF's thickness and up vector ux uy uz (m_bsdf.c: getfunc(m, 5, 0x1d, 1): the file name between), and aBSDF's
# up vector (getfunc(m, 4, 0xe, 1), after the file name)
BSDF_THICKNESS = dict(nexpr=1, ff=5, min=6, name="bsdf thickness")
BSDF_UP = dict(nexpr=3, first=2, ff=5, min=6, name="bsdf up")
ABSDF_UP = dict(nexpr=3, first=1, ff=4, min=5, name="absdf up")
# a material's directional function of the light source (m_brdf.c dirbrdf: funvalue(name, 4, lddx) of the
# direction to the source in function space and its solid angle, LIGHT_CHANNELS): BRTDfunc's three (its seventh
# to ninth string arguments, "0" for none); plasfunc's, metfunc's and transfunc's one (getfunc(m, 1, 0, 0));
# plasdata's, metdata's and transdata's first function of a data array's value and the source, the array's
# coordinates functions of the source (getfunc(m, 2, 0, 0))
BRTD_DIRECTIONAL = dict(light="brtd", ff=9, min=10, name="directional")
BRDF_FUNC = dict(light="func", ff=1, min=2, name="directional")
BRDF_DATA = dict(light="data", ff=2, min=4, name="directional")
LIGHT_CHANNELS = (35, 36, 37, 38)

_CHANNEL_TEXT = {1: "pr.d[0]", 2: "pr.d[1]", 3: "pr.d[2]", 4: "pr.n[0]", 5: "pr.n[1]", 6: "pr.n[2]",
                 7: "pr.p[0]", 8: "pr.p[1]", 9: "pr.p[2]", 10: "pr.t", 11: "pr.rod", 12: "pr.sca",
                 13: "pr.org[0]", 14: "pr.org[1]", 15: "pr.org[2]", 16: "pr.i[0]", 17: "pr.i[1]", 18: "pr.i[2]",
                 19: "pr.j[0]", 20: "pr.j[1]", 21: "pr.j[2]", 22: "pr.k[0]", 23: "pr.k[1]", 24: "pr.k[2]",
                 25: "pr.ts", 26: "pr.uv[0]", 27: "pr.uv[1]", 28: "pr.pn[0]", 29: "pr.pn[1]", 30: "pr.pn[2]",
                 31: "pr.pdot", 32: "pr.mcol[0]", 33: "pr.mcol[1]", 34: "pr.mcol[2]",
                 35: "pr.l[0]", 36: "pr.l[1]", 37: "pr.l[2]", 38: "pr.omega"}
SIGNATURE = "pr: PatRay, args: wp.array(dtype=float), a0: int, na: int, dat: PatData"


def isxfopt(a: str) -> bool:
    """xf.c isxfopt: does this argument start a transform?"""
    if not a.startswith("-"):
        return False
    p = a[1:]
    if p in ("t", "s", "i"):
        return True
    return len(p) == 2 and p[0] in "rm" and p[1] in "xyz"


def _inputs(n) -> str:
    if n.op == "overflow":                       # a recursion deeper than calcgen unrolled it, counted
        return "cal_overflow(dat.overflow)"
    if n.op == "chan":
        t = _CHANNEL_TEXT.get(n.val)
        if t is None:
            raise RadError(f"illegal channel number ${n.val}")
        return t
    t = argument_text(n)
    if t is None:
        raise RadError(f"cannot compile {n.op}")
    return t


def _for_pattern(e: RadError, what: str, where: str) -> RadError:
    """An error met compiling the pattern ``what`` (at ``where``): one inside a function file keeps that
    file's place and names the pattern; else it is the pattern's."""
    if e.where and e.where != where:
        return e.again(f"{e.message} (for {what})", e.where)
    return e.again(f"{what}: {e.message}", where)


class PatternSet:
    """The pattern rows of a scene, and the programs they run."""

    def __init__(self, searchpath: str | None = None, cwd: str | None = None):
        self.searchpath = searchpath
        self.cwd = cwd
        self._defs: Definitions | None = None
        self._compiler: CalcCompiler | None = None
        self.programs: list[str] = []            # generated function sources
        self._program_of: dict[str, int] = {}
        self._src_of: dict[tuple, str] = {}       # (expressions, context, definitions) -> their program's source
        self.rows: list[dict] = []
        self._row_of: dict = {}
        self.data: list = []                     # radparse.data.DataArray, by id
        self.texts = None                        # patterns.text.TextSet, once a scene has text
        self._data_of: dict[str, int] = {}

    def _calc(self) -> CalcCompiler:
        if self._compiler is None:
            self._defs = ray_definitions(self.searchpath)
            self._compiler = CalcCompiler(self._defs)
        return self._compiler

    def row(self, scene, obj: int, layout: dict | None = None) -> int:
        """The pattern row of object ``obj`` (a PATTERN_TYPES modifier) of ``scene``, or of the string
        arguments ``layout`` describes (ORIENTATION)."""
        key = (id(scene), obj, layout["name"] if layout else "")
        got = self._row_of.get(key)
        if got is not None:
            return got
        name = ot.OTYPES[int(scene.otype[obj])]
        kind = layout or PATTERN_TYPES[name]
        if kind.get("text"):
            return self._text_row(scene, obj, key, kind)
        sargs = [str(s) for s in scene.sargs[obj]][2 if kind.get("mix") else 0:]
        where = scene.where(obj)
        what = scene.describe(obj)
        if len(sargs) < kind["min"]:
            raise RadError(f"{what}: {'too few string arguments' if layout else 'bad # arguments'}", where)
        ff = kind["ff"]                          # getfunc's file argument
        fname = sargs[ff]
        context = context_of(fname)
        self._calc()
        try:
            if fname != ".":
                self._defs.load(fname, self.searchpath, cwd=self.cwd, context=context)
            data = [-1, -1, -1]
            if "ndata" in kind:
                outs, data, nexpr = self._data_outputs(sargs, kind, context, where)
            elif "light" in kind:
                outs, data, nexpr = self._light_outputs(sargs, kind, context, where)
            else:
                first = kind.get("first", 0)
                nexpr = first + kind["nexpr"]
                outs = None
        except RadError as e:
            raise _for_pattern(e, what, where) from None
        i = max(nexpr, ff + 1)                   # getfunc: the transform starts at the first xf option after
        while i < len(sargs) and not isxfopt(sargs[i]):
            i += 1
        bxp, used = invxf(sargs[i:])
        if used != len(sargs) - i:
            raise RadError(f"{what}: bad transform", where)
        fxp, _ = xf(sargs[i:])                   # getfunc's forward transform (dofwd, for textures)
        if outs is None:
            # the same expressions in the same context and definitions compile to the same program (a model's
            # thousands of per-polygon texfuncs differ only in their real arguments): compiled once
            ekey = (tuple(sargs[first:nexpr]), context, len(self._defs.defs), len(self._defs.loaded))
            src = self._src_of.get(ekey)
            if src is None:
                try:
                    outs = [self._compiler.compile(parse_expression(s, where), context, where)
                            for s in sargs[first:nexpr]]
                except RadError as e:
                    raise _for_pattern(e, what, where) from None
                src = emit_function("PROGRAM", outs, _inputs, SIGNATURE)
                self._src_of[ekey] = src
        else:
            src = emit_function("PROGRAM", outs, _inputs, SIGNATURE)
        prog = self._program_of.get(src)
        if prog is None:
            prog = len(self.programs)
            self.programs.append(src)
            self._program_of[src] = prog
        self.rows.append(dict(prog=prog, reals=np.asarray(scene.reals(obj), np.float64), xfm=bxp.xfm,
                              sca=abs(bxp.sca), name=what, scene=id(scene), data=data,
                              texture=bool(kind.get("texture")), fxfm=fxp.xfm, fsca=abs(fxp.sca),
                              mix=bool(kind.get("mix")), mixlen=(0, 0)))
        self._row_of[key] = len(self.rows) - 1
        return len(self.rows) - 1

    def _text_row(self, scene, obj: int, key, kind) -> int:
        """A brighttext's, colortext's or mixtext's row: no program (prog -1), its text pattern instead
        (text.c do_text sees the point in world or placement coordinates: no transform of its own)."""
        from .text import TextSet
        if self.texts is None:
            self.texts = TextSet(self.searchpath, self.cwd)
        k = self.texts.add(scene, obj)
        eye = np.eye(4)
        self.rows.append(dict(prog=-1, reals=np.asarray(scene.reals(obj), np.float64), xfm=eye, sca=1.0,
                              name=scene.describe(obj), scene=id(scene), data=[-1, -1, -1], texture=False,
                              fxfm=eye, fsca=1.0, mix=bool(kind.get("mix")), mixlen=(0, 0), text=k))
        self._row_of[key] = len(self.rows) - 1
        return len(self.rows) - 1

    def _data_outputs(self, sargs, kind, context, where):
        """p_data.c p_bdata / p_cdata: the data arrays' values at the coordinate expressions, each through its
        function (sargs[0], or sargs[0..2]).  Returns (outputs, data array ids, index after the expressions)."""
        cc = self._compiler
        ndata, ff = kind["ndata"], kind["ff"]
        if kind.get("pict"):                      # colorpict, mixpict: one picture, its red, green and blue
            files = [sargs[ndata]] * 3
            ids = self._picture(sargs[ndata])
        else:
            files = sargs[ndata:2 * ndata]
            ids = [self._data_array(f) for f in files]
        nd = self.data[ids[0]].nd
        if any(self.data[k].nd != nd for k in ids):
            raise RadError("dimension error")
        first = ff + 1
        if len(sargs) < first + nd:
            raise RadError("too few string arguments")
        coords = [cc.compile(parse_expression(s, where), context, where) for s in sargs[first:first + nd]]
        if kind.get("pict"):
            coords = coords[::-1]                # p_pdata: y major, pt[0] = the second expression
        coords += [cc.const(0.0)] * (5 - nd)
        chan = []
        for c, f in enumerate(files):                     # "same data": the red channel's value
            same = c and f == files[0] and not kind.get("pict")
            chan.append(chan[0] if same else cc.node("data", *coords, val=c))
        if ndata == 1:                            # mixpict's function takes the picture's three values
            outs = [cc.call(sargs[0], chan if kind.get("pict") else [chan[0]], context, where)]
        else:
            outs = []
            for c in range(3):                    # t_data passes all three values to each function
                if c and cc.nparams(sargs[c], context) < 3 and not kind.get("three_args"):
                    outs.append(cc.call(sargs[c], [chan[c]], context, where))
                else:
                    outs.append(cc.call(sargs[c], chan, context, where))
        ids += [ids[0]] * (3 - len(ids))
        return outs, ids, first + nd

    def _data_array(self, name: str) -> int:
        """common/data.c getdata: the data file ``name``, read once."""
        if name not in self._data_of:
            from radparse.data import read_data
            self.data.append(read_data(name, self.searchpath, cwd=self.cwd))
            self._data_of[name] = len(self.data) - 1
        return self._data_of[name]

    def _light_outputs(self, sargs, kind, context, where):
        """m_brdf.c dirbrdf's functions of the light source (BRTD_DIRECTIONAL, BRDF_FUNC, BRDF_DATA).  Returns
        (outputs, data array ids, index after the function names)."""
        cc = self._compiler
        light = [cc.node("chan", val=c) for c in LIGHT_CHANNELS]
        if kind["light"] == "brtd":               # "0" is 0; a name the same as an earlier one, its value
            return [cc.const(0.0) if f == "0" else cc.funvalue(f, light, context, where)
                    for f in sargs[6:9]], [-1, -1, -1], 9
        if kind["light"] == "func":
            return [cc.funvalue(sargs[0], light, context, where)], [-1, -1, -1], 1
        k = self._data_array(sargs[1])
        nd = self.data[k].nd
        if len(sargs) < 3 + nd:
            raise RadError("bad # arguments")
        coords = [cc.funvalue(f, light, context, where) for f in sargs[3:3 + nd]]
        value = cc.node("data", *coords, *[cc.const(0.0)] * (5 - nd), val=0)
        return [cc.funvalue(sargs[0], [value, *light], context, where)], [k, k, k], 3 + nd

    def _picture(self, name: str) -> list[int]:
        """common/data.c getpict: a picture as three 2-D data arrays (y, then x, the bottom row first)."""
        key = "picture:" + name
        if key not in self._data_of:
            from radparse.data import DataArray, DataDim
            from radparse.instance import getpath, getrlibpath
            from ..picture import read_picture
            path = getpath(name, getrlibpath() if self.searchpath is None else self.searchpath, os.R_OK, cwd=self.cwd)
            if path is None:
                raise RadSystemError(f'cannot find picture file "{name}"')
            try:
                pic = read_picture(path)
            except (ValueError, OSError, EOFError, IndexError):
                raise RadError(f'bad picture file "{path}"') from None
            if pic.format != "32-bit_rle_rgbe" or pic.pixaspect <= 1e-6:
                raise RadError(f'bad picture file "{path}"')
            yr, xr = pic.pixels.shape[:2]
            if xr <= yr * pic.pixaspect:
                siz = (pic.pixaspect * yr / xr, 1.0)
            else:
                siz = (1.0, xr / yr / pic.pixaspect)
            rows = pic.pixels[::-1]
            first = len(self.data)
            for c in range(3):
                self.data.append(DataArray(name, [DataDim(0.0, siz[0], yr, None), DataDim(0.0, siz[1], xr, None)],
                                           np.ascontiguousarray(rows[:, :, c]).reshape(-1).astype(np.float32)))
            self._data_of[key] = first
        first = self._data_of[key]
        return [first, first + 1, first + 2]

    def recursions_cut(self) -> dict[str, tuple]:
        """The calc functions whose run-time recursion calcgen cut (name -> (where defined, calls deep))."""
        return dict(self._compiler.overflows) if self._compiler is not None else {}

    def module_source(self) -> str:
        parts = ["# generated by rpict_gpu.patterns.table from a scene's patterns and textures\n",
                 "import warp as wp\n",
                 "from rpict_gpu.patterns.builtins import PatData, PatRay, cal_arg, cal_data, cal_overflow, cal_pow, "
                 "cal_rand, cal_source_corr, cal_source_phi, cal_source_theta  # noqa: F401\n"
                 "from rpict_gpu.patterns.noise import cal_fnoise3, cal_noise3, cal_noise3x, cal_noise3y, cal_noise3z"
                 "  # noqa: F401\n\n"]
        for k, src in enumerate(self.programs):
            parts.append("\n" + src.replace("def PROGRAM(", f"def cal_program_{k}(") + "\n")
        parts.append(f"\n@wp.func\ndef pattern_program(prog: int, {SIGNATURE}) -> wp.vec3:\n    c = wp.vec3(1.0)\n")
        for k in range(len(self.programs)):
            parts.append(f"    if prog == {k}:\n        c = cal_program_{k}(pr, args, a0, na, dat)\n")
        parts.append("    return c\n")
        return "".join(parts)


def _cache_dir() -> str:
    import warp as wp
    wp.init()
    return os.path.join(os.path.dirname(wp.config.kernel_cache_dir.rstrip(os.sep)), "rpict_gpu_patterns")


def load_generated(source: str, prefix: str):
    """The module with this source, written once (named by its hash) to the cache folder and imported."""
    key = hashlib.sha1(source.encode()).hexdigest()[:16]
    name = f"{prefix}_{key}"
    if name in sys.modules:
        return key, sys.modules[name]
    base = os.environ.get("RPICT_GPU_PATTERN_DIR") or _cache_dir()
    try:
        os.makedirs(base, exist_ok=True)
    except OSError:
        import tempfile
        base = tempfile.mkdtemp(prefix="rpict_gpu_patterns_")
    path = os.path.join(base, name + ".py")
    if not os.path.exists(path) or open(path).read() != source:
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as f:
            f.write(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return key, mod


def generated_program(source: str) -> str:
    """The generated module with this source, loaded; its hash (``program_for`` finds it by that)."""
    return load_generated(source, "rpict_gpu_patterns")[0]


def program_for(features) -> object:
    """The generated ``pattern_program`` a feature set names (None without patterns)."""
    for f in features:
        if f.startswith("pattern_module:"):
            return sys.modules[f"rpict_gpu_patterns_{f.split(':', 1)[1]}"].pattern_program
    return None
