"""One picture split over several devices (render.py: each level's records made on all of them and gathered
on the first, the finished cache copied to the others, the rows split among them), with Warp's CPU device standing
in for each (RPICT_GPU_DEVICES=cpu,cpu,...), or over forked processes on the CPU (-n N, rpict_gpu.forked):
at -ab 0 the picture is the single device's pixel for pixel (every pixel's random numbers are its own); with the
cache, the final gather's infill hemispheres draw theirs by their place in a band's queue, so the split picture
is the same in distribution: its mean within 2%, nearly every pixel within 10%."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

import radcompare

from radiance_tools import run
from rpict_gpu.forked import run_forked
from rpict_gpu.picture import read_picture
from test_ambient_cache import ROOM, VIEW


@pytest.mark.parametrize("extra", [["-ab", "0"], ["-ab", "2", "-aa", ".1", "-ac", "128", "-ad", "256", "-as", "64"]])
def test_split_picture_equals_single_device(tmp_path, extra):
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-w-", "-x", "24", "-y", "20", "-ps", "1", "-pj", "0", *VIEW, *extra]
    pictures = []
    # one device; three (Warp's CPU standing in for each); -n 2 on the CPU: two forked processes
    for devices, more, made_re in (("cpu", [], None), ("cpu,cpu,cpu", [], r"made on (\d+) devices: ([\d, ]+)"),
                                   ("", ["-n", "2"], r"made by (\d+) processes: ([\d, ]+)")):
        out = tmp_path / f"{len(pictures)}.hdr"
        env = dict(os.environ, RPICT_GPU_DEVICES=devices)
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", *args, *more, "-t", "100", "-o", str(out), "s.oct"],
                           cwd=tmp_path, env=env, capture_output=True)
        assert p.returncode == 0 and b"rpict-gpu: warning" not in p.stderr, p.stderr.decode()[-1500:]
        pictures.append(read_picture(out).pixels)
        made = re.search(made_re or "^$", p.stderr.decode())
        if extra[1] != "0" and made_re:             # every device or process made a share of every level's records
            assert made and int(made.group(1)) == len(made.group(2).split(",")) > 1, p.stderr.decode()[-1500:]
            assert all(int(n) > 0 for n in made.group(2).split(","))
    assert pictures[0].max() > 0
    rargs = [a for k, a in enumerate(args) if a != "-ac" and (k == 0 or args[k - 1] != "-ac")]  # (Accelerad's)
    theirs = read_picture(run(["rpict", *rargs, "-dt", "0", "s.oct"], cwd=tmp_path)).pixels   # and real rpict
    for split in pictures[1:]:
        if extra[1] == "0":
            np.testing.assert_array_equal(pictures[0], split)
            radcompare.assert_matches(split, theirs)
        else:
            radcompare.assert_matches(split, theirs, mean_tol=0.05, per_pixel=False)   # the cache's 5%
            m0, m1 = pictures[0].mean(), split.mean()
            assert abs(m1 - m0) <= 0.02 * m0, (m0, m1)
            rel = np.abs(split - pictures[0]) / np.maximum(pictures[0], 1e-3)
            assert (rel > 0.1).mean() < 0.05


def test_forked_tasks_return_in_order_and_raise_their_errors():
    """rpict_gpu.forked: each task after the first in a child of its own, at once; results in order, what a
    child computed in its copy of the memory coming back, a child's exception raised here with its traceback."""
    state = np.zeros(3)

    def task(k):
        def f():
            state[k] = k + 1                # (in the child's copy only, for k > 0)
            return k, state.copy(), os.getpid()
        return f
    out = run_forked([task(k) for k in range(3)])
    assert [o[0] for o in out] == [0, 1, 2]
    assert out[2][1].tolist() == [0, 0, 3] and state.tolist() == [1, 0, 0]     # (forked before the first ran)
    assert len({o[2] for o in out}) == 3 and out[0][2] == os.getpid()

    def fails():
        raise ValueError("no such pixel")
    with pytest.raises(RuntimeError, match="no such pixel"):
        run_forked([task(0), fails])
