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
def glass_coefs(color: wp.vec3, rindex: float, pdot_in: float) -> GlassCoefs:
    """m_glass's angular transmission and reflection.  Computed in double
    precision as Radiance does: near grazing incidence the Fresnel terms go
    to 1 and float32 would give 0/0 (a stiff case tests this)."""
    n = wp.float64(rindex)
    pdot = wp.max(wp.float64(pdot_in), wp.float64(1.0e-12))
    one = wp.float64(1.0)
    half = wp.float64(0.5)
    hastrans = int(wp.max(color) > 1.0e-15)
    cos2 = wp.sqrt((one - one / (n * n)) + pdot * pdot / (n * n))
    r1e = (pdot - n * cos2) / (pdot + n * cos2)
    r1e = r1e * r1e
    r1m = (one / pdot - n / cos2) / (one / pdot + n / cos2)
    r1m = r1m * r1m
    out = GlassCoefs()
    out.trans = wp.vec3(0.0)
    out.refl = wp.vec3(0.0)
    for i in range(3):
        d = wp.float64(wp.max(color[i], 1.0e-15))
        if hastrans != 0:
            d = wp.pow(d, one / cos2)
        if hastrans != 0:
            out.trans[i] = float(half * (one - r1e) * (one - r1e) * d / (one - r1e * r1e * d * d)
                                 + half * (one - r1m) * (one - r1m) * d / (one - r1m * r1m * d * d))
        d2 = d * d
        out.refl[i] = float(half * r1e * (one + (one - wp.float64(2.0) * r1e) * d2) / (one - r1e * r1e * d2)
                            + half * r1m * (one + (one - wp.float64(2.0) * r1m) * d2) / (one - r1m * r1m * d2))
    return out
