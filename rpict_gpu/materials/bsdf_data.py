"""The device tables of a scene's BSDF files (radparse/bsdf.py, radparse/bsdf_tree.py): ``bsdf_tables`` packs
every file, its Klems matrices or its tensor trees, into the two arrays of ``BsdfTables``; the small accessors
here read a file's components and Lambertian parts.  Klems matrices are evaluated and sampled in bsdf.py, tensor
trees in bsdf_tree.py."""

from __future__ import annotations

import numpy as np
import warp as wp


@wp.struct
class BsdfTables:
    """Every BSDF file of a scene in two arrays (few fields: SceneGPU, which holds this, is copied into every
    call of an out-of-line function, each array field adding to the compiled code): ``ints`` and ``flts``, laid
    out from the offsets here.  Per file (i_file: 4 ints, f_file: 4 floats): its rf, rb, tf, tb matrices (-1 none)
    and Lambertian parts (rLambFront, rLambBack, tLambFront, tLambBack).  Per matrix (i_comp: COMP_INTS ints,
    f_comp: 2 floats): where its values (value[o * ninc + i]), its cumulative distributions (per incident patch
    nout + 1 values, then per outgoing patch ninc + 1: reciprocity) and their totals are in flts, ninc, nout, its
    two bases and sign flips; its maxHemi and minProjSA.  Per basis (i_basis: 3): its first latitude, their
    number and its first patch's entry at i_plat (each patch's latitude); per latitude (i_lat: 2 ints, f_lat: 2
    floats; nlat + 1 per basis, the last 90 degrees with no patches): its patches and first patch, its lower
    bound (degrees) and a patch's projected solid angle.  A tensor tree's component (C_KIND its dimensions, 3 or
    4) has instead the root nodes of its trees (T_*: Y, u', v', and of the incident cells of its cumulative
    distributions, forward and reversed); nodes (i_node: 2 ints each) are a branch (-1, its first child: 2^nd
    of them in a row) or a leaf grid (log2 of its width in cells, the offset of its values from f_tree; for the
    incident cells: 0, the cell's distribution); per distribution (i_cdf: 2 ints, f_cdf: 3 floats) its entries'
    offset from f_tree and number, cTotal, its smallest and largest leaf width; per entry 4 floats: the
    cumulative share before it, its leaf's outgoing square (x, y) and width."""
    ints: wp.array(dtype=wp.int32)
    flts: wp.array(dtype=float)
    i_file: int
    i_comp: int
    i_basis: int
    i_lat: int
    i_plat: int
    f_file: int
    f_comp: int
    f_lat: int
    i_node: int
    i_cdf: int
    f_cdf: int
    f_tree: int


# a matrix's ints
C_VAL0, C_NINC, C_NOUT, C_BINC, C_BOUT, C_FWD0, C_REV0, C_TOT0, C_FINC, C_FOUT, C_RGB0, C_KIND = range(12)
COMP_INTS = 12
# a tensor tree's (C_KIND 3 or 4)
T_Y, T_U, T_V, T_FWD, T_REV, T_SIDE = range(6)
FILE_FLTS = 16                  # a file's Lambertian parts: four values, then their RGB
FLIP_CODE = {"fi": 0, "bi": 1, "fo": 2, "bo": 3}


def bsdf_tables(files: list, device) -> BsdfTables:
    """The device tables of radparse.bsdf BSDFs (in the order of ``files``)."""
    from radparse.bsdf import SIDES
    from radparse.bsdf_tree import Tree
    t = BsdfTables()
    bases: list = []
    lat0, nlat, patch0, tmin, nphis, first, ohm, plat = [], [], [], [], [], [], [], []

    def basis(b) -> int:
        for k, x in enumerate(bases):
            if x is b:
                return k
        bases.append(b)
        lat0.append(len(tmin))
        nlat.append(len(b.nphis))
        patch0.append(len(plat))
        f = b.first()
        per = b.ohm()
        for k in range(len(b.nphis)):
            tmin.append(b.tmin[k])
            nphis.append(b.nphis[k])
            first.append(int(f[k]))
            ohm.append(float(per[f[k]]))
        tmin.append(b.tmin[-1])
        nphis.append(0)
        first.append(b.nangles)
        ohm.append(0.0)
        plat.extend(int(lat0[-1] + x) for x in b.lat_of())
        return len(bases) - 1

    fcomp, flamb = [], []
    rows: list[list[int]] = []                  # per component: its COMP_INTS ints (offsets relative, see below)
    cmax, cmin = [], []
    values, cdf, total = [np.zeros(0)], [np.zeros(0)], [np.zeros(0)]
    nval = ncdf = ntot = 0
    trees = _TreePacker()
    for sd in files:
        ids = []
        for side in ("rf", "rb", "tf", "tb"):
            m = getattr(sd, side)
            if m is None:
                ids.append(-1)
                continue
            ids.append(len(rows))
            cmax.append(m.max_hemi)
            cmin.append(m.min_proj_sa)
            if isinstance(m, Tree):
                rows.append(trees.add(m))
                continue
            nout, ninc = m.raw.shape
            values.append(m.value.reshape(-1))
            values.append(m.rgb().reshape(-1))          # each value's RGB (ccy2rgb of its chromaticity)
            # make_cdist: forward (an incident patch, over outgoing ones, by their solid angles) and reverse
            fwd = np.cumsum(np.c_[np.zeros(ninc), (m.raw * m.out.ohm()[:, None]).T], axis=1)    # (ninc, nout+1)
            rev = np.cumsum(np.c_[np.zeros(nout), m.raw * m.inc.ohm()[None, :]], axis=1)        # (nout, ninc+1)
            tot = np.r_[fwd[:, -1], rev[:, -1]]
            norm = lambda c: c / np.where(c[:, -1:] > 0.0, c[:, -1:], 1.0)  # noqa: E731
            cdf.append(np.r_[norm(fwd).reshape(-1), norm(rev).reshape(-1)])
            total.append(tot)
            rows.append([nval, ninc, nout, basis(m.inc), basis(m.out), ncdf, ncdf + fwd.size, ntot,
                         FLIP_CODE[SIDES[side][0]], FLIP_CODE[SIDES[side][1]], nval + nout * ninc, 0])
            nval += 4 * nout * ninc
            ncdf += fwd.size + rev.size
            ntot += len(tot)
        fcomp.append(ids)
        names = ("r_lamb_front", "r_lamb_back", "t_lamb_front", "t_lamb_back")
        flamb.append([getattr(sd, n) for n in names] + [v for n in names for v in sd.lamb_rgb(n)])
    nfile, ncomp = len(fcomp), len(rows)
    lat_ints = np.c_[nphis, first].reshape(-1) if nphis else np.zeros(0)
    i_file, i_comp = 0, 4 * nfile
    i_basis = i_comp + COMP_INTS * ncomp
    i_lat = i_basis + 3 * len(lat0)
    i_plat = i_lat + len(lat_ints)
    i_node = i_plat + len(plat)
    i_cdf = i_node + 2 * len(trees.nodes)
    f_file, f_comp = 0, FILE_FLTS * nfile
    f_lat = f_comp + 2 * ncomp
    f_data = f_lat + 2 * len(tmin)
    f_cdf = f_data + nval
    f_tot = f_cdf + ncdf
    f_tcdf = f_tot + ntot
    f_tree = f_tcdf + 3 * len(trees.cdf_ints)
    comp = np.asarray(rows, np.int64).reshape(-1, COMP_INTS)
    klems = comp[:, C_KIND] == 0
    for col, base in ((C_VAL0, f_data), (C_FWD0, f_cdf), (C_REV0, f_cdf), (C_TOT0, f_tot), (C_RGB0, f_data)):
        comp[klems, col] += base
    ints = np.concatenate([np.asarray(fcomp, np.int64).reshape(-1), comp.reshape(-1),
                           np.c_[lat0, nlat, patch0].reshape(-1) if lat0 else np.zeros(0, np.int64),
                           np.asarray(lat_ints, np.int64), np.asarray(plat, np.int64),
                           np.asarray(trees.nodes, np.int64).reshape(-1),
                           np.asarray(trees.cdf_ints, np.int64).reshape(-1), [0]])
    flts = np.concatenate([np.asarray(flamb, np.float64).reshape(-1), np.c_[cmax, cmin].reshape(-1) if ncomp else [],
                           np.c_[tmin, ohm].reshape(-1) if tmin else [], *values, *cdf, *total,
                           np.asarray(trees.cdf_flts, np.float64).reshape(-1), *trees.flts, [0.0]])
    t.ints = wp.array(ints.astype(np.int32), dtype=wp.int32, device=device)
    t.flts = wp.array(flts.astype(np.float32), dtype=float, device=device)
    t.i_file, t.i_comp, t.i_basis, t.i_lat, t.i_plat = i_file, i_comp, i_basis, i_lat, i_plat
    t.f_file, t.f_comp, t.f_lat = f_file, f_comp, f_lat
    t.i_node, t.i_cdf, t.f_cdf, t.f_tree = i_node, i_cdf, f_tcdf, f_tree
    return t


SIDEF = {"rf": 0, "rb": 1, "tf": 2, "tb": 3}    # libBSDF's SD_FREFL, SD_BREFL, SD_FXMIT, SD_BXMIT


def _perturbation(lo: np.ndarray) -> np.ndarray:
    """SDqueryTre's position-specific perturbation of a leaf's value, from its min corner (n, nd): 1 + 1e-4 d, d
    the sum over dimensions i of the fraction of 2^(i+1) / (corner_i + .01687) less 1/2."""
    q = (2.0 ** np.arange(1, lo.shape[1] + 1))[None, :] / (lo + .01687)
    return 1.0 + 1e-4 * (q - np.floor(q) - 0.5).sum(axis=1)


class _TreePacker:
    """Tensor trees into the node, distribution and value tables (BsdfTables' layout)."""

    def __init__(self):
        self.nodes: list[list[int]] = []        # (lg, offset) pairs
        self.cdf_ints: list[list[int]] = []     # (entries' offset from f_tree, their number)
        self.cdf_flts: list[list[float]] = []   # (cTotal, smallest and largest leaf width)
        self.flts: list[np.ndarray] = []        # values and entries, from f_tree
        self.nflt = 0

    def _values(self, v: np.ndarray) -> int:
        self.flts.append(np.asarray(v, np.float64).reshape(-1))
        self.nflt += self.flts[-1].size
        return self.nflt - self.flts[-1].size

    def _tree(self, st, nd: int, perturb: bool) -> int:
        """The root node of ``st`` (radparse.bsdf_tree.Node); Y values with SDqueryTre's perturbation."""
        root = len(self.nodes)
        self.nodes.append([0, 0])

        def emit(s, at: int, corner: np.ndarray, width: float) -> None:
            if s.lg < 0:                        # a branch: its children in a row
                first = len(self.nodes)
                self.nodes[at] = [-1, first]
                self.nodes.extend([0, 0] for _ in range(1 << nd))
                for n, kid in enumerate(s.kids):
                    bits = np.array([(n >> i) & 1 for i in range(nd)], np.float64)
                    emit(kid, first + n, corner + 0.5 * width * bits, 0.5 * width)
                return
            self.nodes[at] = [s.lg, self.nflt]
            v = s.v.reshape(-1)
            if perturb:
                g = 1 << s.lg
                cells = np.indices((g,) * nd).reshape(nd, -1).T
                v = v * _perturbation(corner + cells * (width / g))
            self._values(v)

        emit(st, root, np.zeros(nd), 1.0)
        return root

    def _cells(self, tree, rev: bool) -> int:
        """The root node of the incident cells of tree's distributions (forward, or reversed: reciprocity)."""
        nodes, dists, cum, entries = tree.distributions(rev)
        lo, size, _ = tree.leaves()
        base, dbase = len(self.nodes), len(self.cdf_ints)
        nic = tree.nd - 2
        if rev:                                 # the outgoing square: the incident one's, reversed
            sq = np.c_[1.0 - lo[entries, 0] - size[entries], 1.0 - lo[entries, 1] - size[entries]]
        else:
            sq = lo[entries, nic:nic + 2]
        ent = self._values(np.c_[cum, sq, size[entries]])
        for lg, off in nodes:
            self.nodes.append([-1, int(off) + base] if lg < 0 else [0, int(off) + dbase])
        for first, count, ctotal, wmin, wmax in dists:
            self.cdf_ints.append([ent + 4 * int(first), int(count)])
            self.cdf_flts.append([ctotal, wmin, wmax])
        return base

    def add(self, tree) -> list[int]:
        """A tree's component row (COMP_INTS ints)."""
        row = [0] * COMP_INTS
        row[T_Y] = self._tree(tree.y, tree.nd, True)
        u, v = tree.u, tree.v
        if tree.fixed_xy is not None:           # one chromaticity for all: one-leaf u' and v' trees
            from radparse.bsdf_tree import Node
            x, y = tree.fixed_xy
            den = -2.0 * x + 12.0 * y + 3.0
            u = Node(0, v=np.full((1,) * tree.nd, 4.0 * x / den))
            v = Node(0, v=np.full((1,) * tree.nd, 9.0 * y / den))
        row[T_U] = self._tree(u, tree.nd, False) if u is not None else -1
        row[T_V] = self._tree(v, tree.nd, False) if u is not None else -1
        row[T_FWD] = self._cells(tree, False)
        row[T_REV] = self._cells(tree, True) if tree.nd == 4 and tree.side in ("tf", "tb") else -1
        row[T_SIDE] = SIDEF[tree.side]
        row[C_KIND] = tree.nd
        return row


@wp.func
def comp_int(t: BsdfTables, c: int, k: int) -> int:
    return t.ints[t.i_comp + c * COMP_INTS + k]


@wp.func
def file_comps(t: BsdfTables, f: int) -> wp.vec4i:
    i = t.i_file + 4 * f
    return wp.vec4i(t.ints[i], t.ints[i + 1], t.ints[i + 2], t.ints[i + 3])


@wp.func
def file_lamb(t: BsdfTables, f: int) -> wp.vec4:
    """The Lambertian parts' values: rLambFront, rLambBack, tLambFront, tLambBack (cieY)."""
    i = t.f_file + FILE_FLTS * f
    return wp.vec4(t.flts[i], t.flts[i + 1], t.flts[i + 2], t.flts[i + 3])


@wp.func
def lamb_rgb(t: BsdfTables, f: int, k: int) -> wp.vec3:
    """Lambertian part k (as file_lamb) in RGB (cvt_sdcolor)."""
    i = t.f_file + FILE_FLTS * f + 4 + 3 * k
    return wp.vec3(t.flts[i], t.flts[i + 1], t.flts[i + 2])


@wp.func
def comp_maxhemi(t: BsdfTables, c: int) -> float:
    return t.flts[t.f_comp + 2 * c]


@wp.func
def comp_minpsa(t: BsdfTables, c: int) -> float:
    return t.flts[t.f_comp + 2 * c + 1]


