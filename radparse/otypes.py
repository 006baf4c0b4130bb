"""Radiance's object types, in the order of Radiance 6's ``common/otypes.h``.

The index of a name in :data:`OTYPES` is the type number oconv writes in a
frozen octree's type table.  The flags follow ``INIT_OTYPE`` there: surfaces
(``T_S``) and volumes (``T_V``, instance and mesh) go in the octree; every
other type is a modifier and is entered in the modifier table by name.
"""

from __future__ import annotations

T_S, T_M, T_P, T_T, T_X, T_V, T_L, T_LV, T_F, T_D, T_I, T_E = (
    0o1, 0o2, 0o4, 0o10, 0o20, 0o40, 0o100, 0o200, 0o400, 0o1000, 0o2000, 0o4000)

# (name, flags), otypes.h order (NUMOTYPE = 59)
_TABLE = (
    ("polygon", T_S), ("cone", T_S), ("sphere", T_S), ("texfunc", T_T | T_F),
    ("ring", T_S), ("cylinder", T_S), ("instance", T_V), ("cup", T_S),
    ("bubble", T_S), ("tube", T_S), ("mesh", T_V), ("alias", 0),
    ("plastic", T_M), ("metal", T_M), ("glass", T_M), ("trans", T_M),
    ("dielectric", T_M), ("plastic2", T_M | T_F), ("metal2", T_M | T_F),
    ("trans2", T_M | T_F), ("interface", T_M), ("plasfunc", T_M | T_F),
    ("metfunc", T_M | T_F), ("brightfunc", T_P | T_F), ("brightdata", T_P | T_D),
    ("brighttext", T_P | T_E), ("colorpict", T_P | T_I), ("glow", T_M | T_L),
    ("source", T_S), ("light", T_M | T_L), ("illum", T_M | T_L),
    ("spotlight", T_M | T_L), ("mist", T_M), ("mirror", T_M | T_LV),
    ("transfunc", T_M | T_F), ("BRTDfunc", T_M | T_F), ("BSDF", T_M | T_D),
    ("aBSDF", T_M | T_D), ("WGMDfunc", T_M | T_F), ("plasdata", T_M | T_D),
    ("metdata", T_M | T_D), ("transdata", T_M | T_D), ("colorfunc", T_P | T_F),
    ("antimatter", T_M), ("colordata", T_P | T_D), ("colortext", T_P | T_E),
    ("texdata", T_T | T_D), ("mixfunc", T_X | T_F), ("mixdata", T_X | T_D),
    ("mixtext", T_X | T_E), ("mixpict", T_X | T_I), ("prism1", T_M | T_F | T_LV),
    ("prism2", T_M | T_F | T_LV), ("ashik2", T_M | T_F), ("spectrum", T_P),
    ("specfile", T_P | T_D), ("specfunc", T_P | T_F), ("specdata", T_P | T_D),
    ("specpict", T_P | T_I),
)

OTYPES: tuple[str, ...] = tuple(name for name, _ in _TABLE)
FLAGS: tuple[int, ...] = tuple(flags for _, flags in _TABLE)
TYPE_INDEX: dict[str, int] = {name: i for i, name in enumerate(OTYPES)}
NUMOTYPE = len(OTYPES)
assert NUMOTYPE == 59


# The type numbers code refers to.
OBJ_FACE = TYPE_INDEX["polygon"]
OBJ_CONE = TYPE_INDEX["cone"]
OBJ_SPHERE = TYPE_INDEX["sphere"]
OBJ_RING = TYPE_INDEX["ring"]
OBJ_CYLINDER = TYPE_INDEX["cylinder"]
OBJ_INSTANCE = TYPE_INDEX["instance"]
OBJ_CUP = TYPE_INDEX["cup"]
OBJ_BUBBLE = TYPE_INDEX["bubble"]
OBJ_TUBE = TYPE_INDEX["tube"]
OBJ_MESH = TYPE_INDEX["mesh"]
MOD_ALIAS = TYPE_INDEX["alias"]
OBJ_SOURCE = TYPE_INDEX["source"]
MAT_CLIP = TYPE_INDEX["antimatter"]
MAT_ILLUM = TYPE_INDEX["illum"]
MAT_MIRROR = TYPE_INDEX["mirror"]
MIX_TYPES = frozenset(TYPE_INDEX[n] for n in ("mixfunc", "mixdata", "mixtext", "mixpict"))

OVOID = -1  # the void modifier


def issurface(t: int) -> bool:
    return bool(FLAGS[t] & T_S)


def isvolume(t: int) -> bool:
    return bool(FLAGS[t] & T_V)


def ismodifier(t: int) -> bool:
    return not FLAGS[t] & (T_S | T_V)


def ismaterial(t: int) -> bool:
    return bool(FLAGS[t] & T_M)


def islight(t: int) -> bool:
    return bool(FLAGS[t] & T_L)


def in_octree(t: int) -> bool:
    """True for the types oconv puts in the tree (surfaces and volumes but source)."""
    return bool(FLAGS[t] & (T_S | T_V)) and t != OBJ_SOURCE
