"""Radiance ambient files (-af), as rt/ambio.c and ambient.c write and read
them: a header (the render options, SOFTWARE=, the date, WAVELENGTH_SPLITS=,
NCOMP=, FORMAT=Radiance_ambval), the magic 561 in two bytes, then 67-byte
records: level (1 byte), weight, position (3), the normal and u axis as
common/dircode.c codes (4 bytes each), radii (2), position and rotation
gradients (2 + 2), the leak flags (4) and the value as RGBE, every real a
portable 5-byte float (common/portio.c).  Appends hold an exclusive lock on
the file, as Radiance's do, so concurrent writers do not interleave.

Damaged files, as ambient.c setambient and ambio.c ambvalOK: a foreign
header or a wrong magic number stops the render before anything is written;
a partial record at the end is left out and cut off before the next append
(as setambient's ftruncate, so appended records stay aligned); records that
fail ambvalOK are left out with a warning.  Radiance stops reading at the
first bad record and truncates the rest; we keep reading past it and never
remove whole records, so a file shared with Radiance loses nothing."""

from __future__ import annotations

import fcntl
import os
import time

import numpy as np

from radparse.errors import RadError
from radparse.portio import FLTSIZE, decode_flts, putflt, putint
from ..picture import float_to_rgbe, rgbe_to_float

AMBMAGIC = 561
RECSIZE = 1 + FLTSIZE + 3 * FLTSIZE + 4 + 4 + 6 * FLTSIZE + 4 + 4       # 67
FHUGE = 1e10                      # rtmath.h
DCSCALE = 11584.5                 # dircode.c: ((1<<13)-.5)*sqrt(2)
FXNEG, FYNEG, FZNEG, F1X, F2Z, F1SFT, F2SFT, FMASK = 0o1, 0o2, 0o4, 0o10, 0o20, 5, 18, 0x1fff


def encodedir(v) -> int:
    """dircode.c encodedir for a unit vector."""
    dc = 0
    cd = [0, 0, 0]
    for i in range(3):
        if v[i] < 0.0:
            cd[i] = int(v[i] * -DCSCALE + 0.5)
            dc |= FXNEG << i
        else:
            cd[i] = int(v[i] * DCSCALE + 0.5)
    if not (cd[0] | cd[1] | cd[2]):
        return 0
    if cd[0] <= cd[1]:
        dc |= F1X | cd[0] << F1SFT
        cm = cd[1]
    else:
        dc |= cd[1] << F1SFT
        cm = cd[0]
    if cd[2] <= cm:
        dc |= F2Z | cd[2] << F2SFT
    else:
        dc |= cm << F2SFT
    return dc or F1X


def decodedir(dc: np.ndarray) -> np.ndarray:
    """dircode.c decodedir for an array of codes (0 is the zero vector)."""
    dc = np.asarray(dc, np.int64) & 0xffffffff
    d1 = (dc >> F1SFT & FMASK) / DCSCALE
    d2 = (dc >> F2SFT & FMASK) / DCSCALE
    der = np.sqrt(np.maximum(0.0, 1.0 - d1 * d1 - d2 * d2))
    f1x, f2z = (dc & F1X) != 0, (dc & F2Z) != 0
    out = np.empty((len(dc), 3))
    a = np.where(f2z, der, d2)          # the second axis (y if F1X else x)
    b = np.where(f2z, d2, der)          # z
    out[:, 0] = np.where(f1x, d1, a)
    out[:, 1] = np.where(f1x, a, d1)
    out[:, 2] = b
    for i, f in enumerate((FXNEG, FYNEG, FZNEG)):
        out[:, i] = np.where(dc & f, -out[:, i], out[:, i])
    out[dc == 0] = 0.0
    return out


def header(options_line: str) -> bytes:
    """ambient.c initambfile's header and the magic number."""
    now = time.strftime("%Y:%m:%d %H:%M:%S", time.localtime())
    gmt = time.strftime("%Y:%m:%d %H:%M:%S", time.gmtime())
    text = (f"#?RADIANCE\n{options_line}\nSOFTWARE= rpict-gpu (RADIANCE 6.0a)\nCAPDATE= {now}\nGMT= {gmt}\n"
            "WAVELENGTH_SPLITS= 780 588 480 380\nNCOMP=3\nFORMAT=Radiance_ambval\n\n")
    return text.encode() + putint(AMBMAGIC, 2)


def pack(rec: dict) -> bytes:
    """The records of ``rec`` (RecordStore.numpy()'s arrays) as file bytes."""
    out = bytearray()
    colr = float_to_rgbe(np.asarray(rec["val"], np.float32).reshape(-1, 3))
    for i in range(len(rec["val"])):
        out += putint(int(rec["lvl"][i]), 1) + putflt(float(rec["weight"][i]))
        for c in rec["pos"][i]:
            out += putflt(float(c))
        out += putint(encodedir(rec["ndir"][i]), 4) + putint(encodedir(rec["udir"][i]), 4)
        for pair in ("rad", "gpos", "gdir"):
            out += putflt(float(rec[pair][i][0])) + putflt(float(rec[pair][i][1]))
        out += putint(0, 4) + bytes(colr[i].tolist())
    return bytes(out)


def records_start(data: bytes) -> int:
    """Offset of the first record in an ambient file's bytes (after its header
    and magic number), or -1 where there is no complete header."""
    end = data.find(b"\n\n")
    return -1 if end < 0 else end + 4


def append_records(path: str, options_line: str, rec: dict, notes: list | None = None) -> None:
    """Append records to ambient file ``path`` (written with its header if new or empty),
    under an exclusive lock.  A partial record left at the end by an
    interrupted writer is cut off first (setambient), so the new ones stay
    readable; ``notes`` gets a line saying so."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o666)
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX)
        size = os.fstat(fd).st_size
        if size == 0:
            os.write(fd, header(options_line))
        else:
            with open(path, "rb") as f:          # the header's end: 64 kB is more than any header
                start = records_start(f.read(1 << 16))
            tail = (size - start) % RECSIZE if start >= 0 else 0
            if tail:
                os.ftruncate(fd, size - tail)
                if notes is not None:
                    notes.append(f'cut off a partial record ({tail} bytes) at the end of ambient file "{path}"')
        data = pack(rec)
        if data:
            os.write(fd, data)
    finally:
        try:
            fcntl.lockf(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)


def read_records(path: str, notes: list | None = None) -> dict:
    """The records of ambient file ``path`` (as RecordStore arrays).  A
    truncated last record and records that fail ambvalOK are left out,
    each with a line in ``notes``; a foreign file is a RadError."""
    with open(path, "rb") as f:
        data = f.read()
    if not data:
        return _empty()
    end = data.find(b"\n\n")
    if not data.startswith(b"#?RADIANCE") or end < 0:
        raise RadError("not a Radiance ambient file", path)
    head = data[:end].decode("latin-1")
    if "FORMAT=Radiance_ambval" not in head:
        raise RadError("not a Radiance ambient file (no FORMAT=Radiance_ambval)", path)
    if "NCOMP=" in head and "NCOMP=3" not in head:
        raise RadError("ambient file of other than 3 colour components", path)
    body = data[end + 2:]
    if len(body) < 2 or int.from_bytes(body[:2], "big") != AMBMAGIC:
        raise RadError("bad magic number in ambient file", path)
    body = body[2:]
    n = len(body) // RECSIZE
    if len(body) % RECSIZE and notes is not None:
        notes.append(f'ignoring a partial record ({len(body) % RECSIZE} bytes) at the end of ambient file '
                     f'"{path}" (corrupted)')
    b = np.frombuffer(body[:n * RECSIZE], np.uint8).reshape(n, RECSIZE)
    o = 0

    def take(k):
        nonlocal o
        v = b[:, o:o + k]
        o += k
        return v

    lvl = take(1)[:, 0].astype(np.int32)
    weight = decode_flts(np.ascontiguousarray(take(FLTSIZE)).ravel())
    pos = decode_flts(np.ascontiguousarray(take(3 * FLTSIZE)).ravel()).reshape(n, 3)
    codes = lambda raw: raw.astype(np.int64) @ np.array([1 << 24, 1 << 16, 1 << 8, 1])   # noqa: E731
    ndir = decodedir(codes(take(4)))
    udir = decodedir(codes(take(4)))
    rest = decode_flts(np.ascontiguousarray(take(6 * FLTSIZE)).ravel()).reshape(n, 6)
    take(4)                                             # corral: not used (see cache.py)
    val = rgbe_to_float(np.ascontiguousarray(take(4)))
    rec = {"pos": pos.astype(np.float32), "ndir": ndir.astype(np.float32), "udir": udir.astype(np.float32),
           "val": val.astype(np.float32).reshape(n, 3), "lvl": lvl, "weight": weight.astype(np.float32),
           "rad": rest[:, 0:2].astype(np.float32), "gpos": rest[:, 2:4].astype(np.float32),
           "gdir": rest[:, 4:6].astype(np.float32)}
    good = values_ok(pos, ndir, udir, weight, rest[:, 0:2], rest[:, 2:6], val.reshape(n, 3))
    if not good.all() and notes is not None:
        notes.append(f'ignoring {int((~good).sum())} bad values in ambient file "{path}" (corrupted)')
    return {k: v[good] for k, v in rec.items()}


def values_ok(pos, ndir, udir, weight, rad, grads, val) -> np.ndarray:
    """ambio.c ambvalOK for arrays of records: which are consistent."""
    with np.errstate(invalid="ignore"):
        ok = np.all(np.abs(pos) <= FHUGE, axis=1)               # badvec: NaN fails every comparison
        ok &= np.any(ndir != 0, axis=1) & np.any(udir != 0, axis=1)
        ok &= (weight > 0) & (weight <= 1)
        ok &= np.all((rad > 0) & (rad < FHUGE), axis=1) & (rad[:, 0] <= rad[:, 1] + 1e-6)
        ok &= np.all(np.abs(grads) <= FHUGE, axis=1)
        ok &= np.all((val >= 0) & (val < FHUGE), axis=1)
    return ok


def _empty() -> dict:
    z3 = np.zeros((0, 3), np.float32)
    z2 = np.zeros((0, 2), np.float32)
    return {"pos": z3, "ndir": z3, "udir": z3, "val": z3, "lvl": np.zeros(0, np.int32),
            "weight": np.zeros(0, np.float32), "rad": z2, "gpos": z2, "gdir": z2}
