"""BRTDfunc, as Radiance's rt/m_brdf.c (m_brdf, dirbrdf): a surface whose
specular reflection and transmission are calc expressions of the ray, with
diffuse reflection (front and back) and diffuse transmission.

``brdf_setup`` fills a ``NormDat`` from m_brdf's values: the diffuse
colours (times the patterns), the mirror reflection and the transmitted ray
with the colours the expressions gave (``refl``, ``trans``: evaluated by the
caller, patterns.apply ``brtd_values``).  The renderer then follows them as
it follows a smooth trans's children: the reflected ray REFLECTED (one more
level), the transmitted one TRANS (the same level).  ``dirbrdf`` is the
diffuse part of one light-source sample; the directional functions (the
seventh to ninth string arguments) are compiled only as "0" (a notice says
where a scene has others).
"""

from __future__ import annotations

import warp as wp

from .normal import FTINY, PI, NormDat


@wp.func
def brdf_setup(rdiff: wp.vec3, tdiff: wp.vec3, refl: wp.vec3, trans: wp.vec3, pnorm: wp.vec3, pdot: float,
               rdir: wp.vec3, ron: wp.vec3, tdir: wp.vec3) -> NormDat:
    """m_brdf's shading data: ``rdiff`` the side's diffuse reflectance and ``tdiff`` the diffuse
    transmittance (both times the patterns), ``refl`` and ``trans`` the expressions' values, ``pnorm`` and
    ``pdot`` turned to the ray's side, ``tdir`` the transmitted ray's direction."""
    nd = NormDat()
    nd.brdf = 1
    nd.ron = ron
    nd.pnorm = pnorm
    nd.pdot = pdot
    nd.mcolor = rdiff
    nd.tcolor = tdiff
    nd.pure = 1                         # no sampled children: the two rays are pure specular
    nd.rdiff = 0.0                      # hasrefl, hastrans (sintens: the largest channel); rdiff and tdiff
    if wp.max(rdiff) > FTINY:           # are then the colours' factors
        nd.rdiff = 1.0
    nd.tdiff = 0.0
    if wp.max(tdiff) > FTINY:
        nd.tdiff = 1.0
    nd.trans = 0.5                      # m_brdf's dummy: both sides lit
    nd.refl = int(wp.max(refl) > 0.0)
    nd.scolor = refl
    nd.vrefl = wp.normalize(rdir + pnorm * (2.0 * pdot))
    nd.tran = int(wp.max(trans) > 0.0)
    nd.tscolor = trans
    nd.prdir = tdir
    return nd


@wp.func
def dirbrdf(nd: NormDat, ldir: wp.vec3, omega: float) -> wp.vec3:
    """Coefficient of one source sample (m_brdf.c dirbrdf), its diffuse part."""
    ldot = wp.dot(nd.pnorm, ldir)
    if ldot <= FTINY and ldot >= -FTINY:
        return wp.vec3(0.0)             # too close to grazing
    if ldot > 0.0:
        return nd.mcolor * (ldot * omega / PI)
    return nd.tcolor * (-ldot * omega / PI)
