"""Ambient bounces on the GPU machine: error against run time on the office benchmark scene.

    python bench/bench_ambient.py OUT [--size 256x170] [--acs 1024,4096,16384] [--rpict-size 16x11]
                                      [--ref-size 64x43]

The office's sky is gensky's skyfunc pattern, which rpict-gpu does not yet apply (the calc-language issue), so
this bench renders a variant, office_nosky, whose sky and ground glows are plain (their modifier void instead of
skyfunc): a scene both programs render alike.  Its reference is computed here by real Radiance 6.0a on all the
host's cores (vwrays | rtrace -n, every rpict option set explicitly) at --ref-size with the paper's rpict settings
(-ab 5 -ad 3000 -aa 0.05 -lw 0.002); real rpict runs them single-core at --rpict-size, its time scaled per pixel
to --size (said so in the table).  rpict-gpu runs -ab 5 -ad 3000 -lw 0.002 -aa 0.1 with -ac clusters per level,
cold (empty kernel cache) once and warm for each -ac, and brute force (-aa 0) once.  Error: mean radiance ratio
and per-pixel relative RMS against the reference, rpict-gpu's picture filtered down to the reference's size.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PAPER = ["-ab", "5", "-ad", "3000", "-lw", "0.002", "-as", "128", "-ar", "64", "-dj", "0", "-ps", "1", "-pj", "0"]


def main():
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_direct import radiance_env, start_timed, timed
    from rpict_gpu.picture import read_picture

    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--size", default="256x170")
    ap.add_argument("--acs", default="1024,4096,16384")
    ap.add_argument("--rpict-size", default="16x11")
    ap.add_argument("--ref-size", default="64x43")
    ap.add_argument("--bruteforce", action="store_true", help="also run -aa 0 (slow at -ad 3000)")
    ap.add_argument("--ref-file", default=str(ROOT.parent / "shared" / "refs" / "office-256-ab5.hdr"),
                    help="the shared reference (../shared does not travel to the GPU machine: copy it)")
    ap.add_argument("--rpict-timeout", type=float, default=400.0)
    ap.add_argument("--shared-ref", action="store_true",
                    help="no real Radiance runs: compare the real office (sky pattern and all) with "
                         "../shared/refs/office-256-ab5.hdr, whose header gives Radiance's time")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    W, H = map(int, args.size.split("x"))
    env = radiance_env()
    work = Path(tempfile.mkdtemp(prefix="bench_amb_"))
    subprocess.run([sys.executable, str(ROOT / "bench" / "make_bench_scenes.py"), str(work)], check=True,
                   stdout=subprocess.DEVNULL)
    shared = Path(args.ref_file)
    if args.shared_ref and not shared.exists():
        sys.exit(f"no reference picture {shared}")
    text = (work / "office.rad").read_text()
    assert "skyfunc glow sky_glow" in text and "skyfunc glow ground_glow" in text
    text = text.replace("skyfunc glow sky_glow", "void glow sky_glow").replace("skyfunc glow ground_glow",
                                                                               "void glow ground_glow")
    (work / "office_nosky.rad").write_text(text)
    _, proc = timed(["oconv", "office.rad" if args.shared_ref else "office_nosky.rad"], env, work)
    (work / "office.oct").write_bytes(proc.stdout)
    rw, rh = map(int, args.rpict_size.split("x"))
    fw, fh = map(int, args.ref_size.split("x"))
    radopts = ["-dt", ".05", "-dc", ".5", "-dr", "1", "-ds", ".25", "-dj", "0", "-dp", "512", "-lr", "7", "-ss", "1",
               "-st", ".15", "-as", "128", "-ar", "64", "-av", "0", "0", "0", "-aw", "0", "-ab", "5", "-ad", "3000",
               "-aa", "0.05", "-lw", "0.002"]
    ncpu = os.cpu_count() or 1
    ref_cmd = (f"vwrays -ff -vf office.vf -x {fw} -y {fh} | rtrace -n {ncpu} -ffc "
               f"$(vwrays -d -vf office.vf -x {fw} -y {fh}) {' '.join(radopts)} office.oct")
    if args.shared_ref:
        fw, fh = 256, 170
        ref_job = None
    else:
        ref_job = start_timed(["sh", "-c", ref_cmd], env, work, work / "ref.hdr")
    # real rpict, single core, at a size that fits the command limit, beside our runs (16 cores: no contention)
    rpict_job = start_timed(["rpict", "-vf", "office.vf", "-x", str(rw), "-y", str(rh), *radopts, "-ps", "1",
                             "-pj", "0", "office.oct"], env, work, work / "rpict_small.hdr", timeout=args.rpict_timeout)
    ref = None
    # the device machine's copy of the tree may carry a stale .git: BENCH_COMMIT names the commit sent
    commit = os.environ.get("BENCH_COMMIT") or subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                                              capture_output=True,
                            text=True).stdout.strip()
    cache = work / "warpcache"
    genv = dict(env, WARP_CACHE_PATH=str(cache), PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")
    rows = []

    def ours(label, extra, cold=False):
        p = work / f"{label}.hdr"
        p.unlink(missing_ok=True)
        if cold:
            shutil.rmtree(cache, ignore_errors=True)
        t = time.perf_counter()
        pr = subprocess.run([sys.executable, "-m", "rpict_gpu", "-vf", "office.vf", "-x", str(W), "-y", str(H),
                             *PAPER, *extra, "-t", "1000", "-o", str(p), "office.oct"], cwd=work, env=genv,
                            capture_output=True, text=True)
        dt = time.perf_counter() - t
        if pr.returncode != 0:
            raise RuntimeError(pr.stderr[-3000:])
        stage = {k: float(v) for k, v in re.findall(r"(read|scene|kernels|render|write) ([0-9.]+) s", pr.stderr)}
        rays = re.search(r"; (\d+) rays in", pr.stderr)
        r = {"label": label, "args": extra, "wall_s": dt, "stages_s": stage, "rays": int(rays.group(1)) if rays else 0,
             "stderr": pr.stderr[-4000:], "picture": p}
        rows.append(r)
        shutil.copy(p, out / f"{label}.hdr")
        if ref is not None:
            error(r)
        (out / "partial.json").write_text(json.dumps(rows, indent=1, default=str))
        print(f"RUN {label} wall={dt:.2f}s render={stage.get('render', float('nan')):.2f}s "
              f"mean_ratio={r.get('mean_ratio', float('nan')):.4f} rel_rms={r.get('rel_rms', float('nan')):.4f}",
              flush=True)
        return r

    def error(r):
        if "picture" not in r:
            return
        small = subprocess.run(["pfilt", "-1", "-x", str(fw), "-y", str(fh), str(r.pop("picture"))],
                               env=env, capture_output=True, check=True).stdout
        img = read_picture(small).pixels.astype(np.float64)
        if img.shape != ref.shape:
            r["mean_ratio"] = r["rel_rms"] = float("nan")
            return
        m1, m2 = img.mean(axis=(0, 1)), ref.mean(axis=(0, 1))
        a, b = img.mean(-1), ref.mean(-1)
        rel = np.abs(a - b) / np.maximum(0.5 * (a + b), 1e-3 * b.mean())
        r["mean_ratio"] = float((m1 / m2).mean())
        r["rel_rms"] = float(np.sqrt(np.mean(rel ** 2)))

    acs = [int(a) for a in args.acs.split(",") if a]
    if args.shared_ref:
        ref_s, ncpu = 1074.0, 16                        # its TIMING= line: rtrace -n 16 on the H100 host
        ref = read_picture(shared).pixels.astype(np.float64)
    ours(f"cache_ac{acs[0]}_cold", ["-aa", "0.1", "-ac", str(acs[0])], cold=True)
    print(f"RPICT so far: {'finished' if rpict_job.done() else 'running'}", flush=True)
    for ac in acs:                  # the paper's method (-au 1) and refined to 0.5% uncovered (the default)
        ours(f"cache_ac{ac}_paper", ["-aa", "0.1", "-ac", str(ac), "-au", "1"])
        ours(f"cache_ac{ac}_refined", ["-aa", "0.1", "-ac", str(ac)])
    if args.bruteforce:
        ours("bruteforce_aa0", ["-aa", "0"])
    if not args.shared_ref:
        ref_s = ref_job.result()
        ref = read_picture(work / "ref.hdr").pixels.astype(np.float64)
        shutil.copy(work / "ref.hdr", out / "ref_nosky.hdr")
    rpict_s = rpict_job.result()
    rpict_done = bool(np.isfinite(rpict_s))
    rpict_scaled = rpict_s / (rw * rh) * W * H if rpict_done else float("nan")
    for r in rows:
        error(r)
    results = {"card": None, "commit": commit, "size": [W, H], "ref_size": [fw, fh], "ref_s": ref_s, "ref_cores": ncpu,
               "rpict_small": [rw, rh], "rpict_small_s": rpict_s, "rpict_finished": rpict_done,
               "rpict_scaled_s": rpict_scaled, "runs": rows}
    try:
        import warp as wp
        wp.config.log_level = wp.LOG_WARNING
        wp.init()
        results["card"] = wp.get_cuda_device().name if wp.is_cuda_available() else "cpu"
    except Exception:                       # noqa: BLE001 - the table is still useful
        pass
    (out / "results.json").write_text(json.dumps(results, indent=1))
    refname = "../shared/refs/office-256-ab5.hdr (the real office)" if args.shared_ref else "office_nosky, this run"
    print(f"\ncard: {results['card']}   commit: {commit}   size: {W}x{H}   reference: {refname} {fw}x{fh}, "
          f"rtrace -n {ncpu} in {ref_s:.0f} s")
    if args.shared_ref:
        print(f"Radiance: the reference's rtrace -n 16, {ref_s:.0f} s at 256x170 (its header)")
    print(f"real rpict single core, this run: {rpict_s:.1f} s at {rw}x{rh}"
          + (f", scaled per pixel to {W}x{H}: {rpict_scaled:.0f} s" if rpict_done else " (did not finish)"))
    ref16 = ref_s * (W * H) / (fw * fh)
    print(f"{'run':24} {'wall s':>8} {'render s':>9} {'x 1 core':>9} {'x rtrace -n':>11} {'mean ratio':>11} "
          f"{'rel RMS':>8}")
    for r in rows:
        print(f"{r['label']:24} {r['wall_s']:8.2f} {r['stages_s'].get('render', float('nan')):9.2f} "
              f"{rpict_scaled / r['wall_s']:9.1f} {ref16 / r['wall_s']:11.1f} {r['mean_ratio']:11.4f} "
              f"{r['rel_rms']:8.4f}")


if __name__ == "__main__":
    main()
