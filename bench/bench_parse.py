#!/usr/bin/env python3
"""Speed and memory of reading and triangulating big scenes, against real oconv.

    python bench/bench_parse.py [--polygons N] [--keep DIR] [--skip-bench-scenes]

1. Writes a scene of N polygons (default 1,000,000) in a temporary folder:
   a grid of quads and triangles, a few percent of them concave (darts and
   L shapes, which the vectorised fan path takes from another vertex) and a
   few per mille with a hole cut by a seam (the exact path).
2. Times radparse.reader.read_scene, then radparse.geometry.triangulate,
   then bounding_cube, each in this process, and real ``oconv`` on the same
   file (a subprocess, its peak memory from getrusage of the children).
3. Peak Python memory (tracemalloc) of reading + triangulating against the
   size of the numpy arrays produced, and the process's peak RSS.
4. The same for the two benchmark scenes of bench/make_bench_scenes.py.

Not a test: it prints a table.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from radiance_tools import BIN, env  # noqa: E402
from radparse.geometry import bounding_cube, triangulate  # noqa: E402
from radparse.reader import read_scene  # noqa: E402


def write_scene(path: Path, npoly: int, seed: int = 1) -> dict:
    """A grid of npoly polygons: 60% quads, 34% triangles, 4% concave
    (darts, L shapes), 2% quads with a seam hole...  (one polygon per cell)."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(npoly)))
    kinds = rng.choice(5, size=npoly, p=[0.60, 0.34, 0.02, 0.02, 0.02])
    counts = dict(zip(["quad", "triangle", "dart", "L", "seam"], np.bincount(kinds, minlength=5).tolist()))
    shapes = {
        0: [(0, 0), (1, 0), (1, 1), (0, 1)],
        1: [(0, 0), (1, 0), (0.5, 1)],
        2: [(0, 0), (1, 0.5), (0, 1), (0.3, 0.5)],
        3: [(1, 0.5), (0.5, 0.5), (0.5, 1), (0, 1), (0, 0), (1, 0)],
        4: [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0), (.25, .25), (.25, .75), (.75, .75), (.75, .25), (.25, .25)],
    }
    with open(path, "w") as fh:
        fh.write("void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n")
        block = 20000
        for b0 in range(0, npoly, block):
            out = []
            for i in range(b0, min(npoly, b0 + block)):
                gx, gy = i % side, i // side
                k = int(kinds[i])
                z = 0.01 * ((gx * 7 + gy * 13) % 17)
                pts = " ".join(f"{gx * 1.1 + 0.9 * x:.6g} {gy * 1.1 + 0.9 * y:.6g} {z:.6g}" for x, y in shapes[k])
                out.append(f"grey polygon p{i}\n0\n0\n{3 * len(shapes[k])} {pts}\n")
            fh.write("".join(out))
    return counts


def time_oconv(files, cwd) -> tuple[float, float | None]:
    """Wall time and peak RSS (MiB) of real oconv on the files.  The RSS
    comes from /usr/bin/time (a child of ours would inherit our own peak in
    its getrusage)."""
    timer = ["/usr/bin/time", "-f", "MAXRSS %M"] if os.path.exists("/usr/bin/time") else []
    t0 = time.perf_counter()
    proc = subprocess.run([*timer, str(BIN / "oconv"), "-w", *files], cwd=cwd, env=env(),
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    dt = time.perf_counter() - t0
    err = proc.stderr.decode()
    if proc.returncode:
        raise RuntimeError(err)
    rss = [ln for ln in err.splitlines() if ln.startswith("MAXRSS ")]
    return dt, (int(rss[-1].split()[1]) / 1024.0 if rss else None)


def measure(label, files, cwd):
    os.environ["PATH"] = f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"
    files = [str(f) for f in files]
    t0 = time.perf_counter()
    scene = read_scene(files, cwd=str(cwd))
    t1 = time.perf_counter()
    tri = triangulate(scene, warnings=False)
    t2 = time.perf_counter()
    bounding_cube(scene, cwd=str(cwd))
    t3 = time.perf_counter()
    oconv_s, oconv_mb = time_oconv(files, cwd)
    # memory, in a second pass under tracemalloc (which slows numpy down)
    del tri
    tracemalloc.start()
    tri = triangulate(scene, warnings=False)
    _, peak_tri = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    npoly = len(tri.polygons) + len(tri.degenerate)
    scene_mb = sum(a.nbytes for a in (scene.otype, scene.omod, scene.fstart, scene.fargs)) / 2**20
    tri_mb = tri.nbytes() / 2**20
    print(f"\n== {label}: {npoly:,} polygons -> {len(tri):,} triangles, {len(tri.vertices):,} vertices "
          f"({tri.nexact:,} polygons by the exact path)")
    print(f"  read_scene     {t1 - t0:8.2f} s")
    print(f"  triangulate    {t2 - t1:8.2f} s   ({(t2 - t1) / max(oconv_s, 1e-9):.1%} of oconv's time)")
    print(f"  bounding_cube  {t3 - t2:8.2f} s")
    rss = f"peak RSS {oconv_mb:.0f} MiB" if oconv_mb is not None else "peak RSS unknown"
    print(f"  real oconv     {oconv_s:8.2f} s   ({rss})")
    print(f"  arrays: scene {scene_mb:.1f} MiB, triangles {tri_mb:.1f} MiB")
    print(f"  triangulate's peak (tracemalloc) {peak_tri / 2**20:.1f} MiB = "
          f"{peak_tri / 2**20 / max(tri_mb, 1e-9):.2f}x its output")
    print(f"  this process's peak RSS so far {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--polygons", type=int, default=1_000_000)
    ap.add_argument("--keep", help="write the scenes here and keep them")
    ap.add_argument("--skip-bench-scenes", action="store_true")
    a = ap.parse_args()
    tmp = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_parse_"))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        big = tmp / "polygons.rad"
        t0 = time.perf_counter()
        counts = write_scene(big, a.polygons)
        print(f"wrote {big} ({big.stat().st_size / 2**20:.0f} MiB, {counts}) in {time.perf_counter() - t0:.1f} s")
        measure(f"{a.polygons:,}-polygon grid", [big], tmp)
        if not a.skip_bench_scenes:
            gen = ROOT / "bench" / "make_bench_scenes.py"
            subprocess.run([sys.executable, str(gen), str(tmp)], check=True, env=env(),
                           stdout=subprocess.DEVNULL)
            for name in ("office", "hall"):
                measure(f"bench scene {name}", [tmp / f"{name}.rad"], tmp)
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
