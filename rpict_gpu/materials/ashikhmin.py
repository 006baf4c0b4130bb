"""ashik2, as Radiance's rt/ashikhmin.c (m_ashikhmin, dirashik, getacoords_as,
ashiksamp): the Ashikhmin-Shirley anisotropic model with Schlick's Fresnel
approximation.

Arguments: ``4+ ux uy uz funcfile [transform]``, ``0``, ``8 dred dgrn dblu
sred sgrn sblu u-power v-power``.  ``ashik_setup`` is m_ashikhmin's set-up of
ASHIKDAT as a ``NormDat`` (``ashik`` set; ``alpha2`` and ``valpha2`` hold the
u and v powers), after the surface was turned toward the ray and given the
orientation vector ``uvec`` (the ux uy uz expressions through their forward
transform, evaluated by the caller, as for plastic2); ``dirashik`` is the
coefficient for one light-source sample; ``ashiksamp_dir`` draws one specular
direction (the sample's coefficient is the specular colour itself: the
half-vector is drawn in proportion to the model).  Shadow rays are stopped
(opaque, as m_ashikhmin's "easy shadow test").
"""

from __future__ import annotations

import warp as wp

from .aniso import orientation_axes
from .normal import FTINY, PI, NormDat

# Radiance's default RGB primaries' luminance weights (color.h CIE_rf, CIE_gf, CIE_bf): pbright
CIE_RGB = wp.constant(wp.vec3(0.265074126, 0.670114631, 0.064811243))


@wp.func
def schlick_fres(dprod: float) -> float:
    """ashikhmin.c schlick_fres: (1 - cos)^5."""
    pf = 1.0 - dprod
    return pf * pf * pf * pf * pf


@wp.func
def ashik_setup(mcolor: wp.vec3, scolor_in: wp.vec3, u_power: float, v_power: float, pnorm: wp.vec3, pdot: float,
                rdir: wp.vec3, ron: wp.vec3, specthresh: float, uvec: wp.vec3) -> NormDat:
    """m_ashikhmin up to its sampling: the colours (the specular one raised toward white by Schlick's
    Fresnel term at the perturbed normal's angle), then getacoords_as's axes."""
    nd = NormDat()
    nd.ashik = 1
    nd.ron = ron
    nd.mcolor = mcolor                      # the diffuse colour, times the patterns (by the caller)
    nd.pnorm = pnorm
    nd.pdot = wp.max(pdot, 0.001)           # non-zero for dirashik
    nd.pure = 0
    nd.refl = 0
    nd.rblt = 0
    nd.rdiff = 1.0                          # multambient's coefficient is the diffuse colour itself
    nd.vrefl = rdir
    nd.prdir = rdir
    nd.scolor = scolor_in
    if wp.max(scolor_in) > FTINY:           # sintens
        nd.refl = 1
        if specthresh >= wp.dot(CIE_RGB, scolor_in) - FTINY:
            nd.rblt = 1                     # below -st: folded into the ambient
        fres = schlick_fres(nd.pdot)
        nd.scolor = scolor_in + (wp.vec3(1.0) - scolor_in) * fres
    # getacoords_as: along the normal, a perpendicular and the harmonic mean of the powers (rpict also
    # warns, if they differ)
    up = u_power
    vp = v_power
    ax = orientation_axes(pnorm, uvec)
    u = wp.vec3(ax[0], ax[1], ax[2])
    v = wp.cross(pnorm, u)
    if ax[3] != 0.0:
        nd.badorient = int(wp.abs(up - vp) > 0.1)                   # getacoords_as: "bad orientation vector"
        up = 2.0 / (1.0 / (up + 1.0e-5) + 1.0 / (vp + 1.0e-5))
        vp = up
    nd.u = u
    nd.v = v
    nd.alpha2 = up
    nd.valpha2 = vp
    return nd


@wp.func
def dirashik(nd: NormDat, rdir: wp.vec3, ldir: wp.vec3, omega: float) -> wp.vec3:
    """Coefficient of one source sample (ashikhmin.c dirashik)."""
    ldot = wp.dot(nd.pnorm, ldir)
    if ldot <= FTINY:
        return wp.vec3(0.0)                 # wrong side
    cval = nd.mcolor * (ldot * omega * (1.0 / PI) * (1.0 - schlick_fres(ldot)))
    if nd.refl == 0:
        return cval
    h = wp.normalize(ldir - rdir)           # half vector
    du = wp.dot(nd.u, h)
    dv = wp.dot(nd.v, h)
    dn = wp.dot(nd.pnorm, h)
    e = (du * du * nd.alpha2 + dv * dv * nd.valpha2) / wp.max(1.0 - dn * dn, 1.0e-12)
    dtmp = wp.pow(wp.max(dn, 0.0), e)
    dtmp = dtmp * wp.sqrt((nd.alpha2 + 1.0) * (nd.valpha2 + 1.0))
    dtmp = dtmp / (8.0 * PI * wp.dot(ldir, h) * wp.max(ldot, nd.pdot))
    if dtmp > FTINY:                        # worth using?
        cval = cval + nd.scolor * (dtmp * ldot * omega)
    return cval


@wp.func
def ashiksamp_dir(nd: NormDat, rdir: wp.vec3, ron: wp.vec3, rv0: float, rv1: float) -> wp.vec3:
    """One specular sample of ashiksamp: the half vector drawn from the model's lobe, the ray mirrored
    about it; the zero vector where it is rejected (a cosine of 0, or below the surface)."""
    phi = 2.0 * PI * rv0
    cosph = wp.sqrt(nd.valpha2 + 1.0) * wp.cos(phi)
    sinph = wp.sqrt(nd.alpha2 + 1.0) * wp.sin(phi)
    s = 1.0 / wp.sqrt(cosph * cosph + sinph * sinph)
    cosph = cosph * s
    sinph = sinph * s
    costh = wp.pow(rv1, 1.0 / (nd.alpha2 * cosph * cosph + nd.valpha2 * sinph * sinph + 1.0))
    if costh <= FTINY:
        return wp.vec3(0.0)
    sinth = wp.sqrt(wp.max(1.0 - costh * costh, 0.0))
    h = nd.u * (cosph * sinth) + nd.v * (sinph * sinth) + nd.pnorm * costh
    sdir = rdir + h * (-2.0 * wp.dot(h, rdir))
    if wp.dot(sdir, ron) <= FTINY:          # sample rejection test
        return wp.vec3(0.0)
    return wp.normalize(sdir)
