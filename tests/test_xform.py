"""radparse.xform against real Radiance's xform (common/xf.c)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from radiance_tools import run
from radparse.errors import RadError
from radparse.xform import Transform, fullxf, invxf, multp3, multv3, parse_transform, xf

POLY = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, 0.5], [0.3, -2.0, 7.0], [2.5, 0.25, -1.5]])
RING = (np.array([0.5, -1.0, 2.0]), np.array([0.3, -0.4, 0.866]), 0.25, 1.5)


@pytest.fixture(scope="module")
def polyfile(tmp_path_factory):
    d = tmp_path_factory.mktemp("xform")
    p = d / "poly.rad"
    c, n, r0, r1 = RING
    p.write_text("void polygon p\n0\n0\n12 " + " ".join(f"{x:.17g}" for x in POLY.ravel()) + "\n"
                 "void ring r\n0\n0\n8 " + " ".join(f"{x:.17g}" for x in (*c, *n, r0, r1)) + "\n")
    return p


def real_xform(args, polyfile):
    """The polygon's points and the ring (centre, normal, radii) as real xform prints them."""
    out = run(["xform", *args, str(polyfile)]).decode().split()
    k = out.index("polygon")
    pts = np.array([float(w) for w in out[k + 5:k + 5 + 12]]).reshape(4, 3)
    k = out.index("ring")
    ring = np.array([float(w) for w in out[k + 5:k + 5 + 8]])
    return pts, ring


def close(a, b, tol=1e-6):
    a, b = np.asarray(a), np.asarray(b)
    return np.all(np.abs(a - b) <= tol * np.maximum(1.0, np.abs(b)))


_float = st.floats(-10, 10, allow_nan=False).map(lambda x: f"{x:.6g}")
_angle = st.floats(-360, 360, allow_nan=False).map(lambda x: f"{x:.6g}")
_scale = st.one_of(st.floats(0.2, 4), st.floats(-4, -0.2)).map(lambda x: f"{x:.5g}")
_opt = st.one_of(
    st.tuples(st.just("-t"), _float, _float, _float),
    st.tuples(st.sampled_from(["-rx", "-ry", "-rz"]), _angle),
    st.tuples(st.just("-s"), _scale),
    st.tuples(st.sampled_from(["-mx", "-my", "-mz"])),
    st.tuples(st.just("-i"), st.integers(0, 3).map(str)),
)
_args = st.lists(_opt, min_size=0, max_size=8).map(lambda l: [w for o in l for w in o])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(args=_args)
def test_points_match_real_xform(args, polyfile):
    pts, ring = real_xform(args, polyfile)
    f, n = xf(args)
    assert n == len(args)
    ours = multp3(POLY, f.xfm)
    if f.sca < 0:                      # xform reverses a mirrored polygon's vertices
        ours = ours[::-1]
    assert close(ours, pts), (args, ours, pts)
    t = parse_transform(args)
    c, nrm, r0, r1 = RING
    assert close(t.points(c), ring[0:3])
    assert close(t.vectors(nrm), ring[3:6])        # xform does not normalise ring normals
    assert close(t.radii([r0, r1]), ring[6:8])     # radii by |scale|
    # the inverse undoes it
    assert close(t.inv_points(t.points(POLY)), POLY, 1e-9)
    assert abs(t.sca * t.isca - 1) < 1e-12
    nn = t.normals(nrm)
    assert abs(np.linalg.norm(nn) - 1) < 1e-12
    assert close(nn, multv3(nrm, t.fwd) / np.linalg.norm(multv3(nrm, t.fwd)), 1e-12)


def test_mirror_and_iterate_example(polyfile):
    args = "-rx 30 -s 2 -t 1 2 3 -i 3 -rz 20 -mx -t 0 1 0 -i 2 -ry 45 -s -1.5".split()
    pts, _ = real_xform(args, polyfile)
    f, n = xf(args)
    assert n == len(args) and f.sca == pytest.approx(2 * (-1) ** 3 * 1.5 ** 2)
    assert close(multp3(POLY, f.xfm)[::-1], pts)


def test_iterate_zero_drops_the_group(polyfile):
    args = "-t 1 0 0 -i 0 -rz 90 -i 1 -t 0 0 5".split()
    pts, _ = real_xform(args, polyfile)
    f, _ = xf(args)
    assert close(multp3(POLY, f.xfm), pts)
    assert close(multp3(POLY, f.xfm), POLY + [1, 0, 5])


@pytest.mark.parametrize("args", [
    ["-s", "0"], ["-t", "1", "2"], ["-t", "1", "x", "3"], ["-rq", "30"], ["-r", "30"],
    ["-rx"], ["-tx", "1", "2", "3"], ["-mxx"], ["-i", "1.5"], ["-s", "2", "-q"],
    ["-rx", "1e"], ["-t", "1", "2", "."],
])
def test_bad_arguments(args, polyfile):
    # real xform stops where xf() stops, and complains about the '-' word left
    with pytest.raises(RuntimeError):
        run(["xform", *args, str(polyfile)])
    f, b, n = fullxf(args)
    assert n < len(args)
    with pytest.raises(RadError, match="bad transform"):
        parse_transform(args, "test.rad:3", 'instance "x"')


def test_stops_at_non_option():
    f, n = xf(["-t", "1", "2", "3", "file.oct", "-s", "2"])
    assert n == 4
    with pytest.raises(RadError):
        parse_transform(["-t", "1", "2", "3", "file.oct"])


def test_forward_times_backward_is_identity():
    args = "-t 1 2 3 -rx 10 -ry 20 -rz 30 -s 3 -my -i 2 -t -1 0 2 -s .5".split()
    f, n1 = xf(args)
    b, n2 = invxf(args)
    assert n1 == n2 == len(args)
    assert np.allclose(f.xfm @ b.xfm, np.eye(4), atol=1e-12)
    assert f.sca * b.sca == pytest.approx(1.0)
    t = parse_transform(args)
    assert t.mirrored and t.sca == pytest.approx(3 * 0.5 ** 2)
    assert parse_transform(["-mx"]).mirrored
    assert np.array_equal(Transform.identity().fwd, np.eye(4))
    assert np.array_equal(parse_transform([]).fwd, np.eye(4))
