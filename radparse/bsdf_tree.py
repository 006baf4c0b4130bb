"""Tensor-tree BSDF data (TensorTree3, TensorTree4), read as Radiance's libBSDF reads them (common/bsdf_t.c).

A tensor tree is a BSDF over the unit hypercube of Shirley-Chiu square coordinates: for an anisotropic
(TensorTree4) one, the incident direction's square (of its reversed x and y) then the outgoing one's; for an
isotropic (TensorTree3) one, the incident direction's distance from the normal (only [0, .5) is used) then the
outgoing direction's square after turning the incident one to azimuth 180 degrees.  Each node either branches into
2^nd children (bit i of a child's index: the upper half of dimension i) or holds a grid of 2^(nd lg) values (the
last dimension varying fastest); lookups take the value of the leaf that holds a point, with no interpolation.

``load_tree(layer, sd, nd, path)`` fills a ``radparse.bsdf.BSDF`` with ``Tree`` components (SDloadTre): a Visible
tree per side, CIE-u and CIE-v trees for colour, the smallest leaf and the largest directional-hemispherical
value (get_extrema), the diffuse minimum taken out (extract_diffuse: subtract_min_Y, or subtract_min_RGB per
sharpened primary in colour).  ``Tree.leaves()`` and ``Tree.distributions()`` give the renderer the leaves and the
cumulative distributions libBSDF's make_cdist would build for each incident cell (rpict_gpu/materials/bsdf.py puts
them on the device).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .errors import RadError

FTINY = 1e-6
FHUGE = 1e10


class Node:
    """SDNode: ``lg`` < 0 for a branch (``kids``: 2^nd nodes), else a grid of (2^lg)^nd values ``v`` (an array of
    nd axes of 2^lg, dimension 0 first)."""
    __slots__ = ("lg", "kids", "v")

    def __init__(self, lg: int, kids=None, v=None):
        self.lg, self.kids, self.v = lg, kids, v


_TOKEN = re.compile(r"[{},]|[^\s{},]+")
_REAL = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def parse_tree(text: str, nd: int, name: str, where: str) -> Node:
    """load_tree_data over the whole ScatteringData: braces around either 2^nd subtrees or a grid of values
    (white space or commas between them, negative values as 0); nothing may follow."""
    toks = _TOKEN.findall(text)
    pos = 0
    braces = np.flatnonzero(np.isin(np.asarray(toks, dtype=object), ["{", "}"]))   # for a grid's run of values

    def tok() -> str:
        return toks[pos] if pos < len(toks) else ""

    def eat(c: str) -> bool:
        nonlocal pos
        if tok() == c:
            pos += 1
            return True
        return False

    def values_one_by_one() -> list[float]:
        """load_values as libBSDF: atof after fskip, a token's rest after its number left for what follows."""
        nonlocal pos
        vals = []
        while tok() not in ("}", ""):
            m = _REAL.match(tok())
            if m is None:
                raise RadError("Real format error in tensor tree", where)
            vals.append(float(m.group(0)))
            if m.end() < len(tok()):
                toks[pos] = toks[pos][m.end():]
                break
            pos += 1
            eat(",")
        return vals

    def node() -> Node:
        nonlocal pos
        if not eat("{"):
            raise RadError("Missing '{' in tensor tree", where)
        if tok() == "{":
            st = Node(-1, [node() for _ in range(1 << nd)])
        else:
            end = braces[np.searchsorted(braces, pos)] if len(braces) and braces[-1] >= pos else len(toks)
            run = [t for t in toks[pos:end] if t != ","]
            if all(_REAL.fullmatch(t) for t in run):    # the usual case: numbers up to the next brace
                vals = [float(t) for t in run]
                pos = end
            else:
                vals = values_one_by_one()
            n = len(vals)
            lg = next((b // nd for b in range(0, 64, nd) if 1 << b == n), None)
            if lg is None:
                raise RadError("Illegal value count in tensor tree", where)
            st = Node(lg, v=np.maximum(np.asarray(vals, np.float64), 0.0).reshape((1 << lg,) * nd))
        if not eat("}"):
            raise RadError("Missing '}' in tensor tree", where)
        eat(",")
        return st

    st = node()
    if pos < len(toks):
        raise RadError(f"Extra characters at end of ScatteringData in '{name}'", where)
    return st


def tree_min(st: Node) -> float:
    """SDgetTreMin."""
    if st.lg < 0:
        return min(tree_min(k) for k in st.kids)
    return float(st.v.min())


def subtract(st: Node, val: float) -> None:
    """SDsubtractTreVal: less val everywhere, not below 0."""
    if st.lg < 0:
        for k in st.kids:
            subtract(k, val)
    else:
        st.v = np.maximum(np.float32(st.v - val), 0.0).astype(np.float64)


def avg_box(st: Node | None, bmin, bmax) -> float:
    """SDavgTreBox: the average over the box [bmin, bmax) of the unit hypercube (grid cells it touches counted
    whole)."""
    if st is None:
        return 0.0
    nd = len(bmin)
    for i in range(nd):
        if bmin[i] >= 1.0 or bmax[i] <= 0 or bmin[i] >= bmax[i]:
            return 0.0
    if st.lg < 0:
        total, wsum = 0.0, 1e-20
        for n in range((1 << nd) - 1, -1, -1):
            w = 1.0
            smin, smax = [0.0] * nd, [0.0] * nd
            for i in range(nd - 1, -1, -1):
                smin[i], smax[i] = 2.0 * bmin[i], 2.0 * bmax[i]
                if n & 1 << i:
                    smin[i] -= 1.0
                    smax[i] -= 1.0
                smin[i], smax[i] = max(smin[i], 0.0), min(smax[i], 1.0)
                if smin[i] >= smax[i]:
                    w = 0.0
                    break
                w *= smax[i] - smin[i]
            if w > 1e-10:
                total += w * avg_box(st.kids[n], smin, smax)
                wsum += w
        return total / wsum
    g = 1 << st.lg
    sl = tuple(slice(0 if bmin[i] <= 0 else int(g * bmin[i]), g if bmax[i] >= 1.0 else int(g * bmax[i] + .999999))
               for i in range(nd))
    block = st.v[sl]
    return float(block.mean()) if block.size else 0.0


def leaves(st: Node, nd: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every leaf (a grid's cells each one): (min corners (n, nd), widths (n,), values (n,)), in the order of a
    depth-first walk (children and cells in index order)."""
    los, sizes, grids = [], [], []
    bits = [tuple((n >> i) & 1 for i in range(nd)) for n in range(1 << nd)]

    def walk(s: Node, cmin: tuple, csiz: float) -> None:
        if s.lg < 0:
            csiz *= 0.5
            for n in range(1 << nd):
                walk(s.kids[n], tuple(c + csiz * b for c, b in zip(cmin, bits[n])), csiz)
            return
        grids.append(s)
        if s.lg == 0:
            los.append(np.asarray(cmin)[None, :])
            sizes.append(csiz)
            return
        g = 1 << s.lg
        idx = np.indices((g,) * nd).reshape(nd, -1).T
        los.append(np.asarray(cmin) + idx * (csiz / g))
        sizes.append(np.full(len(idx), csiz / g))

    walk(st, (0.0,) * nd, 1.0)
    lo = np.concatenate(los)
    size = np.concatenate([np.atleast_1d(z) for z in sizes])
    return lo, size, np.concatenate([s.v.reshape(-1) for s in grids])


def lookup(st: Node, pos) -> tuple[float, np.ndarray, float]:
    """SDlookupTre: the value at a position and its leaf's min corner and width."""
    pos = list(pos)
    nd = len(pos)
    corner = np.zeros(nd)
    size = 1.0
    while st.lg < 0:
        size *= 0.5
        n = 0
        for i in range(nd):
            t = int(2.0 * pos[i] >= 1.0)
            n |= t << i
            pos[i] = 2.0 * pos[i] - t
            corner[i] += t * size
        st = st.kids[n]
    g = 1 << st.lg
    cell = tuple(int(g * p) for p in pos)
    corner += np.asarray(cell) * (size / g)
    return float(st.v[cell]), corner, size / g


def _depth(*sizes: np.ndarray) -> int:
    return max(int(round(-math.log2(float(z.min())))) for z in sizes)


def _morton(ci: np.ndarray, depth: int) -> np.ndarray:
    """Z-order codes of integer corners (n, nd) at 2^depth per dimension: a dyadic cube's cells are one run."""
    nd = ci.shape[1]
    code = np.zeros(len(ci), np.uint64)
    for b in range(depth):
        for i in range(nd):
            code |= ((ci[:, i].astype(np.uint64) >> np.uint64(b)) & np.uint64(1)) << np.uint64(b * nd + i)
    return code


def box_averages(st: Node, nd: int, blo: np.ndarray, bsize: np.ndarray) -> np.ndarray:
    """avg_box over many dyadic boxes (each a leaf of some tree: corners ``blo`` (n, nd), widths ``bsize``) at once:
    over Z-order, a tree's leaves tile the line and a dyadic box is one interval of it, so each average is a
    difference of the tree's running integral (the same as avg_box's, whose cells and branches then meet a box
    whole or not at all)."""
    lo, size, val = leaves(st, nd)
    depth = _depth(size, bsize)
    scale = float(1 << depth)
    start = _morton(np.rint(lo * scale).astype(np.int64), depth)
    length = np.rint(size * scale).astype(np.uint64) ** np.uint64(nd)
    order = np.argsort(start)
    start, length, val = start[order], length[order], val[order]
    before = np.r_[0.0, np.cumsum(val * length.astype(np.float64))[:-1]]

    def integral(m: np.ndarray) -> np.ndarray:
        j = np.clip(np.searchsorted(start, m, side="right").astype(np.int64) - 1, 0, len(start) - 1)
        return before[j] + val[j] * (m - start[j]).astype(np.float64)

    b0 = _morton(np.rint(blo * scale).astype(np.int64), depth)
    blen = np.rint(bsize * scale).astype(np.uint64) ** np.uint64(nd)
    return (integral(b0 + blen) - integral(b0)) / blen.astype(np.float64)


def set_leaves(st: Node, nd: int, vals: np.ndarray) -> Node:
    """A tree of st's shape with the leaf values ``vals`` (in ``leaves``' order)."""
    k = 0

    def build(s: Node) -> Node:
        nonlocal k
        if s.lg < 0:
            return Node(-1, [build(c) for c in s.kids])
        n = s.v.size
        out = Node(s.lg, v=np.asarray(vals[k:k + n], np.float64).reshape(s.v.shape))
        k += n
        return out

    return build(st)


@dataclass
class Tree:
    """One side's tensor tree (an SDTre): the Visible tree ``y``, and for colour the CIE u' and v' trees (None:
    grey), its side (SIDEF), the smallest leaf's projected solid angle and the largest directional-hemispherical
    value (get_extrema, less the diffuse part taken out)."""
    side: str
    nd: int
    y: Node | None
    u: Node | None = None
    v: Node | None = None
    max_hemi: float = 0.0
    min_proj_sa: float = math.pi
    fixed_xy: tuple | None = None   # every value's chromaticity where the u' and v' trees were lost
    _leaves: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def color(self) -> bool:
        return self.u is not None and self.v is not None

    def leaves(self):
        """The Y tree's leaves (the module's ``leaves``), once the file is read: made once, for the forward and the
        reversed distributions and the device tables (the loader changes the values until then)."""
        if self._leaves is None:
            self._leaves = leaves(self.y, self.nd)
        return self._leaves

    def distributions(self, rev: bool):
        """make_cdist for every incident cell: a tree over the incident coordinates (the first nd - 2 of the
        hypercube, or for ``rev`` (reciprocity, anisotropic transmission only) the last two) whose leaves are the
        cells where the set of leaves a slice meets is the same, and for each cell its distribution over the
        leaves of that slice.  Returns (cell nodes: (lg, offset) pairs as the device reads them (lg -1: a branch,
        offset its first child; else offset the cell's distribution), per distribution (first entry, entries,
        cTotal, the slice's smallest and largest leaf width), per entry (the cumulative share before it, its
        leaf)).  cTotal is pi times the sum of value times width squared, as make_cdist."""
        lo, size, val = self.leaves()
        nic = self.nd - 2
        dims = slice(2, 4) if rev else slice(0, nic)
        ilo = lo[:, dims]
        nodes: list[list[int]] = []
        dists: list[tuple] = []
        entries: list[np.ndarray] = []
        cum: list[np.ndarray] = []
        nent = 0

        def cell(sel: np.ndarray, cmin: np.ndarray, w: float, at: int) -> None:
            """Node ``at`` for the incident cell [cmin, cmin + w) that leaves ``sel`` (indices) meet."""
            nonlocal nent
            if np.all(size[sel] >= w - 1e-12) or w <= 1e-9:
                weight = val[sel] * size[sel] ** 2
                total = float(weight.sum())
                nodes[at] = [0, len(dists)]
                dists.append((nent, len(sel), math.pi * total, float(size[sel].min()), float(size[sel].max())))
                entries.append(sel)
                cum.append(np.r_[0.0, np.cumsum(weight)[:-1]] / (total if total > 0.0 else 1.0))
                nent += len(sel)
                return
            first = len(nodes)
            nodes[at] = [-1, first]
            nodes.extend([0, 0] for _ in range(1 << nic))
            h = 0.5 * w
            for n in range(1 << nic):
                cm = cmin + np.array([(n >> i) & 1 for i in range(nic)], np.float64) * h
                a = ilo[sel]
                meets = np.all((a < cm + h - 1e-12) & (a + size[sel, None] > cm + 1e-12), axis=1)
                cell(sel[meets], cm, h, first + n)

        nodes.append([0, 0])
        cell(np.arange(len(val)), np.zeros(nic), 1.0, 0)
        return (np.asarray(nodes, np.int64).reshape(-1, 2), np.asarray(dists, np.float64).reshape(-1, 5),
                np.concatenate(cum) if cum else np.zeros(0), np.concatenate(entries) if entries else np.zeros(0, int))


def _extrema(t: Tree) -> None:
    """get_extrema: the smallest leaf's projected solid angle, and the largest average (times pi) over the
    outgoing coordinates of a slab of incident cells of the smallest leaf's width (at least 1/32): as avg_box's,
    each leaf adding its value times its volume in the slabs it covers (a difference array per dimension)."""
    lo, size, val = leaves(t.y, t.nd)
    step = float(size.min())                    # SDsmallestLeaf
    t.min_proj_sa = math.pi * step * step
    step = max(step, .03125)
    nic = t.nd - 2
    n = int(round(1.0 / step))
    first = np.floor(lo[:, :nic] / step + 1e-9).astype(np.int64)
    span = np.maximum(1, np.rint(size / step).astype(np.int64))
    part = val * np.where(size >= step, size ** 2, size ** t.nd / step ** nic)
    diff = np.zeros((n + 1,) * nic)
    for corner in np.ndindex(*(2,) * nic):
        at = tuple(first[:, i] + corner[i] * span for i in range(nic))
        np.add.at(diff, at, part * (-1.0) ** sum(corner))
    slab = diff
    for i in range(nic):
        slab = np.cumsum(slab, axis=i)
    slab = slab[(slice(0, n),) * nic]
    if t.nd == 3:
        slab = slab[:int(math.ceil((0.5 - FTINY) / step))]
    t.max_hemi = math.pi * float(slab.max())


def _subtract_min_y(t: Tree) -> float:
    """subtract_min_Y: the smallest value (of the used half, isotropic) taken out where it is between .01/pi and
    1.5/pi; returns it times pi."""
    vmaxmin = 1.5 / math.pi
    st = t.y
    if t.nd == 3:
        if st.lg < 0:
            vmin = min([vmaxmin] + [tree_min(st.kids[n]) for n in (0, 2, 4, 6)])
        elif st.lg:
            vmin = min(vmaxmin, float(st.v.reshape(-1)[:st.v.size // 2].min()))
        else:
            vmin = float(st.v.reshape(-1)[0])
    else:
        vmin = tree_min(st)
    vmin = float(np.float32(vmin))
    if vmin >= vmaxmin or vmin <= .01 / math.pi:
        return 0.0
    subtract(st, vmin)
    return math.pi * vmin


def _yuv_to_sharp(y, u, v) -> np.ndarray:
    """SDyuv2rgb before its primaries' weights: (Y, u', v') to sharpened RGB (c_toSharpRGB)."""
    from .bsdf import XYZ_TO_SHARP
    d = 1.0 / (6.0 * u - 16.0 * v + 12.0)
    x, yc = 9.0 * u * d, 4.0 * v * d
    xyz = np.stack([x / yc * y, y * np.ones_like(x), (1.0 - x - yc) / yc * y], axis=-1)
    return xyz @ XYZ_TO_SHARP.T


def _subtract_min_rgb(t: Tree) -> tuple[float, tuple | None]:
    """subtract_min_RGB: the smallest sharpened RGB over the Y tree's leaves (u' and v' averaged over each; the
    unused half of an isotropic tree skipped) is the diffuse part; the u' and v' trees are remade, leaf by leaf,
    for what remains, the Y tree less its Y.  An isotropic tree's new u' and v' trees, whose unused half is left
    unset, are lost (libBSDF's SDsimplifyTre returns no tree for a branch with a missing child): its values then
    take the chromaticity of the sharpened red primary (``fixed_xy``), as rpict renders them.  Returns
    (its Y times pi, its (x, y))."""
    from .bsdf import _from_sharp
    nd = t.nd

    def boxes(st: Node):
        lo, size, val = leaves(st, nd)
        keep = lo[:, 0] + 0.5 * size < 0.5 if nd == 3 else np.ones(len(val), bool)
        return lo, size, val, keep

    lo, size, val, keep = boxes(t.y)
    sharp = np.float32(_yuv_to_sharp(val[keep], box_averages(t.u, nd, lo[keep], size[keep]),
                                     box_averages(t.v, nd, lo[keep], size[keep])))
    rgb = sharp.min(axis=0) if len(sharp) else np.full(3, FHUGE)
    ymin, xy = _from_sharp(rgb)
    ymin = float(ymin)
    if ymin >= .5 * FHUGE or ymin <= .01 / math.pi:
        return 0.0, None
    new = {}
    for name in ("u", "v"):
        st = getattr(t, name)
        blo, bsize, bval, bkeep = boxes(st)
        if not bkeep.all():
            new[name] = None                    # (see the docstring: the colour lost)
            continue
        yv = box_averages(t.y, nd, blo, bsize)
        other = box_averages(t.v if name == "u" else t.u, nd, blo, bsize)
        sh = np.float32(_yuv_to_sharp(yv, bval, other) if name == "u" else _yuv_to_sharp(yv, other, bval))
        _, cxy = _from_sharp(np.maximum(sh - rgb, 1e-5 * yv[:, None]))
        den = -2.0 * cxy[:, 0] + 12.0 * cxy[:, 1] + 3.0
        new[name] = set_leaves(st, nd, np.float32((4.0 * cxy[:, 0] if name == "u" else 9.0 * cxy[:, 1]) / den))
    t.u, t.v = new["u"], new["v"]
    if t.u is None or t.v is None:
        t.u = t.v = None                        # then SDqueryTre gives Y alone, which SDevalBSDF mixes in the
        t.fixed_xy = tuple(float(c) for c in _from_sharp(np.array([1.0, 0.0, 0.0]))[1])  # component's first
    subtract(t.y, ymin)                                                                  # primary's colour
    return math.pi * ymin, tuple(float(c) for c in xy)


def extract_diffuse(t: Tree | None) -> tuple[float, tuple | None]:
    """extract_diffuse: (the Lambertian part taken out, its (x, y) or None for grey); lowers max_hemi by it."""
    if t is None:
        return 0.0, None
    if t.color:
        y, xy = _subtract_min_rgb(t)
    else:
        y, xy = _subtract_min_y(t), None
    t.max_hemi -= y
    return y, xy


def load_tree(layer, sd, nd: int, path: str, where: str) -> None:
    """SDloadTre's components: each WavelengthData of Visible, CIE-u or CIE-v, each block's direction (WINDOW
    6's names, the reverse of Radiance's sides) and angle basis (LBNL/Shirley-Chiu), its tree."""
    from .bsdf import DIRECTIONS, _child, _children, _txt
    trees: dict[str, Tree] = {}
    for wld in _children(layer, "WavelengthData"):
        comp = {"visible": "y", "cie-u": "u", "cie-v": "v"}.get(_txt(_child(wld, "Wavelength")).lower())
        if comp is None:
            continue
        for wdb in _children(wld, "WavelengthDataBlock"):
            side = DIRECTIONS.get(_txt(_child(wdb, "WavelengthDataDirection")).lower())
            if side is None:
                continue
            basis = _txt(_child(wdb, "AngleBasis"))
            if basis.lower() != "lbnl/shirley-chiu":
                raise RadError(f"{'Unsupported' if basis else 'Missing'} angle basis for BSDF '{path}'", where)
            data = _txt(_child(wdb, "ScatteringData"))
            if not data:
                raise RadError(f"Missing BSDF ScatteringData in '{path}'", where)
            st = parse_tree(data, nd, path, where)
            t = trees.setdefault(side, Tree(side, nd, None))
            setattr(t, comp, st)
            if comp == "y":
                _extrema(t)
    for side, t in trees.items():
        if t.y is not None:                     # (without one, nothing: libBSDF drops it as insignificant)
            setattr(sd, side, t)
