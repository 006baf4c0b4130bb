"""The objects of a Radiance scene, in Radiance's order, as struct-of-arrays.

Object ``i`` of a :class:`Scene` is the ``i``-th primitive read, counting
every primitive as Radiance's ``newobject`` does (modifiers, aliases and the
output of ``!`` commands included), so octree sets and modifier indices refer
to the same numbers as in Radiance.

Columns (all of length ``len(scene)``):

``otype``   int16, index into :data:`radparse.otypes.OTYPES`
``omod``    int32, object index of the modifier, ``OVOID`` (-1) for void
``names``   list of str
``sargs``   list of tuples of str (string arguments)
``fstart``  int64, length n+1: the real arguments of object i are
            ``fargs[fstart[i]:fstart[i+1]]``
``fargs``   float64, all real arguments back to back
``where``   per-object provenance ("file:line"), computed on demand

Integer arguments are always 0 in Radiance 6 (IARGS is not defined).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bisect import bisect_left

from .otypes import MAT_CLIP, MAT_ILLUM, MAT_MIRROR, MIX_TYPES, MOD_ALIAS, OTYPES, OVOID

FTINY = 1e-6  # Radiance's FTINY for RREAL = double (common/rtmath.h)

_EMPTY: tuple[str, ...] = ()


@dataclass
class Source:
    """Where objects came from: a file name (or ``!command``) and its bytes,
    kept so that error messages can name a line."""

    name: str
    data: bytes | None = None

    def line(self, offset: int) -> int:
        """Line of the first non-blank byte at or after ``offset``."""
        if self.data is None or offset < 0:
            return 0
        n = len(self.data)
        while offset < n and self.data[offset] in b" \t\n\r\f\v":
            offset += 1
        return self.data.count(b"\n", 0, offset) + 1

    def where(self, offset: int) -> str:
        if self.data is None:
            return self.name if offset < 0 else f"{self.name}:byte {offset}"
        return f"{self.name}:{self.line(offset)}"


class Scene:
    """A growing list of Radiance objects; see the module docstring."""

    def __init__(self) -> None:
        self._otype: list[np.ndarray] = []
        self._omod: list[np.ndarray] = []
        self._fcount: list[np.ndarray] = []
        self._fargs: list[np.ndarray] = []
        self._src: list[np.ndarray] = []
        self._pos: list[np.ndarray] = []
        self.names: list[str] = []
        self.sargs: list[tuple[str, ...]] = []
        self.sources: list[Source] = []
        self.modtab: dict[str, int] = {}   # modifier() : name -> most recent definition
        # every modifier's record, index -> (otype, omod, sargs, reals), and the
        # definitions of each name in order, for eqobjects and lastmod
        self.modrec: dict[int, tuple] = {}
        self.moddefs: dict[str, list[int]] = {}
        self._n = 0
        self._cache: dict | None = None

    # ---- building ---------------------------------------------------------
    def add_source(self, source: Source) -> int:
        self.sources.append(source)
        return len(self.sources) - 1

    def extend(self, otype, omod, names, sargs, fcount, fargs, src: int, pos) -> None:
        """Append a block of objects.  ``otype``, ``omod``, ``fcount`` and
        ``pos`` (byte offsets in source ``src``) are array-likes of equal
        length; ``fargs`` holds their real arguments back to back."""
        k = len(names)
        if k == 0:
            return
        self._otype.append(np.asarray(otype, dtype=np.int16))
        self._omod.append(np.asarray(omod, dtype=np.int32))
        self._fcount.append(np.asarray(fcount, dtype=np.int64))
        self._fargs.append(np.asarray(fargs, dtype=np.float64))
        self._src.append(np.full(k, src, dtype=np.int32))
        self._pos.append(np.asarray(pos, dtype=np.int64))
        self.names.extend(names)
        self.sargs.extend(sargs)
        self._n += k
        self._cache = None

    def __len__(self) -> int:
        return self._n

    # ---- columns ----------------------------------------------------------
    def _columns(self) -> dict:
        if self._cache is None:
            def cat(parts, dtype):
                if not parts:
                    return np.zeros(0, dtype=dtype)
                if len(parts) > 1:   # consolidate, so later calls are cheap
                    parts[:] = [np.concatenate(parts)]
                return parts[0]
            fcount = cat(self._fcount, np.int64)
            fstart = np.zeros(self._n + 1, dtype=np.int64)
            np.cumsum(fcount, out=fstart[1:])
            self._cache = dict(otype=cat(self._otype, np.int16), omod=cat(self._omod, np.int32),
                               fstart=fstart, fargs=cat(self._fargs, np.float64),
                               src=cat(self._src, np.int32), pos=cat(self._pos, np.int64))
        return self._cache

    @property
    def otype(self) -> np.ndarray:
        return self._columns()["otype"]

    @property
    def omod(self) -> np.ndarray:
        return self._columns()["omod"]

    @property
    def fstart(self) -> np.ndarray:
        return self._columns()["fstart"]

    @property
    def fargs(self) -> np.ndarray:
        return self._columns()["fargs"]

    def reals(self, i: int) -> np.ndarray:
        c = self._columns()
        return c["fargs"][c["fstart"][i]:c["fstart"][i + 1]]

    def type_name(self, i: int) -> str:
        return OTYPES[int(self.otype[i])]

    def where(self, i: int) -> str:
        """``file:line`` of object ``i`` for messages."""
        c = self._columns()
        return self.sources[int(c["src"][i])].where(int(c["pos"][i]))

    def describe(self, i: int) -> str:
        """``type "name"`` as Radiance's objerror names an object."""
        return f'{self.type_name(i)} "{self.names[i]}"'

    def modifier(self, name: str) -> int:
        """Index of the most recent modifier definition called ``name``, or OVOID."""
        return self.modtab.get(name, OVOID)

    def lastmod(self, obj: int, name: str) -> int:
        """Radiance's lastmod: the modifier ``name`` defined last before ``obj``."""
        i = self.modifier(name)
        if obj == OVOID or i < obj:
            return i
        defs = self.moddefs.get(name, [])
        k = bisect_left(defs, obj)
        return defs[k - 1] if k else OVOID

    def insert_modifier(self, obj: int, name: str, otype: int, omod: int,
                        sargs: tuple, reals: np.ndarray) -> None:
        """insertobject (common/modobject.c) for a modifier: index it by name
        unless it equals the definition already indexed (eqobjects)."""
        self.modrec[obj] = (otype, omod, sargs, reals)
        self.moddefs.setdefault(name, []).append(obj)
        old = self.modtab.get(name, OVOID)
        if old != OVOID and self.eqobjects(obj, old):
            return
        self.modtab[name] = obj

    def eqobjects(self, a: int, b: int) -> bool:
        """Are two modifiers (and their modifier chains) equal? (modobject.c)"""
        while a != b:
            if a == OVOID or b == OVOID:
                return False
            ta, ma, sa, ra = self.modrec[a]
            tb, mb, sb, rb = self.modrec[b]
            if ta != tb or len(sa) != len(sb) or len(ra) != len(rb):
                return False
            if len(ra):
                d = np.where(rb != 0, ra / np.where(rb != 0, rb, 1) - 1, ra)
                if np.any(np.abs(d) > FTINY):
                    return False
            n = 0
            if ta in (MOD_ALIAS, MAT_ILLUM, MAT_MIRROR):
                n = int(len(sa) > 0)
            elif ta in MIX_TYPES:
                n = 2 * int(len(sa) >= 2)
            elif ta == MAT_CLIP:
                n = len(sa)
            if sa[n:] != sb[n:]:
                return False
            for k in range(n):
                if not self.eqobjects(self.lastmod(a, sa[k]), self.lastmod(b, sb[k])):
                    return False
            a, b = ma, mb
        return True

    def counts(self) -> dict[str, int]:
        """Number of objects of each type present, in otypes order."""
        n = np.bincount(self.otype, minlength=len(OTYPES)) if self._n else np.zeros(len(OTYPES), int)
        return {OTYPES[t]: int(n[t]) for t in range(len(OTYPES)) if n[t]}

    def record(self, i: int) -> tuple:
        """(modifier name, type, name, sargs, reals) of object ``i``."""
        m = int(self.omod[i])
        return (self.names[m] if m >= 0 else "void", self.type_name(i), self.names[i],
                self.sargs[i], tuple(self.reals(i).tolist()))
