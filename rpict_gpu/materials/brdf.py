"""The materials of Radiance's rt/m_brdf.c: BRTDfunc (m_brdf) and plasfunc, metfunc, transfunc with their data
forms plasdata, metdata, transdata (m_brdf2), and their light-source coefficient (dirbrdf).

BRTDfunc's specular reflection and transmission are calc expressions of the ray, with diffuse reflection
(front and back) and diffuse transmission.  ``brdf_setup`` fills a ``NormDat`` from m_brdf's values: the
diffuse colours (times the patterns), the mirror reflection and the transmitted ray with the colours the
expressions gave (``refl``, ``trans``: evaluated by the caller, patterns.apply ``brtd_value``).  The renderer
then follows them as it follows a smooth trans's children: the reflected ray REFLECTED (one more level), the
transmitted one TRANS (the same level).

plasfunc and the others trace no specular rays at all: ``brdf2_setup`` gives m_brdf2's ambient factors (the
material's colour times 1 - trans on the ray's side, trans on the other, the specular part included) and the
specular fractions, which only light sources see.

``dirbrdf`` is one light-source sample's coefficient for all of them: the diffuse part, and the directional
part from the material's function(s) of the direction to the source (BRTDfunc's seventh to ninth string
arguments, the others' first; patterns.apply ``dir_function``, evaluated by the caller where
``dirfunc_wanted`` says m_brdf.c would).
"""

from __future__ import annotations

import warp as wp

from .ashikhmin import CIE_RGB
from .normal import FTINY, PI, NormDat

# NormDat.brdf: which of m_brdf.c's materials (0: another)
BRDF_BRTDF, BRDF_PLASTIC, BRDF_METAL, BRDF_TRANS = 1, 2, 3, 4


@wp.func
def brdf_setup(rdiff: wp.vec3, tdiff: wp.vec3, refl: wp.vec3, trans: wp.vec3, pnorm: wp.vec3, pdot: float,
               rdir: wp.vec3, ron: wp.vec3, tdir: wp.vec3) -> NormDat:
    """m_brdf's shading data: ``rdiff`` the side's diffuse reflectance and ``tdiff`` the diffuse
    transmittance (both times the patterns), ``refl`` and ``trans`` the expressions' values, ``pnorm`` and
    ``pdot`` turned to the ray's side, ``tdir`` the transmitted ray's direction."""
    nd = NormDat()
    nd.brdf = BRDF_BRTDF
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
    nd.trans = 0.5                      # m_brdf's dummies: both sides lit, the directional functions whole
    nd.rspec = 1.0
    nd.tspec = 1.0
    nd.refl = int(wp.max(refl) > 0.0)
    nd.scolor = refl
    nd.vrefl = wp.normalize(rdir + pnorm * (2.0 * pdot))
    nd.tran = int(wp.max(trans) > 0.0)
    nd.tscolor = trans
    nd.prdir = tdir
    return nd


@wp.func
def brdf2_setup(brdf: int, mcolor: wp.vec3, rspec: float, trans_arg: float, tspec_arg: float, pnorm: wp.vec3,
                pdot: float, ron: wp.vec3) -> NormDat:
    """m_brdf2's shading data (``brdf`` BRDF_PLASTIC, BRDF_METAL or BRDF_TRANS): ``mcolor`` the material's colour
    times its patterns, ``rspec`` its specularity, ``trans_arg`` and ``tspec_arg`` transfunc's A5 and A6
    (transmissivity, its specular fraction), ``pnorm`` and ``pdot`` the perturbed normal turned to the ray."""
    nd = NormDat()
    nd.brdf = brdf
    nd.ron = ron
    nd.pnorm = pnorm
    nd.pdot = pdot
    nd.mcolor = mcolor
    nd.tcolor = mcolor
    nd.rspec = rspec
    nd.trans = 0.0
    nd.tspec = 0.0
    if brdf == BRDF_TRANS:
        nd.trans = trans_arg * (1.0 - rspec)
        nd.tspec = nd.trans * tspec_arg
    nd.rdiff = 0.0                      # multambient's factors (of mcolor): no specular ray samples the rest
    if nd.trans < 1.0 - FTINY:
        nd.rdiff = 1.0 - nd.trans
    nd.tdiff = 0.0
    if nd.trans > FTINY:
        nd.tdiff = nd.trans
    return nd


@wp.func
def dirfunc_wanted(nd: NormDat, ldir: wp.vec3) -> int:
    """Whether dirbrdf evaluates the directional function for a source in direction ``ldir``: not grazing, on
    a lit side, with specular reflection (or transmission) to that side."""
    ldot = wp.dot(nd.pnorm, ldir)
    if ldot <= FTINY and ldot >= -FTINY:
        return 0
    if ldot < 0.0:
        return int(nd.trans > FTINY and nd.tspec > FTINY)
    return int(nd.trans < 1.0 - FTINY and nd.rspec > FTINY)


@wp.func
def dirbrdf(nd: NormDat, ldir: wp.vec3, omega: float, fval: wp.vec3) -> wp.vec3:
    """Coefficient of one source sample (m_brdf.c dirbrdf), ``fval`` the directional function's value for it
    (0 where dirfunc_wanted said no)."""
    ldot = wp.dot(nd.pnorm, ldir)
    if ldot <= FTINY and ldot >= -FTINY:
        return wp.vec3(0.0)             # too close to grazing
    if ldot < 0.0:
        if nd.trans <= FTINY:
            return wp.vec3(0.0)         # wrong side
    elif nd.trans >= 1.0 - FTINY:
        return wp.vec3(0.0)
    c = wp.vec3(0.0)
    spec = fval
    if nd.brdf == BRDF_BRTDF:           # the diffuse colours, the function's colour as given
        if ldot > 0.0:
            c = nd.mcolor * (ldot * omega / PI)
        else:
            c = nd.tcolor * (-ldot * omega / PI)
        if wp.dot(CIE_RGB, fval) <= FTINY:     # bright()
            return c
    else:                               # grey fractions of the colour; metfunc's reflection and
        if ldot > 0.0:                  # transfunc's transmission coloured by it
            c = nd.mcolor * ((1.0 - nd.trans - nd.rspec) * ldot * omega / PI)
            if nd.brdf == BRDF_METAL:
                spec = wp.cw_mul(spec, nd.mcolor)
        else:
            c = nd.mcolor * ((nd.trans - nd.tspec) * -ldot * omega / PI)
            spec = wp.cw_mul(spec, nd.mcolor)
        if fval[0] <= FTINY:
            return c
    if ldot > 0.0:
        return c + spec * (ldot * omega * nd.rspec)
    return c + spec * (-ldot * omega * nd.tspec)
