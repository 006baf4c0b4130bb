"""Registers and local memory of the CUDA kernels a scene compiles, and a register-cap experiment.

    python bench/kernel_props.py OUT [--scene office|hall] [--size 512x384] [--args "-ab 5 -ac 256"]
                                     [--maxreg 0,64,128]

On the device machine (after source .device/bin/setup.sh).  For each value of --maxreg (0: Warp's default,
no cap) a fresh process renders the scene twice with rpict-gpu's command line, in process: the first run
compiles the kernels (each cap is a different module, so each variant compiles cold), the second is timed warm.
Then it lists every compiled kernel's register count and local memory per thread (its stack frame: spills,
stack arrays, and copies of structures passed to out-of-line functions), from wp.get_cuda_kernel_properties.  A cap N decorates the render kernel and the hemisphere
sample kernel with cuda_max_registers=N (CUDA's __maxnreg__), by wrapping wp.kernel before rpict_gpu builds
them: nothing in rpict_gpu changes.  Stage times come from -t.  OUT/kernel_props.json has everything; a short
table is printed last.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
CAPPED = ("render_kernel", "sample_kernel")         # the two kernels that trace paths


def one_variant(scene_dir: Path, scene: str, size: str, args: list[str], maxreg: int) -> dict:
    """In this process: cap the path kernels' registers, render twice, report kernel properties."""
    import warp as wp
    from sweep import stages
    if maxreg > 0:
        plain = wp.kernel

        def capped(f=None, **kw):
            if f is not None and not kw:
                return capped(**kw)(f)

            def deco(fn):
                if fn.__name__ in CAPPED:
                    kw.setdefault("cuda_max_registers", maxreg)
                return plain(fn, **kw)
            return deco if f is None else deco(f)
        wp.kernel = capped
    from rpict_gpu import cli
    from rpict_gpu import render
    from rpict_gpu.ambient import hemisphere
    W, H = size.split("x")
    argv = ["-vf", f"{scene}.vf", "-x", W, "-y", H, *args, "-t", "1000", "-o", "out.hdr", f"{scene}.oct"]
    os.chdir(scene_dir)
    runs = []
    for label in ("first (compiles)", "warm"):
        Path("out.hdr").unlink(missing_ok=True)             # (-o does not overwrite, as rpict's)
        err = io.StringIO()
        t = time.perf_counter()
        with contextlib.redirect_stderr(err):
            rc = cli.run(argv)
        wall = time.perf_counter() - t
        text = err.getvalue()
        st = stages(text)
        runs.append({"run": label, "rc": rc, "wall_s": wall, "stages_s": st["stages_s"], "rays": st["rays"],
                     "stderr": text[-3000:]})
    props = {}
    seen = set()
    for group in (*render._kernels.values(), *hemisphere._kernels.values()):
        for k in group if isinstance(group, (list, tuple)) else [group]:
            if id(k) in seen:
                continue
            seen.add(id(k))
            try:
                props[k.key] = wp.get_cuda_kernel_properties(k, "cuda:0")
            except Exception as e:              # noqa: BLE001 - a kernel the scene never launched
                props[k.key] = {"error": str(e)[:200]}
    return {"maxreg": maxreg, "runs": runs, "kernels": props}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?")
    ap.add_argument("--scene", default="office", choices=["office", "hall"])
    ap.add_argument("--size", default="512x384")
    ap.add_argument("--args", default="-ab 5 -ac 256 -aa 0.1 -ad 3000 -as 128 -lw 0.002 -ps 1 -pj 0 -dj 0")
    ap.add_argument("--maxreg", default="0,128,64")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)        # (internal: run one variant)
    ap.add_argument("--dir", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one is not None:
        r = one_variant(Path(a.dir), a.scene, a.size, a.args.split(), a.one)
        print("RESULT " + json.dumps(r), flush=True)
        return
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    from bench_direct import radiance_env
    from sweep import build
    env = radiance_env()
    work = build(a.scene, Path(tempfile.mkdtemp(prefix="kprops_")), env).parent
    commit = os.environ.get("BENCH_COMMIT", "")
    results = {"commit": commit, "scene": a.scene, "size": a.size, "args": a.args, "variants": []}
    for n in map(int, a.maxreg.split(",")):
        cache = work / f"warpcache{n}"                  # each variant compiles cold, into its own cache
        penv = dict(env, WARP_CACHE_PATH=str(cache), PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")
        p = subprocess.run([sys.executable, __file__, "--one", str(n), "--dir", str(work), "--scene", a.scene,
                            "--size", a.size, "--args", a.args], env=penv, capture_output=True, text=True)
        line = next((ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")), None)
        v = json.loads(line[7:]) if line else {"maxreg": n, "error": (p.stderr or p.stdout)[-2000:]}
        results["variants"].append(v)
        (out / "kernel_props.json").write_text(json.dumps(results, indent=1))
        print(f"VARIANT maxreg={n} rc={p.returncode}", flush=True)
    import warp as wp
    wp.config.quiet = True
    wp.init()
    card = wp.get_cuda_device().name if wp.is_cuda_available() else "cpu"
    print(f"\ncard: {card}   commit: {commit}   scene: {a.scene} {a.size}   {a.args}")
    print(f"{'cap':>4} {'first s':>8} {'kernels s':>9} {'warm s':>7} {'render s':>8} {'G rays/s':>8}   "
          "registers / local bytes of the path kernels")
    for v in results["variants"]:
        if "error" in v:
            print(f"{v['maxreg']:>4} failed: {v['error'][-300:]}")
            continue
        first, warm = v["runs"]
        rs = warm["stages_s"].get("render", float("nan"))
        ks = {k: p for k, p in v["kernels"].items() if any(c in k for c in CAPPED) and "error" not in p}
        desc = ", ".join(f"{k.split('__')[-1]}: {p['register_count']}/{p['local_memory_size']}" for k, p in ks.items())
        print(f"{v['maxreg']:>4} {first['wall_s']:8.2f} {first['stages_s'].get('kernels', float('nan')):9.2f} "
              f"{warm['wall_s']:7.2f} {rs:8.2f} {warm['rays'] / rs / 1e9 if rs > 0 else float('nan'):8.3f}   {desc}")


if __name__ == "__main__":
    main()
