"""The CUDA compile of a scene's render module, measured without a GPU: NVRTC for sm_90 (the H100's), as
Warp compiles it on the device for a cold start.

    python bench/compile_nvrtc.py scene.oct [--ambient] [--arch 90] [--out DIR]

Prints the feature set, the sizes of the generated CUDA source and PTX, and the compile time (one core).
Warp needs only NVRTC for this (its wheel carries it), not a driver or a card.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main():
    import warp as wp
    ap = argparse.ArgumentParser()
    ap.add_argument("octree")
    ap.add_argument("--ambient", action="store_true", help="with the ambient and cache kernels (-ab > 0 -aa > 0)")
    ap.add_argument("--arch", type=int, default=90)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    wp.config.quiet = True
    wp.init()
    from radparse.octree import read_octree
    from rpict_gpu.compile import compile_scene
    from rpict_gpu.render import make_kernel
    oc = read_octree(args.octree, load_tree=False)
    comp = compile_scene(oc.scene, "cpu", float(oc.cusize))
    feats = set(comp.features) | ({"ambient", "ambcache"} if args.ambient else set())
    print("features:", " ".join(sorted(f for f in feats if not f.startswith("pattern_module"))))
    module = make_kernel(frozenset(feats))[0].module
    out = args.out or tempfile.mkdtemp(prefix="nvrtc_")
    t = time.perf_counter()
    files = wp.compile_aot_module(module, arch=args.arch, module_dir=out, use_ptx=True)
    dt = time.perf_counter() - t
    cu = [f for f in Path(out).iterdir() if f.suffix == ".cu"]
    print(f"CUDA source {sum(os.path.getsize(f) for f in cu) / 1e3:.0f} kB, PTX "
          f"{sum(os.path.getsize(f) for f in files) / 1e3:.0f} kB, NVRTC sm_{args.arch} compile {dt:.1f} s")


if __name__ == "__main__":
    main()
