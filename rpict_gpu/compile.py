"""Scene compilation: a radparse Scene becomes device arrays and a feature set.

What is here, in the order the renderer needs it:

- ``find_materials``: each surface's material, following the modifier chain
  as Radiance's ``findmaterial``/``m_alias`` do (patterns are skipped with a
  warning until the calc-language issue lands);
- ``Materials``: the material table (type, colour, spec, roughness);
- ``light_sources``: the direct light sources, set up as ``rt/srcsupp.c``
  ``fsetsrc``/``sphsetsrc``/``ssetsrc`` do;
- ``compile_scene``: everything on a Warp device, plus ``features``, the
  set of primitive and material kinds the scene uses, so the render kernel
  compiles only those (``wp.static``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from radparse import otypes as ot
from radparse.errors import RadError, warn
from radparse.geometry import analytic, face_setup, triangulate
from radparse.scene import Scene

FTINY = 1e-6

# material kinds the kernel knows (MAT_*)
MAT_VOID, MAT_PLASTIC, MAT_METAL, MAT_LIGHT, MAT_GLOW = 0, 1, 2, 3, 4
_KIND = {"plastic": MAT_PLASTIC, "metal": MAT_METAL, "light": MAT_LIGHT, "glow": MAT_GLOW}
_NARGS = {"plastic": 5, "metal": 5, "light": 3, "glow": 4}

# source kinds (SFLAT polygons, spheres, distant sources)
SRC_FLAT, SRC_SPHERE, SRC_DISTANT = 0, 1, 2


def find_materials(scene: Scene, objs: np.ndarray, unsupported: set[str]) -> tuple[np.ndarray, list]:
    """Material of each object in ``objs`` as (material-table index array,
    table of (kind, reals, object index)).  Index -1 is void: rays pass."""
    cache: dict[int, int] = {}
    table: list[tuple[int, np.ndarray, int]] = []
    otype = scene.otype
    omod = scene.omod

    def resolve(m: int) -> int:
        start = m
        if m in cache:
            return cache[m]
        seen = 0
        while m != ot.OVOID:
            seen += 1
            if seen > 10000:
                raise RadError(f"modifier loop at {scene.describe(start)}", scene.where(start))
            t = int(otype[m])
            name = ot.OTYPES[t]
            if t == ot.MOD_ALIAS:
                if scene.sargs[m]:
                    # m_alias: a copy of the referenced material with the alias's modifier
                    ref = scene.lastmod(m, scene.sargs[m][0])
                    if ref == ot.OVOID:
                        raise RadError(f'cannot find alias reference "{scene.sargs[m][0]}"', scene.where(m))
                    m_real = ref
                    while int(otype[m_real]) == ot.MOD_ALIAS and not scene.sargs[m_real]:
                        m_real = int(omod[m_real])
                    if int(otype[m_real]) == ot.MOD_ALIAS:
                        m = m_real
                        continue
                    t = int(otype[m_real])
                    name = ot.OTYPES[t]
                    src_obj = m_real
                else:
                    m = int(omod[m])
                    continue
            else:
                src_obj = m
            if ot.ismaterial(t):
                if name not in _KIND:
                    unsupported.add(name)
                    idx = -1
                else:
                    reals = scene.reals(src_obj)
                    if len(reals) != _NARGS[name] or scene.sargs[src_obj]:
                        raise RadError(f"{scene.describe(src_obj)}: bad number of arguments",
                                       scene.where(src_obj))
                    table.append((_KIND[name], reals.copy(), src_obj))
                    idx = len(table) - 1
                cache[start] = idx
                return idx
            unsupported.add(name)            # a pattern, texture or mixture
            m = int(omod[m])
        cache[start] = -1
        return -1

    mat = np.array([resolve(int(omod[o])) for o in objs], dtype=np.int32)
    return mat, table


@dataclass
class Sources:
    kind: np.ndarray
    obj: np.ndarray
    sloc: np.ndarray
    snorm: np.ndarray
    ss: np.ndarray        # (n, 3, 3): ss[SU], ss[SV], ss[SW]
    ss2: np.ndarray
    srad: np.ndarray
    color: np.ndarray
    maxrad: np.ndarray    # glow proximity radius, 0 for none


def _getperpendicular(v: np.ndarray) -> np.ndarray:
    """fvect.c getperpendicular, not randomised (rpict's -u- default)."""
    for i in (2, 1, 0):
        if -0.6 < v[i] < 0.6:
            break
    else:
        i = 0
    v1 = np.zeros(3)
    v1[i] = 1.0
    vp = np.cross(v1, v)
    return vp / np.linalg.norm(vp)


def light_sources(scene: Scene, tris, spheres, sources, mat_of: dict, table: list) -> Sources:
    """Radiance's marksources for polygons, spheres and distant sources."""
    rows = []
    face_objs = {}
    if tris is not None and len(tris.polygons):
        face_objs = {int(o): k for k, o in enumerate(tris.polygons)}
    for obj, mi in mat_of.items():
        kind, reals, mobj = table[mi]
        if kind not in (MAT_LIGHT, MAT_GLOW):
            continue
        rgb = reals[:3]
        if np.all(rgb <= FTINY):
            continue
        maxrad = float(reals[3]) if kind == MAT_GLOW else 0.0
        t = int(scene.otype[obj])
        if kind == MAT_GLOW and maxrad <= FTINY and t != ot.OBJ_SOURCE:
            continue
        if kind == MAT_GLOW and t == ot.OBJ_SOURCE:
            continue          # a glow sky: SSKIP, visible only through sourcehit
        ss = np.zeros((3, 3))
        if t == ot.OBJ_FACE:
            if obj not in face_objs:
                continue
            W = scene.reals(obj).reshape(-1, 3)
            if len(W) > 3 and np.all(np.abs(W[-1] - W[0]) <= FTINY):
                W = W[:-1]
            k = face_objs[obj]
            sloc = W.mean(axis=0)
            snorm = tris.normal[k]
            ss2 = float(tris.area[k])
            srad = float(np.sqrt(((W - sloc) ** 2).sum(axis=1).max()))
            if len(W) == 4:
                ss[0] = 0.5 * (W[1] - W[0])
                ss[1] = 0.5 * (W[3] - W[0])
            else:   # setflatss
                ss[0] = _getperpendicular(snorm) * 0.5 * math.sqrt(ss2)
                ss[1] = np.cross(snorm, ss[0])
            rows.append((SRC_FLAT, obj, sloc, snorm, ss, ss2, srad, rgb, maxrad))
        elif t == ot.OBJ_SPHERE and spheres is not None:
            k = int(np.searchsorted(spheres["obj"], obj))
            if k >= len(spheres["obj"]) or spheres["obj"][k] != obj:
                continue
            r = float(spheres["radius"][k])
            ss[0, 0] = ss[1, 1] = ss[2, 2] = 0.7236 * r
            rows.append((SRC_SPHERE, obj, spheres["center"][k], np.zeros(3), ss, math.pi * r * r, r, rgb,
                         maxrad))
        elif t == ot.OBJ_SOURCE and sources is not None:
            k = int(np.searchsorted(sources["obj"], obj))
            d = sources["direction"][k]
            ss2 = float(sources["ss2"][k])
            ss[0] = _getperpendicular(d) * 0.5 * math.sqrt(ss2)
            ss[1] = np.cross(d, ss[0])
            rows.append((SRC_DISTANT, obj, d, d, ss, ss2, float(sources["srad"][k]), rgb, maxrad))
        else:
            warn(f"{scene.describe(obj)} as a light source is not yet supported; it is not a source")
    n = len(rows)
    if n == 0:
        return Sources(*(np.zeros((0,) + s) for s in [(), (), (3,), (3,), (3, 3), (), (), (3,), ()]))
    cols = list(zip(*rows))
    return Sources(np.array(cols[0], np.int32), np.array(cols[1], np.int32), np.array(cols[2]),
                   np.array(cols[3]), np.array(cols[4]), np.array(cols[5]), np.array(cols[6]),
                   np.array(cols[7]), np.array(cols[8]))


@wp.struct
class SceneGPU:
    mesh: wp.uint64
    tri_obj: wp.array(dtype=wp.int32)
    sph_bvh: wp.uint64
    sph_center: wp.array(dtype=wp.vec3)
    sph_radius: wp.array(dtype=float)
    sph_obj: wp.array(dtype=wp.int32)
    sph_inside: wp.array(dtype=wp.int32)       # 1 for bubbles (normal inward)
    dsrc_dir: wp.array(dtype=wp.vec3)          # distant sources (any material)
    dsrc_ss2: wp.array(dtype=float)
    dsrc_obj: wp.array(dtype=wp.int32)
    obj_mat: wp.array(dtype=wp.int32)          # object -> material (-1 void)
    mat_kind: wp.array(dtype=wp.int32)
    mat_color: wp.array(dtype=wp.vec3)
    mat_spec: wp.array(dtype=float)
    mat_rough: wp.array(dtype=float)
    mat_maxrad: wp.array(dtype=float)
    src_kind: wp.array(dtype=wp.int32)
    src_obj: wp.array(dtype=wp.int32)
    src_loc: wp.array(dtype=wp.vec3)
    src_norm: wp.array(dtype=wp.vec3)
    src_su: wp.array(dtype=wp.vec3)
    src_sv: wp.array(dtype=wp.vec3)
    src_sw: wp.array(dtype=wp.vec3)
    src_ss2: wp.array(dtype=float)
    src_rad: wp.array(dtype=float)
    src_color: wp.array(dtype=wp.vec3)
    src_maxrad: wp.array(dtype=float)
    nsrc: int
    ndsrc: int
    eps: float                                 # ray offset, relative to the cube


@dataclass
class CompiledScene:
    gpu: SceneGPU
    features: frozenset
    keep: list = field(default_factory=list)   # device objects kept alive
    ntriangles: int = 0
    unsupported: set = field(default_factory=set)
    cube_size: float = 1.0


def _arr(a, dtype, device):
    return wp.array(np.ascontiguousarray(a), dtype=dtype, device=device)


def compile_scene(scene: Scene, device, cube_size: float | None = None) -> CompiledScene:
    unsupported: set[str] = set()
    tris = triangulate(scene)
    ana = analytic(scene)
    for t in ana:
        if t not in ("sphere", "bubble", "source"):
            unsupported.add(t)
    for t in ("instance", "mesh"):
        if np.any(scene.otype == ot.TYPE_INDEX[t]):
            unsupported.add(t)
    sph = None
    sph_parts = [ana[t] for t in ("sphere", "bubble") if t in ana]
    if sph_parts:
        order = np.argsort(np.concatenate([p["obj"] for p in sph_parts]), kind="stable")
        sph = {k: np.concatenate([p[k] for p in sph_parts])[order] for k in ("obj", "center", "radius")}
        sph["inside"] = np.concatenate([np.full(len(p["obj"]), int(t == "bubble"), np.int32)
                                        for t, p in zip([t for t in ("sphere", "bubble") if t in ana],
                                                        sph_parts)])[order]
    dsrc = ana.get("source")
    surf_objs = [tris.polygons.astype(np.int64)]
    if sph is not None:
        surf_objs.append(sph["obj"].astype(np.int64))
    if dsrc is not None:
        surf_objs.append(dsrc["obj"].astype(np.int64))
    objs = np.unique(np.concatenate(surf_objs)) if surf_objs else np.zeros(0, np.int64)
    mat, table = find_materials(scene, objs, unsupported)
    obj_mat = np.full(len(scene), -1, np.int32)
    obj_mat[objs] = mat
    mat_of = {int(o): int(m) for o, m in zip(objs, mat) if m >= 0}
    srcs = light_sources(scene, tris, sph, dsrc, mat_of, table)

    kinds = {k for k, _, _ in table}
    features = set()
    if len(tris.indices):
        features.add("mesh")
    if sph is not None:
        features.add("sphere")
    if dsrc is not None:
        features.add("distant")
    features |= {name for name, k in _KIND.items() if k in kinds}
    if len(srcs.kind):
        features.add("sources")

    if cube_size is None:
        from radparse.geometry import bounding_cube
        cube_size = float(bounding_cube(scene)[1])
    g = SceneGPU()
    keep = []
    if len(tris.indices):
        points = _arr(tris.vertices.astype(np.float32), wp.vec3, device)
        idx = _arr(tris.indices.astype(np.int32).reshape(-1), wp.int32, device)
        mesh = wp.Mesh(points=points, indices=idx, bvh_constructor="sah")
        keep += [points, idx, mesh]
        g.mesh = mesh.id
    else:
        g.mesh = wp.uint64(0)
    g.tri_obj = _arr(tris.obj.astype(np.int32), wp.int32, device)
    if sph is not None:
        c = sph["center"].astype(np.float32)
        r = sph["radius"].astype(np.float32)[:, None]
        lo = _arr(c - r, wp.vec3, device)
        hi = _arr(c + r, wp.vec3, device)
        bvh = wp.Bvh(lo, hi)
        keep += [lo, hi, bvh]
        g.sph_bvh = bvh.id
        g.sph_center = _arr(c, wp.vec3, device)
        g.sph_radius = _arr(sph["radius"].astype(np.float32), float, device)
        g.sph_obj = _arr(sph["obj"].astype(np.int32), wp.int32, device)
        g.sph_inside = _arr(sph["inside"], wp.int32, device)
    else:
        g.sph_bvh = wp.uint64(0)
        g.sph_center = wp.zeros(0, dtype=wp.vec3, device=device)
        g.sph_radius = wp.zeros(0, dtype=float, device=device)
        g.sph_obj = wp.zeros(0, dtype=wp.int32, device=device)
        g.sph_inside = wp.zeros(0, dtype=wp.int32, device=device)
    if dsrc is not None:
        g.dsrc_dir = _arr(dsrc["direction"].astype(np.float32), wp.vec3, device)
        g.dsrc_ss2 = _arr(dsrc["ss2"].astype(np.float32), float, device)
        g.dsrc_obj = _arr(dsrc["obj"].astype(np.int32), wp.int32, device)
        g.ndsrc = len(dsrc["obj"])
    else:
        g.dsrc_dir = wp.zeros(0, dtype=wp.vec3, device=device)
        g.dsrc_ss2 = wp.zeros(0, dtype=float, device=device)
        g.dsrc_obj = wp.zeros(0, dtype=wp.int32, device=device)
        g.ndsrc = 0
    g.obj_mat = _arr(obj_mat, wp.int32, device)
    nm = max(len(table), 1)
    kind = np.zeros(nm, np.int32)
    color = np.zeros((nm, 3), np.float32)
    spec = np.zeros(nm, np.float32)
    rough = np.zeros(nm, np.float32)
    maxrad = np.zeros(nm, np.float32)
    for i, (k, reals, _) in enumerate(table):
        kind[i] = k
        color[i] = reals[:3]
        if k in (MAT_PLASTIC, MAT_METAL):
            spec[i], rough[i] = reals[3], reals[4]
        if k == MAT_GLOW:
            maxrad[i] = reals[3]
    g.mat_kind = _arr(kind, wp.int32, device)
    g.mat_color = _arr(color, wp.vec3, device)
    g.mat_spec = _arr(spec, float, device)
    g.mat_rough = _arr(rough, float, device)
    g.mat_maxrad = _arr(maxrad, float, device)
    ns = len(srcs.kind)
    g.nsrc = ns
    g.src_kind = _arr(srcs.kind.astype(np.int32), wp.int32, device)
    g.src_obj = _arr(srcs.obj.astype(np.int32), wp.int32, device)
    f3 = lambda a: _arr(np.asarray(a, np.float32).reshape(-1, 3), wp.vec3, device)  # noqa: E731
    g.src_loc = f3(srcs.sloc)
    g.src_norm = f3(srcs.snorm)
    g.src_su = f3(srcs.ss[:, 0] if ns else np.zeros((0, 3)))
    g.src_sv = f3(srcs.ss[:, 1] if ns else np.zeros((0, 3)))
    g.src_sw = f3(srcs.ss[:, 2] if ns else np.zeros((0, 3)))
    g.src_ss2 = _arr(srcs.ss2.astype(np.float32), float, device)
    g.src_rad = _arr(srcs.srad.astype(np.float32), float, device)
    g.src_color = f3(srcs.color)
    g.src_maxrad = _arr(srcs.maxrad.astype(np.float32), float, device)
    g.eps = float(cube_size) * 1e-6
    return CompiledScene(gpu=g, features=frozenset(features), keep=keep, ntriangles=len(tris.indices),
                         unsupported=unsupported, cube_size=float(cube_size))
