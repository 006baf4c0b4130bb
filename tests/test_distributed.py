"""Many views over Dask workers (rpict_gpu/distributed.py), on local worker processes: each frame's picture
is the one rpict-gpu -S writes for it (pixel for pixel at -ab 0, and so real rpict's), and with -af the frames
share one ambient file, every task appending its records under the file's lock, each frame's mean within the
cache's 5% of real rpict's."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import radcompare
from radiance_tools import run
from rpict_gpu.ambient.ambfile import read_records
from rpict_gpu.picture import read_picture
from test_cli import EXAMPLES, VIEWS, rpict_gpu

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_frames_on_workers_are_the_sequence(client, tmp_path, monkeypatch):
    from rpict_gpu.distributed import render_frames
    base = ["-x", "24", "-y", "24", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", str(EXAMPLES / "room.oct")]
    monkeypatch.setattr(sys, "stdin", __import__("io").StringIO(VIEWS.decode()))
    assert render_frames(client, ["-S", "3", "-o", str(tmp_path / "w%03d.hdr"), *base], cwd=str(tmp_path)) == 0
    p = rpict_gpu(["-S", "3", "-o", str(tmp_path / "s%03d.hdr"), *base], input=VIEWS)
    assert p.returncode == 0
    run(["rpict", "-S", "3", "-o", str(tmp_path / "r%03d.hdr"), *base[:-1], "-dt", "0", base[-1]], input=VIEWS)
    for n in (3, 4, 5):
        ours = read_picture(tmp_path / f"w00{n}.hdr")
        np.testing.assert_array_equal(ours.pixels, read_picture(tmp_path / f"s00{n}.hdr").pixels)
        assert f"FRAME={n}" in (tmp_path / f"w00{n}.hdr").read_bytes().split(b"\n\n")[0].decode()
        radcompare.assert_matches(ours.pixels, read_picture(tmp_path / f"r00{n}.hdr").pixels)


def test_blurred_frames_on_workers_are_the_sequence(client, tmp_path, monkeypatch):
    """-pm: each task blurs toward the frame before it (its command-line view), as the sequence does."""
    from rpict_gpu.distributed import render_frames
    base = ["-x", "16", "-y", "16", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", "-pm", "1",
            str(EXAMPLES / "room.oct")]
    monkeypatch.setattr(sys, "stdin", __import__("io").StringIO(VIEWS.decode()))
    assert render_frames(client, ["-S", "2", "-o", str(tmp_path / "w%d.hdr"), *base], cwd=str(tmp_path)) == 0
    assert rpict_gpu(["-S", "2", "-o", str(tmp_path / "s%d.hdr"), *base], input=VIEWS).returncode == 0
    for n in (2, 3, 4):
        np.testing.assert_array_equal(read_picture(tmp_path / f"w{n}.hdr").pixels,
                                      read_picture(tmp_path / f"s{n}.hdr").pixels)


def test_frames_share_one_ambient_file(client, tmp_path, monkeypatch):
    from rpict_gpu.distributed import render_frames
    amb = tmp_path / "shared.amb"
    base = ["-x", "16", "-y", "16", "-ab", "1", "-aa", ".15", "-ad", "128", "-as", "32", "-af", str(amb),
            str(EXAMPLES / "room.oct")]
    monkeypatch.setattr(sys, "stdin", __import__("io").StringIO(VIEWS.decode()))
    assert render_frames(client, ["-S", "1", "-o", str(tmp_path / "f%d.hdr"), *base], cwd=str(tmp_path)) == 0
    recs = read_records(str(amb))                       # every task's records, whole (the lock)
    listed = run(["lookamb", "-d", str(amb)]).decode().splitlines()
    assert len(recs["val"]) > 0 and len([ln for ln in listed if len(ln.split()) == 21]) == len(recs["val"])
    run(["rpict", "-S", "1", "-o", str(tmp_path / "r%d.hdr"), *base[:-3], base[-1]], input=VIEWS)   # no -af
    for n in (1, 2, 3):                                 # each frame within the cache's 5% of real rpict's
        radcompare.assert_matches(read_picture(tmp_path / f"f{n}.hdr").pixels,
                                  read_picture(tmp_path / f"r{n}.hdr").pixels, mean_tol=0.05, per_pixel=False)


def test_needs_frames_and_files():
    from rpict_gpu.distributed import frame_tasks
    with pytest.raises(ValueError, match="-S and -o"):
        frame_tasks(["-x", "8", str(EXAMPLES / "room.oct")])
