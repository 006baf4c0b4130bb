"""Runs of plain objects read in bulk: the fast path of radparse.reader.

A *plain* object has no string arguments and no quotes::

    modifier type identifier 0 0 N r1 ... rN

which is what big models (triangulated geometry from obj2rad, genbox, xform)
consist of.  ``parse_plain`` reads consecutive plain objects (and comments
between them) with one regular expression per 4 MiB of file and converts all
their reals with one numpy call.  The regular expression takes an object's
head and then every following numeric-looking word; an object is accepted
only when that word count equals its declared N, so every accepted object
consumed exactly the words Radiance's readfargs reads.  Anything else (a
``!command``, an object with string arguments, quotes, a malformed object)
ends the run, and the reader takes it word by word.

``parse_parallel`` splits a big file into pieces at object boundaries and
parses them in worker processes; a split point is only used if the piece
before it parses exactly up to it, so the result is the sequential one.
Modifier names are left unresolved: binding them is sequential (reader.py).
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from itertools import repeat

import numpy as np

from .otypes import MOD_ALIAS, TYPE_INDEX

TYPE_BYTES = {name.encode(): i for name, i in TYPE_INDEX.items()}
_RUN = re.compile(rb"""(\s*([^\s"'#!][^\s]*)\s+([A-Za-z][A-Za-z0-9]*)\s+([^\s"']\S*)\s+0\s+0\s+(\d+)"""
                  rb"""((?:\s+[-+.0-9eE]+(?!\S))*+))""")
_WS = re.compile(rb"\s*")
RUN_BYTES = 4 << 20          # bytes of file per findall
PARALLEL_MIN = 24 << 20      # files at least this big are split over processes


@dataclass
class PlainRun:
    """Consecutive plain objects: their columns, in file order."""

    otype: np.ndarray        # int16
    nr: np.ndarray           # int64, real arguments per object
    heads: np.ndarray        # int64, byte offset (the blank before each head)
    mods: list               # modifier words (bytes), unresolved
    names: list              # identifiers (bytes)
    vals: np.ndarray         # float64, every object's reals back to back
    end: int                 # where the run stopped

    def __len__(self) -> int:
        return len(self.names)


def _chunk(data: bytes, pos: int, stop: int, exact_stop: bool):
    """One findall: the accepted prefix as lists, and where it ends."""
    found = _RUN.findall(data, pos, stop)
    if not exact_stop and found:
        found.pop()                            # may be cut by the chunk's end
    if not found:
        return None
    whole, mods, tnames, names, nrs, reals = zip(*found)
    k = len(whole)
    if b"".join(whole) != data[pos:pos + sum(map(len, whole))]:
        # a gap (comment, command, other object): the contiguous prefix
        lo, hi = 0, k
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if b"".join(whole[:mid]) == data[pos:pos + sum(map(len, whole[:mid]))]:
                lo = mid
            else:
                hi = mid - 1
        k = lo
    if k == 0:
        return None
    tlist = list(map(TYPE_BYTES.get, tnames[:k], repeat(-1)))
    nr = np.fromiter(map(int, nrs[:k]), dtype=np.int64, count=k)
    tarr = np.array(tlist, dtype=np.int64)
    bad = (tarr < 0) | (tarr == MOD_ALIAS) | (
        np.fromiter(map(len, map(bytes.split, reals[:k])), dtype=np.int64, count=k) != nr)
    if b"inherit" in mods[:k]:
        bad |= np.array([m == b"inherit" for m in mods[:k]])
    if bad.any():                              # the first object we cannot take
        k = int(np.argmax(bad))
        if k == 0:
            return None
    ends = np.cumsum(np.fromiter(map(len, whole[:k]), dtype=np.int64, count=k)) + pos
    heads = np.empty(k, dtype=np.int64)
    heads[0] = pos
    heads[1:] = ends[:-1]
    return tarr[:k], nr[:k], heads, mods[:k], names[:k], reals[:k], int(ends[-1])


def to_floats(words: list) -> np.ndarray | None:
    """The reals of many objects (each a bytes of words), or None if strtod
    cannot read them all (a word isflt refuses, e.g. "1e" or ".")."""
    if not words:
        return np.zeros(0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(b" ".join(words), dtype=np.float64, sep=" ")
        except (DeprecationWarning, ValueError):
            return None


def parse_plain(data: bytes, pos: int, stop: int, exact_stop: bool = False,
                max_bytes: int | None = None) -> PlainRun | None:
    """Plain objects (and comments between them) from ``pos`` up to ``stop``;
    None if the object at ``pos`` is not plain.  With ``exact_stop``, ``stop``
    is known to be an object boundary (the last object is not cut).  The run
    ends at the first thing that is not a plain object or a comment, at
    ``stop``, or after ``max_bytes``."""
    parts = []
    end = pos
    limit = stop if max_bytes is None else min(stop, pos + max_bytes)
    while end < limit:
        p = _WS.match(data, end).end()
        if p >= stop:
            end = p
            break
        if data[p] == 0x23:                   # '#': fgets(buf, 2048) after it
            e = data.find(b"\n", p + 1, p + 2048)
            end = e + 1 if e >= 0 else min(len(data), p + 2048)
            continue
        cstop = min(stop, p + RUN_BYTES)
        got = _chunk(data, p, cstop, exact_stop and cstop == stop)
        if got is None:
            break
        parts.append(got)
        end = got[6]
    if not parts:
        return None
    vals = to_floats([w for part in parts for w in part[5]])
    nr = np.concatenate([p[1] for p in parts])
    if vals is None or len(vals) != int(nr.sum()):
        vals = None
    return PlainRun(otype=np.concatenate([p[0] for p in parts]).astype(np.int16), nr=nr,
                    heads=np.concatenate([p[2] for p in parts]),
                    mods=[m for p in parts for m in p[3]], names=[x for p in parts for x in p[4]],
                    vals=vals, end=end)


# ---- several processes --------------------------------------------------------
_SHARED: bytes | None = None


def _worker(args):
    pos, stop = args
    run = parse_plain(_SHARED, pos, stop, exact_stop=True)
    if run is None or run.vals is None:
        return None
    return (run.otype, run.nr, run.heads, b"\n".join(run.mods), b"\n".join(run.names), run.vals, run.end)


def _split_points(data: bytes, nproc: int) -> list[int]:
    """Candidate object boundaries near equal fractions of the file: the
    start of a line that begins with an object head."""
    pts = []
    n = len(data)
    for k in range(1, nproc):
        p = data.find(b"\n", k * n // nproc)
        while p >= 0:
            q = p + 1
            m = _RUN.match(data, q, min(n, q + 4096))
            if m is not None and data[q:q + 1] not in b" \t\r\n":
                pts.append(q)
                break
            p = data.find(b"\n", q)
        if p < 0:
            break
    return pts


def parse_parallel(data: bytes, nproc: int | None = None) -> list[PlainRun] | None:
    """The whole file as plain runs parsed in ``nproc`` processes, or None if
    the file is not entirely plain objects and comments (then the caller
    reads it sequentially)."""
    global _SHARED
    nproc = nproc or min(8, os.cpu_count() or 1)
    if nproc < 2:
        return None
    # commands and quoted words end plain runs: such a file is read sequentially
    if data.startswith(b"!") or b"\n!" in data or b'"' in data or b"'" in data:
        return None
    import multiprocessing as mp
    try:
        ctx = mp.get_context("fork")
    except ValueError:
        return None
    pts = _split_points(data, nproc)
    bounds = list(zip([0] + pts, pts + [len(data)]))
    _SHARED = data
    try:
        with ctx.Pool(len(bounds)) as pool:
            results = pool.map(_worker, bounds)
    finally:
        _SHARED = None
    runs = []
    for (a, b), r in zip(bounds, results):
        if r is None:
            return None
        otype, nr, heads, mods, names, vals, end = r
        if _WS.match(data, end).end() < b:    # the piece did not reach the next split
            return None
        runs.append(PlainRun(otype, nr, heads, mods.split(b"\n"), names.split(b"\n"), vals, end))
    return runs
