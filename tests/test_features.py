"""What a scene does not use is not compiled, and stiff cases stay finite."""

from __future__ import annotations

import numpy as np
import warp as wp

from radparse.reader import read_bytes
from rpict_gpu.compile import compile_scene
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
