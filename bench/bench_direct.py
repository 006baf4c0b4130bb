"""-ab 0 benchmark on the GPU machine: rpict-gpu against real rpict, same host, same run.

    python bench/bench_direct.py OUT [--size 1024x768] [--scenes office,hall] [--quick]

For each benchmark scene (bench/make_bench_scenes.py, oconv'd by real oconv):
  - real rpict, single core, rpict's defaults with -ab 0, and with -ps 1 -pj 0 (every pixel, as rpict-gpu);
  - rpict-gpu cold (empty Warp kernel cache) and warm, as a user runs it (the command line);
  - stage times in-process: octree read, scene compilation (triangulation, BVH), kernel compile, render, write;
  - rays per second against Warp's own mesh_query_ray ceiling, measured in this run on the same mesh
    (coherent primary rays, and incoherent 4-bounce rays);
  - the difference from rpict -ps 1 -pj 0 -dt 0: mean radiance and Radiance's radcompare metric.
Then compile and render time of a plastic-only scene against a scene with every feature.
Full results go to OUT/results.json; a short table is printed last.
"""

from __future__ import annotations

import argparse
import json
import re
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))


def tree_commit() -> str:
    """The commit these results are of: BENCH_COMMIT, else git's HEAD, with "+changes" where the tracked
    files differ from it.  (The device machine's copy of the tree carries a stale .git, so there HEAD names an
    older commit: set BENCH_COMMIT to the one sent, from this machine, never from git there.)"""
    if os.environ.get("BENCH_COMMIT"):
        return os.environ["BENCH_COMMIT"]
    git = ["git", "-C", str(ROOT)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    changed = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                             text=True).stdout.strip()
    return (head or "unknown") + ("+changes" if changed else "")


def radiance_env():
    import pyradiance
    pkg = Path(pyradiance.__file__).resolve().parent
    env = dict(os.environ)
    env["PATH"] = f"{pkg / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["RAYPATH"] = f".{os.pathsep}{pkg / 'lib'}"
    os.environ.update(PATH=env["PATH"], RAYPATH=env["RAYPATH"])
    return env


def timed(cmd, env, cwd, stdout=None):
    t = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, stdout=stdout or subprocess.PIPE, stderr=subprocess.PIPE)
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed: {proc.stderr.decode(errors='replace')[-2000:]}")
    return dt, proc


def start_timed(cmd, env, cwd, outpath, timeout=None):
    """Start cmd in a thread of its own, stdout to outpath; .result() waits and gives its wall time
    (nan where it ran past ``timeout`` seconds and was stopped)."""
    from concurrent.futures import ThreadPoolExecutor

    def job():
        with open(outpath, "wb") as f:
            t = time.perf_counter()
            try:
                proc = subprocess.run(cmd, env=env, cwd=cwd, stdout=f, stderr=subprocess.PIPE, timeout=timeout)
            except subprocess.TimeoutExpired:
                return float("nan")
            if proc.returncode != 0:
                raise RuntimeError(f"{cmd} failed: {proc.stderr.decode(errors='replace')[-2000:]}")
            return time.perf_counter() - t
    pool = ThreadPoolExecutor(max_workers=1)
    fut = pool.submit(job)
    pool.shutdown(wait=False)
    return fut


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--scenes", default="office,hall")
    ap.add_argument("--quick", action="store_true", help="skip rpict's every-pixel run")
    ap.add_argument("--skip-features", action="store_true", help="skip the plastic-only/every-feature part")
    ap.add_argument("--module-options", default="",
                    help="Warp module options for the render kernels, as JSON (RPICT_GPU_MODULE_OPTIONS), "
                         "e.g. '{\"max_unroll\": 1, \"optimization_level\": 2}' for cold-compile experiments")
    ap.add_argument("--rpict-timeout", type=float, default=240.0,
                    help="stop a real rpict run after this many seconds (its time is then reported as nan)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    W, H = map(int, args.size.split("x"))
    env = radiance_env()
    if args.module_options:
        env["RPICT_GPU_MODULE_OPTIONS"] = args.module_options
        os.environ["RPICT_GPU_MODULE_OPTIONS"] = args.module_options
    work = Path(tempfile.mkdtemp(prefix="bench_direct_"))
    t = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "bench" / "make_bench_scenes.py"), str(work)], check=True,
                   stdout=subprocess.DEVNULL)
    make_s = time.perf_counter() - t

    import warp as wp
    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    device = wp.get_cuda_device() if wp.is_cuda_available() else wp.get_device("cpu")
    card = device.name if device.is_cuda else "cpu"
    commit = tree_commit()
    results = {"card": card, "commit": commit, "size": [W, H], "scenes": {}, "make_scenes_s": make_s}
    from bench_ceiling import measure_ceiling

    import radcompare
    from radparse.octree import read_octree
    from radparse.view import View, normaspect, viewaspect, viewfile
    from rpict_gpu.camera import view_to_gpu
    from rpict_gpu.compile import compile_scene
    from rpict_gpu.picture import read_picture, write_picture
    from rpict_gpu.render import OptsGPU, make_kernel, render

    # real rpict runs single-core; the host has many cores, so every rpict run of every scene starts at once,
    # in its own process, while the GPU part runs (each on a core of its own: its wall time is its own time)
    names = args.scenes.split(",")
    oconv_s, rpict_jobs = {}, {}
    for name in names:
        dt, proc = timed(["oconv", f"{name}.rad"], env, work)
        (work / f"{name}.oct").write_bytes(proc.stdout)
        oconv_s[name] = dt
        base = ["-vf", f"{name}.vf", "-x", str(W), "-y", str(H), "-ab", "0"]
        runs = {"rpict_default_s": ([], f"{name}_rpict_default.hdr")}
        if not args.quick:
            runs["rpict_every_pixel_s"] = (["-ps", "1", "-pj", "0", "-dt", "0"], f"{name}_rpict_every.hdr")
        for key, (extra, outname) in runs.items():
            rpict_jobs[name, key] = start_timed(["rpict", *base, *extra, f"{name}.oct"], env, work, work / outname,
                                                timeout=args.rpict_timeout)

    for name in names:
        r = {"oconv_s": oconv_s[name]}
        vf = f"{name}.vf"
        base = ["-vf", vf, "-x", str(W), "-y", str(H), "-ab", "0"]
        # rpict-gpu as a user runs it: cold (empty kernel cache), then warm
        cache = work / "warpcache"
        shutil.rmtree(cache, ignore_errors=True)
        genv = dict(env, WARP_CACHE_PATH=str(cache), PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")
        cli = [sys.executable, "-m", "rpict_gpu", *base, "-ps", "1", "-pj", "0", "-w-"]
        for label in ("cold", "warm"):
            p = work / f"gpu_{label}.hdr"
            p.unlink(missing_ok=True)
            r[f"gpu_{label}_s"], _ = timed([*cli, "-o", str(p), f"{name}.oct"], genv, work)
        # stage times, in-process (kernel cache warm by now)
        cwd = os.getcwd()
        os.chdir(work)
        try:
            t0 = time.perf_counter()
            oc = read_octree(f"{name}.oct", load_tree=False)
            t1 = time.perf_counter()
            compiled = compile_scene(oc.scene, device, float(oc.cusize))
            wp.synchronize()
            t2 = time.perf_counter()
            kernel = make_kernel(compiled.features)[0]
            wp.load_module(kernel.module, device=device)
            t3 = time.perf_counter()
            view = View()
            viewfile(vf, view)
            _, xr, yr = normaspect(viewaspect(view), 1.0, W, H)
            g = OptsGPU()
            g.ds, g.dj, g.dv, g.bv, g.st, g.ss, g.lr, g.lw = .25, 0., 1, 1, .15, 1., 7, 1e-4
            g.av = wp.vec3(0.0, 0.0, 0.0)
            g.pj, g.seed, g.irrad, g.pd = 0.0, 0, 0, 0.0
            vg = view_to_gpu(view, compiled.origin)
            render(compiled, vg, g, xr, yr, device)            # warm-up launch
            res = render(compiled, vg, g, xr, yr, device)
            t4 = time.perf_counter()
            import io
            buf = io.BytesIO()
            write_picture(buf, res.pixels, ["#?RADIANCE"])
            t5 = time.perf_counter()
            r["stages_s"] = {"read_octree": t1 - t0, "compile_scene_bvh": t2 - t1, "kernel_load": t3 - t2,
                             "render": res.seconds, "write": t5 - t4}
            r["triangles"] = compiled.ntriangles
            r["features"] = sorted(compiled.features)
            r["unsupported"] = sorted(compiled.unsupported)
            r["resolution"] = [xr, yr]
            r["rays"] = res.rays
            r["rays_per_s"] = res.rays / res.seconds
            r["ceiling"] = measure_ceiling(compiled, vg, xr, yr, device)
        finally:
            os.chdir(cwd)
        shutil.copy(work / "gpu_warm.hdr", work / f"{name}_gpu_warm.hdr")
        print(f"GPU {name} card={card} gpu_cold={r['gpu_cold_s']:.2f}s gpu_warm={r['gpu_warm_s']:.2f}s "
              f"render={r['stages_s']['render']:.4f}s rays_per_s={r['rays_per_s']:.3g}", flush=True)
        results["scenes"][name] = r

    # compile only what the scene needs: plastic-only against every feature
    from features_scenes import feature_scenes
    results["features"] = {}
    for label, text in ({} if args.skip_features else feature_scenes()).items():
        d = work / f"feat_{label}"
        d.mkdir()
        (d / "s.rad").write_text(text)
        (d / "s.oct").write_bytes(subprocess.run(["oconv", "s.rad"], cwd=d, env=env, capture_output=True,
                                                 check=True).stdout)
        cache = d / "cache"
        genv = dict(env, WARP_CACHE_PATH=str(cache), PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")
        cmd = [sys.executable, "-m", "rpict_gpu", "-vp", "3", ".3", "1.6", "-vd", "0", "1", "-.1",
               "-vh", "80", "-vv", "60", "-x", str(W), "-y", str(W), "-w-", "-t", "1000"]
        cold, p1 = timed([*cmd, "-o", str(d / "a.hdr"), "s.oct"], genv, d)
        warm, p2 = timed([*cmd, "-o", str(d / "b.hdr"), "s.oct"], genv, d)

        def stages(proc):
            line = [ln for ln in proc.stderr.decode().splitlines() if "kernels" in ln][-1]
            return {k: float(v) for k, v in re.findall(r"(read|scene|kernels|render|write) ([0-9.]+) s", line)}
        results["features"][label] = {"cold_s": cold, "warm_s": warm, "cold_stages": stages(p1),
                                      "warm_stages": stages(p2)}
    for (name, key), job in rpict_jobs.items():
        results["scenes"][name][key] = job.result()
    for name in names:
        r = results["scenes"][name]
        if not args.quick and np.isfinite(r.get("rpict_every_pixel_s", float("nan"))):
            ours = read_picture(work / f"{name}_gpu_warm.hdr").pixels
            theirs = read_picture(work / f"{name}_rpict_every.hdr").pixels
            m1, m2 = radcompare.mean_radiance(ours), radcompare.mean_radiance(theirs)
            ok, msg = radcompare.check(ours, theirs)
            r["mean_ratio_to_rpict"] = (m1 / np.maximum(m2, 1e-12)).tolist()
            r["radcompare"] = msg
            r["radcompare_pass"] = ok
            shutil.copy(work / f"{name}_gpu_warm.hdr", out / f"{name}_gpu.hdr")
            shutil.copy(work / f"{name}_rpict_every.hdr", out / f"{name}_rpict.hdr")
        (out / f"{name}.json").write_text(json.dumps(r, indent=1))
        st = r["stages_s"]
        print(f"SUMMARY {name} card={card} tris={r['triangles']} res={r['resolution']} "
              f"rpict_ps4={r['rpict_default_s']:.2f}s rpict_ps1={r.get('rpict_every_pixel_s', float('nan')):.2f}s "
              f"gpu_cold={r['gpu_cold_s']:.2f}s gpu_warm={r['gpu_warm_s']:.2f}s read={st['read_octree']:.2f} "
              f"scene={st['compile_scene_bvh']:.2f} kernel={st['kernel_load']:.2f} render={st['render']:.4f} "
              f"rays={r['rays']} rays_per_s={r['rays_per_s']:.3g} ceil_coh={r['ceiling']['coherent_rays_per_s']:.3g} "
              f"ceil_inc={r['ceiling']['incoherent_rays_per_s']:.3g} mean_ratio={r.get('mean_ratio_to_rpict')}",
              flush=True)

    (out / "results.json").write_text(json.dumps(results, indent=1))

    print(f"\ncard: {card}   commit: {commit}   size: {W}x{H}")
    print(f"{'scene':8} {'tris':>7} {'rpict -ps4':>10} {'rpict -ps1':>10} {'gpu cold':>9} {'gpu warm':>9} "
          f"{'render':>8} {'speedup':>8} {'Mrays/s':>8} {'ceil coh':>9} {'ceil inc':>9} {'mean ratio':>10}")
    for name, r in results["scenes"].items():
        ps1 = r.get("rpict_every_pixel_s", float("nan"))
        c = r["ceiling"]
        mr = r.get("mean_ratio_to_rpict", [float("nan")])
        print(f"{name:8} {r['triangles']:7d} {r['rpict_default_s']:10.2f} {ps1:10.2f} {r['gpu_cold_s']:9.2f} "
              f"{r['gpu_warm_s']:9.2f} {r['stages_s']['render']:8.3f} {ps1 / r['gpu_warm_s']:8.1f} "
              f"{r['rays_per_s'] / 1e6:8.1f} {c['coherent_rays_per_s'] / 1e6:9.1f} "
              f"{c['incoherent_rays_per_s'] / 1e6:9.1f} {np.mean(mr):10.4f}")
    print(f"{'features':16} {'cold s':>8} {'warm s':>8} {'kernel compile s':>17} {'render s':>9}")
    for label, f in results["features"].items():
        print(f"{label:16} {f['cold_s']:8.2f} {f['warm_s']:8.2f} {f['cold_stages']['kernels']:17.2f} "
              f"{f['warm_stages']['render']:9.3f}")


if __name__ == "__main__":
    main()
