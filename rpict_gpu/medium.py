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

A ``mist`` volume (m_mist) adds its extinction to the ray's while the ray is
inside it, may set the ray's albedo and eccentricity (-ma and -mg
otherwise), and names the light sources that scatter into the ray there
(``r->slights``): srcscatter samples each along the segment (-ms apart, at
most MAXSSAMP), with the Henyey-Greenstein phase function of the
eccentricity.  Besides its extinction a ray carries that state as one int,
its medium state (exact in a stack row's float): bit 0 whether it scatters
(it is in the global medium or mist, not inside a dielectric), bits 1-8 one
plus the number of the mist whose albedo and eccentricity it has (compile's
mist_albedo; 0: -ma and -mg), and from bit 9 the bits of the mist sources it sees (slots of
compile's ``mist_src``).
"""

from __future__ import annotations

import warp as wp

from .compile import MAXMISTSRC, SceneGPU
from .trace import FHUGE

FTINY = 1.0e-6
NO_MEDIUM = 1.0 / FHUGE          # rayparticipate: intens(cext) at most this is no medium


def has_global_medium(me) -> bool:
    """rayparticipate's test on the host: -me's extinction (any sequence of three) makes a medium."""
    return max(float(x) for x in me) > NO_MEDIUM


MAXSSAMP = 16                    # source.c: srcscatter's samples per segment, at most
SLIGHTS = 9                      # the medium state's first source bit
SLIGHTS_MASK = wp.constant((1 << MAXMISTSRC) - 1)


@wp.struct
class ShadowMedium:
    """What a shadow ray is absorbed by: the medium at its origin and the global one, which it enters on
    leaving a dielectric (both cext x (1 - albedo)); for mist boundaries, which change the ray's extinction
    and albedo (m_mist), those of its origin's ray (and the mist sources it knows) and the global -me and
    -ma."""
    cext: wp.vec3
    outside: wp.vec3
    ext: wp.vec3
    albedo: wp.vec3
    me: wp.vec3
    ma: wp.vec3
    slights: int


def shadow_medium_at(me, ma) -> ShadowMedium:
    """On the host: the medium of a shadow ray that starts in the global medium of -me and -ma, outside any
    mist (srcdraw's rays from the eye)."""
    me = wp.vec3(*map(float, me))
    ma = wp.vec3(*map(float, ma))
    m = ShadowMedium()
    m.cext = m.outside = wp.vec3(me[0] * (1.0 - ma[0]), me[1] * (1.0 - ma[1]), me[2] * (1.0 - ma[2]))
    m.ext, m.albedo, m.me, m.ma = me, ma, me, ma
    m.slights = 0
    return m


@wp.func
def mist_crossing(scene: SceneGPU, m: int, entering: int, seg: float, med: ShadowMedium):
    """m_mist for a shadow ray that meets the boundary of mist m (going in where ``entering``) after a segment
    of length ``seg`` absorbed by ``med.cext``: the medium beyond, and the factor still owed for that segment
    where the ray leaves a mist it did not know it was in ("fix old": the segment was in the mist), else 1.
    Its absorption is extinction x (1 - albedo), so an albedo the mist sets changes all of it."""
    mext = scene.mat_color[m]
    k = scene.mat_mist[m]                       # (-1: the mist sets no albedo)
    mbits = scene.mat_slights[m]
    out = med
    fix = wp.vec3(1.0)
    sl = med.slights
    if entering != 0:
        out.ext = med.ext + mext
        if k >= 0:
            out.albedo = scene.mist_albedo[k]
        sl = sl | mbits
    else:
        if mbits != 0 and (sl & mbits) != mbits:
            out.ext = med.ext + mext
            if k >= 0:
                out.albedo = scene.mist_albedo[k]
            fixed = shadow_extinction(out.ext, out.albedo)
            fix = wp.vec3(wp.exp(-(fixed[0] - med.cext[0]) * seg), wp.exp(-(fixed[1] - med.cext[1]) * seg),
                          wp.exp(-(fixed[2] - med.cext[2]) * seg))
        out.ext = wp.max(out.ext - mext, med.me)
        if k >= 0:
            out.albedo = med.ma
        sl = sl & ~mbits
    out.slights = sl
    out.cext = shadow_extinction(out.ext, out.albedo)
    return out, fix


@wp.func
def medium_state(scatters: int, mist: int, slights: int) -> int:
    """A ray's medium state: whether it scatters, the mist row whose albedo it has (-1: -ma), its mist sources."""
    return scatters | ((mist + 1) << 1) | (slights << SLIGHTS)


@wp.func
def state_scatters(ms: int) -> int:
    return ms & 1


@wp.func
def state_mist(ms: int) -> int:
    return ((ms >> 1) & 255) - 1


@wp.func
def state_slights(ms: int) -> int:
    return (ms >> SLIGHTS) & SLIGHTS_MASK


@wp.func
def ray_albedo(ms: int, ma: wp.vec3, mist_albedo: wp.array(dtype=wp.vec3)) -> wp.vec3:
    """r->albedo: 0 where the ray does not scatter (inside a dielectric), a mist's where one set it (compile's
    mist_albedo), else -ma."""
    if (ms & 1) == 0:
        return wp.vec3(0.0)
    k = state_mist(ms)
    if k >= 0:
        return mist_albedo[k]
    return ma


@wp.func
def ray_gecc(ms: int, mg: float, mist_gecc: wp.array(dtype=float)) -> float:
    """r->gecc: the eccentricity of the mist that set the ray's albedo where it gives one (7 reals), else -mg."""
    k = state_mist(ms)
    if k >= 0:
        if mist_gecc[k] >= 0.0:
            return mist_gecc[k]
    return mg


@wp.func
def hg_phase(gecc: float, cost: float) -> float:
    """srcscatter's P(theta): Henyey-Greenstein of eccentricity gecc at the cosine cost (1 for isotropic)."""
    if gecc <= FTINY:
        return 1.0
    d = 1.0 + gecc * gecc - 2.0 * gecc * cost
    return (1.0 - gecc * gecc) / (d * wp.sqrt(d))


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
