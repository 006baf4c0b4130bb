"""Radiance's polygonal fonts and text layout (common/font.c): getfont, and the
three spacings of a text line, uniftext, squeeztext and proptext.

A font file is integers: for each glyph its character code (1 to 255), its
number of vertices, then that many (x, y) pairs in [0, 255]; ``#`` starts a
comment to the end of its line (fgetval).  A glyph of no vertices is a
space.  A line's spacing is the distance before each of its characters (in
glyph units, 255 to a character cell); its width their sum.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from .errors import RadError, RadSystemError


@dataclass
class Glyph:
    verts: list[tuple[int, int]]
    left: int = 128
    right: int = 128
    bottom: int = 128
    top: int = 128


@dataclass
class Font:
    name: str
    glyphs: dict[int, Glyph] = field(default_factory=dict)
    mwidth: int = 0
    mheight: int = 0


def _integers(text: str, path: str):
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        for w in line.split():
            try:
                yield int(w)
            except ValueError:
                raise RadError(f'non-integer in font file "{path}"') from None


def read_font(path: str, name: str | None = None) -> Font:
    """font.c getfont: the font in file ``path``, with its mean glyph width and height."""
    try:
        text = open(path, errors="replace").read()
    except OSError as e:
        raise RadSystemError(f'cannot open font file "{path}": {e.strerror}') from None
    f = Font(name or path)
    it = _integers(text, path)
    wsum = hsum = ngly = 0
    for gn in it:
        if not 1 <= gn <= 255:
            raise RadError(f'illegal character ({gn}) in font file "{path}"')
        if gn in f.glyphs:
            raise RadError(f'duplicate character ({gn}) in font file "{path}"')
        nv = next(it, None)
        if nv is None or not 0 <= nv <= 32000:
            raise RadError(f'bad # vertices for character ({gn}) in font file "{path}"')
        g = Glyph([])
        for _ in range(nv):
            x, y = next(it, None), next(it, None)
            if x is None or y is None or not (0 <= x <= 255 and 0 <= y <= 255):
                raise RadError(f'bad vertex for character ({gn}) in font file "{path}"')
            g.verts.append((x, y))
            # font.c follows the limits with else-ifs from 128: a first x below 128 never raises right
            if x < g.left:
                g.left = x
            elif x > g.right:
                g.right = x
            if y < g.bottom:
                g.bottom = y
            elif y > g.top:
                g.top = y
        if g.right - g.left and g.top - g.bottom:
            ngly += 1
            wsum += g.right - g.left
            hsum += g.top - g.bottom
        f.glyphs[gn] = g
    if ngly:
        f.mwidth, f.mheight = wsum // ngly, hsum // ngly
    return f


def find_font(name: str, searchpath: str | None = None, cwd: str | None = None) -> Font:
    """getfont's file, found through RAYPATH."""
    from .instance import getpath, getrlibpath
    path = getpath(name, getrlibpath() if searchpath is None else searchpath, os.R_OK, cwd=cwd)
    if path is None:
        raise RadSystemError(f'cannot find font file "{name}"')
    return read_font(path, name)


def uniftext(line: bytes, f: Font) -> tuple[list[int], int]:
    """Uniform spacing: a cell of 255 per character the font has, 0 for others."""
    sp = [0]
    for c in line:
        sp.append(255 if c in f.glyphs else 0)
    return sp, sum(sp)


def squeeztext(line: bytes, f: Font, cis: int) -> tuple[list[int], int]:
    """Each character's own width plus ``cis`` between them (font.c squeeztext)."""
    sp = [0] * (len(line) + 1)
    k = 0
    i = 0
    gp = None
    while i < len(line):
        gp = f.glyphs.get(line[i])
        i += 1
        if gp is not None:
            break
        sp[k] = 0
        k += 1
    cis //= 2
    sp[k] = cis
    linelen = 0
    while gp is not None:
        if gp.verts:                     # a regular character
            sp[k] += cis - gp.left
            linelen += sp[k]
            k += 1
            sp[k] = gp.right + cis
        else:                            # a space
            linelen += sp[k]
            k += 1
            sp[k] = f.mwidth
        gp = None
        while i < len(line):
            gp = f.glyphs.get(line[i])
            i += 1
            if gp is not None:
                break
            linelen += sp[k]
            k += 1
            sp[k] = 0
    sp[k] += cis
    linelen += sp[k]
    return sp, linelen


def proptext(line: bytes, f: Font, cis: int, nsi: int) -> tuple[list[int], int]:
    """Proportional spacing: squeezed, then each run between indents stretched to its characters' mean
    width plus ``cis`` (font.c proptext)."""
    sp, _ = squeeztext(line, f, cis)
    width = sp[0]
    s = 1                                # index into sp of the current position
    t = 0                                # index into line
    n = len(line)
    while t < n:
        length = alen = 0
        nsp = s
        end = t
        tab = t
        while end < n:
            tab = end + 1
            alen += sp[nsp]
            nsp += 1
            if line[end] in f.glyphs:
                while tab < n and (g := f.glyphs.get(line[tab])) is not None and not g.verts:
                    alen += sp[nsp]      # tab in
                    nsp += 1
                    tab += 1
                length += tab - end
            if nsi and tab - end > nsi:
                break
            end = tab
        length *= f.mwidth + cis
        width += length
        length -= alen
        while s < nsp:
            a = int(length / (nsp - s))  # C's integer division truncates toward zero
            sp[s] += a
            s += 1
            length -= a
        t = tab
    return sp, width


def layout(line: bytes, f: Font, spacing: float) -> tuple[list[int], int]:
    """text.c gettext: the spacing of one line for the pattern's spacing argument (0 uniform, negative
    squeezed, positive proportional)."""
    i = int(spacing * 255.0)
    if i < 0:
        return squeeztext(line, f, -i)
    if i > 0:
        return proptext(line, f, i, 3)
    return uniftext(line, f)
