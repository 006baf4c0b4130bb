"""What a scene does not use is not compiled, and stiff cases stay finite."""

from __future__ import annotations

import numpy as np
import warp as wp

from radparse.reader import read_bytes
from rpict_gpu.compile import compile_scene
from rpict_gpu.materials.dielectric import dielectric_split
from rpict_gpu.materials.glass import glass_coefs
from rpict_gpu.render import make_kernel

PLASTIC = b"""void plastic p 0 0 5 .5 .5 .5 0 0
void light l 0 0 3 10 10 10
p polygon floor 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0
l polygon lamp 0 0 12 0 0 2 0 1 2 1 1 2 1 0 2
"""


def test_feature_sets_follow_the_scene():
    f = compile_scene(read_bytes(PLASTIC, "p.rad"), "cpu").features
    assert f == {"mesh", "plastic", "light", "sources"}
    more = PLASTIC + b"void glass g 0 0 3 .9 .9 .9\ng sphere s 0 0 4 .5 .5 1 .2\nvoid trans t 0 0 7 .5 .5 .5 0 0 .5 0\n" \
        b"t ring r 0 0 8 .5 .5 .5 0 0 1 0 .1\n"
    g = compile_scene(read_bytes(more, "g.rad"), "cpu").features
    assert {"glass", "trans", "sphere", "ring"} <= g and "cone" not in g and "metal" not in g
    assert not g & {"plastic2", "metal2", "trans2", "patterns"}
    # an anisotropic material brings its type and the generated program of its orientation, nothing else
    aniso = PLASTIC + b"void metal2 brushed 4 1 0 0 . 0 6 .5 .5 .5 .9 .05 .2\nbrushed sphere b 0 0 4 .5 .5 1 .2\n"
    a = compile_scene(read_bytes(aniso, "a.rad"), "cpu").features
    assert {"metal2", "patterns"} <= a and not a & {"plastic2", "trans2", "pattern_surfaces", "trans", "metal"}
    brtd = PLASTIC + b"void BRTDfunc b 10 .1 .1 .1 0 0 0 0 0 0 . 0 9 0 0 0 0 0 0 0 0 0\nb sphere s 0 0 4 .5 .5 1 .2\n"
    b = compile_scene(read_bytes(brtd, "b.rad"), "cpu").features
    assert {"BRTDfunc", "patterns"} <= b and not b & {"metal2", "trans", "pattern_surfaces"}
    # one kernel per feature set; a plastic-only scene's kernel is not the other's
    assert make_kernel(f) is make_kernel(frozenset(f)) and make_kernel(f) is not make_kernel(g)


@wp.kernel
def _glass(cos: wp.array(dtype=float), rindex: float, out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    gc = glass_coefs(wp.vec3(0.96, 0.6, 1.0), rindex, cos[i])
    out[2 * i] = gc.trans
    out[2 * i + 1] = gc.refl


def test_glass_at_grazing_incidence_creates_no_energy():
    """m_glass's coefficients from normal to grazing incidence: finite, and
    reflection + transmission <= 1 in every channel."""
    cos = np.concatenate([np.logspace(-7, 0, 200), [1e-3, 0.5, 1.0]]).astype(np.float32)
    for n in (1.0001, 1.52, 2.5):
        out = wp.zeros(2 * len(cos), dtype=wp.vec3, device="cpu")
        wp.launch(_glass, len(cos), [wp.array(cos, dtype=float, device="cpu"), n, out], device="cpu")
        v = out.numpy().reshape(len(cos), 2, 3)
        assert np.isfinite(v).all()
        assert (v >= 0).all() and (v.sum(axis=1) <= 1.0 + 1e-5).all()
        # at grazing incidence the pane reflects nearly everything
        assert v[0, 1].min() > 0.99


@wp.kernel
def _dielectric(cos: wp.array(dtype=float), n: float, out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    c = cos[i]
    nrm = wp.vec3(0.0, 0.0, 1.0)                           # a surface of normal +z
    for side in range(2):
        d = wp.vec3(wp.sqrt(1.0 - c * c), 0.0, -c)         # from outside
        if side == 1:
            d = wp.vec3(wp.sqrt(1.0 - c * c), 0.0, c)      # from inside
        s = dielectric_split(nrm, d, n)
        out[2 * i + side] = wp.vec3(s.refl, s.trans, wp.length(s.tdir) + wp.length(s.rdir))


def test_dielectric_grazing_and_total_internal_reflection():
    """From both sides, normal to grazing: finite; reflection plus the
    transmitted fraction (trans / nratio^2) is 1; total internal reflection
    past the critical angle from inside."""
    cos = np.concatenate([[0.0, 1e-9], np.logspace(-6, 0, 100)]).astype(np.float32)
    n = 1.5
    out = wp.zeros(2 * len(cos), dtype=wp.vec3, device="cpu")
    wp.launch(_dielectric, len(cos), [wp.array(cos, dtype=float, device="cpu"), n, out], device="cpu")
    v = out.numpy().reshape(len(cos), 2, 3)
    assert np.isfinite(v).all()
    outside, inside = v[:, 0], v[:, 1]
    np.testing.assert_allclose(outside[:, 0] + outside[:, 1] * n * n, 1.0, atol=1e-4)
    critical = np.sqrt(1 - 1 / n ** 2)                    # cos of the critical angle inside
    tir = cos < critical - 1e-3
    assert (inside[tir, 0] == 1.0).all() and (inside[tir, 1] == 0.0).all()
    ok = ~tir & (cos > critical + 1e-3)
    np.testing.assert_allclose(inside[ok, 0] + inside[ok, 1] / n ** 2, 1.0, atol=1e-4)
