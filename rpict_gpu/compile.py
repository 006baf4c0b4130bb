"""Scene compilation: a radparse Scene becomes device arrays and a feature set.

What is here, in the order the renderer needs it:

- ``MaterialTable``: each surface's material, following the modifier chain
  as Radiance's ``findmaterial``/``m_alias`` do, with the pattern rows
  (rpict_gpu.patterns) that modify each material;
- ``_add_instances``: instances and meshes flattened into world triangles
  and primitives;
- ``light_sources``: the direct light sources, set up as ``rt/srcsupp.c``
  ``fsetsrc``/``sphsetsrc``/``ssetsrc`` do;
- ``compile_scene``: everything on a Warp device, plus ``features``, the
  set of primitive and material kinds the scene uses, so the render kernel
  compiles only those (``wp.static``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from radparse import otypes as ot
from radparse.errors import RadError, RadSystemError, warn
from radparse.geometry import analytic, triangulate
from radparse.scene import Scene

from .frame import Bulk, beyond_reach, device_origin, ray_offsets, split_far_reaching
from .materials.bsdf import BsdfTables
from .patterns.builtins import PatData
from .patterns.text import TextSet, TextTables

FTINY = 1e-6

# material kinds the kernel knows (MAT_*)
MAT_VOID, MAT_PLASTIC, MAT_METAL, MAT_LIGHT, MAT_GLOW, MAT_SPOT, MAT_ILLUM, MAT_GLASS, MAT_TRANS, MAT_DIELECTRIC, \
    MAT_MIRROR, MAT_INTERFACE, MAT_PLASTIC2, MAT_METAL2, MAT_TRANS2, MAT_BRTDF, MAT_CLIP, MAT_MIX, MAT_ASHIK2, \
    MAT_PFUNC, MAT_MFUNC, MAT_TFUNC, MAT_MIST, MAT_WGMDF, MAT_PRISM1, MAT_PRISM2, MAT_BSDF, MAT_ABSDF = range(28)
BRDF_FUNCS = (MAT_PFUNC, MAT_MFUNC, MAT_TFUNC)     # m_brdf2's types (their data forms the same kinds)
ANISOTROPIC = (MAT_PLASTIC2, MAT_METAL2, MAT_TRANS2)
ORIENTED = (*ANISOTROPIC, MAT_ASHIK2)       # the types with an orientation vector (ux uy uz funcfile)
NO_ALT = -2                  # mat_alt of a mirror without an alternate material
_KIND = {"plastic": MAT_PLASTIC, "metal": MAT_METAL, "light": MAT_LIGHT, "glow": MAT_GLOW,
         "spotlight": MAT_SPOT, "illum": MAT_ILLUM, "glass": MAT_GLASS, "trans": MAT_TRANS,
         "dielectric": MAT_DIELECTRIC, "mirror": MAT_MIRROR, "interface": MAT_INTERFACE,
         "plastic2": MAT_PLASTIC2, "metal2": MAT_METAL2, "trans2": MAT_TRANS2, "BRTDfunc": MAT_BRTDF,
         "antimatter": MAT_CLIP, "mixture": MAT_MIX, "ashik2": MAT_ASHIK2,
         "plasfunc": MAT_PFUNC, "metfunc": MAT_MFUNC, "transfunc": MAT_TFUNC,
         "plasdata": MAT_PFUNC, "metdata": MAT_MFUNC, "transdata": MAT_TFUNC, "mist": MAT_MIST,
         "WGMDfunc": MAT_WGMDF, "prism1": MAT_PRISM1, "prism2": MAT_PRISM2, "BSDF": MAT_BSDF, "aBSDF": MAT_ABSDF}
BSDFS = (MAT_BSDF, MAT_ABSDF)               # m_bsdf's types (materials/bsdf.py)
PRISMS = (MAT_PRISM1, MAT_PRISM2)            # m_direct's light-redirecting types (materials/prism.py)
RELAYS = (MAT_MIRROR, *PRISMS)              # the types that relay light sources (virtuals.py)
MAXCLIP = 23                 # materials antimatter may clip, in all (their bits must be exact in a float)
MAXMISTSRC = 13              # light sources mist lists may name, in all, and mist materials that set an albedo:
MAXMIST = 255                # a ray's medium state holds a bit per source and one of those (medium.py)
EMITTERS = (MAT_LIGHT, MAT_GLOW, MAT_SPOT, MAT_ILLUM)
_NARGS = {"plastic": (5,), "metal": (5,), "light": (3,), "glow": (4,), "spotlight": (7,), "illum": (3,),
          "glass": (3, 4), "trans": (7,), "dielectric": (5,), "mirror": (3,), "interface": (8,),
          "plastic2": (6,), "metal2": (6,), "trans2": (8,), "BRTDfunc": None,     # None: checked by its type
          "antimatter": (0,), "ashik2": (8,), **{t: None for t in ("plasfunc", "metfunc", "transfunc",
                                                                  "plasdata", "metdata", "transdata")},
          "mist": (0, 1, 2, 3, 4, 5, 6, 7), "WGMDfunc": None, "prism1": None, "prism2": None, "BSDF": None,
          "aBSDF": None}
# at most: illum's and mirror's alternate material; the anisotropic types' ux uy uz funcfile [transform]
_NSARGS = {"illum": 1, "mirror": 1, "plastic2": 10 ** 6, "metal2": 10 ** 6, "trans2": 10 ** 6,
           "BRTDfunc": 10 ** 6, "antimatter": 10 ** 6, "ashik2": 10 ** 6, "mist": 10 ** 6, "WGMDfunc": 10 ** 6,
           "prism1": 10 ** 6, "prism2": 10 ** 6, "BSDF": 10 ** 6, "aBSDF": 10 ** 6}
_HASDATA = ("plasdata", "metdata", "transdata")

# source kinds: SFLAT (polygons, rings), spheres, distant sources, SCYL cylinders
SRC_FLAT, SRC_SPHERE, SRC_DISTANT, SRC_CYL = 0, 1, 2, 3

# analytic primitive kinds (rpict_gpu.trace)
PRIM_SPHERE, PRIM_BUBBLE, PRIM_CONE, PRIM_CUP, PRIM_CYLINDER, PRIM_TUBE, PRIM_RING = range(7)
PRIM_KINDS = {"sphere": PRIM_SPHERE, "bubble": PRIM_BUBBLE, "cone": PRIM_CONE, "cup": PRIM_CUP,
              "cylinder": PRIM_CYLINDER, "tube": PRIM_TUBE, "ring": PRIM_RING}


class MaterialTable:
    """The materials surfaces use, found by following modifier chains as
    Radiance's ``findmaterial``/``m_alias`` do; the patterns and textures on
    the way (and on the material's own modifier chain) become its chain of
    pattern rows, and those we cannot compile are named in ``unsupported``.
    Rows are (kind, reals, object index in its scene); index -1 is void."""

    def __init__(self, unsupported: set[str], patterns=None):
        self.rows: list[tuple[int, np.ndarray, int]] = []
        self.chains: list[list[int]] = []       # each row's pattern rows (rpict_gpu.patterns.table)
        self.patterns = patterns
        self.modnames: list[str] = []           # each row's direct modifier (for -ai/-ae)
        self.described: list[str] = []          # each row's material as objerror names it (its warnings)
        self.alt: dict[int, int] = {}           # illum row -> its alternate material row
        self.funcrow: dict[int, int] = {}       # the pattern row of a material's own expressions: plastic2's,
                                                # metal2's, trans2's orientation; BRTDfunc's reflection (its
                                                # transmission is the next row)
        self.istransp: set[int] = set()         # BRTDfunc rows whose transmission is not "0" (otspecial.h)
        self.dirrow: dict[int, int] = {}        # the pattern row of a material's directional function (m_brdf.c
                                                # dirbrdf): BRTDfunc's where not "0", plasfunc's and the others'
        self.wgmd: dict[int, tuple] = {}        # WGMDfunc row -> the rows of its rs_mod's, ts_mod's and td_mod's
                                                # chains (its own where "inherit" or its modifier's name)
        self.mists: dict[int, tuple] = {}       # mist row -> (its source names, as objerror names it)
        self.alt2: dict[int, int] = {}          # a mixture of materials' background row (alt: its foreground's)
        self.clips: dict[int, list[int]] = {}   # antimatter row -> the rows it clips (m_clip's modset); its
                                                # first argument's row, shaded on exit, is in alt
        self.notes: set[str] = set()            # differences from rpict to warn about
        self.bsdf_of: dict[int, int] = {}       # BSDF row -> its file's index in bsdf_files (radparse.bsdf)
        self.proxies: set[int] = set()          # BSDF rows whose thickness is not the literal 0 (proxies)
        self.bsdf_files: list = []
        self._bsdf_index: dict[str, int] = {}
        self.unsupported = unsupported
        self._cache: dict[tuple[int, int], int] = {}

    def of_modifier(self, scene: Scene, m: int, prefix: tuple[int, ...] = ()) -> int:
        """The material row of modifier ``m`` of ``scene`` (-1 for void); ``prefix``: pattern rows already
        applied on the way to it (a side of a mixture of materials reached through patterns: raymixture
        shades each side with the ray's colour and perturbation so far).  Rows are made once per (m, prefix)."""
        key = (id(scene), m) if not prefix else (id(scene), m, prefix)
        got = self._cache.get(key)
        if got is not None:
            return got
        start = m
        otype, omod = scene.otype, scene.omod
        idx = -1
        pre: list[int] = list(prefix)            # patterns between the surface and its material (rayshade)
        alias_mod = None                         # m_alias: the material takes the (outermost) alias's modifier
        for _ in range(10000):
            if m == ot.OVOID:
                break
            t = int(otype[m])
            src_obj = m
            if t == ot.MOD_ALIAS:
                if not scene.sargs[m]:
                    m = int(omod[m])             # a pure pass-through alias
                    continue
                # m_alias: a copy of the referenced material with the alias's modifier
                if alias_mod is None:
                    alias_mod = int(omod[m])
                ref = scene.lastmod(m, scene.sargs[m][0])
                if ref == ot.OVOID:
                    raise RadError(f'cannot find alias reference "{scene.sargs[m][0]}"', scene.where(m))
                while int(otype[ref]) == ot.MOD_ALIAS and not scene.sargs[ref]:
                    ref = int(omod[ref])
                if int(otype[ref]) == ot.MOD_ALIAS:
                    m = ref
                    continue
                src_obj = ref
                t = int(otype[ref])
            name = ot.OTYPES[t]
            if ot.ismaterial(t):
                chain = pre + self._note_modifiers(scene, int(omod[src_obj]) if alias_mod is None else alias_mod)
                if name in _KIND:
                    reals = scene.reals(src_obj)
                    if _NARGS[name] is None:
                        pass                     # m_brdf and m_brdf2 check their own (below)
                    elif len(reals) not in _NARGS[name] or len(scene.sargs[src_obj]) > _NSARGS.get(name, 0):
                        raise RadError(f"{scene.describe(src_obj)}: bad number of arguments",
                                       scene.where(src_obj))
                    if _KIND[name] in ORIENTED:
                        funcrow = self._orientation(scene, src_obj, reals, _KIND[name] in ANISOTROPIC)
                    if _KIND[name] == MAT_BRTDF:
                        funcrow = self._brtd(scene, src_obj, reals)
                    if _KIND[name] == MAT_WGMDF:
                        funcrow = self._wgmd_rows(scene, src_obj, reals)
                    if _KIND[name] in BRDF_FUNCS:
                        self._brdf2(scene, src_obj, reals, name)
                    if _KIND[name] in PRISMS:
                        funcrow = self._prism_rows(scene, src_obj, _KIND[name])
                    if _KIND[name] in BSDFS:
                        funcrow = self._bsdf_rows(scene, src_obj, reals, _KIND[name] == MAT_BSDF)
                    self.rows.append((_KIND[name], reals.copy(), src_obj))
                    self.chains.append(chain)
                    self.modnames.append(scene.names[start])
                    self.described.append(scene.describe(src_obj))
                    idx = len(self.rows) - 1
                    self._cache[key] = idx
                    if _KIND[name] in ORIENTED or _KIND[name] in (MAT_BRTDF, MAT_WGMDF, *BSDFS, *PRISMS):
                        self.funcrow[idx] = funcrow
                    if _KIND[name] in BSDFS:
                        self.bsdf_of[idx] = self._bsdf_file(scene, src_obj, int(_KIND[name] == MAT_BSDF))
                    if _KIND[name] == MAT_WGMDF:
                        main = int(omod[src_obj]) if alias_mod is None else alias_mod
                        self.wgmd[idx] = self._wgmd_chains(scene, src_obj, reals, pre, main, idx)
                    if _KIND[name] == MAT_CLIP:
                        self._antimatter(scene, src_obj, idx)
                    if _KIND[name] == MAT_MIST:         # m_mist: its sources, found once the sources are
                        self.mists[idx] = ([str(a) for a in scene.sargs[src_obj]], scene.describe(src_obj))
                    if _KIND[name] in (MAT_ILLUM, MAT_MIRROR):
                        # the alternate material rays see (m_light passillum; m_mirror for all but
                        # virtual-source rays): -1 void; a mirror without one reflects (NO_ALT)
                        sa = scene.sargs[src_obj]
                        alt = NO_ALT if (_KIND[name] == MAT_MIRROR and not sa) else -1
                        if sa and sa[0] != "void":
                            am = scene.lastmod(src_obj, sa[0])
                            if am == ot.OVOID:
                                raise RadError(f'{scene.describe(src_obj)}: undefined alternate material "{sa[0]}"',
                                               scene.where(src_obj))
                            alt = self.of_modifier(scene, am)
                        self.alt[idx] = alt
                else:
                    self.unsupported.add(name)
                break
            if self._is_mix(scene, m):
                rows, mixrow = self._mix(scene, m, start, pre, key)
                if mixrow is not None:           # raymixture shades both sides: a row of its own (MAT_MIX)
                    idx = mixrow
                    break
                pre += rows
                m = int(omod[m])
                continue
            row = self._pattern(scene, m)
            if row is None:
                self.unsupported.add(name)       # a pattern or texture type we do not compile
            else:
                pre.append(row)
            m = int(omod[m])
        else:
            raise RadError(f"modifier loop at {scene.describe(start)}", scene.where(start))
        self._cache[key] = idx
        return idx

    def _antimatter(self, scene: Scene, m: int, idx: int) -> None:
        """m_clip's set of clipped modifiers (by name, as lastmod finds them; void skipped), as the rows of
        those direct modifiers, and its first argument's row, which shades the surface where a ray leaves the
        clipped region inside a clipped object (-1 for void)."""
        sargs = [str(a) for a in scene.sargs[m]]
        if not 1 <= len(sargs) <= 512:
            raise RadError(f"{scene.describe(m)}: bad # arguments", scene.where(m))
        rows: list[int] = []
        first = -1
        for k, name in enumerate(sargs):
            if name == "void":
                continue
            mod = scene.lastmod(m, name)
            if mod == ot.OVOID:
                self.notes.add(f'{scene.describe(m)}: unknown modifier "{name}"')
                continue
            row = self.of_modifier(scene, mod)
            if k == 0:
                first = row
            if row < 0 or row in rows:
                if row in rows:
                    self.notes.add(f"{scene.describe(m)}: duplicate modifier")
                continue
            rows.append(row)
        self.clips[idx] = rows
        self.alt[idx] = first

    def _orientation(self, scene: Scene, m: int, reals, rough: bool) -> int:
        """The pattern row that evaluates an anisotropic material's ux uy uz (aniso.c getacoords: getfunc's
        three expressions and its forward transform; ashikhmin.c getacoords_as the same); m_aniso's argument
        checks where ``rough`` (its two roughnesses; ashik2 has no check beyond its count)."""
        from .patterns.table import ORIENTATION
        if rough and (reals[4] <= FTINY or reals[5] <= FTINY):
            raise RadError(f"{scene.describe(m)}: roughness too small", scene.where(m))
        return self.patterns.row(scene, m, ORIENTATION)

    def _brtd(self, scene: Scene, m: int, reals) -> int:
        """BRTDfunc's rows (m_brdf.c: its reflection's three expressions, then its transmission's, with the
        function file and transform after the three directional functions), its argument checks."""
        from .patterns.table import BRTD_DIRECTIONAL, BRTD_REFLECTION, BRTD_TRANSMISSION
        sargs = [str(a) for a in scene.sargs[m]]
        if len(sargs) < 10 or len(reals) < 9:
            raise RadError(f"{scene.describe(m)}: bad # arguments", scene.where(m))
        if any(f != "0" for f in sargs[3:6]):
            self.istransp.add(len(self.rows))   # the row about to be made
        first = self.patterns.row(scene, m, BRTD_REFLECTION)
        second = self.patterns.row(scene, m, BRTD_TRANSMISSION)
        assert second == first + 1
        # m_brdf calls direct (which evaluates all three) where there is diffuse reflection or transmission or
        # the red function is not "0"; a black pattern's zero diffuse is not told apart here
        if any(f != "0" for f in sargs[6:9]) and (sargs[6] != "0" or any(r != 0.0 for r in reals[:9])):
            self.dirrow[len(self.rows)] = self.patterns.row(scene, m, BRTD_DIRECTIONAL)
        return first

    def _wgmd_rows(self, scene: Scene, m: int, reals) -> int:
        """WGMDfunc's argument checks and its expressions' three pattern rows (m_wgmdf.c: getfunc(m, 12, 0xEEE, 1):
        the specular reflection's coefficient and roughnesses, the transmission's, the orientation ux uy uz), the
        first returned."""
        from .patterns.table import WGMD_ORIENTATION, WGMD_REFLECTION, WGMD_TRANSMISSION
        sargs = [str(a) for a in scene.sargs[m]]
        if len(sargs) < 13 or len(reals) < 9:
            raise RadError(f"{scene.describe(m)}: bad number of arguments", scene.where(m))
        if sargs[5] != "0":
            self.istransp.add(len(self.rows))   # otspecial.h istransp: a transmission not "0"
        first = self.patterns.row(scene, m, WGMD_REFLECTION)
        assert self.patterns.row(scene, m, WGMD_TRANSMISSION) == first + 1
        assert self.patterns.row(scene, m, WGMD_ORIENTATION) == first + 2
        return first

    def _wgmd_chains(self, scene: Scene, m: int, reals, pre: list[int], main: int, idx: int) -> tuple:
        """The rows whose pattern chains are WGMDfunc's rs_mod, ts_mod and td_mod (m_wgmdf.c fill_modval): the
        material's own row for "inherit" (ALIASMOD) or its own modifier's name; else a row of its own, whose chain
        is the patterns on the way to the material (rayshade applied them to the ray) and then the named
        modifier's (void: none).  An unknown name is rpict's fatal error where the component is used (a
        specular expression not the constant 0, a diffuse transmittance above 0)."""
        sargs = [str(a) for a in scene.sargs[m]]
        main_name = "void" if main == ot.OVOID else scene.names[main]
        rows = []
        for k, what in ((0, "specular reflection"), (4, "specular transmission"), (8, "diffuse transmission")):
            name = sargs[k]
            if name == "inherit" or name == main_name:
                rows.append(idx)
                continue
            if name == "void":
                chain = list(pre)
            else:
                mod = scene.lastmod(m, name)
                if mod == ot.OVOID:
                    needed = max(reals[6:9]) > FTINY if k == 8 else not _constant_zero(sargs[k + 1])
                    if needed:
                        raise RadError(f"{scene.describe(m)}: unknown {what} modifier '{name}'", scene.where(m))
                    rows.append(idx)
                    continue
                chain = list(pre) + self._note_modifiers(scene, mod)
            self.rows.append((MAT_WGMDF, reals.copy(), m))
            self.chains.append(chain)
            self.modnames.append(self.modnames[idx])
            self.described.append(self.described[idx])
            rows.append(len(self.rows) - 1)
        return tuple(rows)

    def _prism_rows(self, scene: Scene, m: int, kind: int) -> int:
        """prism1's or prism2's pattern rows (m_direct.c getdfunc): for each redirection its coefficient's row and
        its direction's, in order; the first returned.  m_direct checks no real arguments (its function file
        reads them)."""
        from .patterns.table import PRISM1, PRISM2
        rows = [self.patterns.row(scene, m, layout) for layout in (PRISM1 if kind == MAT_PRISM1 else PRISM2)]
        assert rows == list(range(rows[0], rows[0] + len(rows)))
        return rows[0]

    def _bsdf_rows(self, scene: Scene, m: int, reals, hasthick: bool) -> int:
        """BSDF's and aBSDF's argument checks (m_bsdf.c: 6+ or 5+ string arguments, 0, 3, 6 or 9 reals) and the
        row of their up vector's expressions, BSDF's thickness row just before it.  A BSDF whose thickness is
        not the literal 0 is a proxy (otspecial.h isBSDFproxy): noted in ``proxies``."""
        from .patterns.table import ABSDF_UP, BSDF_THICKNESS, BSDF_UP
        sargs = [str(a) for a in scene.sargs[m]]
        if len(sargs) < 5 + hasthick or len(reals) > 9 or len(reals) % 3:
            raise RadError(f"{scene.describe(m)}: bad # arguments", scene.where(m))
        if not hasthick:
            return self.patterns.row(scene, m, ABSDF_UP)
        if sargs[0] != "0":
            self.proxies.add(len(self.rows))   # the row about to be made
        thick = self.patterns.row(scene, m, BSDF_THICKNESS)
        up = self.patterns.row(scene, m, BSDF_UP)
        assert up == thick + 1
        return up

    def _bsdf_file(self, scene: Scene, m: int, k: int) -> int:
        """The index in bsdf_files of the XML file string argument k names (loadBSDF: found on RAYPATH, read
        once)."""
        from radparse.bsdf import read_bsdf
        from radparse.instance import getpath, getrlibpath
        import os
        name = str(scene.sargs[m][k])
        path = getpath(name, getrlibpath(), os.R_OK, cwd=self.patterns.cwd)
        if path is None:
            raise RadSystemError(f'{scene.describe(m)}: cannot find BSDF file "{name}"', scene.where(m))
        key = os.path.realpath(path)
        if key not in self._bsdf_index:
            try:
                sd = read_bsdf(path)
            except RadError as e:
                raise e.again(f"{scene.describe(m)}: {e.message}", scene.where(m)) from None
            self.notes.update(sd.notes)
            self._bsdf_index[key] = len(self.bsdf_files)
            self.bsdf_files.append(sd)
        return self._bsdf_index[key]

    def _brdf2(self, scene: Scene, m: int, reals, name: str) -> None:
        """m_brdf2's argument checks and the row of its directional function (of the source: plasfunc's,
        metfunc's, transfunc's; plasdata's, metdata's, transdata's through their data array)."""
        from .patterns.table import BRDF_DATA, BRDF_FUNC
        data = name in _HASDATA
        if len(scene.sargs[m]) < (4 if data else 2) or len(reals) < (6 if name.startswith("trans") else 4):
            raise RadError(f"{scene.describe(m)}: bad # arguments", scene.where(m))
        self.dirrow[len(self.rows)] = self.patterns.row(scene, m, BRDF_DATA if data else BRDF_FUNC)

    def _pattern(self, scene: Scene, m: int) -> int | None:
        """The pattern row of modifier ``m`` if we compile its type, else None."""
        from .patterns.table import PATTERN_TYPES
        if self.patterns is None or ot.OTYPES[int(scene.otype[m])] not in PATTERN_TYPES:
            return None
        return self.patterns.row(scene, m)

    def _is_mix(self, scene: Scene, m: int) -> bool:
        from .patterns.table import PATTERN_TYPES
        return self.patterns is not None and PATTERN_TYPES.get(ot.OTYPES[int(scene.otype[m])], {}).get("mix", False)

    def _mix(self, scene: Scene, m: int, start: int = -1, pre: list | None = None,
             key: tuple | None = None) -> tuple[list[int], int | None]:
        """A mixture (mx_func.c, mx_data.c).  Between patterns and textures: pattern rows, its own row (the
        coefficient), then its foreground's and its background's chains (raymixture mixes their colour factors
        and perturbations by it; the row's ``mixlen`` says how long each is), returned as (rows, None).  Where a
        side reaches a material, raymixture shades both sides: a material row of kind MAT_MIX of its own (for
        surfaces whose direct modifier is ``start``), with the coefficient's pattern row (funcrow) and the two
        sides' rows (alt, alt2; -1 for a side that reaches no material, which the ray passes), returned as
        ([], that row); the patterns ``pre`` on the way to it (rayshade applied them to the ray) start each
        side's chain.  ``key``: the cache key of the surface's modifier."""
        what, where = scene.describe(m), scene.where(m)
        sides, mods = [], []
        for name in [str(a) for a in scene.sargs[m][:2]]:
            if name == "void":
                sides.append([])
                mods.append(ot.OVOID)
                continue
            mm = scene.lastmod(m, name)
            if mm == ot.OVOID:
                raise RadError(f'{what}: undefined modifier "{name}"', where)
            sides.append(self._pattern_only_chain(scene, mm))
            mods.append(mm)
        if len(sides) < 2:
            raise RadError(f"{what}: bad # arguments", where)
        if all(side is not None for side in sides):
            row = self.patterns.row(scene, m)
            self.patterns.rows[row]["mixlen"] = (len(sides[0]), len(sides[1]))
            return [row] + sides[0] + sides[1], None
        if int(scene.omod[m]) != ot.OVOID:
            raise RadError(f"{what}: inappropriate modifier", where)        # mx_func, mx_data
        coef = self.patterns.row(scene, m)
        self.patterns.rows[coef]["mixlen"] = (0, 0)
        idx = len(self.rows)
        self.rows.append((MAT_MIX, np.zeros(0), m))
        self.chains.append([])
        self.modnames.append(scene.names[start] if start >= 0 else scene.names[m])
        self.described.append(scene.describe(m))
        self._cache[key if key is not None else (id(scene), start)] = idx
        self.funcrow[idx] = coef
        sides_rows = [self.of_modifier(scene, mm, tuple(pre or ())) if side is None else -1
                      for side, mm in zip(sides, mods)]
        self.alt[idx], self.alt2[idx] = sides_rows
        return [], idx

    def _pattern_only_chain(self, scene: Scene, m: int) -> list[int] | None:
        """rayshade's walk from modifier ``m`` when it meets only patterns and textures: their rows (a nested
        mixture is not supported: named in ``unsupported``, and skipped); None where it reaches a material."""
        rows = []
        for _ in range(10000):
            if m == ot.OVOID:
                return rows
            t = int(scene.otype[m])
            if t == ot.MOD_ALIAS or ot.ismaterial(t):
                return None
            if self._is_mix(scene, m):
                for name in [str(a) for a in scene.sargs[m][:2]]:       # one of materials: a material itself
                    side = scene.lastmod(m, name) if name != "void" else ot.OVOID
                    if side != ot.OVOID and self._pattern_only_chain(scene, side) is None:
                        return None
                self.unsupported.add("a mixture inside a mixture")
            else:
                row = self._pattern(scene, m)
                if row is None:
                    self.unsupported.add(ot.OTYPES[t])
                else:
                    rows.append(row)
            m = int(scene.omod[m])
        raise RadError(f"modifier loop at {scene.describe(m)}", scene.where(m))

    def _note_modifiers(self, scene: Scene, m: int) -> list[int]:
        """The pattern rows of a material's own modifier chain (as Radiance's
        raytexture applies it); what we cannot compile is named in ``unsupported``."""
        rows = []
        for _ in range(10000):
            if m == ot.OVOID:
                return rows
            if self._is_mix(scene, m):
                got, mixrow = self._mix(scene, m)
                rows += got
                if mixrow is not None:
                    self.unsupported.add("a mixture of materials modifying a material")
                m = int(scene.omod[m])
                continue
            row = self._pattern(scene, m)
            if row is None:
                self.unsupported.add(ot.OTYPES[int(scene.otype[m])])
            else:
                rows.append(row)
            m = int(scene.omod[m])
        return rows

    def of_objects(self, scene: Scene, objs) -> np.ndarray:
        """The material row of each surface object in ``objs``."""
        omod = scene.omod
        return np.array([self.of_modifier(scene, int(omod[o])) for o in objs], dtype=np.int32)


@dataclass
class Sources:
    kind: np.ndarray
    obj: np.ndarray
    sloc: np.ndarray
    snorm: np.ndarray
    ss: np.ndarray        # (n, 3, 3): ss[SU], ss[SV], ss[SW]
    ss2: np.ndarray
    srad: np.ndarray
    color: np.ndarray
    maxrad: np.ndarray    # glow proximity radius, 0 for none
    circ: np.ndarray      # SCIR: a circular source (sphere, disc, distant)
    mat: np.ndarray       # the source's material row (spotlight parameters)
    glow_skies: int = 0   # distant glows (skipped: SSKIP), which rpict 6.0a counts as found at -ab > 0


def _getperpendicular(v: np.ndarray) -> np.ndarray:
    """fvect.c getperpendicular, not randomised (rpict's -u- default)."""
    for i in (2, 1, 0):
        if -0.6 < v[i] < 0.6:
            break
    else:
        i = 0
    v1 = np.zeros(3)
    v1[i] = 1.0
    vp = np.cross(v1, v)
    return vp / np.linalg.norm(vp)


def _find(entry: dict, obj: int) -> int:
    k = int(np.searchsorted(entry["obj"], obj))
    return k if k < len(entry["obj"]) and entry["obj"][k] == obj else -1


def light_sources(scene: Scene, tris, ana: dict, mat_of: dict, table: list,
                  notices: list | None = None) -> Sources:
    """Radiance's marksources and the setsrc functions of rt/srcsupp.c for
    polygons (fsetsrc), spheres (sphsetsrc), rings (rsetsrc), cylinders
    (cylsetsrc) and distant sources (ssetsrc)."""
    rows = []
    glow_skies = 0
    notices = [] if notices is None else notices
    triangle_warned = False
    face_objs = {}
    if tris is not None and len(tris.polygons):
        face_objs = {int(o): k for k, o in enumerate(tris.polygons)}
    for obj, mi in sorted(mat_of.items()):
        kind, reals, mobj = table[mi]
        if kind not in EMITTERS:
            continue
        rgb = reals[:3]
        if np.all(rgb <= FTINY):
            continue
        maxrad = float(reals[3]) if kind == MAT_GLOW else 0.0
        t = int(scene.otype[obj])
        if kind == MAT_GLOW and maxrad <= FTINY and t != ot.OBJ_SOURCE:
            continue
        if kind == MAT_GLOW and t == ot.OBJ_SOURCE:
            glow_skies += 1   # a glow sky: SSKIP, visible only through sourcehit
            continue
        ss = np.zeros((3, 3))
        tname = ot.OTYPES[t]
        if t == ot.OBJ_FACE:
            if obj not in face_objs:
                continue
            W = scene.reals(obj).reshape(-1, 3)
            if len(W) > 3 and np.all(np.abs(W[-1] - W[0]) <= FTINY):
                W = W[:-1]
            k = face_objs[obj]
            sloc = W.mean(axis=0)
            snorm = tris.normal[k]
            ss2 = float(tris.area[k])
            srad = float(np.sqrt(((W - sloc) ** 2).sum(axis=1).max()))
            if len(W) == 4:
                ss[0] = 0.5 * (W[1] - W[0])
                ss[1] = 0.5 * (W[3] - W[0])
            else:   # setflatss
                ss[0] = _getperpendicular(snorm) * 0.5 * math.sqrt(ss2)
                ss[1] = np.cross(snorm, ss[0])
                if len(W) == 3 and not triangle_warned:
                    triangle_warned = True
                    notices.append(f"{scene.describe(obj)}: triangular light sources are sampled as other "
                                   "polygons, not with Radiance 6's triangle vectors (see docs/design.md)")
            rows.append((SRC_FLAT, obj, sloc, snorm, ss, ss2, srad, rgb, maxrad, 0, mi))
        elif tname == "sphere" and "sphere" in ana and _find(ana["sphere"], obj) >= 0:
            k = _find(ana["sphere"], obj)
            r = float(ana["sphere"]["radius"][k])
            ss[0, 0] = ss[1, 1] = ss[2, 2] = 0.7236 * r
            rows.append((SRC_SPHERE, obj, ana["sphere"]["center"][k], np.zeros(3), ss, math.pi * r * r, r,
                         rgb, maxrad, 1, mi))
        elif tname == "ring" and "ring" in ana and _find(ana["ring"], obj) >= 0:
            e = ana["ring"]
            k = _find(e, obj)
            if e["r0"][k] > 0.0:
                raise RadError(f'{scene.describe(obj)}: cannot hit source center', scene.where(obj))
            r1 = float(e["r1"][k])
            n = e["normal"][k]
            ss2 = math.pi * r1 * r1
            ss[0] = _getperpendicular(n) * 0.5 * math.sqrt(ss2)
            ss[1] = np.cross(n, ss[0])
            rows.append((SRC_FLAT, obj, e["center"][k], n, ss, ss2, r1, rgb, maxrad, 1, mi))
        elif tname == "cylinder" and "cylinder" in ana and _find(ana["cylinder"], obj) >= 0:
            e = ana["cylinder"]
            k = _find(e, obj)
            r0, al, ad = float(e["radius"][k]), float(e["al"][k]), e["axis"][k]
            ss[0] = 0.5 * al * ad
            ss[2] = _getperpendicular(ad) * 0.8559 * r0
            ss[1] = np.cross(ss[2], ad)
            rows.append((SRC_CYL, obj, 0.5 * (e["p0"][k] + e["p1"][k]), ad, ss, 2.0 * r0 * al, 0.5 * al, rgb,
                         maxrad, 0, mi))
        elif tname == "source" and "source" in ana and _find(ana["source"], obj) >= 0:
            e = ana["source"]
            k = _find(e, obj)
            d = e["direction"][k]
            ss2 = float(e["ss2"][k])
            ss[0] = _getperpendicular(d) * 0.5 * math.sqrt(ss2)
            ss[1] = np.cross(d, ss[0])
            if kind == MAT_SPOT:
                warn(f"{scene.describe(obj)}: distant source is a spotlight")
            rows.append((SRC_DISTANT, obj, d, d, ss, ss2, float(e["srad"][k]), rgb, maxrad, 1, mi))
        else:   # marksources: no setsrc for this surface type
            raise RadError(f"{scene.describe(obj)}: illegal material", scene.where(obj))
    if not rows:
        return Sources(*(np.zeros((0,) + s) for s in [(), (), (3,), (3,), (3, 3), (), (), (3,), (), (), ()]),
                       glow_skies=glow_skies)
    cols = list(zip(*rows))
    return Sources(np.array(cols[0], np.int32), np.array(cols[1], np.int32), np.array(cols[2]),
                   np.array(cols[3]), np.array(cols[4]), np.array(cols[5]), np.array(cols[6]),
                   np.array(cols[7]), np.array(cols[8]), np.array(cols[9], np.int32),
                   np.array(cols[10], np.int32), glow_skies=glow_skies)


@wp.struct
class SceneGPU:
    mesh: wp.uint64
    tri_obj: wp.array(dtype=wp.int32)          # top-level object (-1 inside instances)
    tri_mat: wp.array(dtype=wp.int32)          # material row (-1 void)
    tri_n0: wp.array(dtype=wp.vec3)            # mesh corner normals (empty without any)
    tri_n1: wp.array(dtype=wp.vec3)
    tri_n2: wp.array(dtype=wp.vec3)
    prim_bvh: wp.uint64                        # analytic primitives (PRIM_*)
    prim_type: wp.array(dtype=wp.int32)
    prim_obj: wp.array(dtype=wp.int32)
    prim_mat: wp.array(dtype=wp.int32)
    prim_p0: wp.array(dtype=wp.vec3)           # centre (sphere, ring) or first end
    prim_axis: wp.array(dtype=wp.vec3)         # unit axis (cone family) or ring normal
    prim_al: wp.array(dtype=float)             # axis length
    prim_r0: wp.array(dtype=float)             # radius (sphere), r0 (cone, ring)
    prim_r1: wp.array(dtype=float)
    tri_inst: wp.array(dtype=wp.int32)         # each surface's placement, -1 at the top level (empty unless
    prim_inst: wp.array(dtype=wp.int32)        # patterns inside instances need it)
    inst_m: wp.array(dtype=wp.mat33)           # a placement's world-to-object transform (o_instance's
    inst_t: wp.array(dtype=wp.vec3)            # r->rox->b) from the device frame: M p + t, and its scale
    inst_sca: wp.array(dtype=float)
    tri_uv0: wp.array(dtype=wp.vec2)           # mesh corner (u, v) (empty unless patterns read Lu, Lv)
    tri_uv1: wp.array(dtype=wp.vec2)
    tri_uv2: wp.array(dtype=wp.vec2)
    dsrc_dir: wp.array(dtype=wp.vec3)          # distant sources (any material)
    dsrc_ss2: wp.array(dtype=float)
    dsrc_obj: wp.array(dtype=wp.int32)
    dsrc_mat: wp.array(dtype=wp.int32)
    mat_kind: wp.array(dtype=wp.int32)
    mat_color: wp.array(dtype=wp.vec3)        # (mist: its extinction)
    mat_spec: wp.array(dtype=float)
    mat_rough: wp.array(dtype=float)
    mat_maxrad: wp.array(dtype=float)
    mat_spot: wp.array(dtype=wp.vec4)          # spotlight: aim (unit), siz (cone solid angle)
    mat_flen: wp.array(dtype=float)            # spotlight: focal distance
    mat_alt: wp.array(dtype=wp.int32)          # illum, mirror: alternate material (-1 none); antimatter: the
                                               # material shaded where a ray leaves it inside a clipped object
    mat_alt2: wp.array(dtype=wp.int32)         # a mixture of materials: its background (mat_alt its foreground,
                                               # mat_funcrow its coefficient's pattern row; -1: a side rays pass)
    mat_clip: wp.array(dtype=wp.int32)         # a material's bit where some antimatter clips it (else 0)
    mat_clipmask: wp.array(dtype=wp.int32)     # antimatter: the bits of the materials it clips
    mat_trans: wp.array(dtype=float)           # trans: transmission (A6), its specular part (A7); trans2's A7, A8;
                                               # BRTDfunc: 1 where istransp (a transmission not "0"), for -i;
                                               # BSDF: 1 for a proxy (isBSDFproxy);
                                               # transfunc: its A5, A6 (mat_spec: plasfunc's and its kin's A4)
    mat_tspec: wp.array(dtype=float)
    mat_vrough: wp.array(dtype=float)          # plastic2, metal2, trans2: the v roughness (mat_rough the u);
                                               # ashik2: the v power (mat_rough the u power)
    mat_funcrow: wp.array(dtype=wp.int32)      # the pattern row of the material's own expressions (-1 none):
                                               # plastic2/metal2/trans2/ashik2's orientation, BRTDfunc's reflection
                                               # (its transmission the row after)
    mat_slights: wp.array(dtype=wp.int32)      # mist: the bits (slots of mist_src) of the sources it lists
    mist_src: wp.array(dtype=wp.int32)         # each such slot's source
    mat_mist: wp.array(dtype=wp.int32)         # mist that sets an albedo: its index in mist_albedo (else -1)
    mist_albedo: wp.array(dtype=wp.vec3)       # such a mist's albedo, and its eccentricity (-1 where it gives
    mist_gecc: wp.array(dtype=float)           # none: -mg)
    mat_dirrow: wp.array(dtype=wp.int32)       # the pattern row of a material's directional function (-1 none:
                                               # BRTDfunc's seventh to ninth arguments, plasfunc's and its kin's)
    mat_color3: wp.array(dtype=wp.vec3)        # BRTDfunc: the diffuse transmittance (mat_color2 the back's
                                               # diffuse reflectance, mat_color the front's)
    mat_wgmd: wp.array(dtype=wp.vec3i)         # WGMDfunc: the rows whose chains are its rs_mod's, ts_mod's and
                                               # td_mod's (mat_funcrow: its rs expressions, then ts's, ux uy uz)
    mat_bsdf: wp.array(dtype=wp.int32)         # BSDF, aBSDF: its file in bsdf (-1 other rows); mat_color, mat_color2
                                               # and mat_color3 its added diffuse parts, mat_funcrow its up vector
    bsdf: BsdfTables                           # the BSDF files (materials/bsdf.py)
    mat_warned: wp.array(dtype=wp.int32)       # written by the kernels (1): a row's material met a case rpict
                                               # warns of (an orientation along the normal), read after the
                                               # render (cli.py _material_warnings)
    mat_color2: wp.array(dtype=wp.vec3)         # interface: the outside medium's colour; ashik2: the specular
                                                # colour; BRTDfunc: the back's
    mat_pat_start: wp.array(dtype=wp.int32)    # patterns: each row's first entry in pat_chain
    mat_pat_count: wp.array(dtype=wp.int32)
    pat_chain: wp.array(dtype=wp.int32)        # pattern rows, per material row in turn
    pat_prog: wp.array(dtype=wp.int32)         # a pattern row's program (its generated function)
    pat_arg0: wp.array(dtype=wp.int32)         # its real arguments in pat_args
    pat_nargs: wp.array(dtype=wp.int32)
    pat_args: wp.array(dtype=float)
    pat_m: wp.array(dtype=wp.mat33)            # world to function space: v -> pat_m v (transposed xfm)
    pat_t: wp.array(dtype=wp.vec3)             # and its translation
    pat_t0: wp.array(dtype=wp.vec3)            # the translation alone, after a placement's transform
    pat_sca: wp.array(dtype=float)             # its scale
    pat_data: wp.array(dtype=wp.vec3i)         # its data arrays in pdat (brightdata, colordata)
    pat_texture: wp.array(dtype=wp.int32)      # 1: a texture (its value perturbs the normal), 2: a mixture
    pat_fm: wp.array(dtype=wp.mat33)           # a texture's forward transform over its scale (t_func.c)
    pat_nfore: wp.array(dtype=wp.int32)        # a mixture: how many rows of its foreground, then of its
    pat_nback: wp.array(dtype=wp.int32)        # background, follow it in pat_chain (0 for other rows)
    pdat: PatData
    pat_text: wp.array(dtype=wp.int32)         # a text pattern's row: its pattern in text (-1 other rows)
    text: TextTables
    src_kind: wp.array(dtype=wp.int32)
    src_obj: wp.array(dtype=wp.int32)
    src_loc: wp.array(dtype=wp.vec3)
    src_norm: wp.array(dtype=wp.vec3)
    src_su: wp.array(dtype=wp.vec3)
    src_sv: wp.array(dtype=wp.vec3)
    src_sw: wp.array(dtype=wp.vec3)
    src_ss2: wp.array(dtype=float)
    src_rad: wp.array(dtype=float)
    src_color: wp.array(dtype=wp.vec3)
    src_maxrad: wp.array(dtype=float)
    src_circ: wp.array(dtype=wp.int32)
    src_mat: wp.array(dtype=wp.int32)
    src_next: wp.array(dtype=wp.int32)         # virtual sources (virtuals.py): the source relayed to (-1 real)
    src_relay_mat: wp.array(dtype=wp.int32)    # the relay's material row (src_obj is the mirror or prism)
    src_pn: wp.array(dtype=wp.int32)           # and, for a prism2, which of its two redirections made it (sa.sv.pn)
    src_aim: wp.array(dtype=wp.vec3)           # a spotlight's aim (reflected for a virtual source)
    nsrc: int                                  # real and virtual sources (the real ones first)
    ndsrc: int
    eps: float                                 # the least ray offset (frame.ray_offsets)
    eps_max: float                             # the most


@dataclass
class CompiledScene:
    gpu: SceneGPU
    features: frozenset
    keep: list = field(default_factory=list)   # device objects kept alive
    ntriangles: int = 0
    unsupported: set = field(default_factory=set)
    cube_size: float = 1.0
    sources: Sources | None = None             # host copy, for srcdraw
    virtual_sources: Sources | None = None     # and of the virtual ones (their obj: the mirror), or None
    material_kinds: list = field(default_factory=list)
    notices: list = field(default_factory=list)  # differences from rpict to warn about
    modifier_names: list = field(default_factory=list)  # each material row's direct modifier
    material_names: list = field(default_factory=list)  # each material row's material, as objerror names it
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # world point at the device frame's 0
    bvh_seconds: float = 0.0                   # of the compile's time, building the triangle and primitive BVHs
    recursions_cut: dict = field(default_factory=dict)  # calc recursions unrolled only so deep (calcgen)

    def recursion_error(self) -> str | None:
        """The error for the pattern evaluations of the last render that needed a deeper recursion than
        the functions were unrolled to (calcgen._limit), or None."""
        if not self.recursions_cut:
            return None
        count = int(self.gpu.pdat.overflow.numpy()[0])
        if not count:
            return None
        from .patterns.calcgen import recursion_message
        return recursion_message(self.recursions_cut, count)


def _mist_sources(scene: Scene, table: MaterialTable, srcs: Sources, nm: int, notices: list, vsrcs=(),
                  relay_list=()):
    """m_mist's source lists: (each material row's bits, each bit's source index).  A name is a real
    source's surface, or a relayed one's as "mirror>source" (mirror>mirror>source for a relay of a relay:
    srcmatch; the last source of that name); each source some mist names has a bit (a slot) of a ray's medium
    state, MAXMISTSRC in all.  ``vsrcs``: the virtual sources (virtuals.py), after the real ones."""
    nreal = len(srcs.kind)

    def srcmatch(k: int, name: str) -> bool:
        while ">" in name:
            head, name = name.split(">", 1)
            if k < nreal or scene.names[int(relay_list[vsrcs[k - nreal].relay].obj)] != head:
                return False
            k = vsrcs[k - nreal].of
        return k < nreal and scene.names[int(srcs.obj[k])] == name

    bits = np.zeros(nm, np.int32)
    slots: list[int] = []
    for row, (names, what) in table.mists.items():
        for name in names:
            found = [k for k in range(nreal + len(vsrcs)) if srcmatch(k, name)]
            if not found:
                notices.append(f'unknown source "{name}" for {what}')      # (objerror's wording)
                continue
            k = found[-1]
            if k not in slots:
                if len(slots) >= MAXMISTSRC:
                    notices.append(f'{what}: more than {MAXMISTSRC} light sources named by mist: "{name}" does '
                                   "not scatter here")
                    continue
                slots.append(k)
            bit = 1 << slots.index(k)
            if bits[row] & bit:
                notices.append(f'duplicate source "{name}" for {what}')
            bits[row] |= bit
    return bits, np.asarray(slots or [-1], np.int32)


def _arr(a, dtype, device):
    return wp.array(np.ascontiguousarray(a), dtype=dtype, device=device)


def _prims(ana: dict) -> dict | None:
    """The analytic primitives as one table (object order), with bounds."""
    rows = []
    for name, kind in PRIM_KINDS.items():
        e = ana.get(name)
        if e is None:
            continue
        n = len(e["obj"])
        p0 = np.zeros((n, 3))
        axis = np.zeros((n, 3))
        al = np.zeros(n)
        r0 = np.zeros(n)
        r1 = np.zeros(n)
        if name in ("sphere", "bubble"):
            p0, r0 = e["center"], e["radius"]
            r1 = r0
            lo, hi = p0 - r0[:, None], p0 + r0[:, None]
        elif name == "ring":
            p0, axis, r0, r1 = e["center"], e["normal"], e["r0"], e["r1"]
            ext = r1[:, None] * np.sqrt(np.clip(1.0 - axis ** 2, 0.0, 1.0))
            lo, hi = p0 - ext, p0 + ext
        else:
            p0, axis, al = e["p0"], e["axis"], e["al"]
            if name in ("cylinder", "tube"):
                r0 = r1 = e["radius"]
            else:
                r0, r1 = e["r0"], e["r1"]
            p1 = p0 + axis * al[:, None]
            s_ = np.sqrt(np.clip(1.0 - axis ** 2, 0.0, 1.0))
            lo = np.minimum(p0 - r0[:, None] * s_, p1 - r1[:, None] * s_)
            hi = np.maximum(p0 + r0[:, None] * s_, p1 + r1[:, None] * s_)
        rows.append(dict(type=np.full(n, kind, np.int32), obj=e["obj"].astype(np.int32), p0=p0, axis=axis,
                         al=al, r0=r0, r1=r1, lo=lo, hi=hi))
    if not rows:
        return None
    out = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    order = np.argsort(out["obj"], kind="stable")
    return {k: v[order] for k, v in out.items()}


def _transform_prims(pr: dict, xfs: list) -> dict:
    """Primitives of an instance placed in the world: points and axes
    through each transform in turn, radii and lengths scaled (xf.c)."""
    out = dict(pr)
    p0, axis, al, r0, r1 = pr["p0"], pr["axis"], pr["al"], pr["r0"], pr["r1"]
    for xf in xfs:
        ring = pr["type"] == PRIM_RING
        p1 = p0 + axis * al[:, None]
        p0 = xf.points(p0)
        p1 = xf.points(p1)
        ax = xf.vectors(axis)
        ax /= np.maximum(np.linalg.norm(ax, axis=1, keepdims=True), 1e-300)
        al = np.where(ring, 0.0, np.linalg.norm(p1 - p0, axis=1))
        axis = np.where(ring[:, None], ax, (p1 - p0) / np.maximum(al, 1e-300)[:, None])
        r0, r1 = xf.radii(r0), xf.radii(r1)
    out.update(p0=p0, axis=axis, al=al, r0=r0, r1=r1)
    # bounds again, as _prims computes them
    sph = (pr["type"] == PRIM_SPHERE) | (pr["type"] == PRIM_BUBBLE)
    ring = pr["type"] == PRIM_RING
    s_ = np.sqrt(np.clip(1.0 - axis ** 2, 0.0, 1.0))
    p1 = p0 + axis * al[:, None]
    lo = np.minimum(p0 - r0[:, None] * s_, p1 - r1[:, None] * s_)
    hi = np.maximum(p0 + r0[:, None] * s_, p1 + r1[:, None] * s_)
    lo = np.where(sph[:, None], p0 - r0[:, None], np.where(ring[:, None], p0 - r1[:, None] * s_, lo))
    hi = np.where(sph[:, None], p0 + r0[:, None], np.where(ring[:, None], p0 + r1[:, None] * s_, hi))
    out.update(lo=lo, hi=hi)
    return out


@dataclass
class Geometry:
    """Triangles and primitives in the world, each with its material row and
    (for top-level objects, which can be light sources) its object index."""

    vertices: list = field(default_factory=list)
    indices: list = field(default_factory=list)
    tri_mat: list = field(default_factory=list)
    tri_obj: list = field(default_factory=list)
    tri_normals: list = field(default_factory=list)   # (T, 3, 3) corner normals, zero if none
    tri_inst: list = field(default_factory=list)      # each triangle's placement (-1: the top level)
    tri_uv: list = field(default_factory=list)        # (T, 3, 2) corner (u, v) of meshes, None where none
    prims: list = field(default_factory=list)
    placements: list = field(default_factory=list)    # each instance's or mesh's world-to-object transform
    nvert: int = 0

    def add_triangles(self, v, idx, mat, obj, normals=None, inst: int = -1, uv=None) -> None:
        self.vertices.append(np.asarray(v, np.float64))
        self.indices.append(np.asarray(idx, np.int64) + self.nvert)
        self.tri_mat.append(np.asarray(mat, np.int32))
        self.tri_obj.append(np.asarray(obj, np.int32))
        self.tri_normals.append(np.zeros((len(idx), 3, 3)) if normals is None else normals)
        self.tri_inst.append(np.full(len(idx), inst, np.int32))
        self.tri_uv.append(uv)
        self.nvert += len(v)

    def placement(self, chain: list) -> int:
        """A new placement: the world-to-object transform of ``chain`` (innermost first), as o_instance's
        r->rox->b, which setfunc puts before a pattern's own (func.c)."""
        inv, isca = np.eye(4), 1.0
        for xf in chain:                      # b = the outermost's inverse first, the innermost's last
            inv, isca = xf.inv @ inv, isca * xf.isca
        self.placements.append((inv, isca))
        return len(self.placements) - 1


def _add_instances(geo: Geometry, scene: Scene, table: MaterialTable, unsupported: set, xfs: list,
                   override: int | None, loader, cache: dict) -> None:
    """Instances and meshes of ``scene`` flattened into ``geo`` (not light
    sources: Radiance ignores them as sources).  ``override``: the material
    of an enclosing instance whose modifier is not void (instance.c: it
    replaces every material inside).  Each is a placement, in whose object
    coordinates its surfaces' patterns are evaluated."""
    from radparse.instance import resolve_instances
    for inst in resolve_instances(scene, loader):
        chain = [inst.xf] + xfs
        place = geo.placement(chain)
        mod = int(scene.omod[inst.index])
        ovr = override
        if ovr is None and mod != ot.OVOID:
            ovr = table.of_modifier(scene, mod)
        if inst.octree is not None:
            sub = inst.octree.scene
            if inst.path not in cache:
                t = triangulate(sub, warnings=False, dtype=np.float64)
                cache[inst.path] = (t, _prims(analytic(sub, warnings=False)))
            t, pr = cache[inst.path]
            mats = (np.full(len(t.obj), ovr, np.int32) if ovr is not None
                    else table.of_objects(sub, t.obj) if len(t.obj) else np.zeros(0, np.int32))
            v = t.vertices.astype(np.float64)
            for xf in chain:
                v = xf.points(v)
            idx = t.indices[:, ::-1] if sum(x.mirrored for x in chain) % 2 else t.indices
            geo.add_triangles(v, idx, mats, np.full(len(mats), -1), inst=place)
            if pr is not None:
                q = _transform_prims(pr, chain)
                q["inst"] = np.full(len(pr["obj"]), place, np.int32)
                q["mat"] = (np.full(len(pr["obj"]), ovr, np.int32) if ovr is not None
                            else table.of_objects(sub, pr["obj"]))
                q["obj"] = np.full(len(pr["obj"]), -1, np.int32)
                geo.prims.append(q)
            _add_instances(geo, sub, table, unsupported, chain, ovr, loader, cache)
        else:
            mesh = inst.mesh
            if ovr is not None:
                mats = np.full(len(mesh.triangles), ovr, np.int32)
            else:
                rows = np.array([table.of_modifier(mesh.materials, i) for i in range(len(mesh.materials))] or [0],
                                np.int32)
                mats = np.where(mesh.material >= 0, rows[np.maximum(mesh.material, 0)], -1).astype(np.int32)
            v = mesh.vertices
            for xf in chain:
                v = xf.points(v)
            flip = sum(x.mirrored for x in chain) % 2
            idx = mesh.triangles[:, ::-1] if flip else mesh.triangles
            corner = None
            if mesh.normals is not None:
                # o_mesh: a triangle whose three vertices have normals is
                # shaded with their interpolation (a normal perturbation)
                n = mesh.normals
                for xf in chain:
                    n = xf.vectors(n)
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
                smooth = mesh.has_normal[mesh.triangles].all(axis=1)
                corner = np.where(smooth[:, None, None], n[idx], 0.0)
            uv = None
            if mesh.uv is not None:           # o_mesh: (u, v) interpolated where all three corners have one
                has = mesh.has_uv[mesh.triangles].all(axis=1)
                uv = np.where(has[:, None, None], mesh.uv[idx], 0.0)
            geo.add_triangles(v, idx, mats, np.full(len(mats), -1), corner, inst=place, uv=uv)


def compile_scene(scene: Scene, device, cube_size: float | None = None, cwd: str | None = None,
                  dr: int = 0) -> CompiledScene:
    """The scene on ``device``: triangles, primitives, materials, sources, and the virtual sources
    of ``dr`` relays through mirrors (rpict's -dr; virtuals.py)."""
    from .patterns.table import PatternSet
    unsupported: set[str] = set()
    patterns = PatternSet(cwd=cwd)
    table = MaterialTable(unsupported, patterns)
    tris = triangulate(scene, dtype=np.float64)   # (float32 would lose millimetres 1e5 m out)
    ana = analytic(scene)
    prims = _prims(ana)
    dsrc = ana.get("source")
    surf_objs = [tris.polygons.astype(np.int64)]
    if prims is not None:
        surf_objs.append(prims["obj"].astype(np.int64))
    if dsrc is not None:
        surf_objs.append(dsrc["obj"].astype(np.int64))
    objs = np.unique(np.concatenate(surf_objs))
    mat = table.of_objects(scene, objs)
    obj_mat = np.full(len(scene), -1, np.int32)
    obj_mat[objs] = mat
    mat_of = {int(o): int(m) for o, m in zip(objs, mat) if m >= 0}
    notices: list[str] = []
    srcs = light_sources(scene, tris, ana, mat_of, table.rows, notices)
    vsrcs, relay_list = [], []
    if dr > 0 and len(srcs.kind):
        from .virtuals import relays
        relay_list = relays(scene, tris, mat_of, table.rows, notices)
    # everything in world space: top-level surfaces, then instances and meshes
    geo = Geometry()
    geo.add_triangles(tris.vertices, tris.indices, obj_mat[tris.obj], tris.obj)
    if prims is not None:
        prims["mat"] = obj_mat[prims["obj"]]
        prims["inst"] = np.full(len(prims["obj"]), -1, np.int32)
        geo.prims.append(prims)
    if np.any((scene.otype == ot.OBJ_INSTANCE) | (scene.otype == ot.OBJ_MESH)):
        from radparse.instance import InstanceLoader
        _add_instances(geo, scene, table, unsupported, [], None, InstanceLoader(cwd=cwd), {})
    vertices = np.concatenate(geo.vertices)
    indices = np.concatenate(geo.indices).astype(np.int32)
    tri_mat = np.concatenate(geo.tri_mat)
    tri_obj = np.concatenate(geo.tri_obj)
    tri_normals = np.concatenate(geo.tri_normals)
    has_smooth = bool(np.any(tri_normals))
    tri_inst = np.concatenate(geo.tri_inst)
    tri_uv = None                       # (T, 3, 2), only where some mesh has (u, v)
    if any(uv is not None for uv in geo.tri_uv):
        tri_uv = np.concatenate([np.zeros((len(m), 3, 2)) if uv is None else uv
                                 for m, uv in zip(geo.tri_mat, geo.tri_uv)])
    prims = ({k: np.concatenate([p[k] for p in geo.prims]) for k in geo.prims[0]} if geo.prims else None)
    table_rows = table.rows
    # the device frame (frame.py): about the scene's bulk where that lies far from the world's origin, and
    # triangles far larger than their distance from the bulk cut, so that float32 resolves them where rays meet
    if cube_size is None:
        from radparse.geometry import bounding_cube
        cube_size = float(bounding_cube(scene)[1])
    bulk = Bulk.of(np.concatenate([vertices] + ([prims["lo"], prims["hi"]] if prims is not None else [])),
                   cube_size)
    flat = ~np.any(tri_normals, axis=(1, 2))
    if tri_uv is not None:
        flat &= ~np.any(tri_uv, axis=(1, 2))
    per_tri = dict(mat=tri_mat, obj=tri_obj, normals=tri_normals, inst=tri_inst)
    if tri_uv is not None:
        per_tri["uv"] = tri_uv
    vertices, indices, per_tri = split_far_reaching(vertices, indices, per_tri, flat, bulk)
    indices = indices.astype(np.int32)
    tri_mat, tri_obj, tri_normals, tri_inst = per_tri["mat"], per_tri["obj"], per_tri["normals"], per_tri["inst"]
    tri_uv = per_tri.get("uv")
    origin = device_origin(bulk)
    vertices = vertices - origin
    for o in beyond_reach(vertices, indices, tri_obj):
        notices.append(f"{scene.describe(int(o))}: reaches beyond float32's range; "
                       "rays may miss it far from the scene")
    if prims is not None:
        prims = dict(prims, p0=prims["p0"] - origin, lo=prims["lo"] - origin, hi=prims["hi"] - origin)

    kinds = {k for k, _, _ in table_rows}
    features = set()
    if len(indices):
        features.add("mesh")
    if has_smooth:
        features.add("smooth_normals")
    if prims is not None:
        features |= {name for name, k in PRIM_KINDS.items() if np.any(prims["type"] == k)}
    if dsrc is not None:
        features.add("distant")
    features |= {name for name, k in _KIND.items() if k in kinds}
    if patterns.rows:
        from .patterns.table import generated_program
        key = generated_program(patterns.module_source())
        features |= {"patterns", f"pattern_module:{key}"}
        # where the patterns are needed, so that only those call sites are compiled
        chained = np.array([bool(c) for c in table.chains] + [False], bool)     # index -1: void
        own_funcs = np.array([k in ORIENTED or k in (MAT_BRTDF, MAT_WGMDF, *BSDFS, *PRISMS) or k in BRDF_FUNCS
                              for k, _, _ in table_rows] + [False], bool)
        for row, aux in table.wgmd.items():     # WGMDfunc's components' chains count as its own
            chained[row] |= chained[list(aux)].any()
        for _ in range(len(table.alt2)):        # a mixture of materials shades its sides' rows: theirs count
            for mix, back in table.alt2.items():
                fore = table.alt[mix]
                chained[mix] |= chained[fore] | chained[back]
                own_funcs[mix] |= own_funcs[fore] | own_funcs[back]

        def uses(rows) -> bool:
            rows = np.asarray(rows, np.int64).reshape(-1)
            return bool(len(rows) and chained[rows].any())
        if uses(tri_mat) or (prims is not None and uses(prims["mat"])):
            features.add("pattern_surfaces")
        inside = np.r_[tri_mat[tri_inst >= 0], prims["mat"][prims["inst"] >= 0] if prims is not None else []]
        if uses(inside) or own_funcs[np.asarray(inside, np.int64)].any():
            features.add("pattern_instances")     # patterns in an instance's or mesh's coordinates
            if tri_uv is not None:
                features.add("mesh_uv")           # and meshes' local coordinates (Lu, Lv)
        if dsrc is not None and uses(obj_mat[dsrc["obj"]]):
            features.add("pattern_distant")
        if uses(srcs.mat):
            features.add("pattern_sources")
        if any(c and k in (MAT_GLASS, MAT_TRANS, MAT_DIELECTRIC, MAT_INTERFACE, MAT_BRTDF, MAT_WGMDF, MAT_ABSDF)
               for (k, _, _), c in zip(table_rows, table.chains)):
            features.add("pattern_transmit")      # what shadow rays keep through them
        textured = {k for i, (k, _, _) in enumerate(table_rows) if any(patterns.rows[r]["texture"]
                                                                         for r in table.chains[i])}
        if textured:
            features.add("textures")
        if MAT_GLASS in textured:
            features.add("glass_textures")        # which change what shadow rays keep through glass
        if any(r["mix"] for r in patterns.rows):
            features.add("pattern_mix")
        if patterns.texts is not None:
            features.add("pattern_text")          # brighttext, colortext, mixtext
        kind_name = {v: n for n, v in _KIND.items()}
        for k in sorted(textured - {MAT_PLASTIC, MAT_METAL, MAT_TRANS, *ORIENTED, MAT_BRTDF, *BRDF_FUNCS, MAT_GLASS,
                                    MAT_MIRROR, MAT_DIELECTRIC, MAT_INTERFACE, MAT_WGMDF}):
            notices.append(f"textures on {kind_name[k]} are ignored (they perturb plastic, metal, trans, "
                           "their anisotropic types, ashik2, BRTDfunc, plasfunc and its kin, WGMDfunc, glass, "
                           "mirror, dielectric and interface here)")
    if table.proxies:
        features.add("bsdf_proxy")                # BSDFs with a thickness (m_bsdf's proxies)
    from radparse.bsdf_tree import Tree
    if any(isinstance(getattr(sd, side), Tree) for sd in table.bsdf_files for side in ("rf", "rb", "tf", "tb")):
        features.add("bsdf_tree")                 # tensor-tree BSDF files (materials/bsdf_tree.py)
    if table.dirrow:
        features.add("dirfunc")                   # directional functions of the light source (m_brdf.c dirbrdf)
    if len(srcs.kind):
        features.add("sources")
        if np.any(srcs.kind == SRC_CYL):
            features.add("cylinder_source")

    g = SceneGPU()
    keep = []
    bvh_seconds = 0.0
    f3 = lambda a: _arr(np.asarray(a, np.float32).reshape(-1, 3), wp.vec3, device)  # noqa: E731
    f1 = lambda a: _arr(np.asarray(a, np.float32).reshape(-1), float, device)  # noqa: E731
    i1 = lambda a: _arr(np.asarray(a, np.int32).reshape(-1), wp.int32, device)  # noqa: E731
    if len(indices):
        points = f3(vertices)
        idx = i1(indices)
        t_bvh = time.perf_counter()
        mesh = wp.Mesh(points=points, indices=idx, bvh_constructor="sah")
        wp.synchronize_device(device)
        bvh_seconds += time.perf_counter() - t_bvh
        keep += [points, idx, mesh]
        g.mesh = mesh.id
    else:
        g.mesh = wp.uint64(0)
    g.tri_obj = i1(tri_obj)
    g.tri_mat = i1(tri_mat)
    tn = tri_normals if has_smooth else np.zeros((0, 3, 3))
    g.tri_n0 = f3(tn[:, 0])
    g.tri_n1 = f3(tn[:, 1])
    g.tri_n2 = f3(tn[:, 2])
    if prims is not None:
        lo, hi = f3(prims["lo"]), f3(prims["hi"])
        t_bvh = time.perf_counter()
        bvh = wp.Bvh(lo, hi)
        wp.synchronize_device(device)
        bvh_seconds += time.perf_counter() - t_bvh
        keep += [lo, hi, bvh]
        g.prim_bvh = bvh.id
    else:
        g.prim_bvh = wp.uint64(0)
        prims = {k: np.zeros((0, 3) if k in ("p0", "axis") else 0) for k in
                 ("type", "obj", "mat", "p0", "axis", "al", "r0", "r1", "inst")}
    g.prim_type = i1(prims["type"])
    g.prim_obj = i1(prims["obj"])
    g.prim_mat = i1(prims["mat"])
    g.prim_p0 = f3(prims["p0"])
    g.prim_axis = f3(prims["axis"])
    g.prim_al = f1(prims["al"])
    g.prim_r0 = f1(prims["r0"])
    g.prim_r1 = f1(prims["r1"])
    _placement_arrays(g, geo.placements, tri_inst, prims["inst"], tri_uv, "pattern_instances" in features,
                      "mesh_uv" in features, origin, f1, i1, device)
    if dsrc is not None:
        g.dsrc_dir = f3(dsrc["direction"])
        g.dsrc_ss2 = f1(dsrc["ss2"])
        g.dsrc_obj = i1(dsrc["obj"])
        g.dsrc_mat = i1(obj_mat[dsrc["obj"]])
        g.ndsrc = len(dsrc["obj"])
    else:
        g.dsrc_dir, g.dsrc_ss2, g.dsrc_obj = f3(np.zeros((0, 3))), f1(np.zeros(0)), i1(np.zeros(0))
        g.dsrc_mat = i1(np.zeros(0))
        g.ndsrc = 0
    nm = max(len(table_rows), 1)
    kind = np.zeros(nm, np.int32)
    color = np.zeros((nm, 3), np.float32)
    spec = np.zeros(nm, np.float32)
    rough = np.zeros(nm, np.float32)
    maxrad = np.zeros(nm, np.float32)
    spot = np.zeros((nm, 4), np.float32)
    ttrans = np.zeros(nm, np.float32)
    ttspec = np.zeros(nm, np.float32)
    flen = np.zeros(nm, np.float32)
    color2 = np.zeros((nm, 3), np.float32)
    vrough = np.zeros(nm, np.float32)
    funcrow = np.full(nm, -1, np.int32)
    dirrow = np.full(nm, -1, np.int32)
    for i, r in table.dirrow.items():
        dirrow[i] = r
    color3 = np.zeros((nm, 3), np.float32)
    for i, (k, reals, mobj) in enumerate(table_rows):
        kind[i] = k
        if k == MAT_CLIP:
            continue                            # antimatter: no reals (its arrays are made below)
        if k == MAT_MIX:                        # a mixture of materials: its coefficient's pattern row
            funcrow[i] = table.funcrow[i]
            continue
        if k in PRISMS:                         # m_direct: its expressions' rows, nothing else
            funcrow[i] = table.funcrow[i]
            continue
        if k in BSDFS:                          # m_bsdf: the added diffuse reflectances (front, back), transmittance
            r9 = np.zeros(9)
            r9[:len(reals)] = reals
            color[i], color2[i], color3[i] = r9[:3], r9[3:6], r9[6:9]
            funcrow[i] = table.funcrow[i]
            ttrans[i] = float(i in table.proxies)      # a proxy: -i and shadow rays pass it
            continue
        if k == MAT_MIST:                       # m_mist: its extinction (0 without; its albedo and eccentricity
            if len(reals) > 2:                  # in mist_albedo, mist_gecc)
                color[i] = reals[:3]
            continue
        color[i] = reals[:3]
        if k in (MAT_PLASTIC, MAT_METAL, MAT_TRANS):
            spec[i], rough[i] = reals[3], reals[4]
        if k == MAT_TRANS:
            ttrans[i], ttspec[i] = reals[5], reals[6]
        if k in ANISOTROPIC:                    # aniso.c: rspec, u-rough, v-rough (trans2: trans, tspec)
            spec[i], rough[i], vrough[i] = reals[3], reals[4], reals[5]
            funcrow[i] = table.funcrow[i]
        if k == MAT_TRANS2:
            ttrans[i], ttspec[i] = reals[6], reals[7]
        if k == MAT_ASHIK2:                     # ashikhmin.c: diffuse colour, specular colour, u and v powers
            color2[i], rough[i], vrough[i] = reals[3:6], reals[6], reals[7]
            funcrow[i] = table.funcrow[i]
        if k == MAT_BRTDF:                      # m_brdf: front and back diffuse reflectance, diffuse transmittance
            color2[i], color3[i] = reals[3:6], reals[6:9]
            ttrans[i] = float(i in table.istransp)
            funcrow[i] = table.funcrow[i]
        if k == MAT_WGMDF:                      # m_wgmdf: diffuse front, back, transmitted; its components' rows
            color2[i], color3[i] = reals[3:6], reals[6:9]
            ttrans[i] = float(i in table.istransp)
            funcrow[i] = table.funcrow.get(i, -1)      # (-1 for its components' rows, which only hold chains)
        if k in BRDF_FUNCS:                     # m_brdf2: specularity (transfunc: transmissivity, its specular
            spec[i] = reals[3]                  # fraction)
            if k == MAT_TFUNC:
                ttrans[i], ttspec[i] = reals[4], reals[5]
        if k == MAT_GLASS:                      # spec holds glass's index of refraction
            spec[i] = reals[3] if len(reals) == 4 else 1.52
        if k == MAT_DIELECTRIC:                 # and dielectric's (with the Hartmann constant)
            spec[i] = reals[3] + reals[4] / 500.0
        if k == MAT_INTERFACE:                  # and interface's ratio n1 / n2, the outside's colour
            spec[i] = reals[3] / reals[7]
            color2[i] = reals[4:7]
        if k == MAT_GLOW:
            maxrad[i] = reals[3]
        if k == MAT_SPOT:                       # srcsupp.c makespot
            if reals[3] <= FTINY:
                raise RadError("spotlight: zero angle", None)
            aim = np.asarray(reals[4:7], np.float64)
            fl = float(np.linalg.norm(aim))
            if fl == 0.0:
                raise RadError("spotlight: zero focus vector", None)
            spot[i, :3] = aim / fl
            spot[i, 3] = 2.0 * math.pi * (1.0 - math.cos(math.pi / 180.0 / 2.0 * reals[3]))
            flen[i] = fl
    g.mat_kind = i1(kind)
    g.mat_color = f3(color)
    g.mat_spec = f1(spec)
    g.mat_rough = f1(rough)
    g.mat_maxrad = f1(maxrad)
    g.mat_spot = _arr(spot, wp.vec4, device)
    g.mat_flen = f1(flen)
    g.mat_trans = f1(ttrans)
    g.mat_tspec = f1(ttspec)
    g.mat_color2 = f3(color2)
    g.mat_vrough = f1(vrough)
    g.mat_funcrow = i1(funcrow)
    g.mat_dirrow = i1(dirrow)
    g.mat_color3 = f3(color3)
    wgmd = np.full((nm, 3), -1, np.int32)
    for i, aux in table.wgmd.items():
        wgmd[i] = aux
    g.mat_wgmd = _arr(wgmd, wp.vec3i, device)
    from .materials.bsdf import bsdf_tables
    mat_bsdf = np.full(nm, -1, np.int32)
    for i, f in table.bsdf_of.items():
        mat_bsdf[i] = f
    g.mat_bsdf = i1(mat_bsdf)
    g.bsdf = bsdf_tables(table.bsdf_files, device)
    g.mat_warned = wp.zeros(nm + 1, dtype=wp.int32, device=device)
    _pattern_arrays(g, table, patterns, nm, f1, i1, device, origin)
    if relay_list:
        # the virtual sources: after the patterns are on the device, whose prisms' expressions say where theirs are
        from .virtuals import virtual_sources
        aims = np.zeros((len(srcs.kind), 3))
        for i, m in enumerate(srcs.mat):
            k, reals, _ = table.rows[m]
            if k == MAT_SPOT and np.linalg.norm(reals[4:7]) > 0:
                aims[i] = np.asarray(reals[4:7], np.float64) / np.linalg.norm(reals[4:7])
        project = None
        if any(r.kind in PRISMS for r in relay_list):
            from .materials.prism import prism_projector
            project = prism_projector(g, tris, features, origin, device)
        vsrcs = virtual_sources(srcs, relay_list, dr, SRC_DISTANT, {SRC_FLAT}, aims, project)
        if vsrcs:
            features.add("virtual_sources")
    alt = np.full(nm, -1, np.int32)
    for r, a in table.alt.items():
        alt[r] = a
    g.mat_alt = i1(alt)
    alt2 = np.full(nm, -1, np.int32)
    for r, a in table.alt2.items():
        alt2[r] = a
    g.mat_alt2 = i1(alt2)
    # antimatter (m_clip.c): a bit for each clipped material row, and each antimatter row's bits
    clipbit = np.zeros(nm, np.int32)
    clipmask = np.zeros(nm, np.int32)
    clipped = sorted({r for rows in table.clips.values() for r in rows})
    if len(clipped) > MAXCLIP:
        raise RadError(f"antimatter clips {len(clipped)} materials: at most {MAXCLIP} are supported", None)
    for k, r in enumerate(clipped):
        clipbit[r] = 1 << k
    for a, rows in table.clips.items():
        clipmask[a] = int(np.bitwise_or.reduce(clipbit[rows])) if rows else 0
    g.mat_clip = i1(clipbit)
    g.mat_clipmask = i1(clipmask)
    # the real sources, then the virtual ones (each a reflected copy of the source it relays to)
    nreal = len(srcs.kind)
    root = [v.of for v in vsrcs]
    for k in range(len(root)):
        while root[k] >= nreal:
            root[k] = vsrcs[root[k] - nreal].of
    kinds = np.r_[srcs.kind, [v.kind for v in vsrcs]].astype(np.int32)
    ns = len(kinds)
    sloc = np.concatenate([srcs.sloc.reshape(-1, 3), np.array([v.sloc for v in vsrcs]).reshape(-1, 3)])
    ss = np.concatenate([srcs.ss.reshape(-1, 3, 3), np.array([v.ss for v in vsrcs]).reshape(-1, 3, 3)])
    pick = lambda a: np.r_[a, np.asarray(a)[root]] if vsrcs else a      # noqa: E731 - the root's value
    g.nsrc = ns
    g.src_kind = i1(kinds)
    g.src_obj = i1(np.r_[srcs.obj, [relay_list[v.relay].obj for v in vsrcs]])
    g.src_loc = f3(np.where((kinds == SRC_DISTANT)[:, None], sloc, sloc - origin) if ns else sloc)
    g.src_norm = f3(np.concatenate([srcs.snorm.reshape(-1, 3), np.array([v.snorm for v in vsrcs]).reshape(-1, 3)]))
    g.src_su = f3(ss[:, 0])
    g.src_sv = f3(ss[:, 1])
    g.src_sw = f3(ss[:, 2])
    g.src_ss2 = f1(pick(srcs.ss2))
    g.src_rad = f1(pick(srcs.srad))
    g.src_color = f3(pick(srcs.color).reshape(-1, 3))
    g.src_maxrad = f1(pick(srcs.maxrad))
    g.src_circ = i1(pick(srcs.circ))
    g.src_mat = i1(pick(srcs.mat))
    # a virtual source's relay: the source it relays to, the mirror's material row (its colour), and a
    # spotlight's aim, reflected (real sources: -1, -1, their own material's aim)
    g.src_next = i1(np.r_[np.full(nreal, -1), [v.of for v in vsrcs]])
    g.src_relay_mat = i1(np.r_[np.full(nreal, -1), [relay_list[v.relay].mat for v in vsrcs]])
    g.src_pn = i1(np.r_[np.full(nreal, 0), [v.pn for v in vsrcs]])     # which of a prism2's redirections
    aim = np.concatenate([spot[srcs.mat, :3].reshape(-1, 3) if nreal else np.zeros((0, 3)),
                          np.array([v.spot_aim for v in vsrcs]).reshape(-1, 3)])
    g.src_aim = f3(aim)
    g.mat_slights, g.mist_src = (i1(a) for a in _mist_sources(scene, table, srcs, nm, notices, vsrcs, relay_list))
    # the mists that set an albedo, numbered for a ray's medium state (medium.py: at most MAXMIST)
    setting = sorted(r for r in table.mists if len(table.rows[r][1]) > 5)
    if len(setting) > MAXMIST:
        raise RadError(f"more than {MAXMIST} mist materials set an albedo: not supported", None)
    mat_mist = np.full(nm, -1, np.int32)
    mat_mist[setting] = np.arange(len(setting))
    g.mat_mist = i1(mat_mist)
    g.mist_albedo = f3(np.asarray([table.rows[r][1][3:6] for r in setting] or [[0.0, 0.0, 0.0]]))
    g.mist_gecc = f1(np.asarray([table.rows[r][1][6] if len(table.rows[r][1]) > 6 else -1.0 for r in setting]
                                or [-1.0]))
    g.eps, g.eps_max = ray_offsets(cube_size, bulk)
    notices += sorted(table.notes)
    vgeo = None
    if vsrcs:
        vgeo = Sources(kinds[nreal:], np.array([relay_list[v.relay].obj for v in vsrcs], np.int32), sloc[nreal:],
                       np.array([v.snorm for v in vsrcs]), ss[nreal:], np.asarray(srcs.ss2)[root],
                       np.asarray(srcs.srad)[root], np.asarray(srcs.color)[root], np.asarray(srcs.maxrad)[root],
                       np.asarray(srcs.circ)[root], np.asarray(srcs.mat)[root])
    return CompiledScene(gpu=g, features=frozenset(features), keep=keep, ntriangles=len(indices),
                         unsupported=unsupported, cube_size=float(cube_size), sources=srcs, virtual_sources=vgeo,
                         material_kinds=[r[0] for r in table_rows], notices=notices,
                         modifier_names=list(table.modnames), material_names=list(table.described),
                         origin=origin,
                         bvh_seconds=bvh_seconds, recursions_cut=patterns.recursions_cut())


def _constant_zero(expr: str) -> bool:
    """m_wgmdf.c set_scomp's test of a specular coefficient: a number no more than FTINY."""
    try:
        return float(expr) <= FTINY
    except ValueError:
        return False


def _placement_arrays(g: SceneGPU, placements: list, tri_inst, prim_inst, tri_uv, needed: bool, uv: bool,
                      origin, f1, i1, device) -> None:
    """Each surface's placement and each placement's world-to-object transform as M p + t from the device
    frame, with its scale (only where patterns inside instances need them, else empty), and meshes' corner
    (u, v) where their patterns read Lu and Lv."""
    n = len(placements) if needed else 0
    g.tri_inst = i1(tri_inst if needed else np.zeros(0))
    g.prim_inst = i1(prim_inst if needed else np.zeros(0))
    g.inst_m = _arr(np.array([b[:3, :3].T for b, _ in placements[:n]], np.float32).reshape(-1, 3, 3), wp.mat33,
                    device)
    g.inst_t = _arr(np.array([origin @ b[:3, :3] + b[3, :3] for b, _ in placements[:n]],
                             np.float32).reshape(-1, 3), wp.vec3, device)
    g.inst_sca = f1(np.array([sca for _, sca in placements[:n]]))
    corners = tri_uv if uv and tri_uv is not None else np.zeros((0, 3, 2))
    for c in range(3):
        setattr(g, f"tri_uv{c}", _arr(np.asarray(corners[:, c], np.float32).reshape(-1, 2), wp.vec2, device))


def _pattern_arrays(g: SceneGPU, table: MaterialTable, patterns, nm: int, f1, i1, device, origin) -> None:
    """The pattern rows and each material row's chain of them, on the device (a point of the device frame
    p maps to function space as M p + t, t including the frame's origin)."""
    start = np.zeros(nm, np.int32)
    count = np.zeros(nm, np.int32)
    chain: list[int] = []
    for i, c in enumerate(table.chains):
        start[i], count[i] = len(chain), len(c)
        chain += c
    rows = patterns.rows
    g.mat_pat_start, g.mat_pat_count, g.pat_chain = i1(start), i1(count), i1(np.array(chain, np.int32))
    g.pat_prog = i1(np.array([r["prog"] for r in rows], np.int32))
    nargs = np.array([len(r["reals"]) for r in rows], np.int32)
    g.pat_nargs = i1(nargs)
    g.pat_arg0 = i1(np.concatenate([[0], np.cumsum(nargs)[:-1]]).astype(np.int32) if len(rows) else nargs)
    g.pat_args = f1(np.concatenate([r["reals"] for r in rows]) if len(rows) else np.zeros(0))
    m = np.array([np.asarray(r["xfm"])[:3, :3].T for r in rows], np.float32).reshape(-1, 3, 3)
    g.pat_m = _arr(m, wp.mat33, device)
    g.pat_t0 = _arr(np.array([np.asarray(r["xfm"])[3, :3] for r in rows], np.float32).reshape(-1, 3), wp.vec3,
                    device)                  # without the device frame's origin, after a placement's transform
    g.pat_t = _arr(np.array([np.asarray(r["xfm"])[3, :3] + origin @ np.asarray(r["xfm"])[:3, :3] for r in rows],
                            np.float32).reshape(-1, 3), wp.vec3, device)
    g.pat_sca = f1(np.array([r["sca"] for r in rows]))
    g.pat_data = _arr(np.array([r["data"] for r in rows], np.int32).reshape(-1, 3), wp.vec3i, device)
    g.pat_texture = i1(np.array([2 if r["mix"] else int(r["texture"]) for r in rows], np.int32))
    g.pat_nfore = i1(np.array([r["mixlen"][0] for r in rows], np.int32))
    g.pat_nback = i1(np.array([r["mixlen"][1] for r in rows], np.int32))
    fm = np.array([np.asarray(r["fxfm"])[:3, :3].T / r["fsca"] for r in rows], np.float32).reshape(-1, 3, 3)
    g.pat_fm = _arr(fm, wp.mat33, device)
    g.pdat = _data_tables(patterns.data, f1, i1)
    g.pat_text = i1(np.array([r.get("text", -1) for r in rows], np.int32))
    g.text = (patterns.texts or TextSet()).tables(device)


def _data_tables(arrays, f1, i1) -> PatData:
    """radparse.data arrays as one PatData."""
    d = PatData()
    nd, dim0, val0, org, siz, ne, p0, pts, vals = [], [], [], [], [], [], [], [], []
    nval = npts = 0
    for a in arrays:
        nd.append(a.nd)
        dim0.append(len(org))
        val0.append(nval)
        nval += len(a.values)
        vals.append(a.values)
        for dim in a.dims:
            org.append(dim.org)
            siz.append(dim.siz)
            ne.append(dim.ne)
            if dim.points is None:
                p0.append(-1)
            else:
                p0.append(npts)
                npts += len(dim.points)
                pts.append(dim.points)
    d.nd, d.dim0, d.val0 = i1(np.array(nd, np.int32)), i1(np.array(dim0, np.int32)), i1(np.array(val0, np.int32))
    d.dim_org, d.dim_siz = f1(np.array(org)), f1(np.array(siz))
    d.dim_ne, d.dim_p0 = i1(np.array(ne, np.int32)), i1(np.array(p0, np.int32))
    d.pts = f1(np.concatenate(pts) if pts else np.zeros(0))
    d.values = f1(np.concatenate(vals) if vals else np.zeros(0))
    d.overflow = i1(np.zeros(1, np.int32))
    return d
