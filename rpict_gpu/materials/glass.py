"""glass, as Radiance's rt/glass.c (m_glass): a thin pane with two
interfaces; the ray goes on unrefracted, with the multiple-reflection
transmission and reflection of the pane.

``glass_coefs`` returns, for a hit whose normal has been turned toward the
ray (pdot > 0), the transmission and reflection coefficients (per channel);
``pdot`` is -dir.normal.  Shadow rays use only the transmission.
"""

from __future__ import annotations

import warp as wp

RINDEX = 1.52       # glass.c: the default index of refraction


@wp.struct
class GlassCoefs:
    trans: wp.vec3
    refl: wp.vec3


@wp.func
def glass_coefs(color: wp.vec3, rindex: float, pdot: float) -> GlassCoefs:
    """m_glass's angular transmission and reflection."""
    hastrans = int(wp.max(color) > 1.0e-15)
    mc = wp.vec3(wp.max(color[0], 1.0e-15), wp.max(color[1], 1.0e-15), wp.max(color[2], 1.0e-15))
    cos2 = wp.sqrt((1.0 - 1.0 / (rindex * rindex)) + pdot * pdot / (rindex * rindex))
    if hastrans != 0:
        mc = wp.vec3(wp.pow(mc[0], 1.0 / cos2), wp.pow(mc[1], 1.0 / cos2), wp.pow(mc[2], 1.0 / cos2))
    r1e = (pdot - rindex * cos2) / (pdot + rindex * cos2)
    r1e = r1e * r1e
    r1m = (1.0 / pdot - rindex / cos2) / (1.0 / pdot + rindex / cos2)
    r1m = r1m * r1m
    out = GlassCoefs()
    out.trans = wp.vec3(0.0)
    out.refl = wp.vec3(0.0)
    for i in range(3):
        d = mc[i]
        if hastrans != 0:
            out.trans[i] = (0.5 * (1.0 - r1e) * (1.0 - r1e) * d / (1.0 - r1e * r1e * d * d)
                            + 0.5 * (1.0 - r1m) * (1.0 - r1m) * d / (1.0 - r1m * r1m * d * d))
        d2 = d * d
        out.refl[i] = (0.5 * r1e * (1.0 + (1.0 - 2.0 * r1e) * d2) / (1.0 - r1e * r1e * d2)
                       + 0.5 * r1m * (1.0 + (1.0 - 2.0 * r1m) * d2) / (1.0 - r1m * r1m * d2))
    return out
