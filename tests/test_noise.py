"""noise3, noise3x/y/z and fnoise3 (rpict_gpu/patterns/noise.py) against real Radiance.

These are rt-only functions (rcalc has none), so the reference is rtrace:
each test point p gets its own tiny square polygon in the plane z = pz,
centred on (px, py), made of a glow whose colorfunc is three of the noise
functions of (Px, Py, Pz), and a ray straight down onto it from just
above.  Every coordinate involved is a float32 number or a sum with a power
of two that double holds exactly, so Radiance's hit point is p exactly
(the square's normal is exactly +z, the ray's distance 1/64 exactly) and
both programs evaluate the functions at the same point.

rtrace prints 7 significant digits (%e) of a float colour, and our result is
float32 of a double computation: they agree to 1e-6 of the value.  fnoise3
is piecewise constant on cells of 1/2000, so an inexact hit point would show
at once near cell edges; the points include integers (negative ones take
perlin_noise's (int)x-1 path), values an ulp or so off integers and off
multiples of 1/2000, and a few large coordinates (the table's & 0xff wrap).
"""

from __future__ import annotations

import numpy as np

from rpict_gpu.patterns.evaluate import evaluate
from radiance_tools import run

HALF = 2.0 ** -10           # the squares' half side
RISE = 2.0 ** -6            # the rays' height above their square
CHANNELS = (("noise3x", "noise3y", "noise3z"), ("noise3", "fnoise3", "Pz"))


def points(n=300, seed=7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-20, 20, (n, 3)).astype(np.float32)
    x[:8] = rng.uniform(-1000, 1000, (8, 3)).astype(np.float32)
    x[8:12] = rng.uniform(-1e5, 1e5, (4, 3)).astype(np.float32)   # far cells (the table wraps)
    special = rng.random((n, 3)) < 0.3               # some coordinates at or near integers and k/2000
    k = rng.integers(-20, 21, (n, 3)).astype(np.float32)
    near = np.where(rng.random((n, 3)) < 0.5, k, k + rng.integers(-40, 41, (n, 3)).astype(np.float32) / 2000)
    ulps = rng.integers(-2, 3, (n, 3))
    near = near.astype(np.float32)
    ulps[near == 0] = 0                              # (0 less an ulp is denormal: z + RISE is inexact)
    for _ in range(2):
        near = np.where(ulps > 0, np.nextafter(near, np.float32(np.inf)), near)
        near = np.where(ulps < 0, np.nextafter(near, np.float32(-np.inf)), near)
        ulps = ulps - np.sign(ulps)
    x = np.where(special, near, x).astype(np.float32)
    x[-1] = (-2, -3, 1)                                       # a lattice point, all negative cells
    x[-2] = (0, 0, 0)
    # no ray may meet another point's square before its own
    keep = []
    for i, p in enumerate(x.astype(np.float64)):
        q = x[keep].astype(np.float64)
        clash = (np.abs(q[:, 0] - p[0]) <= 2 * HALF) & (np.abs(q[:, 1] - p[1]) <= 2 * HALF) \
            & (np.abs(q[:, 2] - p[2]) <= 2 * RISE)
        if not clash.any() and (p[2] + RISE) - RISE == p[2]:   # (the ray's start, exact in double)
            keep.append(i)
    return x[keep]


def rtrace_values(x: np.ndarray, tmp_path) -> np.ndarray:
    """The six channels of CHANNELS at each point, from rtrace (one octree per three functions)."""
    rays = "".join(f"{float(p[0])!r} {float(p[1])!r} {float(p[2]) + RISE!r} 0 0 -1\n"
                   for p in x.astype(np.float64).tolist()).encode()
    cols = []
    for k, funcs in enumerate(CHANNELS):
        exprs = " ".join(f if f == "Pz" else f"{f}(Px,Py,Pz)" for f in funcs)
        lines = [f"void colorfunc pat 4 {exprs} . 0 0", "pat glow g 0 0 4 1 1 1 0"]
        for i, p in enumerate(x.astype(np.float64).tolist()):
            corners = [(p[0] - HALF, p[1] - HALF), (p[0] + HALF, p[1] - HALF),
                       (p[0] + HALF, p[1] + HALF), (p[0] - HALF, p[1] + HALF)]   # counterclockwise: normal +z
            lines.append(f"g polygon q{i} 0 0 12 " + " ".join(f"{a!r} {b!r} {p[2]!r}" for a, b in corners))
        scene = tmp_path / f"noise{k}.rad"
        scene.write_text("\n".join(lines) + "\n")
        octree = tmp_path / f"noise{k}.oct"
        octree.write_bytes(run(["oconv", scene]))     # not -f: a frozen octree rounds the coordinates
        out = run(["rtrace", "-h", "-ov", "-ab", "0", "-dj", "0", octree], input=rays)
        cols.append(np.array([[float(v) for v in line.split()] for line in out.decode().splitlines()]))
    return np.hstack(cols)


def test_noise_functions_match_rtrace(tmp_path):
    x = points()
    assert len(x) > 250
    ref = rtrace_values(x, tmp_path)
    assert ref.shape == (len(x), 6)
    assert np.allclose(ref[:, 5], x[:, 2], rtol=1e-6, atol=0)       # every ray met its own square
    names = [f for funcs in CHANNELS for f in funcs if f != "Pz"]
    ours = evaluate([f"{f}($1,$2,$3)" for f in names], x).astype(np.float64)
    ref = ref[:, [0, 1, 2, 3, 4]]
    for k, name in enumerate(names):
        a, r = ours[:, k], ref[:, k]
        assert np.ptp(r) > 0.5 and np.count_nonzero(r) > 0.9 * len(r), name   # the comparison can fail
        bad = np.abs(a - r) > 1e-6 * np.abs(r) + 1e-10
        assert not bad.any(), (name, x[bad][:5], a[bad][:5], r[bad][:5])
    # the functions differ from each other (a mixed-up column would not pass)
    for k in range(len(names)):
        for m in range(k):
            assert np.abs(ours[:, k] - ours[:, m]).max() > 0.1
