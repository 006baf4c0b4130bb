"""Radiance's ray tree on the device: the options a ray needs, the weight and
level rules of a new ray (raytrace.c ``rayorigin``), and the rows of the
explicit stack that holds the rays still to trace.

A ray's state on the stack is one row of 16 floats (19 in scenes with antimatter or mixtures of materials): origin, direction,
coefficient (the product of ``rcoef`` down the tree), the medium's
extinction and the rest of its medium state (medium.py: whether it scatters, the mist albedo it has, the
mist sources it sees), weight (``rweight``), level (``rlvl``), whether light sources are
black to it (an ambient or rough-specular ancestor: source.c
``badcomponent``), its ambient depth (ambient.c's ``rdepth``), its
antimatter state (m_clip.c: the clipped materials' bits, ``clipset``, and the
clipped surfaces it passed into less those it passed out of, ``inside``), and
which sides of the mixtures of materials at its first hit it takes
(``mixsel``: raymixture's background side is this ray traced again).
"""

from __future__ import annotations

from typing import Any

import warp as wp

STACK = 8                                               # pending rays per path
AMB_LOOKUP = 0                                          # ambmode: diffuse hits read the cache
AMB_SEEDS = 1                                           # ambmode: diffuse hits at the first bounce are seeds

ROWLEN = 16                                             # a ray's state
ROWLEN_CLIP = 19                                        # and its antimatter and mixture state (scenes with them)
RayRow = wp.types.vector(length=ROWLEN, dtype=float)
RayRowClip = wp.types.vector(length=ROWLEN_CLIP, dtype=float)
stack_rows = wp.types.matrix(shape=(STACK, ROWLEN), dtype=float)
stack_rows_clip = wp.types.matrix(shape=(STACK, ROWLEN_CLIP), dtype=float)


@wp.struct
class OptsGPU:
    ds: float       # -ds
    dj: float       # -dj
    dv: int         # -dv
    bv: int         # -bv
    st: float       # -st
    ss: float       # -ss
    lr: int         # -lr (maxdepth)
    lw: float       # -lw (minweight)
    av: wp.vec3     # -av (ambval)
    me: wp.vec3     # -me (cextinction): the global medium's extinction per unit length
    ma: wp.vec3     # -ma (salbedo): its scattering albedo
    mg: float       # -mg (seccg): the scattering eccentricity (mist sources' in-scatter)
    ms: float       # -ms (ssampdist): the distance between their samples along a ray
    pj: float       # -pj
    irrad: int      # -i
    pd: float       # -pd
    pm: float       # -pm (mblur), 0 without a previous view: how far toward the previous view's ray a pixel's
                    # may move (the pixel kernel's lastview)
    ambounce: int   # -ab
    ambdiv: int     # -ad
    ambssamp: int   # -as
    ambacc: float   # -aa
    cusize: float   # the octree cube's size (sample hit points are clamped to 10 cusize + 1000)
    ambmode: int    # with the cache: AMB_SEEDS (find record locations) or AMB_LOOKUP
    ambdiv_final: int   # Accelerad -ag: the final gather's divisions where no record covers (0: none)
    ambsel: int     # 0: no -ai/-ae list; else amb_skip says which material rows take -av
    amb_skip: wp.array(dtype=int)   # per material row: 1 where its direct modifier is excluded
    seed: int


@wp.struct
class Origin:
    ok: int         # the ray is traced
    w: float        # its weight
    scale: float    # Russian roulette's promotion of its coefficient


@wp.func
def rayorigin(rcoef: wp.vec3, parent_w: float, lvl: int, opts: OptsGPU, u: float) -> Origin:
    """raytrace.c rayorigin: the weight of a ray with coefficient ``rcoef``
    spawned from a ray of weight ``parent_w``, at level ``lvl`` (already
    counted), and whether it is traced (-lr, -lw, Russian roulette for
    -lr <= 0 with the uniform number ``u``)."""
    o = Origin()
    o.scale = 1.0
    o.w = parent_w * wp.min(1.0, wp.max(rcoef))
    o.ok = int(o.w > 0.0)
    if o.ok == 0:
        return o
    if opts.lr <= 0:
        if opts.lr < 0 and lvl > -opts.lr:
            o.ok = 0
        elif o.w < opts.lw:
            if u > o.w / opts.lw:
                o.ok = 0                                # lost the gamble
            else:
                o.scale = opts.lw / o.w                 # promote the survivor
                o.w = opts.lw
    else:
        o.ok = int(o.w >= opts.lw and lvl <= opts.lr)
    return o


@wp.func
def ray_row(org: wp.vec3, d: wp.vec3, coef: wp.vec3, cext: wp.vec3, mstate: int, w: float, lvl: int,
            black_src: int, adepth: int, clip: int, inside: int, mixsel: int) -> RayRow:
    """A pending ray as a stack row (for a scene without antimatter or mixtures of materials: the last
    three are 0 there and not kept).  ``mstate``: its medium state (medium.py, at most 22 bits), kept with
    black_src, as black_src + 2 mstate (exact in a float)."""
    r = RayRow()
    for j in range(3):
        r[j] = org[j]
        r[3 + j] = d[j]
        r[6 + j] = coef[j]
        r[9 + j] = cext[j]
    r[12] = w
    r[13] = float(lvl)
    r[14] = float(black_src + 2 * mstate)
    r[15] = float(adepth)
    return r


@wp.func
def ray_row_clip(org: wp.vec3, d: wp.vec3, coef: wp.vec3, cext: wp.vec3, mstate: int, w: float, lvl: int,
                 black_src: int, adepth: int, clip: int, inside: int, mixsel: int) -> RayRowClip:
    """A pending ray as a stack row, with its antimatter and mixture state."""
    base = ray_row(org, d, coef, cext, mstate, w, lvl, black_src, adepth, clip, inside, mixsel)
    r = RayRowClip()
    for j in range(ROWLEN):
        r[j] = base[j]
    r[16] = float(clip)             # (at most 23 bits: exact in a float)
    r[17] = float(inside)
    r[18] = float(mixsel)
    return r


@wp.func
def row_org(r: Any) -> wp.vec3:
    return wp.vec3(r[0], r[1], r[2])


@wp.func
def row_dir(r: Any) -> wp.vec3:
    return wp.vec3(r[3], r[4], r[5])


@wp.func
def row_coef(r: Any) -> wp.vec3:
    return wp.vec3(r[6], r[7], r[8])


@wp.func
def row_cext(r: Any) -> wp.vec3:
    return wp.vec3(r[9], r[10], r[11])


@wp.func
def row_black(r: Any) -> int:
    return int(r[14]) & 1


@wp.func
def row_medium(r: Any) -> int:
    return int(r[14]) >> 1


@wp.func
def rand_at(opts: OptsGPU, salt: int, step: int, tid: int) -> float:
    """A uniform number for decision ``salt`` at step ``step`` of thread ``tid``."""
    rng = wp.rand_init(opts.seed + 3571 * step + 7919 * salt, tid)
    return wp.randf(rng)
