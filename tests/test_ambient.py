"""Ambient bounces without the cache (-aa 0), on Warp's CPU device: mean
radiance against real rpict -aa 0 (the same options, -ps 1 -pj 0 -dt 0) on
small scenes, and integrating spheres against the analytic illuminance.

At -aa 0 every pixel's hemisphere is sampled afresh (rpict's 23 x 23 strata
and 128 super-samples at the defaults), so pictures differ pixel by pixel
by sampling noise: the tests compare means, which average thousands of
independent hemispheres, within 2%."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

import radcompare
from radiance_tools import SCENES as SCENE_DIR, our_picture, rpict_picture, run
from rpict_gpu.ambient.hemisphere import hemi_divisions
from rpict_gpu.raytree import OptsGPU

ROOM = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic grey 0 0 5 .4 .45 .5 .03 .1
void metal gold 0 0 5 .8 .6 .2 .9 .05
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
grey polygon floor_patch 0 0 12 .5 .5 .001  5.5 .5 .001  5.5 5.5 .001  .5 5.5 .001
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
gold sphere gball 0 0 4 4 4 .6 .6
"""

# a translucent partition: the lit half's light reaches the dark half through
# it, by its diffuse transmission (ambient from the other side, TAMBIENT)
TRANS = """
void plastic white 0 0 5 .7 .7 .7 0 0
void trans panel_mat 0 0 7 .8 .8 .8 0 0 .6 .1
void light bright 0 0 3 30 30 30
!genbox white room 6 6 3 -i
panel_mat polygon partition 0 0 12 0 3 0  6 3 0  6 3 3  0 3 3
bright polygon lamp 0 0 12 2.5 4 2.99  2.5 5 2.99  3.5 5 2.99  3.5 4 2.99
"""

VIEW = ["-vp", "3", ".3", "1.6", "-vd", "0", "1", "-.1", "-vu", "0", "0", "1", "-vh", "80", "-vv", "60"]
COMMON = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "32", "-y", "32", "-aa", "0"]


@pytest.fixture(scope="module")
def octrees(tmp_path_factory):
    d = tmp_path_factory.mktemp("amb")
    out = {}
    for name, text in {"room": ROOM, "trans": TRANS}.items():
        (d / f"{name}.rad").write_text(text)
        out[name] = d / f"{name}.oct"
        out[name].write_bytes(run(["oconv", "-f", f"{name}.rad"], cwd=d))
    return out


@pytest.mark.parametrize("scene,extra", [
    ("room", ["-ab", "1"]),
    ("room", ["-ab", "2"]),
    ("room", ["-ab", "1", "-av", ".05", ".05", ".05"]),     # -av past the last bounce
    ("room", ["-ab", "3", "-lr", "-6", "-lw", ".003"]),       # Russian roulette
    ("room", ["-ab", "2", "-ad", "64", "-as", "0"]),          # few divisions, no super-samples
    ("room", ["-ab", "1", "-i"]),                             # irradiance picture
    ("room", ["-ab", "1", "-ae", "white"]),                   # the walls' ambient from -av only
    ("room", ["-ab", "2", "-ai", "grey", "-av", ".02", ".02", ".02"]),   # only the grey surfaces sample
    ("trans", ["-ab", "1"]),
    ("trans", ["-ab", "2"]),
])
def test_aa0_mean_matches_rpict(scene, extra, octrees, tmp_path):
    args = COMMON + VIEW + extra
    radcompare.assert_matches(our_picture(args, octrees[scene], tmp_path), rpict_picture(args, octrees[scene]), mean_tol=0.02, per_pixel=False)


def test_mean_rises_with_bounces_and_levels_off(octrees, tmp_path):
    means = [radcompare.mean_radiance(our_picture(COMMON + VIEW + ["-ab", str(ab)], octrees["room"], tmp_path)).mean()
             for ab in range(5)]
    steps = np.diff(means)                  # each bounce adds light, less than the one before
    assert np.all(steps > 0) and np.all(np.diff(steps) < 0), means


def test_cornell_box_aa0_matches_rpict(tmp_path):
    where = SCENE_DIR / "cornell-box"
    oct_path = tmp_path / "c.oct"
    oct_path.write_bytes(run(["oconv", "-f", str(where / "cornell.rad")]))
    args = ["-vf", str(where / "cornell.vf"), *COMMON, "-x", "24", "-y", "24", "-ab", "1"]
    radcompare.assert_matches(our_picture(args, oct_path, tmp_path), rpict_picture(args, oct_path), mean_tol=0.02, per_pixel=False)


@pytest.mark.parametrize("rho", [0.5, 0.8])
def test_integrating_sphere_illuminance(rho, tmp_path):
    """A small light sphere at the centre of a closed sphere of reflectance
    rho: the illuminance on the wall after b bounces is the direct Phi/S
    times 1 + rho + ... + rho^b (E = rho Phi / (S (1 - rho)) indirect in the
    limit); -i pictures give it as 179 (0.265 R + 0.670 G + 0.065 B).  The
    light sphere's own shadow on the indirect light is (r/R)^2 = 0.25%."""
    R, r0, L = 1.0, 0.05, 100.0
    (tmp_path / "s.rad").write_text(f"void plastic wall 0 0 5 {rho} {rho} {rho} 0 0\n"
                                    f"void light lamp 0 0 3 {L} {L} {L}\n"
                                    f"wall bubble shell 0 0 4 0 0 0 {R}\nlamp sphere bulb 0 0 4 0 0 0 {r0}\n")
    oct_path = tmp_path / "s.oct"
    oct_path.write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    ab = 6 if rho < 0.7 else 14
    phi = 4 * np.pi * r0 ** 2 * np.pi * L                 # a Lambertian sphere's flux
    e_direct = phi / (4 * np.pi * R ** 2)
    expected = 179.0 * e_direct * (1 - rho ** (ab + 1)) / (1 - rho)
    # -lr 7 would stop the bounces at 7 (an ambient ray is a reflection): -lr 30
    args = ["-i", "-ab", str(ab), "-aa", "0", "-ad", "128", "-lw", "1e-6", "-lr", "30", "-ps", "1", "-pj", "0",
            "-x", "12", "-y", "12", "-vta", "-vp", ".2", "0", "0", "-vd", "1", "0", "0", "-vh", "120",
            "-vv", "120"]
    ours = our_picture(args, oct_path, tmp_path)
    lum = 179.0 * (ours.reshape(-1, 3) @ np.array([0.265, 0.670, 0.065]))
    seen = lum > 0
    assert seen.mean() > 0.5
    assert abs(lum[seen].mean() - expected) <= 0.02 * expected, (lum[seen].mean(), expected)
    theirs = rpict_picture(args, oct_path)
    radcompare.assert_matches(ours, theirs, mean_tol=0.02, per_pixel=False)


def test_hemisphere_divisions_follow_samp_hemi():
    """samp_hemi's rule: n = sqrt(ad wt) + .5 with wt clamped at -aa 0 to
    .8 sintens(c) rweight / (ad lw), at least 1 (7 with the cache)."""
    cases = [(.5, 1.0, 512, 1e-4, 0.0), (.5, 1.0, 512, 2e-3, 0.0), (.9, .01, 512, 1e-4, 0.0),
             (.3, 1.0, 3000, 2e-3, 0.0), (.5, .001, 512, 1e-4, 0.0), (.5, .001, 512, 1e-4, .1),
             (.5, .5, 1024, 1e-4, .1), (1e-7, 1.0, 512, 1e-4, 0.0)]

    @wp.kernel
    def k(opts: wp.array(dtype=OptsGPU), c: wp.array(dtype=float), w: wp.array(dtype=float),
          out: wp.array(dtype=wp.vec2)):
        i = wp.tid()
        out[i] = hemi_divisions(wp.vec3(c[i], c[i] * 0.5, c[i] * 0.25), w[i], w[i], opts[i].ambdiv, opts[i])

    optl = []
    for c, w, ad, lw, aa in cases:
        o = OptsGPU()
        o.ambdiv, o.lw, o.ambacc = ad, lw, aa
        optl.append(o)
    out = wp.zeros(len(cases), dtype=wp.vec2, device="cpu")
    wp.launch(k, len(cases), inputs=[wp.array(optl, dtype=OptsGPU, device="cpu"),
                                     wp.array([c[0] for c in cases], dtype=float, device="cpu"),
                                     wp.array([c[1] for c in cases], dtype=float, device="cpu"), out], device="cpu")
    got = out.numpy()
    for (c, w, ad, lw, aa), (n, wt) in zip(cases, got):
        if c <= 1e-6:
            assert n == 0
            continue
        want_wt = w
        if aa <= 1e-6:
            want_wt = min(w, 0.8 * c * w / (ad * lw))
        want_n = max(int(np.sqrt(ad * want_wt) + 0.5), 7 if aa > 1e-6 else 1)
        assert int(n) == want_n and wt == pytest.approx(want_wt, rel=1e-5)
