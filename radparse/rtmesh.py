"""Reading Radiance triangle meshes (``Radiance_tmesh``, written by obj2mesh),
as ``common/readmesh.c`` and ``common/mesh.c`` do.

Layout (``ot/writemesh.c``)::

    header lines, empty line              (#?RADIANCE, obj2mesh args, FORMAT=Radiance_tmesh)
    int16  magic = MESHMAGIC + sizeof(OBJECT)     (319 + 4 = 323)
    str    cuorg[0..2], cusize                    ("%.12g")
    flt    uvlim[0][0], uvlim[1][0], uvlim[0][1], uvlim[1][1]
    tree   pre-order, like an octree's, its sets holding triangle IDs
    scene  the mesh's materials, a frozen scene (type names, objects, -1)
    int32  number of patches, then each patch:
      int8   flags (1 = xyz, 2 = normals, 4 = uv)
      int16  nverts (1..256);  nverts x 3 uint32 xyz;  [nverts x int32 normal code]
             [nverts x 2 uint32 uv]
      int16  ntris (0..512);  ntris x 3 uint8 local vertices
      int16  nmat; nmat > 1: ntris x int16 material, else 1 x int16 sole material
      int16  nj1 (0..256); nj1 x (int32 vertex ID, uint8 v2, uint8 v3, int16 mat)
      int16  nj2 (0..256); nj2 x (int32 vertex ID, int32 vertex ID, uint8 v3, int16 mat)

A vertex ID is ``patch << 8 | local``; a triangle ID is ``patch << 10 | k``
with k < 0x200 a local triangle, ``0x200 | k`` a single joiner and ``0x300 |
k`` a double joiner (``getmeshtrivid``).  A position is
``cuorg + (xyz + .5) * cusize/2^32``; a normal is ``decodedir`` of its code (0:
none); a uv is ``uvlim[0] + (uvlim[1]-uvlim[0]) * (uv + .5)/2^32`` (uv[0] = 0:
none).

:func:`read_mesh` returns a :class:`Mesh` of numpy arrays: all vertices (in
patch order), the triangles in ``nextmeshtri`` order with the vertex order of
``getmeshtrivid``, each triangle's material (an index into ``materials``, the
mesh's own frozen scene, or -1 for void) and its Radiance triangle ID.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import RadError, RadSystemError, warn
from .octree import _ISMOD, MAXOBJSIZ, OctTree, atof, read_binary_scene, read_header, walk_tree
from .otypes import OTYPES
from .portio import ByteReader
from .scene import Scene

MESHFMT = "Radiance_tmesh"
MESHMAGIC = 1 * MAXOBJSIZ + 311        # 319; the file holds MESHMAGIC + sizeof(OBJECT)
MT_V, MT_N, MT_UV = 1, 2, 4
FTINY = 1e-6

# ---- common/dircode.c -----------------------------------------------------
DCSCALE = 11584.5               # ((1<<13)-.5)*sqrt(2)
FXNEG, FYNEG, FZNEG, F1X, F2Z = 0o1, 0o2, 0o4, 0o10, 0o20
F1SFT, F2SFT, FMASK = 5, 18, 0x1fff
_ITAB = np.array([[1, 0, 2], [0, 1, 2], [1, 2, 0], [0, 2, 1]], dtype=np.int64)


def decodedir(codes) -> np.ndarray:
    """decodedir for an array of int32 direction codes -> (n, 3); code 0 is
    the zero vector."""
    dc = np.asarray(codes, dtype=np.int64).reshape(-1) & 0xffffffff
    d1 = ((dc >> F1SFT) & FMASK) * (1. / DCSCALE)
    d2 = ((dc >> F2SFT) & FMASK) * (1. / DCSCALE)
    der = np.sqrt(np.maximum(1. - d1 * d1 - d2 * d2, 0.0))   # C gives NaN for bad codes
    ndx = ((dc & F2Z) != 0).astype(np.int64) << 1 | ((dc & F1X) != 0)
    out = np.empty((len(dc), 3), dtype=np.float64)
    rows = np.arange(len(dc))
    out[rows, _ITAB[ndx, 0]] = d1
    out[rows, _ITAB[ndx, 1]] = d2
    out[rows, _ITAB[ndx, 2]] = der
    out[:, 0] *= np.where(dc & FXNEG, -1.0, 1.0)
    out[:, 1] *= np.where(dc & FYNEG, -1.0, 1.0)
    out[:, 2] *= np.where(dc & FZNEG, -1.0, 1.0)
    out[dc == 0] = 0.0
    return out


def encodedir(dv) -> np.ndarray:
    """encodedir for (n, 3) unit vectors -> int32 codes (0 for a zero vector)."""
    dv = np.atleast_2d(np.asarray(dv, dtype=np.float64))
    neg = dv < 0.
    cd = (np.abs(dv) * DCSCALE + .5).astype(np.int64)
    dc = (neg[:, 0] * FXNEG | neg[:, 1] * FYNEG | neg[:, 2] * FZNEG).astype(np.int64)
    c1x = cd[:, 0] <= cd[:, 1]
    dc |= np.where(c1x, F1X | cd[:, 0] << F1SFT, cd[:, 1] << F1SFT)
    cm = np.where(c1x, cd[:, 1], cd[:, 0])
    dc |= np.where(cd[:, 2] <= cm, F2Z | cd[:, 2] << F2SFT, cm << F2SFT)
    dc = np.where(dc == 0, F1X, dc)
    dc = np.where((cd == 0).all(axis=1), 0, dc)
    return dc.astype(np.int32)


# ---- the mesh -------------------------------------------------------------
@dataclass
class Mesh:
    """A loaded Radiance mesh; see the module docstring.  Vertex i of patch
    p is ``vertices[patch_start[p] + i]``."""

    name: str
    header: list[str]
    objsize: int
    cuorg: np.ndarray                   # (3,)
    cusize: float
    uvlim: np.ndarray                   # (2, 2): uvlim[0] = (umin, vmin), uvlim[1] = (umax, vmax)
    vertices: np.ndarray                # (V, 3) float64
    normals: np.ndarray | None          # (V, 3), zero rows where a vertex has none; None if none has
    uv: np.ndarray | None               # (V, 2), zero rows where a vertex has none; None if none has
    has_normal: np.ndarray              # (V,) bool
    has_uv: np.ndarray                  # (V,) bool
    triangles: np.ndarray               # (T, 3) int32 vertex indices
    material: np.ndarray                # (T,) int32 index into materials, -1 for void
    tri_ids: np.ndarray                 # (T,) int32 Radiance triangle ID
    patch_start: np.ndarray             # (npatches + 1,) int64
    materials: Scene                    # the mesh's own modifiers
    tree: OctTree | None = None         # the mesh octree (sets of triangle IDs)
    _P: np.ndarray | None = field(default=None, repr=False)        # patch table
    _vid_ok: np.ndarray | None = field(default=None, repr=False)
    _kind: np.ndarray | None = field(default=None, repr=False)     # 0 local, 1 j1, 2 j2

    @property
    def npatches(self) -> int:
        return len(self.patch_start) - 1

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        """The mesh cube (what oconv and getbbox use for a mesh)."""
        lo = np.asarray(self.cuorg, dtype=np.float64)
        return lo.copy(), lo + self.cusize

    def vertex_bbox(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def tri_flags(self) -> np.ndarray:
        """getmeshtri's flags per triangle: what all three vertices have."""
        fl = np.full(len(self.triangles), MT_V, dtype=np.int32)
        fl |= np.where(self.has_normal[self.triangles].all(axis=1), MT_N, 0)
        fl |= np.where(self.has_uv[self.triangles].all(axis=1), MT_UV, 0)
        return fl

    def triangle_index(self, tids) -> np.ndarray:
        """Map Radiance triangle IDs (e.g. from the mesh octree's sets) to
        rows of ``triangles`` (-1 for an ID that is no triangle)."""
        tids = np.asarray(tids, dtype=np.int64)
        if not len(self.tri_ids):
            return np.full(len(tids), -1, dtype=np.int64)
        order = np.argsort(self.tri_ids, kind="stable")       # (already ascending)
        sid = self.tri_ids[order].astype(np.int64)
        k = np.minimum(np.searchsorted(sid, tids), len(sid) - 1)
        return np.where(sid[k] == tids, order[k], -1)


def read_mesh(path: str, load_tree: bool = True) -> Mesh:
    """Read a Radiance_tmesh file; RadError (file and byte) for bad data."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise RadSystemError(f'cannot open mesh file "{path}": {e.strerror}') from None
    return parse_mesh(data, path, load_tree)


def parse_mesh(data: bytes, name: str, load_tree: bool = True) -> Mesh:
    header, pos = read_header(data, name, MESHFMT, "a mesh")
    rd = ByteReader(data, name, pos, truncated="truncated mesh file")
    mpos = rd.pos
    objsize = rd.getint(2) - MESHMAGIC
    if objsize <= 0 or objsize > MAXOBJSIZ:
        raise RadError("incompatible mesh format", f"{name}:byte {mpos}")
    cuorg = np.array([atof(rd.getstr()) for _ in range(3)], dtype=np.float64)
    cusize = float(atof(rd.getstr()))
    uvlim = np.zeros((2, 2))
    for i in range(2):
        uvlim[0, i] = rd.getflt()
        uvlim[1, i] = rd.getflt()
    rd.truncated = "truncated mesh octree"
    tree = walk_tree(rd, objsize, 0, "mesh octree")
    rd.truncated = "truncated mesh file"
    materials = Scene()
    read_binary_scene(rd, objsize, materials, "mesh file")[0]
    nmats = len(materials)
    np_pos = rd.pos
    npatches = rd.getint(4)
    if npatches < 0 or npatches > 1 << 22:
        raise RadError(f"bad number of patches ({npatches})", f"{name}:byte {np_pos}")
    patches = _read_patches(rd, npatches, objsize)
    mesh = _assemble(name, header, objsize, cuorg, cusize, uvlim, patches, materials, data)
    if load_tree:
        mesh.tree = tree
    _checkmesh(mesh, patches, nmats, tree, name)
    return mesh


def _read_patches(rd: ByteReader, npatches: int, objsize: int) -> list[tuple]:
    """getpatch for every patch: byte offsets of each table, checked counts."""
    data = rd.data
    n = len(data)
    name = rd.name
    fb = int.from_bytes
    out = []
    p = rd.pos
    trunc = RadError("truncated mesh file", f"{name}:byte {n}")
    for _ in range(npatches):
        start = p
        if p + 3 > n:
            raise trunc
        flags = data[p]
        if not (flags & MT_V) or flags & ~(MT_V | MT_N | MT_UV):
            raise RadError(f"bad patch flags ({flags})", f"{name}:byte {p}")
        nv = fb(data[p + 1:p + 3], "big", signed=True)
        if nv <= 0 or nv > 256:
            raise RadError(f"bad number of patch vertices ({nv})", f"{name}:byte {p + 1}")
        p += 3
        xyz = p
        p += 12 * nv
        nrm = -1
        if flags & MT_N:
            nrm = p
            p += 4 * nv
        uvp = -1
        if flags & MT_UV:
            uvp = p
            p += 8 * nv
        if p + 2 > n:
            raise trunc
        nt = fb(data[p:p + 2], "big", signed=True)
        if nt < 0 or nt > 512:
            raise RadError(f"bad number of local triangles ({nt})", f"{name}:byte {p}")
        p += 2
        tri = p
        p += 3 * nt
        if p + 2 > n:
            raise trunc
        nm = fb(data[p:p + 2], "big", signed=True)
        p += 2
        if nm > 1:
            trimat = p
            solemat = None
            p += 2 * nt
        else:
            trimat = -1
            if p + 2 > n:
                raise trunc
            solemat = fb(data[p:p + 2], "big", signed=True)
            p += 2
        if p + 2 > n:
            raise trunc
        nj1 = fb(data[p:p + 2], "big", signed=True)
        if nj1 < 0 or nj1 > 256:
            raise RadError(f"bad number of joiner triangles ({nj1})", f"{name}:byte {p}")
        p += 2
        j1 = p
        p += 8 * nj1
        if p + 2 > n:
            raise trunc
        nj2 = fb(data[p:p + 2], "big", signed=True)
        if nj2 < 0 or nj2 > 256:
            raise RadError(f"bad number of double joiner triangles ({nj2})", f"{name}:byte {p}")
        p += 2
        j2 = p
        p += 11 * nj2
        if p > n:
            raise trunc
        out.append((start, flags, nv, xyz, nrm, uvp, nt, tri, trimat, solemat, nj1, j1, nj2, j2))
    rd.pos = p
    return out


def _take(buf: np.ndarray, starts, lens) -> np.ndarray:
    """Concatenate ``buf[s:s+l]`` for all (s, l), in one gather."""
    starts = np.asarray(starts, dtype=np.int64)
    lens = np.asarray(lens, dtype=np.int64)
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.uint8)
    off = np.repeat(starts - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(total)
    return buf[off]


def _assemble(name, header, objsize, cuorg, cusize, uvlim, patches, materials, data) -> Mesh:
    buf = np.frombuffer(data, dtype=np.uint8)
    npch = len(patches)
    if npch:
        P = np.array([(s, f, nv, x, nr, u, nt, t, tm, -2 if sm is None else sm, n1, j1, n2, j2)
                      for (s, f, nv, x, nr, u, nt, t, tm, sm, n1, j1, n2, j2) in patches],
                     dtype=np.int64)
    else:
        P = np.zeros((0, 14), dtype=np.int64)
    (start, flags, nv, xyzp, nrmp, uvp, nt, trip, trimp, solem, nj1, j1p, nj2, j2p) = P.T
    patch_start = np.zeros(npch + 1, dtype=np.int64)
    np.cumsum(nv, out=patch_start[1:])
    V = int(patch_start[-1])
    # positions
    xyz = _take(buf, xyzp, 12 * nv).view(">u4").reshape(-1, 3).astype(np.float64)
    vres = (1. / 4294967296.) * cusize
    vertices = cuorg + (xyz + .5) * vres
    # normals
    hasn = (flags & MT_N) != 0
    has_normal = np.zeros(V, dtype=bool)
    normals = None
    if hasn.any():
        codes = np.zeros(V, dtype=np.int64)
        vsel = np.repeat(hasn, nv)
        codes[vsel] = _take(buf, nrmp[hasn], 4 * nv[hasn]).view(">i4").astype(np.int64)
        has_normal = codes != 0
        normals = decodedir(codes)
    # uv
    hasu = (flags & MT_UV) != 0
    has_uv = np.zeros(V, dtype=bool)
    uv = None
    if hasu.any():
        raw = np.zeros((V, 2), dtype=np.float64)
        vsel = np.repeat(hasu, nv)
        raw[vsel] = _take(buf, uvp[hasu], 8 * nv[hasu]).view(">u4").reshape(-1, 2).astype(np.float64)
        has_uv = vsel & (raw[:, 0] != 0)
        rng = uvlim[1] - uvlim[0]
        uv = uvlim[0] + rng * (raw + .5) * (1. / 4294967296.)
        uv[~has_uv] = 0.0
    pbase = patch_start[:-1]
    pidx = np.arange(npch, dtype=np.int64)
    # local triangles (per patch: local tris, then j1, then j2: nextmeshtri order)
    lt = _take(buf, trip, 3 * nt).reshape(-1, 3).astype(np.int64)
    lt_patch = np.repeat(pidx, nt)
    lt_rank = np.arange(len(lt_patch)) - np.repeat(np.cumsum(nt) - nt, nt)
    lt_mat = np.empty(len(lt_patch), dtype=np.int64)
    tsel = trimp >= 0
    if tsel.any():
        rows = np.repeat(tsel, nt)
        lt_mat[rows] = _take(buf, trimp[tsel], 2 * nt[tsel]).view(">i2").astype(np.int64)
    if (~tsel).any():
        rows = np.repeat(~tsel, nt)
        lt_mat[rows] = np.repeat(solem[~tsel], nt[~tsel])
    lt_vid = (lt_patch[:, None] << 8) | lt                   # vertex IDs
    lt_tid = (lt_patch << 10) | lt_rank
    # single joiners: v1j (vertex ID), v2, v3 local, mat
    r1 = _take(buf, j1p, 8 * nj1).reshape(-1, 8)
    j1_patch = np.repeat(pidx, nj1)
    j1_rank = np.arange(len(j1_patch)) - np.repeat(np.cumsum(nj1) - nj1, nj1)
    j1_v1 = np.ascontiguousarray(r1[:, 0:4]).view(">i4").reshape(-1).astype(np.int64)
    j1_vid = np.stack([j1_v1, (j1_patch << 8) | r1[:, 4], (j1_patch << 8) | r1[:, 5]], axis=1)
    j1_mat = np.ascontiguousarray(r1[:, 6:8]).view(">i2").reshape(-1).astype(np.int64)
    j1_tid = (j1_patch << 10) | 0x200 | j1_rank
    # double joiners: v1j, v2j (vertex IDs), v3 local, mat
    r2 = _take(buf, j2p, 11 * nj2).reshape(-1, 11)
    j2_patch = np.repeat(pidx, nj2)
    j2_rank = np.arange(len(j2_patch)) - np.repeat(np.cumsum(nj2) - nj2, nj2)
    j2_v1 = np.ascontiguousarray(r2[:, 0:4]).view(">i4").reshape(-1).astype(np.int64)
    j2_v2 = np.ascontiguousarray(r2[:, 4:8]).view(">i4").reshape(-1).astype(np.int64)
    j2_vid = np.stack([j2_v1, j2_v2, (j2_patch << 8) | r2[:, 8]], axis=1)
    j2_mat = np.ascontiguousarray(r2[:, 9:11]).view(">i2").reshape(-1).astype(np.int64)
    j2_tid = (j2_patch << 10) | 0x300 | j2_rank
    # order: by patch, then local / j1 / j2, then rank -- a stable sort on (patch, kind)
    vid = np.concatenate([lt_vid, j1_vid, j2_vid])
    mat = np.concatenate([lt_mat, j1_mat, j2_mat])
    tid = np.concatenate([lt_tid, j1_tid, j2_tid])
    key = np.concatenate([lt_patch * 3, j1_patch * 3 + 1, j2_patch * 3 + 2])
    order = np.argsort(key, kind="stable")
    vid, mat, tid = vid[order], mat[order], tid[order]
    # vertex IDs -> vertex rows (checked by _checkmesh)
    vp = vid >> 8
    vl = vid & 0xff
    ok = (vid >= 0) & (vp < npch)
    vpc = np.where(ok, vp, 0)
    ok &= vl < (nv[vpc] if npch else 0)
    rows = np.where(ok, (pbase[vpc] if npch else 0) + vl, -1)
    m = Mesh(name, header, objsize, cuorg, cusize, uvlim, vertices, normals, uv, has_normal, has_uv,
             rows.astype(np.int32).reshape(-1, 3), mat.astype(np.int32), tid.astype(np.int32),
             patch_start, materials, None, P, ok.reshape(-1, 3), key[order] % 3)
    return m


def _checkmesh(mesh: Mesh, patches, nmats: int, tree: OctTree, name: str) -> None:
    """checkmesh (common/mesh.c)."""
    if mesh.cusize <= FTINY:
        raise RadError("illegal octree bounds in mesh", name)
    lim = mesh.uvlim
    nouvbounds = (lim[1, 0] - lim[0, 0] <= FTINY) or (lim[1, 1] - lim[0, 1] <= FTINY)
    if len(tree.kinds) == 1 and tree.kinds[0] == 0:
        warn(f"({name}): empty mesh octree")
    ms = mesh.materials
    for i in range(nmats - 1, -1, -1):
        t = int(ms.otype[i])
        if not _ISMOD[t]:
            raise RadError(f'non-modifier in mesh ({OTYPES[t]} "{ms.names[i]}")', name)
    P = mesh._P
    if not len(P):
        warn(f"({name}): no patches in mesh")
        return
    start, flags = P[:, 0], P[:, 1]
    if nouvbounds and ((flags & MT_UV) != 0).any():
        j = int(np.flatnonzero((flags & MT_UV) != 0)[0])
        raise RadError("unreferenced uv coordinates", f"{name}:byte {int(start[j])}")
    mat = mesh.material.astype(np.int64)
    kind = mesh._kind
    tpatch = mesh.tri_ids.astype(np.int64) >> 10
    # material range: with materials every triangle needs one (checkmesh);
    # without, all must be void (getmeshpseudo would fail at render time)
    badm = (mat >= nmats) | (mat < (0 if nmats > 0 else -1))
    msgs = {0: "bad local triangle material", 1: "bad j1 triangle material", 2: "bad j2 triangle material"}
    vmsgs = {0: "bad local triangle index", 1: "bad j1 triangle joiner", 2: "bad j2 triangle joiner"}
    ok = mesh._vid_ok
    # which vertex slots are "local" (index into the patch) vs joiner IDs
    local_bad = np.zeros_like(ok)
    join_bad = np.zeros_like(ok)
    local_bad[kind == 0] = ~ok[kind == 0]
    join_bad[kind == 1, 0] = ~ok[kind == 1, 0]
    local_bad[kind == 1, 1:] = ~ok[kind == 1, 1:]
    join_bad[kind == 2, :2] = ~ok[kind == 2, :2]
    local_bad[kind == 2, 2] = ~ok[kind == 2, 2]
    # Radiance walks patches in order and reports the first problem it meets
    # in each; we report the first bad triangle in patch order.
    bad = badm | local_bad.any(axis=1) | join_bad.any(axis=1)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        k = int(kind[j])
        if badm[j]:
            msg = msgs[k]
        elif join_bad[j].any():
            msg = vmsgs[k]
        else:
            msg = {0: "bad local triangle index", 1: "bad j1 triangle local index",
                   2: "bad j2 triangle local index"}[k]
        raise RadError(msg, f"{name}:byte {int(start[int(tpatch[j])])}")
    # mesh octree: its sets must name triangles
    if len(tree.objects):
        rows = mesh.triangle_index(tree.objects)
        if (rows < 0).any():
            e = int(np.flatnonzero(rows < 0)[0])
            jn = int(np.searchsorted(tree.set_start, e, side="right") - 1)
            raise RadError(f"damaged mesh octree (no triangle {int(tree.objects[e])})",
                           f"{name}:byte {int(tree.node_pos[jn])}")
