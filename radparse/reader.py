"""Reading Radiance scene descriptions, as ``common/readobj.c`` does.

``read_scene(inputs)`` reads scene files, ``!command`` lines and ``-``
(standard input) into a :class:`~radparse.scene.Scene`, numbering every
primitive in reading order (``newobject``) and binding each modifier name to
its most recent definition (``modifier``/``insertobject``).

The grammar is Radiance's::

    modifier type identifier  nS s1..sn  nI(=0)  nR r1..rn
    modifier alias identifier reference
    # comment to end of line      (only where an object may start)
    !command                      (its output read recursively)

Words follow ``fgetword``: whitespace separated, or quoted with ``"``/``'``.
Counts must pass ``isint`` and reals ``isflt`` (``common/words.c``).

Speed: most objects in big models have no string arguments and no quotes,
so one regular expression reads their head and a second skips their reals;
the reals of a whole file are then converted by numpy in one call.  Any
object the fast path cannot take is read word by word (``_slow_object``),
with identical results.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import warnings
from array import array

import numpy as np

from .errors import RadError, RadSystemError, warn
from .otypes import MOD_ALIAS, OTYPES, OVOID, TYPE_INDEX, ismodifier
from .plainrun import PARALLEL_MIN, RUN_BYTES, PlainRun, parse_parallel, parse_plain
from .scene import Scene, Source

VOIDID = "void"
ALIASMOD = "inherit"
OALIAS = -2

_WS = re.compile(rb"\s*")
# fgetword: a word quoted with " or ' runs to the matching quote (or EOF),
# otherwise it runs to the next white space.
_WORD = re.compile(rb"""\s*(?:"([^"]*)"?|'([^']*)'?|(\S+))""")
# The head of an object with no string arguments and no quotes:
#   modifier type identifier 0 0 nR
_FAST_HEAD = re.compile(rb"""([^\s"'][^\s]*)\s+([A-Za-z0-9]+)\s+([^\s"']\S*)\s+0\s+0\s+(\d+)(?!\S)""")
_INT = re.compile(rb"[+-]?\d+\Z")                       # isint
_FLT = rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"   # isflt
_FLT_WORD = re.compile(_FLT + rb"\Z")
_BAD_CHAR = re.compile(rb"[^0-9eE+\-.\s]")
_reals_skip: dict[int, re.Pattern] = {}
_TYPE_BYTES = {name.encode(): i for name, i in TYPE_INDEX.items()}
_MOD_TYPES = np.array([ismodifier(t) for t in range(len(OTYPES))])
_IS_MODIFIER = [ismodifier(t) for t in range(len(OTYPES))]


def _skip_words(n: int) -> re.Pattern:
    """A pattern matching ``n`` unquoted white-space separated words."""
    pat = _reals_skip.get(n)
    if pat is None:
        pat = re.compile(rb"(?:\s+[^\s\"']\S*){%d}(?!\S)" % n)
        if len(_reals_skip) < 4096:
            _reals_skip[n] = pat
    return pat


def _decode(b: bytes) -> str:
    return b.decode("utf-8", "surrogateescape")


_CHUNK = 1 << 16   # fast-path objects whose reals are converted together


class _Block:
    """Objects read from one input, not yet handed to the Scene.

    Compact columns (array.array) keep a million-object file small; the
    reals of fast-path objects are converted by numpy every _CHUNK objects."""

    __slots__ = ("otype", "omod", "names", "sargs", "fcount", "pos", "span_a", "span_b",
                 "fast", "nfast", "fixed", "nreal")

    def __init__(self) -> None:
        self.otype = array("h")
        self.omod = array("i")
        self.fcount = array("q")
        self.pos = array("q")
        self.names: list[bytes] = []
        self.sargs: list[tuple[str, ...]] = []
        self.span_a = array("q")                   # byte spans of fast-path reals
        self.span_b = array("q")
        self.fast: list[np.ndarray] = []           # converted fast-path reals
        self.nfast = 0                             # how many reals the spans hold
        self.fixed: dict[int, np.ndarray] = {}     # object (in block) -> reals read word by word
        self.nreal = 0

    def convert(self, data: bytes, source: Source) -> None:
        """Convert the pending spans' reals (see _bulk_reals)."""
        if not self.span_a:
            return
        spans = list(zip(self.span_a, self.span_b))
        vals = _bulk_reals(data, spans)
        if vals is None or len(vals) != self.nfast:
            _find_bad_real(data, spans, source)
        self.fast.append(vals)
        self.span_a = array("q")
        self.span_b = array("q")
        self.nfast = 0


class SceneReader:
    """Reads inputs into one Scene; keeps the modifier table between inputs."""

    def __init__(self, scene: Scene | None = None, cwd: str | None = None):
        self.scene = scene if scene is not None else Scene()
        self.cwd = cwd
        self._modcache: dict[bytes, int] = {}   # modifier word -> index, until the table changes

    # ---- inputs -----------------------------------------------------------
    def read(self, inpspec: str, where: str | None = None) -> None:
        """Read one input: a file name, ``!command`` or ``-`` (readobj)."""
        if inpspec == "-":
            data = sys.stdin.buffer.read()
            name = "standard input"
        elif inpspec.startswith("!"):
            data = self._run(inpspec, where)
            name = inpspec
        else:
            path = inpspec if self.cwd is None or os.path.isabs(inpspec) else os.path.join(self.cwd, inpspec)
            try:
                with open(path, "rb") as f:
                    data = f.read()
            except OSError as e:
                raise RadSystemError(f'cannot open scene file "{inpspec}": {e.strerror}', where) from None
            name = inpspec
        self.read_bytes(data, name)

    def _run(self, command: str, where: str | None) -> bytes:
        # readobj runs the command with popen, in the current directory.
        try:
            proc = subprocess.run(command[1:], shell=True, cwd=self.cwd, stdout=subprocess.PIPE)
        except OSError as e:
            raise RadError(f'cannot execute "{command}": {e.strerror}', where) from None
        if proc.returncode != 0:                 # readobj: a warning, and what the command wrote is read
            warn(f'bad status from "{command}"')
        return proc.stdout

    def read_bytes(self, data: bytes, name: str) -> None:
        scene = self.scene
        src = scene.add_source(Source(name, data))
        first = len(scene)
        blk = _Block()
        n = len(data)
        pos = 0
        if n >= PARALLEL_MIN:                 # a big file of plain objects: several processes
            runs = parse_parallel(data)
            if runs is not None:
                for run in runs:
                    self._take_run(run, data, blk, src)
                pos = n
        while True:
            pos = _WS.match(data, pos).end()
            if pos >= n:
                break
            c = data[pos]
            if c == 0x23:                                   # '#' comment
                # fgets(buf, 2048) after the '#': at most 2047 bytes
                end = data.find(b"\n", pos + 1, pos + 2048)
                pos = end + 1 if end >= 0 else min(n, pos + 2048)
            elif c == 0x21:                                 # '!' command
                cmd_pos = pos
                line, pos = _fgetline(data, pos)
                self._flush(blk, src)
                blk = _Block()
                self.read(_decode(line), scene.sources[src].where(cmd_pos))
            else:
                nxt = self._bulk_run(data, pos, blk, src)
                pos = nxt if nxt > pos else self._object(data, pos, blk, src)
        self._flush(blk, src)
        if len(scene) == first:
            warn(f"({name}): empty file")

    # ---- objects ----------------------------------------------------------
    def _bulk_run(self, data: bytes, pos: int, blk: _Block, src: int) -> int:
        """A run of plain objects from ``pos`` (radparse.plainrun); returns
        where it stopped (``pos`` if the object at ``pos`` is not plain)."""
        run = parse_plain(data, pos, len(data), max_bytes=RUN_BYTES)
        if run is None:
            return pos
        self._take_run(run, data, blk, src)
        return run.end

    def _take_run(self, run: PlainRun, data: bytes, blk: _Block, src: int) -> None:
        """Bind a run's modifiers in order (modifier definitions inside it
        enter the table as they come) and append its objects to the block."""
        k = len(run)
        if run.vals is None:                   # a word strtod cannot read: find it
            starts = np.concatenate(([0], np.cumsum(run.nr)))
            for i in range(k):
                m = _FAST_HEAD.match(data, _WS.match(data, int(run.heads[i])).end())
                for w in data[m.end():m.end() + 64 * int(run.nr[i]) + 64].split()[:int(run.nr[i])]:
                    if not _FLT_WORD.match(w):
                        raise RadError(f'bad real argument "{_decode(w)}"', self._where(src, int(run.heads[i])))
            raise RadError("bad real arguments", self._where(src, int(run.heads[0])))
        tlist = run.otype.tolist()
        first = len(self.scene) + len(blk.names)
        blk.convert(data, self.scene.sources[src])       # keep the reals in order
        modpos = np.flatnonzero(_MOD_TYPES[run.otype]).tolist()
        omod: list[int] = []
        starts = np.concatenate(([0], np.cumsum(run.nr))) if modpos else None
        lo = 0
        for hi in modpos + [k]:
            # the objects before the next modifier definition: bind their
            # distinct modifier words once, then map
            seg = run.mods[lo:hi + 1] if hi < k else run.mods[lo:hi]
            cache = self._modcache
            for mb in set(seg) - cache.keys():
                i = lo + seg.index(mb)
                cache[mb] = self._lookup(_decode(mb), tlist[i], data, int(run.heads[i]), src)
            omod.extend(map(cache.get, seg))
            if hi < k:                         # a modifier defined in the run
                nm = _decode(run.names[hi])
                self._insert(first + hi, nm, tlist[hi], omod[hi], (),
                             run.vals[starts[hi]:starts[hi + 1]].copy())
            lo = hi + 1
        blk.fast.append(run.vals)
        blk.otype.extend(tlist)
        blk.omod.extend(omod)
        blk.names.extend(run.names)
        blk.sargs.extend([()] * k)
        blk.fcount.extend(run.nr.tolist())
        blk.pos.extend(run.heads.tolist())    # the blank before each head: Source.where skips it
        blk.nreal += int(run.nr.sum())

    def _object(self, data: bytes, pos: int, blk: _Block, src: int) -> int:
        m = _FAST_HEAD.match(data, pos)
        if m is not None:
            t = _TYPE_BYTES.get(m.group(2))
            if t is not None and t != MOD_ALIAS and m.group(1) != b"inherit":
                nr = int(m.group(4))
                end = m.end()
                if nr:
                    r = _skip_words(nr).match(data, end)
                    if r is None:
                        return self._slow_object(data, pos, blk, src)
                    rend = r.end()
                else:
                    rend = end
                mb = m.group(1)
                omod = self._modcache.get(mb)
                if omod is None:
                    omod = self._lookup(_decode(mb), t, data, pos, src)
                    self._modcache[mb] = omod
                k = len(blk.names)
                blk.otype.append(t)
                blk.omod.append(omod)
                blk.names.append(m.group(3))
                blk.sargs.append(())
                blk.fcount.append(nr)
                blk.pos.append(pos)
                blk.nreal += nr
                if _IS_MODIFIER[t]:
                    name = _decode(m.group(3))
                    reals = _parse_reals(data[end:rend], self._where(src, pos), OTYPES[t], name)
                    blk.fixed[k] = reals
                    self._insert(len(self.scene) + k, name, t, omod, (), reals)
                elif nr:
                    blk.span_a.append(end)
                    blk.span_b.append(rend)
                    blk.nfast += nr
                    if len(blk.span_a) >= _CHUNK:
                        blk.convert(data, self.scene.sources[src])
                return rend
        return self._slow_object(data, pos, blk, src)

    def _slow_object(self, data: bytes, pos: int, blk: _Block, src: int) -> int:
        """getobject, word by word."""
        start = pos

        def word(what: str) -> bytes:
            nonlocal pos
            m = _WORD.match(data, pos)
            if m is None:
                raise RadError(f"unexpected end of file reading {what}", self._where(src, start))
            pos = m.end()
            g = m.group(1)
            if g is None:
                g = m.group(2)
            if g is None:
                g = m.group(3)
            return g

        def count(what: str) -> int:
            w = word(what)
            if not _INT.match(w) or int(w) < 0:
                raise RadError(f'{OTYPES[t]} "{ident}": bad {what} "{_decode(w)}"', self._where(src, start))
            return int(w)

        modname = _decode(word("modifier"))
        if "\t" in modname:
            raise RadError(f'illegal tab in modifier "{modname}"', self._where(src, start))
        tname = _decode(word("type"))
        t = TYPE_INDEX.get(tname)
        if t is None:
            raise RadError(f'unknown type "{tname}"', self._where(src, start))
        ident = _decode(word("identifier"))
        if "\t" in ident:
            raise RadError(f'illegal tab in identifier "{ident}"', self._where(src, start))
        k = len(blk.names)
        obj = len(self.scene) + k
        if modname == ALIASMOD:
            omod = OALIAS
        else:
            omod = self._lookup(modname, t, data, start, src)
        sargs: tuple[str, ...] = ()
        reals = np.zeros(0)
        if t == MOD_ALIAS:
            refname = _decode(word("alias reference"))
            ref = self.scene.modifier(refname)
            if ref == OVOID:
                raise RadError(f'alias "{ident}": bad reference "{refname}"', self._where(src, start))
            ref = self._skip_passthru(ref)
            if omod == OALIAS or omod == self._omod_of(ref):
                omod = ref
            else:
                sargs = (refname,)
        else:
            ns = count("string argument count")
            sargs = tuple(_decode(word("string argument")) for _ in range(ns))
            if count("integer argument count") != 0:
                raise RadError(f'{tname} "{ident}": bad arguments (integer arguments must be 0)',
                               self._where(src, start))
            nr = count("real argument count")
            vals = []
            for _ in range(nr):
                w = word("real argument")
                if not _FLT_WORD.match(w):
                    raise RadError(f'{tname} "{ident}": bad real argument "{_decode(w)}"',
                                   self._where(src, start))
                vals.append(float(w))
            reals = np.array(vals, dtype=np.float64)
        if omod == OALIAS:
            raise RadError(f"{tname} \"{ident}\": inappropriate use of '{ALIASMOD}' modifier",
                           self._where(src, start))
        blk.otype.append(t)
        blk.omod.append(omod)
        blk.names.append(ident.encode("utf-8", "surrogateescape"))
        blk.sargs.append(sargs)
        blk.fcount.append(len(reals))
        blk.pos.append(start)
        blk.fixed[k] = reals
        blk.nreal += len(reals)
        if ismodifier(t):
            self._insert(obj, ident, t, omod, sargs, reals)
        return pos

    # ---- modifier table (common/modobject.c) ------------------------------
    def _lookup(self, modname: str, t: int, data: bytes, pos: int, src: int) -> int:
        if modname == VOIDID:
            return OVOID
        m = self.scene.modifier(modname)
        if m == OVOID:
            raise RadError(f'undefined modifier "{modname}"', self._where(src, pos))
        return m

    def _omod_of(self, i: int) -> int:
        return self.scene.modrec[i][1]

    def _skip_passthru(self, ref: int) -> int:
        """Skip aliases that only pass through (readobj.c getobject)."""
        rec = self.scene.modrec
        while rec[ref][0] == MOD_ALIAS and not rec[ref][2] and rec[ref][1] != OVOID:
            ref = rec[ref][1]
        return ref

    def _insert(self, obj: int, name: str, t: int, omod: int, sargs, reals) -> None:
        self.scene.insert_modifier(obj, name, t, omod, sargs, reals)
        self._modcache.clear()

    # ---- handing objects to the scene -------------------------------------
    def _where(self, src: int, pos: int) -> str:
        return self.scene.sources[src].where(pos)

    def _flush(self, blk: _Block, src: int) -> None:
        if not blk.names:
            return
        source = self.scene.sources[src]
        blk.convert(source.data, source)
        counts = np.frombuffer(blk.fcount, dtype=np.int64)
        fast = np.concatenate(blk.fast) if blk.fast else np.zeros(0)
        blk.fast = []
        if not blk.fixed:
            fargs = fast
        else:
            # fast-path objects take their reals from `fast` in order
            fargs = np.empty(blk.nreal, dtype=np.float64)
            starts = np.zeros(len(counts) + 1, dtype=np.int64)
            np.cumsum(counts, out=starts[1:])
            mask = np.ones(blk.nreal, dtype=bool)
            for k, r in blk.fixed.items():
                fargs[starts[k]:starts[k + 1]] = r
                mask[starts[k]:starts[k + 1]] = False
            fargs[mask] = fast
        names = blk.names
        joined = b"\n".join(names)
        if joined.count(b"\n") == len(names) - 1:
            names = _decode(joined).split("\n")
        else:                                        # a quoted name with a newline
            names = [_decode(x) for x in names]
        self.scene.extend(np.frombuffer(blk.otype, dtype=np.int16), np.frombuffer(blk.omod, dtype=np.int32),
                          names, blk.sargs, counts, fargs, src, np.frombuffer(blk.pos, dtype=np.int64))


def _bulk_reals(data: bytes, spans) -> np.ndarray | None:
    """Convert the reals of many objects at once, or None if a word is bad.

    Every word must pass isflt.  The check is done in bulk: no character
    outside ``[0-9eE+-.]`` and white space, and strtod (numpy) must read the
    whole text, one number per word (the caller checks the count); a
    malformed word either stops strtod or splits into two numbers."""
    joined = b" ".join([data[a:b] for a, b in spans])
    if _BAD_CHAR.search(joined):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(joined, dtype=np.float64, sep=" ")
        except (DeprecationWarning, ValueError):
            return None


def _find_bad_real(data: bytes, spans, source: Source) -> None:
    for a, b in spans:
        for m in re.finditer(rb"\S+", data[a:b]):
            if not _FLT_WORD.match(m.group()):
                raise RadError(f'bad real argument "{_decode(m.group())}"', source.where(a + m.start()))
    raise RadError("bad real arguments", source.where(spans[0][0]))


def _parse_reals(chunk: bytes, where: str, tname: str, ident: str) -> np.ndarray:
    words = chunk.split()
    for w in words:
        if not _FLT_WORD.match(w):
            raise RadError(f'{tname} "{ident}": bad real argument "{_decode(w)}"', where)
    return np.array([float(w) for w in words], dtype=np.float64)


def _fgetline(data: bytes, pos: int) -> tuple[bytes, int]:
    """fgetline(buf, 2048): a line, backslash-newline kept; returns (line, next pos)."""
    n = len(data)
    limit = min(n, pos + 2047)
    end = pos
    while True:
        nl = data.find(b"\n", end, limit)
        if nl < 0:
            line, nxt = data[pos:limit], limit
            break
        if nl > pos and data[nl - 1] == 0x5C:       # backslash: keep going
            end = nl + 1
            continue
        line, nxt = data[pos:nl], nl + 1
        break
    line = line.replace(b"\r\n", b"\n")
    if line.endswith(b"\r"):
        line = line[:-1]
    return line, nxt


def read_scene(inputs, scene: Scene | None = None, cwd: str | None = None) -> Scene:
    """Read scene inputs (paths, ``!command``, ``-``) in order into a Scene."""
    reader = SceneReader(scene, cwd)
    for spec in inputs:
        reader.read(spec)
    return reader.scene


def read_bytes(data: bytes, name: str, scene: Scene | None = None) -> Scene:
    reader = SceneReader(scene)
    reader.read_bytes(data, name)
    return reader.scene
