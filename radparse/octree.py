"""Reading Radiance octree files, as ``common/readoct.c`` and
``common/sceneio.c`` do.

Layout (``ot/writeoct.c``)::

    header lines, then an empty line      (#?RADIANCE, oconv args, FORMAT=Radiance_octree)
    int16  magic = OCTMAGIC + sizeof(OBJECT)   (283 + 4 = 287; 291 for 8-byte OBJECTs)
    str    cuorg[0], cuorg[1], cuorg[2], cusize   ("%.12g", NUL-terminated)
    str    scene file 1 .. n, ""                  (n = 0: a frozen octree)
    intK   number of objects                      (K = sizeof(OBJECT))
    tree   pre-order: 0 empty | 1 full, intK n, n x intK object | 2 tree + 8 children
    [frozen]  type names ... "", then objects:
           int8 type, intK modifier (-1 void), str name, int16 nsargs, strs,
           int16 nfargs, nfargs x putflt; int8 -1 ends the list

``read_octree(path)`` returns an :class:`Octree`: the header lines (the
FORMAT line dropped, as ``checkheader`` does, since rpict copies them into
its picture), the cube, the scene-file list, the tree as flat pre-order
arrays, and (``load_scene``) the objects: an unfrozen octree's scene files
are re-read with :func:`radparse.reader.read_scene` relative to the current
directory (``!commands`` included) and checked against the stored object
count ("bad object count; octree stale?"); a frozen octree's binary objects
are decoded, their reals in one numpy pass.

Object numbers in the file are offset by ``objorig``, the length of the
Scene before reading, as ``readoct`` offsets them by ``nobjects``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass, field

import numpy as np

from .errors import RadError, RadSystemError, warn
from .otypes import FLAGS, OTYPES, OVOID, T_S, T_V, TYPE_INDEX
from .portio import ByteReader, gather_flts, ints_at
from .scene import Scene, Source

OCTFMT = "Radiance_octree"
MAXOBJSIZ = 8
OCTMAGIC = 4 * MAXOBJSIZ + 251          # 283; the file holds OCTMAGIC + sizeof(OBJECT)
MAXSET = 511
OT_EMPTY, OT_FULL, OT_TREE = 0, 1, 2
_RUN = re.compile(rb"[\x00\x02]+")
MAXLINE = 2048

_ISMOD = np.array([not (f & (T_S | T_V)) for f in FLAGS], dtype=bool)


def _decode(b: bytes) -> str:
    return b.decode("utf-8", "surrogateescape")


# ---- header (common/header.c: getheader, checkheader, formatval) ----------
def read_header(data: bytes, name: str, fmt: str, what: str) -> tuple[list[str], int]:
    """checkheader(data, fmt): the header's lines except FORMAT lines, and the
    position after the empty line ending it.  A missing header, a missing
    end or another format raises RadError(``not <what>``)."""
    n = len(data)
    if n == 0 or not (0x20 <= data[0] < 0x7f):          # isprint(firstc)
        raise RadError(f"not {what}", f"{name}:byte 0")
    lines: list[str] = []
    found = None
    pos = 0
    while True:
        if pos >= n:
            raise RadError(f"not {what} (no end of header)", f"{name}:byte {n}")
        end = data.find(b"\n", pos)
        if end < 0:
            raise RadError(f"not {what} (no end of header)", f"{name}:byte {n}")
        line = data[pos:end + 1]
        pos = end + 1
        if line in (b"\n", b"\r\n"):
            break
        if line.startswith(b"FORMAT="):
            val = line[7:].strip()
            if val:
                found = _decode(val)
                continue
        lines.append(_decode(line))
    if found is not None and found != fmt:
        raise RadError(f"not {what} (format {found})", f"{name}:byte 0")
    return lines, pos


_ATOF = re.compile(rb"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:inf(?:inity)?|nan))", re.I)


def atof(s: bytes) -> float:
    """C's atof: the leading number of ``s``, 0 if there is none."""
    m = _ATOF.match(s)
    return float(m.group(1)) if m else 0.0


# ---- the tree -------------------------------------------------------------
@dataclass
class OctTree:
    """An octree in flat pre-order form.

    ``kinds[i]`` is node i's type (0 empty, 1 full, 2 tree); a tree node's 8
    children follow it in pre-order (child k covers ``cuorg + s/2*(k&1, k>>1&1,
    k>>2&1)``).  Full node number j (in pre-order among full nodes) holds
    ``objects[set_start[j]:set_start[j+1]]``; ``full_nodes[j]`` is its node
    number.  Object numbers already include ``objorig`` (for a mesh they are
    triangle IDs)."""

    kinds: np.ndarray
    full_nodes: np.ndarray
    set_start: np.ndarray
    objects: np.ndarray
    node_pos: np.ndarray = field(repr=False, default=None)   # byte offset of each full node's count
    _children: np.ndarray | None = field(repr=False, default=None)

    @property
    def nnodes(self) -> int:
        return len(self.kinds)

    @property
    def ntree(self) -> int:
        return int(np.count_nonzero(self.kinds == OT_TREE))

    @property
    def nfull(self) -> int:
        return len(self.full_nodes)

    @property
    def nempty(self) -> int:
        return int(np.count_nonzero(self.kinds == OT_EMPTY))

    def set(self, j: int) -> np.ndarray:
        return self.objects[self.set_start[j]:self.set_start[j + 1]]

    def children(self) -> np.ndarray:
        """(nnodes, 8) int32: the node numbers of each tree node's children
        (-1 rows for leaves)."""
        if self._children is None:
            kids = np.full((len(self.kinds), 8), -1, dtype=np.int32)
            stack: list[list[int]] = []          # [node, next child slot]
            for i, k in enumerate(self.kinds.tolist()):
                if stack:
                    top = stack[-1]
                    kids[top[0], top[1]] = i
                    top[1] += 1
                    if top[1] == 8:
                        stack.pop()
                        while stack and stack[-1][1] == 8:
                            stack.pop()
                if k == OT_TREE:
                    stack.append([i, 0])
            self._children = kids
        return self._children


def walk_tree(rd: ByteReader, objsize: int, objorig: int = 0, what: str = "octree",
              maxset: int = MAXSET) -> OctTree:
    """Read a pre-order tree at ``rd.pos`` (gettree, iteratively)."""
    data = rd.data
    n = len(data)
    p = rd.pos
    pending = 1
    kinds = bytearray()
    fullpos: list[int] = []
    counts: list[int] = []
    append_pos = fullpos.append
    append_cnt = counts.append
    frombytes = int.from_bytes
    run_at = _RUN.match
    while pending:
        if p >= n:
            raise RadError(f"truncated {what}", f"{rd.name}:byte {n}")
        k = data[p]
        if k == OT_FULL:
            p += 1
            q = p + objsize
            if q > n:
                raise RadError(f"truncated {what}", f"{rd.name}:byte {n}")
            c = frombytes(data[p:q], "big", signed=True)
            if c > maxset or c < 0:
                raise RadError(f"bad set in getfullnode ({c} objects)", f"{rd.name}:byte {p}")
            append_pos(p)
            append_cnt(c)
            p = q + objsize * c
            pending -= 1
            kinds.append(OT_FULL)
            continue
        # a run of empty (0) and tree (2) nodes: take it whole unless the
        # tree may end inside it (each 0 closes one pending node, each 2 opens 7)
        m = run_at(data, p)
        if m is None:
            raise RadError(f"damaged {what}", f"{rd.name}:byte {p}")
        r = m.group()
        n2 = r.count(OT_TREE)
        n0 = len(r) - n2
        if pending > n0:
            kinds += r
            pending += 7 * n2 - n0
            p = m.end()
        else:
            for k in r:
                kinds.append(k)
                p += 1
                pending += 7 if k == OT_TREE else -1
                if not pending:
                    break
    if p > n:
        raise RadError(f"truncated {what}", f"{rd.name}:byte {n}")
    rd.pos = p
    kinds_a = np.frombuffer(bytes(kinds), dtype=np.uint8)
    full_nodes = np.flatnonzero(kinds_a == OT_FULL).astype(np.int64)
    cnt = np.asarray(counts, dtype=np.int64)
    set_start = np.zeros(len(cnt) + 1, dtype=np.int64)
    np.cumsum(cnt, out=set_start[1:])
    npos = np.asarray(fullpos, dtype=np.int64)
    total = int(set_start[-1])
    if total:
        first = np.repeat(npos + objsize, cnt)
        rank = np.arange(total, dtype=np.int64) - np.repeat(set_start[:-1], cnt)
        objs = ints_at(data, first + objsize * rank, objsize) + objorig
    else:
        objs = np.zeros(0, dtype=np.int64)
    return OctTree(kinds_a, full_nodes, set_start, objs, npos)


# ---- the frozen scene (common/sceneio.c: readscene, getobj) ---------------
def _ended(what: str, trunc: str, where: str) -> RadError:
    """The objects of a frozen octree that end too soon: getobj's SYSTEM error, as rpict reports it (exit
    status 2); a mesh's: ``trunc``."""
    if what == "octree":
        return RadSystemError("unexpected EOF in getobj", where)
    return RadError(trunc, where)


def read_binary_scene(rd: ByteReader, objsize: int, scene: Scene,
                      what: str = "octree") -> tuple[int, list[str]]:
    """readscene: decode the binary objects at ``rd.pos`` into ``scene``
    (modifier numbers offset by its length before, the modifiers entered in
    its modifier table as insertobject does).  Returns the number of objects
    read and the file's type table (type names in the writer's order)."""
    data = rd.data
    n = len(data)
    trunc = f"truncated {what}"
    object0 = len(scene)
    # type map, by name
    tmap: list[int] = []
    tnames: list[str] = []
    while True:
        s = rd.getstr()
        if not s:
            break
        tnames.append(_decode(s))
        t = TYPE_INDEX.get(_decode(s), -1)
        if t < 0:
            warn(f'({rd.name}): unknown object type "{_decode(s)}"')
        tmap.append(t)
    ntm = len(tmap)
    p = rd.pos
    otype: list[int] = []
    omod: list[int] = []
    names: list[bytes] = []
    sargs: list[tuple] = []
    fpos: list[int] = []
    fcnt: list[int] = []
    opos: list[int] = []
    strs: list[bytes] = []          # all string arguments, decoded together
    sarg_idx: list[tuple[int, int, int]] = []    # (object, first str, count)
    frombytes = int.from_bytes
    find = data.find
    empty: tuple = ()
    k = 0
    while True:
        if p >= n:
            raise _ended(what, trunc, f"{rd.name}:byte {n}")
        t = data[p]
        if t == 0xFF:                                   # terminator (int8 -1)
            p += 1
            break
        if t >= ntm or tmap[t] < 0:
            raise RadError(f"reference to unknown type (type number {t - 256 if t > 127 else t})",
                           f"{rd.name}:byte {p}")
        opos.append(p)
        otype.append(tmap[t])
        q = p + 1 + objsize
        omod.append(frombytes(data[p + 1:q], "big", signed=True))
        e = find(b"\0", q)
        if e < 0:
            raise _ended(what, trunc, f"{rd.name}:byte {n}")
        names.append(data[q:e])
        q = e + 1
        ns = frombytes(data[q:q + 2], "big", signed=True)
        q += 2
        if ns > 0:
            sarg_idx.append((k, len(strs), ns))
            for _ in range(ns):
                e = find(b"\0", q)
                if e < 0:
                    raise _ended(what, trunc, f"{rd.name}:byte {n}")
                strs.append(data[q:e])
                q = e + 1
        elif ns < 0:
            raise RadError(f"bad string argument count ({ns})", f"{rd.name}:byte {q - 2}")
        sargs.append(empty)
        nf = frombytes(data[q:q + 2], "big", signed=True)
        q += 2
        if nf < 0:
            raise RadError(f"bad real argument count ({nf})", f"{rd.name}:byte {q - 2}")
        fpos.append(q)
        fcnt.append(nf)
        q += 5 * nf
        if q > n:
            raise _ended(what, trunc, f"{rd.name}:byte {n}")
        p = q
        k += 1
    rd.pos = p
    if not k:
        return 0, tnames
    # strings, decoded in one go
    name_s = _decode(b"\0".join(names)).split("\0") if len(names) > 1 else [_decode(names[0])]
    if strs:
        str_s = _decode(b"\0".join(strs)).split("\0")
        for obj, first, cnt in sarg_idx:
            sargs[obj] = tuple(str_s[first:first + cnt])
    buf = np.frombuffer(data, dtype=np.uint8)
    fargs = gather_flts(buf, np.asarray(fpos, dtype=np.int64), np.asarray(fcnt, dtype=np.int64))
    ot = np.asarray(otype, dtype=np.int16)
    om = np.asarray(omod, dtype=np.int64)
    # modifiers must be earlier modifiers (readobj guarantees it; a damaged file may not)
    idx = np.arange(object0, object0 + k, dtype=np.int64)
    om = np.where(om != OVOID, om + object0, OVOID)
    bad = (om != OVOID) & ((om < 0) | (om >= idx))
    if not bad.any():
        prev_ot = np.asarray(scene.otype, dtype=np.int64) if object0 else np.zeros(0, dtype=np.int64)
        all_ot = np.concatenate([prev_ot, ot.astype(np.int64)])
        sel = om != OVOID
        badmod = np.zeros(k, dtype=bool)
        badmod[sel] = ~_ISMOD[all_ot[om[sel]]]
        bad |= badmod
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise RadError(f'{OTYPES[otype[j]]} "{name_s[j]}": bad modifier number {int(om[j]) - object0}',
                       f"{rd.name}:byte {opos[j]}")
    src = scene.add_source(Source(rd.name, None))
    scene.extend(ot, om.astype(np.int32), name_s, sargs, fcnt, fargs, src, opos)
    # insertobject for the modifiers, in order
    mods = np.flatnonzero(_ISMOD[ot.astype(np.int64)])
    if len(mods):
        fst = np.zeros(k + 1, dtype=np.int64)
        np.cumsum(np.asarray(fcnt, dtype=np.int64), out=fst[1:])
        for j in mods.tolist():
            scene.insert_modifier(object0 + j, name_s[j], int(ot[j]), int(om[j]), sargs[j],
                                  fargs[fst[j]:fst[j + 1]])
    return k, tnames


# ---- the octree -----------------------------------------------------------
@dataclass
class Octree:
    """What an octree file holds; see the module docstring."""

    name: str
    header: list[str]                   # info lines (FORMAT dropped), each ending in "\n"
    objsize: int                        # sizeof(OBJECT) of the writer (4 or 8)
    cuorg: np.ndarray                   # (3,) cube origin
    cusize: float                       # cube size
    files: list[str]                    # scene files of an unfrozen octree ([] if frozen)
    nobjects: int                       # object count stored in the file
    objorig: int                        # objects in the Scene before this octree's
    tree: OctTree | None = None
    scene: Scene | None = None
    type_names: list[str] = field(default_factory=list)   # a frozen octree's type table

    @property
    def frozen(self) -> bool:
        return not self.files

    @property
    def header_bytes(self) -> bytes:
        return "".join(self.header).encode("utf-8", "surrogateescape")

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.asarray(self.cuorg, dtype=np.float64)
        return lo.copy(), lo + self.cusize


def _load(inpspec: str | None, cwd: str | None) -> tuple[bytes, str, float]:
    """The bytes of an octree input (a path, ``!command`` or ``-``/None for
    standard input), its name for messages and its modification time (0 for
    a stream, as readoct's fddate is only taken for files)."""
    if inpspec is None or inpspec == "-":
        return sys.stdin.buffer.read(), "standard input", 0.0
    if inpspec.startswith("!"):
        try:
            proc = subprocess.run(inpspec[1:], shell=True, cwd=cwd, stdout=subprocess.PIPE)
        except OSError as e:
            raise RadError(f'cannot execute "{inpspec}": {e.strerror}') from None
        if proc.returncode != 0:
            warn(f'bad status from "{inpspec}"')
        return proc.stdout, inpspec, 0.0
    path = inpspec if cwd is None or os.path.isabs(inpspec) else os.path.join(cwd, inpspec)
    try:
        with open(path, "rb") as f:
            data = f.read()
            mtime = float(int(os.fstat(f.fileno()).st_mtime))     # time_t seconds, as fddate
    except OSError as e:
        raise RadSystemError(f'cannot open octree file "{inpspec}": {e.strerror}') from None
    return data, inpspec, mtime


def _fdate(spec: str, cwd: str | None) -> float:
    if spec.startswith("!") or spec == "-":
        return 0.0
    path = spec if cwd is None or os.path.isabs(spec) else os.path.join(cwd, spec)
    try:
        return float(int(os.stat(path).st_mtime))
    except OSError:
        return 0.0


def read_octree(path: str | None, scene: Scene | None = None, load_scene: bool = True,
                load_tree: bool = True, cwd: str | None = None) -> Octree:
    """Read an octree file (a path, ``!command``, or ``-``/None for standard
    input).  With ``load_scene`` its objects are appended to ``scene`` (a new
    Scene by default); with ``load_tree`` its tree is kept.  RadError for
    anything wrong, naming the file and byte."""
    data, name, mtime = _load(path, cwd)
    return parse_octree(data, name, scene, load_scene, load_tree, cwd=cwd, mtime=mtime)


def parse_octree(data: bytes, name: str, scene: Scene | None = None, load_scene: bool = True,
                 load_tree: bool = True, cwd: str | None = None, mtime: float = 0.0) -> Octree:
    """read_octree on bytes already in memory (``mtime`` as readoct's oct_t)."""
    header, pos = read_header(data, name, OCTFMT, "an octree")
    rd = ByteReader(data, name, pos, truncated="truncated octree")
    magic_pos = rd.pos
    objsize = rd.getint(2) - OCTMAGIC
    if objsize <= 0 or objsize > MAXOBJSIZ:
        raise RadError("incompatible octree format", f"{name}:byte {magic_pos}")
    cuorg = np.array([atof(rd.getstr()) for _ in range(3)], dtype=np.float64)
    cusize = atof(rd.getstr())
    if scene is None and load_scene:
        scene = Scene()
    objorig = len(scene) if scene is not None else 0
    files: list[str] = []
    while True:
        s = rd.getstr()
        if not s:
            break
        files.append(_decode(s))
    count_pos = rd.pos
    fnobjects = rd.getint(objsize)
    if fnobjects < 0 or fnobjects >= 1 << 31:
        raise RadError(f"too many objects ({fnobjects})", f"{name}:byte {count_pos}")
    oct = Octree(name, header, objsize, cuorg, float(cusize), files, int(fnobjects), objorig,
                 scene=scene if load_scene else None)
    if load_scene and files:                      # readobj each file, before the tree
        from .reader import read_scene
        read_scene(files, scene, cwd=cwd)
    if not (load_tree or load_scene):
        return oct
    if files and not load_tree:
        # An unfrozen octree's objects are all read: the tree is only needed
        # for readoct's staleness test, which applies when a file is newer.
        if len(scene) != objorig + fnobjects:
            raise RadError(f"bad object count; octree stale? (octree has {fnobjects} objects, "
                           f"scene files give {len(scene) - objorig})", f"{name}:byte {count_pos}")
        if not any(mtime <= _fdate(f, cwd) for f in files):
            return oct
    tree = walk_tree(rd, objsize, objorig, "octree")
    if load_tree:
        oct.tree = tree
    if not load_scene:
        return oct
    if not files:                                 # frozen: the binary scene follows
        got, oct.type_names = read_binary_scene(rd, objsize, scene, "octree")
        if got != fnobjects:
            raise RadError(f"bad object count; octree stale? (file says {fnobjects}, holds {got})",
                           f"{name}:byte {count_pos}")
    else:
        if len(scene) != objorig + fnobjects:
            raise RadError(f"bad object count; octree stale? (octree has {fnobjects} objects, "
                           f"scene files give {len(scene) - objorig})", f"{name}:byte {count_pos}")
    _check_sets(tree, scene, objorig, name)
    if files:                                     # readoct's nonsurfintree, when a file is newer
        last_it = 0.0
        for f in files:
            if mtime > last_it:
                last_it = max(last_it, _fdate(f, cwd))
        if mtime <= last_it and len(tree.objects):
            ot = np.asarray(scene.otype, dtype=np.int64)
            if _ISMOD[ot[tree.objects]].any():
                raise RadError("modifier in tree; octree stale?", name)
    return oct


def _check_sets(tree: OctTree, scene: Scene, objorig: int, name: str) -> None:
    """Every set member must be an object of this octree."""
    objs = tree.objects
    if not len(objs):
        return
    bad = (objs < objorig) | (objs >= len(scene))
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        j = int(np.searchsorted(tree.set_start, e, side="right") - 1)
        raise RadError(f"damaged octree (set member {int(objs[e]) - objorig} out of range)",
                       f"{name}:byte {int(tree.node_pos[j])}")
