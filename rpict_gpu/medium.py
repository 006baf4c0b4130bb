"""Participating media along rays: raytrace.c ``rayparticipate`` and the
extinction estimate of ``rayorigin``.

A ray carries the extinction coefficient of the medium it travels through
(``r->cext``): the global medium of -me (with the scattering albedo of -ma)
or, inside a dielectric or on either side of an interface, that material's
-log(colour) per unit length with albedo 0 (materials/dielectric.py).  Over
a segment of length rot (FHUGE where the ray leaves the scene or meets the
aft plane) rayparticipate multiplies the ray's value by exp(-cext rot) and,
in a medium that scatters, adds albedo x ambval x (1 - exp(-cext rot)): the
-av in-scatter.  A shadow ray is only absorbed, by cext (1 - albedo).
Light sources scatter into a ray only from a ``mist`` volume (srcscatter,
``r->slights``), which rpict-gpu does not build, so -mg and -ms change
nothing here, as in rpict without mist.
"""

from __future__ import annotations

import warp as wp

from .trace import FHUGE

FTINY = 1.0e-6
NO_MEDIUM = 1.0 / FHUGE          # rayparticipate: intens(cext) at most this is no medium


def has_global_medium(me) -> bool:
    """rayparticipate's test on the host: -me's extinction (any sequence of three) makes a medium."""
    return max(float(x) for x in me) > NO_MEDIUM


@wp.struct
class ShadowMedium:
    """What a shadow ray is absorbed by: the medium at its origin and the global one, which it enters on
    leaving a dielectric (both cext x (1 - albedo))."""
    cext: wp.vec3
    outside: wp.vec3


@wp.func
def _extinction1(re: float) -> float:
    if re <= FTINY:
        return 1.0
    if re > 92.0:
        return 0.0
    return wp.exp(-re)


@wp.func
def extinction_factor(cext: wp.vec3, rot: float) -> wp.vec3:
    """rayparticipate's ce: exp(-cext rot) per component (1 where that is below FTINY, 0 above 92)."""
    return wp.vec3(_extinction1(cext[0] * rot), _extinction1(cext[1] * rot), _extinction1(cext[2] * rot))


@wp.func
def spawn_weight(cext: wp.vec3, rot: float) -> float:
    """rayorigin's estimate of extinction for the rays spawned by a ray of length rot in medium cext: the
    factor on their weight (exp(-min(cext) rot) where that exponent exceeds 0.1; 0 beyond 92)."""
    re = wp.min(cext[0], wp.min(cext[1], cext[2])) * rot
    if re <= 0.1:
        return 1.0
    if re > 92.0:
        return 0.0
    return wp.exp(-re)


@wp.func
def shadow_extinction(cext: wp.vec3, albedo: wp.vec3) -> wp.vec3:
    """A shadow ray's extinction in a medium: no scattering for sources, only absorption."""
    return wp.cw_mul(cext, wp.vec3(1.0) - albedo)
