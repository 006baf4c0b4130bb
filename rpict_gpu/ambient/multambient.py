"""ambient.c ``multambient`` with the irradiance cache, for a diffuse hit
of the render kernel: the records' value where they cover the point, else a
final-gather hemisphere at the first bounce (Accelerad's infill, -ag), or
inside a record's hemisphere the nearest record's value, else the constant
-av.  In the seed pass (before the cache exists) the first
diffuse hits are only recorded, as the candidate record locations."""

from __future__ import annotations

import warp as wp

from ..raytree import AMB_SEEDS, OptsGPU
from .cache import AmbCache, nearest_record, sumambient, tally_lookup
from .hemisphere import AmbQueue, hemi_divisions, request_hemisphere

FTINY = 1.0e-6


@wp.func
def cached_ambient(cache: AmbCache, q: AmbQueue, opts: OptsGPU, p_hit: wp.vec3, ron: wp.vec3, onrm: wp.vec3,
                   rn: wp.vec3, ac: wp.vec3, coef: wp.vec3, base: wp.vec3, rweight: float, rlvl: int,
                   adepth: int, side: int, pix: int, slot: int, cext: wp.vec3, scat: int) -> wp.vec4:
    """multambient with the cache: (value, 1) where the records cover
    the point, (0, 2) where the point was handed on (a seed for the
    cache, or a final-gather hemisphere of -ag divisions at the first
    bounce), (0, 0) where -av stands in.  (cext, scat): the ray's medium and medium state, where the hemisphere
    starts."""
    if opts.ambmode == AMB_SEEDS:
        if adepth == 0:
            request_hemisphere(q, p_hit, onrm, rn, ac, coef, rweight, 1.0, 0, rlvl, 0, side, pix, slot, cext, scat)
        return wp.vec4(0.0, 0.0, 0.0, 2.0)
    s4 = sumambient(cache, p_hit, ron, rn, rweight, adepth)
    if adepth > 0:                              # (-t: how many of the deeper lookups the records cover)
        tally_lookup(cache, adepth, 0, pix + slot)
    if s4[3] > FTINY:
        return wp.vec4(s4[0] / s4[3], s4[1] / s4[3], s4[2] / s4[3], 1.0)
    if adepth > 0:                              # inside a record's hemisphere: the nearest record
        tally_lookup(cache, adepth, 1, pix + slot)
        n4 = nearest_record(cache, p_hit, ron, rn, rweight, adepth)
        if n4[3] > 0.0:
            return wp.vec4(n4[0], n4[1], n4[2], 1.0)
        tally_lookup(cache, adepth, 2, pix + slot)
    if adepth == 0 and opts.ambdiv_final > 0:   # the final gather's infill (makeambient, not stored)
        wt = float(1.0)
        if rweight < 0.1:
            wt = 1.25 * rweight
        nw = hemi_divisions(ac, wt, rweight, opts.ambdiv_final, opts)
        if nw[0] > 0.0:
            request_hemisphere(q, p_hit, onrm, rn, ac, wp.cw_mul(base, coef), rweight, nw[1], int(nw[0]),
                               rlvl, adepth + 1, side, pix, slot, cext, scat)
            return wp.vec4(0.0, 0.0, 0.0, 2.0)
    return wp.vec4(0.0)
