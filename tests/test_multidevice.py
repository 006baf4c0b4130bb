"""One picture split over several devices (render.py: each level's records made on all of them and gathered
on the first, the finished cache copied to the others, the rows split among them), with Warp's CPU device standing in for each (RPICT_GPU_DEVICES=cpu,cpu,...):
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
from rpict_gpu.picture import read_picture
from test_ambient_cache import ROOM, VIEW


@pytest.mark.parametrize("extra", [["-ab", "0"], ["-ab", "1", "-aa", ".1", "-ac", "128"]])
def test_split_picture_equals_single_device(tmp_path, extra):
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    args = ["-w-", "-x", "24", "-y", "20", "-ps", "1", "-pj", "0", *VIEW, *extra]
    pictures = []
    for devices in ("cpu", "cpu,cpu,cpu"):
        out = tmp_path / f"{len(devices)}.hdr"
        env = dict(os.environ, RPICT_GPU_DEVICES=devices)
        p = subprocess.run([sys.executable, "-m", "rpict_gpu", *args, "-t", "100", "-o", str(out), "s.oct"],
                           cwd=tmp_path, env=env, capture_output=True)
        assert p.returncode == 0, p.stderr.decode()[-1500:]
        pictures.append(read_picture(out).pixels)
        made = re.search(r"records made on (\d+) devices: ([\d, ]+)", p.stderr.decode())
        if extra[1] != "0" and devices != "cpu":        # every device made a share of every level's records
            assert made and made.group(1) == "3" and all(int(n) > 0 for n in made.group(2).split(",")), \
                p.stderr.decode()[-1500:]
    assert pictures[0].max() > 0
    rargs = [a for k, a in enumerate(args) if a != "-ac" and (k == 0 or args[k - 1] != "-ac")]  # (Accelerad's)
    theirs = read_picture(run(["rpict", *rargs, "-dt", "0", "s.oct"], cwd=tmp_path)).pixels   # and real rpict
    if extra[1] == "0":
        np.testing.assert_array_equal(pictures[0], pictures[1])
        radcompare.assert_matches(pictures[1], theirs)
    else:
        radcompare.assert_matches(pictures[1], theirs, mean_tol=0.05, per_pixel=False)   # the cache's 5%
        m0, m1 = pictures[0].mean(), pictures[1].mean()
        assert abs(m1 - m0) <= 0.02 * m0, (m0, m1)
        rel = np.abs(pictures[1] - pictures[0]) / np.maximum(pictures[0], 1e-3)
        assert (rel > 0.1).mean() < 0.05


def test_device_count_on_the_cpu_warns(tmp_path):
    """-n asks for CUDA devices; with none, one line says the picture is rendered on one CPU device."""
    (tmp_path / "s.rad").write_text(ROOM)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    env = {k: v for k, v in os.environ.items() if k != "RPICT_GPU_DEVICES"}
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-g-", "-n", "4", "-x", "8", "-y", "8", *VIEW, "s.oct"],
                       cwd=tmp_path, env=env, capture_output=True)
    assert p.returncode == 0
    assert p.stderr.count(b"-n 4: no CUDA device: the picture is rendered on one CPU device") == 1
