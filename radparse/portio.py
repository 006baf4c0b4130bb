"""Radiance's portable binary I/O (``common/portio.c``), on bytes in memory.

Integers are big-endian and sign-extended (``getint``); reals are written by
``putflt`` as a 4-byte mantissa ``m = (long)(frexp(f,&e)*0x7fffffff)`` and a
1-byte exponent ``e``, and read back as
``ldexp((m + .5 - (m<0)) * (1./0x7fffffff), e)`` (``m == 0`` is exactly 0);
strings end in a NUL byte.

:class:`ByteReader` walks a buffer with these readers and raises
:class:`~radparse.errors.RadError` naming ``file:byte N`` when the data run
out.  ``decode_flts``/``encode_flts`` convert many reals at once with numpy,
bit-identical to the C code.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import RadError

_FLTSCALE = 1.0 / 0x7fffffff      # the C code multiplies by this constant
FLTSIZE = 5                       # bytes of one putflt real


# ---- single values --------------------------------------------------------
def getint(data: bytes, pos: int, size: int) -> int:
    """A ``size``-byte big-endian sign-extended integer at ``pos`` (no bounds
    check beyond Python's: a short read gives a shorter number)."""
    return int.from_bytes(data[pos:pos + size], "big", signed=True)


def getflt(data: bytes, pos: int) -> float:
    """The putflt real at ``pos`` (5 bytes)."""
    m = int.from_bytes(data[pos:pos + 4], "big", signed=True)
    if m == 0:
        return 0.0
    e = data[pos + 4]
    if e >= 128:
        e -= 256
    return math.ldexp((m + .5 - (m < 0)) * _FLTSCALE, e)


def getstr(data: bytes, pos: int) -> tuple[bytes, int]:
    """The NUL-terminated string at ``pos`` and the position after its NUL.
    Raises ValueError when there is no NUL (a truncated string)."""
    end = data.index(0, pos)
    return data[pos:end], end + 1


def putint(i: int, size: int) -> bytes:
    """putint: ``size`` bytes, big-endian two's complement."""
    return (i & ((1 << (8 * size)) - 1)).to_bytes(size, "big")


def putflt(f: float) -> bytes:
    """putflt, as portio.c writes it (overflow and underflow included)."""
    mant, e = math.frexp(f)
    m = int(mant * 0x7fffffff)          # C's (long) truncates toward zero
    if e > 127:
        m = 0x7fffffff if m > 0 else -0x7fffffff
        e = 127
    elif e < -128:
        m, e = 0, 0
    return putint(m, 4) + putint(e, 1)


def putstr(s: str | bytes) -> bytes:
    if isinstance(s, str):
        s = s.encode("utf-8", "surrogateescape")
    return s + b"\0"


# ---- bulk -----------------------------------------------------------------
def decode_flts(raw) -> np.ndarray:
    """Decode ``len(raw)//5`` back-to-back putflt reals (bytes or uint8 array)."""
    b = np.frombuffer(raw, dtype=np.uint8) if not isinstance(raw, np.ndarray) else raw
    n = len(b) // FLTSIZE
    rec = b[:n * FLTSIZE].reshape(n, FLTSIZE)
    return _decode_rec(rec)


def _decode_rec(rec: np.ndarray) -> np.ndarray:
    m = np.ascontiguousarray(rec[:, :4]).view(">i4").reshape(-1).astype(np.float64)
    e = rec[:, 4].view(np.int8).astype(np.int32)
    d = (m + 0.5 - (m < 0)) * _FLTSCALE
    out = np.ldexp(d, e)
    out[m == 0] = 0.0
    return out


def gather_flts(buf: np.ndarray, starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Decode ``counts[k]`` reals starting at byte ``starts[k]`` of ``buf``
    (a uint8 array) for every k, back to back, in one numpy pass."""
    starts = np.asarray(starts, dtype=np.int64)
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.float64)
    # byte offset of each real: start of its run + 5 * its rank in the run
    first = np.repeat(starts, counts)
    rank = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    off = first + FLTSIZE * rank
    rec = buf[off[:, None] + np.arange(FLTSIZE)]
    return _decode_rec(rec)


def encode_flts(values) -> bytes:
    """putflt of many reals (for writing test files)."""
    return b"".join(putflt(float(v)) for v in np.asarray(values, dtype=np.float64).ravel())


def be_uints(raw, size: int) -> np.ndarray:
    """Big-endian unsigned integers of ``size`` bytes (1, 2 or 4) as int64."""
    dt = {1: ">u1", 2: ">u2", 4: ">u4"}[size]
    return np.frombuffer(raw, dtype=dt).astype(np.int64)


def be_ints(raw, size: int) -> np.ndarray:
    """Big-endian signed integers of ``size`` bytes (1, 2, 4 or 8) as int64."""
    dt = {1: ">i1", 2: ">i2", 4: ">i4", 8: ">i8"}.get(size)
    if dt is not None:
        return np.frombuffer(raw, dtype=dt).astype(np.int64)
    b = np.frombuffer(raw, dtype=np.uint8).reshape(-1, size).astype(np.int64)
    v = np.zeros(len(b), dtype=np.int64)
    for k in range(size):
        v = (v << 8) | b[:, k]
    sign = 1 << (8 * size - 1)
    return np.where(v & sign, v - (sign << 1), v)


def ints_at(data: bytes, offsets: np.ndarray, size: int) -> np.ndarray:
    """The ``size``-byte big-endian signed integers at byte ``offsets`` of
    ``data`` (any alignment), as int64."""
    offsets = np.asarray(offsets, dtype=np.int64)
    if not len(offsets):
        return np.zeros(0, dtype=np.int64)
    dt = {1: ">i1", 2: ">i2", 4: ">i4", 8: ">i8"}.get(size)
    if dt is not None and len(data) >= size:
        # a view of an integer starting at every byte (unaligned, no copy)
        every = np.ndarray((len(data) - size + 1,), dtype=dt, buffer=data, offset=0, strides=(1,))
        return every[offsets].astype(np.int64)
    buf = np.frombuffer(data, dtype=np.uint8)
    raw = buf[offsets[:, None] + np.arange(size)]
    return be_ints(raw.tobytes(), size)


# ---- a cursor -------------------------------------------------------------
class ByteReader:
    """A position in a buffer, with Radiance's readers.  Running out of data
    raises RadError(``truncated``, ``name:byte N``)."""

    __slots__ = ("data", "pos", "name", "truncated")

    def __init__(self, data: bytes, name: str, pos: int = 0, truncated: str = "truncated file"):
        self.data = data
        self.pos = pos
        self.name = name
        self.truncated = truncated

    def where(self, pos: int | None = None) -> str:
        return f"{self.name}:byte {self.pos if pos is None else pos}"

    def error(self, message: str, pos: int | None = None) -> RadError:
        return RadError(message, self.where(pos))

    def need(self, n: int) -> None:
        if self.pos + n > len(self.data):
            raise self.error(self.truncated, len(self.data))

    def getint(self, size: int) -> int:
        p = self.pos
        if p + size > len(self.data):
            raise self.error(self.truncated, len(self.data))
        self.pos = p + size
        return int.from_bytes(self.data[p:p + size], "big", signed=True)

    def getuint(self, size: int) -> int:
        p = self.pos
        if p + size > len(self.data):
            raise self.error(self.truncated, len(self.data))
        self.pos = p + size
        return int.from_bytes(self.data[p:p + size], "big")

    def getflt(self) -> float:
        if self.pos + FLTSIZE > len(self.data):
            raise self.error(self.truncated, len(self.data))
        v = getflt(self.data, self.pos)
        self.pos += FLTSIZE
        return v

    def getstr(self) -> bytes:
        end = self.data.find(b"\0", self.pos)
        if end < 0:
            raise self.error(self.truncated, len(self.data))
        s = self.data[self.pos:end]
        self.pos = end + 1
        return s

    def skip(self, n: int) -> int:
        """Skip ``n`` bytes; returns the position they start at."""
        p = self.pos
        if p + n > len(self.data):
            raise self.error(self.truncated, len(self.data))
        self.pos = p + n
        return p
