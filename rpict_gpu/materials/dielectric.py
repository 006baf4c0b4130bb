"""dielectric and interface, as Radiance's rt/dielectric.c (m_dielectric): refraction
with Fresnel reflection, total internal reflection, the nratio^2 solid-angle
factor, and absorption along the inside path (the ray's extinction
-log(colour) per unit length, applied by rayparticipate).

``dielectric_split`` turns the hit into the reflected and refracted rays'
coefficients and directions; the renderer and the shadow rays use it.
"""

from __future__ import annotations

import warp as wp

FTINY = 1.0e-6
MLAMBDA = 500.0      # dielectric.c: the mean wavelength for the Hartmann constant


@wp.struct
class Split:
    refl: float          # reflected coefficient (grey)
    trans: float         # refracted coefficient (grey), 0 for total internal reflection
    rdir: wp.vec3        # reflected direction
    tdir: wp.vec3        # refracted direction
    dnorm: wp.vec3       # the normal on the ray's side
    entering: int        # the refracted ray goes inside (its extinction is the material's)


@wp.func
def mylog(x: float) -> float:
    if x < 1.0e-40:
        return -100.0
    if x >= 1.0:
        return 0.0
    return wp.log(x)


@wp.func
def extinction(color: wp.vec3) -> wp.vec3:
    """The inside's extinction coefficient per unit length."""
    return wp.vec3(-mylog(color[0]), -mylog(color[1]), -mylog(color[2]))


@wp.func
def dielectric_split(normal: wp.vec3, d: wp.vec3, n_inside: float) -> Split:
    s = Split()
    cos1 = -wp.dot(d, normal)
    dnorm = normal
    nratio = n_inside
    s.entering = 1
    if cos1 < 0.0:                       # inside
        cos1 = -cos1
        dnorm = -normal
        s.entering = 0
    else:
        nratio = 1.0 / nratio
    s.dnorm = dnorm
    s.rdir = wp.normalize(d + dnorm * (2.0 * cos1))
    f = fresnel(cos1, nratio)
    s.refl = f[0]
    s.trans = f[1]
    s.tdir = d
    if f[1] > 0.0:
        s.tdir = wp.normalize(nratio * d + f[2] * dnorm)
    return s


@wp.func
def fresnel(cos1: float, nratio: float) -> wp.vec3:
    """m_dielectric's Fresnel terms for a ray at cos1 to the normal crossing into index ratio nratio:
    (reflectance, transmittance times nratio^2, the refracted direction's normal factor nratio cos1 -
    cos2); (1, 0, 0) for total internal reflection (or a grazing ray: all reflected)."""
    d2 = 1.0 - nratio * nratio * (1.0 - cos1 * cos1)
    if d2 < FTINY or cos1 < FTINY:
        return wp.vec3(1.0, 0.0, 0.0)
    cos2 = wp.sqrt(d2)
    d1 = (cos1 - nratio * cos2) / (cos1 + nratio * cos2)
    refl = d1 * d1
    d1 = (1.0 / cos1 - nratio / cos2) / (1.0 / cos1 + nratio / cos2)
    refl = 0.5 * (refl + d1 * d1)
    return wp.vec3(refl, (1.0 - refl) * nratio * nratio, nratio * cos1 - cos2)


@wp.func
def dielectric_split_textured(normal: wp.vec3, pnorm: wp.vec3, cos1_in: float, d: wp.vec3, n_inside: float) -> Split:
    """dielectric_split with a texture (m_dielectric's hastexture): Fresnel's terms, the side and both
    directions from the perturbed normal ``pnorm`` (cos1_in = -d.pnorm), each direction taken back to the
    unperturbed normal where the texture would turn it through the surface (accidental reflection or
    penetration)."""
    s = Split()
    cos1 = cos1_in
    dnorm = pnorm
    sign = float(1.0)                    # hastexture: 1 outside, -1 inside
    nratio = n_inside
    s.entering = 1
    if cos1 < 0.0:                       # inside
        cos1 = -cos1
        dnorm = -pnorm
        sign = -1.0
        s.entering = 0
    else:
        nratio = 1.0 / nratio
    s.dnorm = normal * sign
    rod = -wp.dot(d, normal)
    s.rdir = d + dnorm * (2.0 * cos1)
    if wp.dot(s.rdir, normal) * sign <= FTINY:          # accidental penetration: the texture ignored
        s.rdir = d + normal * (2.0 * rod)
    s.rdir = wp.normalize(s.rdir)
    f = fresnel(cos1, nratio)
    s.refl = f[0]
    s.trans = f[1]
    s.tdir = d
    if f[1] <= 0.0:
        return s
    d1 = f[2]
    tdir = nratio * d + d1 * dnorm
    if wp.dot(tdir, normal) * sign >= -FTINY:           # accidental reflection: the texture ignored
        tdir = nratio * d + (d1 * sign) * normal
    s.tdir = wp.normalize(tdir)
    return s


@wp.struct
class Media:
    before: wp.vec3      # extinction of the medium the ray came through (r->cext as m_dielectric sets it)
    after: wp.vec3       # extinction beyond the surface, for the refracted ray


@wp.func
def media(interface: int, entering: int, color1: wp.vec3, color2: wp.vec3, current: wp.vec3,
          outside: wp.vec3) -> Media:
    """m_dielectric's media: dielectric's inside is color1, its outside the
    ray's own on the way in and the global medium (``outside``: -me's, 0 for none) on the way out;
    interface's inside is color1, its outside color2."""
    md = Media()
    if entering != 0:
        md.after = extinction(color1)
        md.before = current
        if interface != 0:
            md.before = extinction(color2)
    else:
        md.before = extinction(color1)
        md.after = outside
        if interface != 0:
            md.after = extinction(color2)
    return md


@wp.func
def reabsorb(coef: wp.vec3, applied: wp.vec3, before: wp.vec3, t: float) -> wp.vec3:
    """The incoming segment's absorption redone with the medium m_dielectric
    says it crossed (where that differs from the one it was given)."""
    e = before - applied
    return wp.cw_mul(coef, wp.vec3(wp.exp(-e[0] * t), wp.exp(-e[1] * t), wp.exp(-e[2] * t)))
