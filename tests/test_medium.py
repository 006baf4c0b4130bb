"""The global participating medium (-me, -ma; Radiance's raytrace.c rayparticipate) against real rpict, on
Warp's CPU device.

A room without its ceiling and front wall, lit by a lamp and by a sun and sky that reach it from above,
holds a plastic ball and a tank of water (dielectric, its own medium inside).  In the fog every ray segment
is dimmed by exp(-cext t) and gains albedo x ambval x (1 - exp(-cext t)); what leaves the scene (the sky,
and every shadow ray to the sun) is extinguished whole; shadow rays are only absorbed, by cext (1 - albedo);
rays leaving the water go back into the fog.  At -ab 0 with -pj 0 and -ps 1 both renderers compute the
same picture: compared per pixel, tighter than radcompare.  Each part of the model changes real rpict's
picture by more than the tolerance (shown), so none can be dropped unnoticed.  The ambient cache's records,
made of rays through the fog, agree with rpict's in the mean.  A pool (a dielectric's own medium, no
fog) shows that hemisphere rays start in the medium of the ray that asked for them."""

from __future__ import annotations

import numpy as np
import pytest

import radcompare
from radiance_tools import rpict_and_ours, run

SCENE = """
void plastic grey 0 0 5 .5 .5 .5 0 0
void plastic red 0 0 5 .7 .2 .2 .02 .05
void light bulb 0 0 3 50 50 50
void light sunlight 0 0 3 5e5 5e5 5e5
sunlight source sun 0 0 4 .4 -.3 .8 .53
void glow skyglow 0 0 4 .8 .9 1.2 0
skyglow source sky 0 0 4 0 0 1 360
void dielectric water 0 0 5 .8 .9 .95 1.33 0
grey polygon back 0 0 12 -3 2.5 3  -3 2.5 0  3 2.5 0  3 2.5 3
grey polygon right 0 0 12 3 2.5 0  3 -2.5 0  3 -2.5 3  3 2.5 3
grey polygon left 0 0 12 -3 2.5 0  -3 2.5 3  -3 -2.5 3  -3 -2.5 0
grey polygon floor 0 0 12 3 -2.5 0  3 2.5 0  -3 2.5 0  -3 -2.5 0
grey polygon ground 0 0 12 -20 -20 -.01  20 -20 -.01  20 20 -.01  -20 20 -.01
bulb sphere lamp 0 0 4 0 1 2.4 .1
red sphere ball 0 0 4 -1 0 .5 .5
!genbox water tank 1.2 1.2 1.2 | xform -t .6 -.8 .02
"""

VIEW = ["-vtv", "-vp", "0", "-6", "2.2", "-vd", "0", "1", "-.3", "-vu", "0", "0", "1", "-vh", "70", "-vv", "55"]
FOG = ["-me", ".05", ".08", ".1", "-ma", ".6", ".5", ".4"]
AV = ["-av", ".3", ".3", ".3"]
EXACT = VIEW + ["-x", "80", "-y", "60", "-pj", "0", "-ps", "1", "-ab", "0"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("medium")
    (d / "room.rad").write_text(SCENE)
    (d / "room.oct").write_bytes(run(["oconv", "room.rad"], cwd=d))
    return d


def rpict(room, args):
    from rpict_gpu.picture import read_picture
    return read_picture(run(["rpict", *args, "-dt", "0", "room.oct"], cwd=room)).pixels


def _differs(a, b, by):
    """Real rpict's pictures a and b differ: their RMS relative error (radcompare's) is above ``by``."""
    e = radcompare.errors(a, b)
    return float(np.sqrt(np.mean(e * e))) > by


def test_fog_extinction_and_ambient_inscatter_match_rpict(room):
    """Extinction of every segment (through the water too), the -av in-scatter of -ma, the sky and sun
    extinguished: per pixel."""
    ours, theirs = rpict_and_ours(EXACT + FOG + AV, "room.oct", room)
    ok, why = radcompare.check(ours, theirs, rms=0.01, max_err=0.05)
    assert ok, why
    radcompare.assert_matches(ours, theirs, mean_tol=0.005, per_pixel=False)
    # each part changes rpict's picture: no fog, no in-scatter (-av 0 keeps only the absorption)
    assert _differs(theirs, rpict(room, EXACT + AV), 0.5)
    assert _differs(theirs, rpict(room, EXACT + FOG), 0.5)


def test_shadow_rays_only_absorbed_by_fog(room):
    """A shadow ray loses cext (1 - albedo) per unit length, not cext: with -av 0 the albedo acts only
    there, and it changes rpict's lit surfaces."""
    ours, theirs = rpict_and_ours(EXACT + FOG, "room.oct", room)
    ok, why = radcompare.check(ours, theirs, rms=0.01, max_err=0.05)
    assert ok, why
    assert _differs(theirs, rpict(room, EXACT + FOG[:4] + ["-ma", "0", "0", "0"]), 0.05)


def test_fog_through_the_ambient_cache_matches_rpict(room):
    """Records made of hemisphere rays that cross the fog (their extinction and in-scatter in the record's
    value): the mean within the 5% of the ambient-cache tests, and the bounce is shown to count."""
    args = VIEW + ["-x", "80", "-y", "60", "-ab", "1", "-aa", ".1", "-ad", "256", "-as", "64"] + FOG + AV
    ours, theirs = rpict_and_ours(args, "room.oct", room)
    radcompare.assert_matches(ours, theirs, mean_tol=0.05, per_pixel=False)
    ab0 = rpict(room, VIEW + ["-x", "80", "-y", "60", "-ab", "0"] + FOG + AV)
    assert abs(theirs.mean() / ab0.mean() - 1) > 0.1


POOL = """
void plastic tile 0 0 5 .7 .75 .8 0 0
void light bright 0 0 3 80 80 80
bright sphere lamp 0 0 4 0 .5 3 .3
void dielectric water 0 0 5 .6 .8 .85 1.33 0
!genbox water pool 4 4 1.5 | xform -t -2 -2 -1.5
tile polygon pool_floor 0 0 12 -1.9 -1.9 -1  1.9 -1.9 -1  1.9 1.9 -1  -1.9 1.9 -1
tile polygon wall_n 0 0 12 -1.9 1.9 -1  1.9 1.9 -1  1.9 1.9 -.05  -1.9 1.9 -.05
tile polygon wall_e 0 0 12 1.9 1.9 -1  1.9 -1.9 -1  1.9 -1.9 -.05  1.9 1.9 -.05
tile polygon wall_w 0 0 12 -1.9 -1.9 -1  -1.9 1.9 -1  -1.9 1.9 -.05  -1.9 -1.9 -.05
"""


def test_hemisphere_rays_start_in_the_medium_of_their_surface(tmp_path):
    """A pool: its floor and walls inside the water's volume.  The refracted lamp lights a patch of the
    floor; the rest sees it only by the first bounce, whose rays cross the water from floor to wall and
    never leave it (Radiance's ambient rays inherit r->cext, the water's): their absorption is in rpict's
    picture.  Where the light is the bounce alone, the mean within 3% of rpict's (rays started outside the
    water make the red, which the water absorbs most, 1.75x too bright there)."""
    (tmp_path / "pool.rad").write_text(POOL)
    (tmp_path / "room.oct").write_bytes(run(["oconv", "pool.rad"], cwd=tmp_path))
    view = ["-vp", "0", "-3.5", "2.5", "-vd", "0", ".8", "-.6", "-vu", "0", "0", "1", "-vh", "60", "-vv", "45",
            "-x", "80", "-y", "60", "-pj", "0"]
    ours, theirs = rpict_and_ours(view + ["-ab", "1", "-aa", "0", "-ad", "512"], "room.oct", tmp_path)
    bounce_only = (rpict(tmp_path, view + ["-ab", "0"]).max(-1) == 0) & (theirs.max(-1) > 0)
    assert bounce_only.mean() > 0.2
    m_ours, m_theirs = ours[bounce_only].mean(0), theirs[bounce_only].mean(0)
    assert np.all(np.abs(m_ours - m_theirs) <= 0.03 * m_theirs), (m_ours, m_theirs)
    # the cache: a record on the pool's floor starts its rays in the water, the medium of the ray that found
    # its location (Radiance makes records along rays); started in the air, the red was 1.8x too bright
    ours, theirs = rpict_and_ours(view + ["-ab", "1", "-aa", ".1", "-ad", "512"], "room.oct", tmp_path)
    m_ours, m_theirs = ours[bounce_only].mean(0), theirs[bounce_only].mean(0)
    assert np.all(np.abs(m_ours - m_theirs) <= 0.05 * m_theirs), (m_ours, m_theirs)
