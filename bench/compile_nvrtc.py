"""The CUDA compile of a scene's render module, measured without a GPU: NVRTC for sm_90 (the H100's), as
Warp compiles it on the device for a cold start.

    python bench/compile_nvrtc.py scene.oct [--ambient] [--arch 90] [--out DIR] [--ptxas PATH]

Prints the feature set, the sizes of the generated CUDA source and PTX, and the compile time (one core).
Warp needs only NVRTC for this (its wheel carries it), not a driver or a card.  --ptxas PATH (a CUDA
toolkit's ptxas, e.g. /usr/local/bin/ptxas) also assembles the PTX with -v and prints each kernel's registers,
stack frame (local memory per thread) and spills: what wp.get_cuda_kernel_properties reports on the card
(the same numbers, checked on the H200 for the office).  A ptxas older than NVRTC is given the PTX with its
.version lowered to the one it reads, which holds as long as the code uses nothing newer.  --nvdisasm PATH
(with --ptxas; nvdisasm comes in PyPI's nvidia-cuda-nvdisasm wheel) also disassembles the cubin and counts,
per kernel, its SASS instructions, local-memory loads and stores, global loads, constant-bank reads and calls:
what the card runs, not what NVVM emitted.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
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
    ap.add_argument("--ptxas", help="a ptxas to assemble the PTX with -v: each kernel's registers, stack, spills")
    ap.add_argument("--nvdisasm", help="with --ptxas: disassemble the cubin and count each kernel's SASS")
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
    if args.ptxas:
        for f in files:
            kernel_resources(args.ptxas, Path(f), args.arch, args.nvdisasm)


def kernel_resources(ptxas: str, ptx: Path, arch: int, nvdisasm: str | None = None) -> None:
    """Prints ptxas -v's registers, stack frame and spills of each kernel (entry function) in ptx; with
    nvdisasm, the counts of its SASS (sass_counts)."""
    text = ptx.read_bytes().rstrip(b"\0").decode()
    have = re.search(r"current version is '([0-9.]+)'",
                     subprocess.run([ptxas, "-arch", f"sm_{arch}", "-o", os.devnull, "-"], input=".version 99.9\n",
                                    capture_output=True, text=True).stderr)
    if have:                                # an older ptxas: the version it reads
        text = re.sub(r"(?m)^\.version [0-9.]+", f".version {have.group(1)}", text, count=1)
    cubin = Path(tempfile.mkdtemp(prefix="sass_")) / "module.cubin"
    p = subprocess.run([ptxas, "-arch", f"sm_{arch}", "-v", "-o", str(cubin), "-"], input=text,
                       capture_output=True, text=True)
    log = p.stdout + p.stderr
    if p.returncode != 0:
        print("ptxas failed:", log[-500:])
        return
    pat = (r"Function properties for (\S+)_cuda_kernel_forward\s+(\d+) bytes stack frame, (\d+) bytes spill stores, "
           r"(\d+) bytes spill loads\s+ptxas info\s+: Used (\d+) registers")
    print(f"{'kernel':<48} {'registers':>9} {'stack B':>8} {'spill st':>8} {'spill ld':>8}")
    for name, stack, st, ld, regs in re.findall(pat, log):
        name = re.sub(r"_[0-9a-f]{8}$", "", name).split("__locals__")[-1]
        print(f"{name:<48} {regs:>9} {stack:>8} {st:>8} {ld:>8}")
    if nvdisasm:
        sass_counts(nvdisasm, cubin)


SASS_KINDS = (("local ld", "LDL"), ("local st", "STL"), ("global ld", "LDG"), ("const", "c[0x"), ("calls", "CALL"))


def sass_counts(nvdisasm: str, cubin: Path) -> None:
    """Per kernel (a .text section, with the copies ptxas makes of the functions it calls): SASS
    instructions, and of them local-memory loads and stores, global loads, constant-bank reads and calls."""
    sass = subprocess.run([nvdisasm, "-c", str(cubin)], capture_output=True, text=True, check=True).stdout
    counts, name = {}, None
    for line in sass.splitlines():
        m = re.match(r"\s*\.text\.(\S+?)_cuda_kernel_forward:", line)
        if m:
            name = re.sub(r"_[0-9a-f]{8}$", "", m.group(1)).split("__locals__")[-1]
            counts[name] = dict.fromkeys(["instructions", *(k for k, _ in SASS_KINDS)], 0)
        elif name and re.match(r"\s*/\*[0-9a-f]{4,}\*/", line):
            c = counts[name]
            c["instructions"] += 1
            for key, token in SASS_KINDS:
                c[key] += token in line
    print(f"{'kernel (SASS)':<48} {'instr':>7} " + " ".join(f"{k:>9}" for k, _ in SASS_KINDS))
    for name, c in counts.items():
        print(f"{name:<48} {c['instructions']:>7} " + " ".join(f"{c[k]:>9}" for k, _ in SASS_KINDS))


if __name__ == "__main__":
    main()
