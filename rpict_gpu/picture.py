"""Radiance pictures (RGBE / XYZE), as ``common/color.c`` and ``header.c``.

Writing follows ``setcolr`` (truncation, not rounding) and ``fwritecolrs``
(new-style run-length scanlines for widths 17..32767, flat otherwise), so the
bytes after the header equal Radiance's for the same floats.  Reading takes
both run-length styles, any resolution orientation, and reports EXPOSURE.

Arrays are (height, width, 3) float32 with row 0 the top scanline, the
standard ``-Y height +X width`` orientation.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field

import numpy as np

MINELEN, MAXELEN, MINRUN = 17, 0x7FFF, 4


# ---- RGBE (setcolr / colr_color) -------------------------------------------
def float_to_rgbe(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) floats -> (..., 4) uint8, exactly as setcolr."""
    rgb = np.asarray(rgb, dtype=np.float64)
    d = rgb.max(axis=-1)
    m, e = np.frexp(d)
    ok = d > 1e-32
    scale = np.where(ok, m * 256.0 / np.where(ok, d, 1.0), 0.0)
    out = np.zeros(rgb.shape[:-1] + (4,), dtype=np.uint8)
    # (c > 0) * (int)(c * d'), truncation toward zero
    v = np.where(rgb > 0, np.trunc(rgb * scale[..., None]), 0.0)
    out[..., :3] = np.where(ok[..., None], v, 0).astype(np.uint8)
    out[..., 3] = np.where(ok, e + 128, 0).astype(np.uint8)
    return out


def rgbe_to_float(colr: np.ndarray) -> np.ndarray:
    """(..., 4) uint8 -> (..., 3) float32, exactly as colr_color: (b + .5) 2^(e-136)."""
    colr = np.asarray(colr)
    e = colr[..., 3].astype(np.int32)
    f = np.where(e > 0, np.ldexp(1.0, e - (128 + 8)), 0.0)
    return ((colr[..., :3].astype(np.float64) + 0.5) * f[..., None]).astype(np.float32)


# ---- scanlines (fwritecolrs / freadcolrs) ----------------------------------
def _rle_plane(p: np.ndarray, out: list) -> None:
    """Run-length code one byte plane of a scanline as fwritecolrs does.

    The C loop walks runs of equal bytes (pieces of at most 127); a piece of
    MINRUN or more is written as a run, everything between runs as literals
    in chunks of 128, except a gap of 2-3 equal bytes, written as a short run.
    The pieces are found with numpy, so the Python loop is per run, not per
    byte."""
    n = len(p)
    # maximal runs of equal bytes
    change = np.flatnonzero(p[1:] != p[:-1]) + 1
    starts = np.concatenate(([0], change))
    lens = np.diff(np.concatenate((starts, [n])))
    long_starts, long_lens = [], []
    for s, ln in zip(starts[lens >= MINRUN].tolist(), lens[lens >= MINRUN].tolist()):
        # a long maximal run splits into pieces of 127; a short tail piece
        # (< MINRUN) joins the following gap
        while ln >= MINRUN:
            c = min(ln, 127)
            long_starts.append(s)
            long_lens.append(c)
            s += c
            ln -= c
    j = 0
    pb = p.tobytes()
    for beg, cnt in zip(long_starts + [n], long_lens + [0]):
        gap = beg - j
        if 1 < gap < MINRUN and pb[j:beg] == pb[j:j + 1] * gap:
            out.append(bytes((128 + gap, pb[j])))
            j = beg
        while j < beg:
            c2 = min(beg - j, 128)
            out.append(bytes((c2,)))
            out.append(pb[j:j + c2])
            j += c2
        if cnt:
            out.append(bytes((128 + cnt, pb[beg])))
            j = beg + cnt


def encode_scanline(colr: np.ndarray) -> bytes:
    """One scanline of (width, 4) uint8 -> bytes, as fwritecolrs."""
    w = len(colr)
    if w < MINELEN or w > MAXELEN:
        return colr.tobytes()
    out = [bytes((2, 2, w >> 8, w & 255))]
    for i in range(4):
        _rle_plane(np.ascontiguousarray(colr[:, i]), out)
    return b"".join(out)


def _read_scanline(f, w: int, prev: np.ndarray | None) -> np.ndarray:
    """freadcolrs: new-style or old-style run-length scanline."""
    if w < MINELEN or w > MAXELEN:
        return _read_old(f, w, prev, b"")
    head = f.read(4)
    if len(head) < 4:
        raise ValueError("truncated picture")
    if head[0] != 2 or head[1] != 2 or head[2] & 0x80:
        return _read_old(f, w, prev, head)
    if (head[2] << 8 | head[3]) != w:
        raise ValueError("scanline length mismatch")
    line = np.empty((w, 4), dtype=np.uint8)
    for i in range(4):
        plane = bytearray()
        while len(plane) < w:
            code = f.read(1)
            if not code:
                raise ValueError("truncated picture")
            c = code[0]
            if c > 128:
                v = f.read(1)
                if not v:
                    raise ValueError("truncated picture")
                plane += v * (c & 127)
            else:
                lit = f.read(c)
                if len(lit) < c:
                    raise ValueError("truncated picture")
                plane += lit
        if len(plane) != w:
            raise ValueError("run-length overrun in scanline")
        line[:, i] = np.frombuffer(bytes(plane), dtype=np.uint8)
    return line


def _read_old(f, w: int, prev, head: bytes) -> np.ndarray:
    """oldreadcolrs: flat RGBE with (1,1,1,n) repeat codes."""
    line = np.empty((w, 4), dtype=np.uint8)
    buf = head
    i = 0
    rshift = 0
    last = prev[-1] if prev is not None and len(prev) else np.zeros(4, np.uint8)
    while i < w:
        need = 4 - len(buf)
        if need > 0:
            more = f.read(need)
            if len(more) < need:
                raise ValueError("truncated picture")
            buf += more
        px, buf = buf[:4], buf[4:]
        if px[0] == 1 and px[1] == 1 and px[2] == 1:
            cnt = px[3] << rshift
            if i + cnt > w:
                raise ValueError("run-length overrun in scanline")
            line[i:i + cnt] = last
            i += cnt
            rshift += 8
        else:
            line[i] = np.frombuffer(px, dtype=np.uint8)
            last = line[i].copy()
            i += 1
            rshift = 0
    return line


# ---- header and resolution --------------------------------------------------
def resolution_line(width: int, height: int) -> bytes:
    """fprtresolu for the standard orientation: ``-Y %8d +X %8d``."""
    return b"-Y %8d +X %8d\n" % (height, width)


@dataclass
class Picture:
    """A picture read from a file: pixels, header lines and what they say."""

    pixels: np.ndarray                 # (height, width, 3) float32, row 0 = top
    header: list[str] = field(default_factory=list)
    format: str = "32-bit_rle_rgbe"
    exposure: float = 1.0              # product of EXPOSURE= lines
    view: str | None = None            # the last VIEW= line's value
    pixaspect: float = 1.0


_RES = re.compile(rb"([-+])([XY])\s+(\d+)\s+([-+])([XY])\s+(\d+)\s*$")


def read_picture(source) -> Picture:
    """Read a Radiance picture from a path, bytes or a binary file object."""
    if isinstance(source, (bytes, bytearray)):
        f = io.BytesIO(source)
    elif hasattr(source, "read"):
        f = source
    else:
        f = open(source, "rb")
    try:
        return _read(f)
    finally:
        if f is not source:
            f.close()


def _read(f) -> Picture:
    """header.c getheader and checkheader, then the scanlines: the header ends at its first blank line;
    its "#?RADIANCE" line is optional (old pictures start with the command that made them), and a header
    without FORMAT= is read as RGBE, as checkheader lets it be."""
    header: list[str] = []
    while True:
        line = f.readline()
        if not line:
            raise ValueError("bad picture header (no blank line)")
        if line in (b"\n", b"\r\n"):
            break
        header.append(line.rstrip(b"\r\n").decode("latin-1"))
    pic = Picture(pixels=np.zeros((0, 0, 3), np.float32), header=header)
    for h in header:
        if h.startswith("FORMAT="):
            pic.format = h[7:].strip()
        elif h.startswith("EXPOSURE="):
            pic.exposure *= float(h[9:])
        elif h.startswith("VIEW="):
            pic.view = h[5:].strip()
        elif h.startswith("PIXASPECT="):
            pic.pixaspect *= float(h[10:])
    if pic.format not in ("32-bit_rle_rgbe", "32-bit_rle_xyze"):
        raise ValueError(f"unsupported picture format {pic.format}")
    m = _RES.match(f.readline())
    if not m:
        raise ValueError("bad picture resolution line")
    s1, a1, n1, s2, a2, n2 = m.groups()
    n1, n2 = int(n1), int(n2)
    if a1 == a2:
        raise ValueError("bad picture resolution line")
    # the first axis named is the major (scanline) one
    nscan, w = n1, n2
    rows = np.empty((nscan, w, 4), dtype=np.uint8)
    prev = None
    for y in range(nscan):
        rows[y] = prev = _read_scanline(f, w, prev)
    pix = rgbe_to_float(rows)
    # to the standard orientation: rows top to bottom, columns left to right
    if a1 == b"Y":
        img = pix
        if s1 == b"+":          # first scanline is the bottom row
            img = img[::-1]
        if s2 == b"-":
            img = img[:, ::-1]
    else:                       # column-major: each scanline is a column
        img = np.transpose(pix, (1, 0, 2))
        if s1 == b"-":
            img = img[:, ::-1]
        if s2 == b"+":
            img = img[::-1]
    pic.pixels = np.ascontiguousarray(img)
    return pic


def _resolution_after_header(f):
    """The resolution line's match after a picture's header (getheader, then fgetsresolu), or None."""
    while True:
        line = f.readline()
        if not line:
            return None
        if line in (b"\n", b"\r\n"):
            break
    m = _RES.match(f.readline())
    return m if m and m.group(2) != m.group(5) else None


def picture_size(path: str):
    """A picture's (width, height), or None."""
    with open(path, "rb") as f:
        m = _resolution_after_header(f)
    if m is None:
        return None
    s1, a1, n1, s2, a2, n2 = m.groups()
    return (int(n2), int(n1)) if a1 == b"Y" else (int(n1), int(n2))


def salvage_scanlines(path: str, width: int, height: int):
    """rpict's salvage: the complete scanlines (from the top) of a picture a killed rpict left, as floats
    (n, width, 3), or None where its header or resolution line cannot be read.  Raises ValueError for another
    resolution."""
    with open(path, "rb") as f:
        m = _resolution_after_header(f)
        if m is None:
            return None
        if int(m.group(3)) != height or int(m.group(6)) != width:
            raise ValueError("resolution mismatch")
        rows, prev = [], None
        for _ in range(height):
            try:
                prev = _read_scanline(f, width, prev)
            except (ValueError, EOFError, IndexError):
                break
            rows.append(prev)
    return rgbe_to_float(np.asarray(rows, np.uint8).reshape(len(rows), width, 4))


def write_picture(f, pixels: np.ndarray, header_lines: list[str], fmt: str = "32-bit_rle_rgbe",
                  height: int | None = None) -> None:
    """Write a picture: the header lines (the first should be ``#?RADIANCE``),
    FORMAT=, a blank line, the resolution line and run-length scanlines.  With
    ``height`` larger than the rows given, the resolution line says ``height``
    and only the rows given follow, top first: a killed rpict's picture, which
    -r and -ro recover."""
    h, w, _ = pixels.shape
    head = "".join(line + "\n" for line in header_lines) + f"FORMAT={fmt}\n\n"
    colr = float_to_rgbe(pixels)
    parts = [head.encode("latin-1"), resolution_line(w, max(h, height or 0))]
    parts.extend(encode_scanline(colr[y]) for y in range(h))
    f.write(b"".join(parts))


# ---- other formats through OpenImageIO --------------------------------------
OIIO_FORMATS = {".exr": "float", ".tif": "float", ".tiff": "float", ".png": "uint8"}


def tone_map_srgb(pixels: np.ndarray) -> np.ndarray:
    """A display picture for PNG: the log-average luminance to 0.18, then
    the sRGB curve, clipped (a global operator, like pcond without -h)."""
    lum = 0.265074126 * pixels[..., 0] + 0.670114631 * pixels[..., 1] + 0.064811243 * pixels[..., 2]
    lum = lum[lum > 0]
    key = float(np.exp(np.mean(np.log(lum)))) if lum.size else 1.0
    v = np.clip(pixels * (0.18 / key), 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)


def write_oiio(path: str, pixels: np.ndarray, header_lines: list[str], view: str | None) -> None:
    """Write .exr/.tif (32-bit float RGB radiance) or .png (tone mapped,
    8-bit sRGB) through OpenImageIO, with the view and the header in the
    metadata.  The file must not exist: it is written under a temporary
    name and linked into place, so an existing file is never clobbered."""
    import os

    import OpenImageIO as oiio

    ext = os.path.splitext(path)[1].lower()
    kind = OIIO_FORMATS[ext]
    h, w, _ = pixels.shape
    spec = oiio.ImageSpec(w, h, 3, oiio.UINT8 if kind == "uint8" else oiio.FLOAT)
    spec.attribute("ImageDescription", "\n".join(header_lines))
    spec.attribute("Software", "rpict-gpu")
    if view:
        spec.attribute("radiance:view", view)
    data = (np.round(tone_map_srgb(pixels) * 255.0).astype(np.uint8) if kind == "uint8"
            else np.ascontiguousarray(pixels, dtype=np.float32))
    tmp = f"{path}.tmp{os.getpid()}{ext}"
    out = oiio.ImageOutput.create(tmp)
    if out is None or not out.open(tmp, spec):
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    ok = out.write_image(data)
    out.close()
    try:
        if not ok:
            raise OSError(f"cannot write {path}: {oiio.geterror()}")
        os.link(tmp, path)          # fails if path exists: never clobbers
    finally:
        os.unlink(tmp)
