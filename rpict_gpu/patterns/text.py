"""brighttext, colortext and mixtext (Radiance's rt/text.c): is a point inside a glyph of the text?

Host side, ``TextSet`` lays each text pattern out as gettext does (its lines read from the arguments or from
a text file, spaced by radparse.font) and flattens the patterns, their lines and characters and their fonts'
glyph outlines into ``TextTables``.  Device side, ``text_value`` is do_text's factor for a pattern row:
intext finds the line and the character cell under the point, inglyph tests the glyph's outline by crossings
(the test point moved half a unit so that no comparison is equal), and the pattern's foreground or
background brightness or colour is chosen (a mixtext's coefficient, 1 or 0).
"""

from __future__ import annotations

import os

import numpy as np
import warp as wp

from radparse import otypes as ot
from radparse.errors import RadError, RadSystemError
from radparse.font import find_font, layout

TEXT_BRIGHT, TEXT_COLOR, TEXT_MIX = 0, 1, 2
# text.c fndx, tndx, sndx: the font's and the text's string arguments, and the spacing's real argument
_LAYOUT = {"brighttext": (TEXT_BRIGHT, 0, 1, 11), "colortext": (TEXT_COLOR, 0, 1, 15), "mixtext": (TEXT_MIX, 2, 3, 9)}


@wp.struct
class TextTables:
    kind: wp.array(dtype=wp.int32)        # per text pattern: TEXT_*,
    anchor: wp.array(dtype=wp.vec3)       # its upper left corner,
    right: wp.array(dtype=wp.vec3)        # its right and down vectors (gettext's, scaled to one cell),
    down: wp.array(dtype=wp.vec3)
    xscale: wp.array(dtype=float)         # the units per cell across (255, or mwidth + 255 |spacing|),
    line0: wp.array(dtype=wp.int32)       # its first line and number of lines,
    nlines: wp.array(dtype=wp.int32)
    glyph0: wp.array(dtype=wp.int32)      # its font's first glyph row (256 rows a font, by character code)
    line_width: wp.array(dtype=wp.int32)  # per line: its width, first character and number of characters
    line_char0: wp.array(dtype=wp.int32)
    line_nchars: wp.array(dtype=wp.int32)
    char_spc: wp.array(dtype=wp.int32)    # per character: the spacing before it, its code
    char_code: wp.array(dtype=wp.int32)
    glyph_nverts: wp.array(dtype=wp.int32)   # per glyph row: -1 where the font has no such character
    glyph_v0: wp.array(dtype=wp.int32)
    glyph_box: wp.array(dtype=wp.vec4i)      # left, right, bottom, top
    vx: wp.array(dtype=wp.int32)             # the outlines' vertices
    vy: wp.array(dtype=wp.int32)


@wp.func
def inglyph(tt: TextTables, g: int, x: float, y: float) -> int:
    """text.c inglyph: (x, y) in [0, 255) inside glyph row g's outline (crossings of the positive x axis)."""
    n = tt.glyph_nverts[g]
    if n < 0:
        return 0
    xlb = int(x)
    ylb = int(y)
    box = tt.glyph_box[g]
    if box[0] > xlb or box[1] <= xlb or box[2] > ylb or box[3] <= ylb:
        return 0
    xlb = xlb * 2 + 1                     # add 1/2 to the test point, so no comparison is equal
    ylb = ylb * 2 + 1
    v0 = tt.glyph_v0[g]
    ncross = int(0)
    i0 = v0 + n - 1                       # connect the last to the first
    for k in range(n):
        i1 = v0 + k
        p00 = tt.vx[i0]
        p01 = tt.vy[i0]
        p10 = tt.vx[i1]
        p11 = tt.vy[i1]
        if (p01 * 2 > ylb) != (p11 * 2 > ylb):
            tv = int(p00 * 2 > xlb) | (int(p10 * 2 > xlb) << 1)
            if tv == 3:
                ncross += 1
            elif tv != 0:
                a = int(p11 > p01)
                b = int((float(p01) - y) * (float(p10) - x) > (float(p00) - x) * (float(p11) - y))
                ncross += a ^ b
        i0 = i1
    return ncross & 1


@wp.func
def intext(tt: TextTables, k: int, p: wp.vec3) -> int:
    """text.c intext: is point p (world or placement coordinates) inside a glyph of text pattern k?"""
    v = p - tt.anchor[k]
    x = wp.dot(v, tt.right[k]) * tt.xscale[k]
    yd = wp.dot(v, tt.down[k])
    if x < 0.0 or yd < 0.0:
        return 0
    h = int(x)
    i = int(yd)
    x = x - float(h)
    y = (float(i + 1) - yd) * 255.0
    if i >= tt.nlines[k]:
        return 0
    ln = tt.line0[k] + i
    if h >= tt.line_width[ln]:
        return 0
    c0 = tt.line_char0[ln]
    for c in range(tt.line_nchars[ln]):
        h -= tt.char_spc[c0 + c]
        if h < 0:
            return 0
        code = tt.char_code[c0 + c]
        if h < 255 and code > 0:
            if inglyph(tt, tt.glyph0[k] + code, float(h) + x, y) != 0:
                return 1
    return 0


@wp.func
def text_value(tt: TextTables, k: int, p: wp.vec3, args: wp.array(dtype=float), a0: int) -> wp.vec3:
    """do_text's factor at p for text pattern k, whose real arguments start at args[a0]: brighttext's
    foreground or background brightness, colortext's colour, mixtext's coefficient (1 or 0)."""
    fore = intext(tt, k, p)
    kind = tt.kind[k]
    if kind == 2:                         # TEXT_MIX
        return wp.vec3(float(fore))
    if kind == 0:                         # TEXT_BRIGHT
        if fore != 0:
            return wp.vec3(args[a0 + 9])
        return wp.vec3(args[a0 + 10])
    if fore != 0:
        return wp.vec3(args[a0 + 9], args[a0 + 10], args[a0 + 11])
    return wp.vec3(args[a0 + 12], args[a0 + 13], args[a0 + 14])


class TextSet:
    """A scene's text patterns, laid out (gettext), and their fonts."""

    def __init__(self, searchpath: str | None = None, cwd: str | None = None):
        self.searchpath, self.cwd = searchpath, cwd
        self.patterns: list[dict] = []
        self.fonts: dict[str, tuple[object, int]] = {}     # name -> (Font, its first glyph row)

    def add(self, scene, obj: int) -> int:
        """Text pattern ``obj`` of ``scene`` laid out; its index."""
        name = ot.OTYPES[int(scene.otype[obj])]
        kind, fi, ti, si = _LAYOUT[name]
        what, where = scene.describe(obj), scene.where(obj)
        sargs = [str(a) for a in scene.sargs[obj]]
        reals = np.asarray(scene.reals(obj), np.float64)
        if len(sargs) - ti < 1 or len(reals) < si:
            raise RadError(f"{what}: bad # arguments", where)
        R, D = reals[3:6], reals[6:9]
        dxr = np.cross(D, R)
        right = np.cross(dxr, D)
        d = right @ right
        if d <= 1e-24:
            raise RadError(f"{what}: illegal motion vector", where)
        right = right * (D @ D / d)
        down = np.cross(R, dxr)
        down = down * (R @ R / (down @ down))
        if len(sargs) - ti > 1:                        # a single line: the words, one space between
            lines = [" ".join(sargs[ti + 1:]).encode("latin-1", "replace")]
        else:
            from radparse.instance import getpath, getrlibpath
            sp = getrlibpath() if self.searchpath is None else self.searchpath
            path = getpath(sargs[ti], sp, os.R_OK, cwd=self.cwd)
            if path is None:
                raise RadSystemError(f'cannot find text file "{sargs[ti]}"', where)
            try:
                data = open(path, "rb").read()
            except OSError as e:
                raise RadSystemError(f'cannot open text file "{path}": {e.strerror}', where) from None
            lines = [ln[:-1] if ln.endswith(b"\n") else ln for ln in data.splitlines(keepends=True)]
            lines = [ln[:511] for ln in lines]         # fgets into a 512-byte buffer
        fname = sargs[fi]
        if fname not in self.fonts:
            base = 256 * len(self.fonts)
            self.fonts[fname] = (find_font(fname, self.searchpath, self.cwd), base)
        font, base = self.fonts[fname]
        spacing = float(reals[si]) if si < len(reals) else 0.0
        laid = [layout(ln, font, spacing) for ln in lines]
        xscale = font.mwidth + 255.0 * abs(spacing) if si < len(reals) else 255.0
        self.patterns.append(dict(kind=kind, anchor=reals[0:3], right=right, down=down, xscale=xscale,
                                  lines=[(ln, sp, w) for ln, (sp, w) in zip(lines, laid)], glyph0=base))
        return len(self.patterns) - 1

    def tables(self, device) -> TextTables:
        """The text patterns on the device (anchors in world or placement coordinates, as the point a pattern
        row sees: patterns.apply pattern_ray)."""
        i1 = lambda a: wp.array(np.asarray(a, np.int32).reshape(-1), dtype=wp.int32, device=device)  # noqa: E731
        f3 = lambda a: wp.array(np.asarray(a, np.float32).reshape(-1, 3), dtype=wp.vec3, device=device)  # noqa: E731
        t = TextTables()
        pats = self.patterns
        t.kind = i1([p["kind"] for p in pats])
        t.anchor = f3([p["anchor"] for p in pats])
        t.right = f3([p["right"] for p in pats])
        t.down = f3([p["down"] for p in pats])
        t.xscale = wp.array(np.array([p["xscale"] for p in pats], np.float32), dtype=float, device=device)
        t.glyph0 = i1([p["glyph0"] for p in pats])
        line0, nlines, width, char0, nchars, spc, code = [], [], [], [], [], [], []
        for p in pats:
            line0.append(len(width))
            nlines.append(len(p["lines"]))
            for text, sp, w in p["lines"]:
                width.append(w)
                char0.append(len(spc))
                nchars.append(len(text))
                spc += sp[:len(text)]
                code += list(text)
        t.line0, t.nlines = i1(line0), i1(nlines)
        t.line_width, t.line_char0, t.line_nchars = i1(width), i1(char0), i1(nchars)
        t.char_spc, t.char_code = i1(spc), i1(code)
        nverts = np.full(256 * len(self.fonts), -1, np.int32)
        v0 = np.zeros(256 * len(self.fonts), np.int32)
        box = np.zeros((256 * len(self.fonts), 4), np.int32)
        vx, vy = [], []
        for font, base in self.fonts.values():
            for c, g in font.glyphs.items():
                nverts[base + c] = len(g.verts)
                v0[base + c] = len(vx)
                box[base + c] = (g.left, g.right, g.bottom, g.top)
                vx += [x for x, _ in g.verts]
                vy += [y for _, y in g.verts]
        t.glyph_nverts, t.glyph_v0 = i1(nverts), i1(v0)
        t.glyph_box = wp.array(box.reshape(-1, 4), dtype=wp.vec4i, device=device)
        t.vx, t.vy = i1(vx), i1(vy)
        return t
