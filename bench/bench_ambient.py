"""Ambient bounces on the GPU machine: error against run time on a benchmark scene, real Radiance beside.

    python bench/bench_ambient.py OUT --scene office|hall [--size 1024x768] [--plan PLAN] [--budget S]
                                  [--ref-file PICTURE | --ref-size 96x64] [--rpict-size 16x11] [--quick]

One call of the device machine (10 minutes at most) runs, in this order and in parallel where they can:
  - the reference: --ref-file, a real Radiance picture whose header carries its command and TIMING= (the office's
    is docs/results/office-ref-256x170-ab5.hdr), else real Radiance on
    all but two of the host's cores now (vwrays | rtrace -n, every rpict option set explicitly, since rtrace's
    defaults differ) at --ref-size with the paper's rpict settings (-ab 5 -ad 3000 -aa 0.05 -lw 0.002);
  - real rpict, single core, at --rpict-size (its time scaled per pixel to --size, said so), stopped at
    --rpict-timeout; or, with --rpict-file, real rpict's picture made on one core of another host, whose
    TIMING= line gives its time, carried over by --host-ratio (this host's single-core time over that one's:
    bench/host_speed.py).  Besides the time scaled per pixel, rpict's time at its own size is kept as a
    floor: a larger picture never takes it less;
  - rpict-gpu's runs of --plan, in its order, each a command line as a user runs it, until --budget seconds have
    passed: entries AB:AC[:MODE] with MODE cold (refined, empty kernel cache), refined (the default, coverage
    refined to -au 0.5%), paper (-au 1: the paper's fixed -ac per level; paper+atref at the reference's rays),
    bf (-aa 0, brute force: the converged reference, at the reference's rays as atref, with AC divisions at the
    first bounce, 16384 for AC 0, and -lw 1e-7, so that every bounce is sampled) or atref (refined, at the
    reference's own size with -pa 0: the reference's rays, one per pixel, compared ray for ray; a reference
    traced one ray per pixel cannot be compared with a larger picture filtered down where the scene has thin
    bright things, as the hall has: docs/benchmarks.md).
Error of each run: mean radiance ratio and per-pixel relative RMS against the reference (rpict-gpu's picture
filtered down to its size with pfilt -1), and against the brute-force picture where the plan has one.
Full results: OUT/results.json (rewritten after every run), OUT/pictures/*.hdr (a folder of their own: the
device tool brings back 8 files, a folder's own files first, so results.json comes back whatever the count);
a short table is printed last.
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
sys.path.insert(0, str(ROOT / "bench"))
# the paper's rpict settings (Jones & Reinhart, section 4) and every pixel traced (-ps 1 -pj 0), as rtrace does
PAPER = ["-ad", "3000", "-lw", "0.002", "-as", "128", "-ar", "64", "-dj", "0", "-ps", "1", "-pj", "0"]
BF_AD, BF_LW = 16384, "1e-7"        # the brute-force (converged) run's first-bounce divisions and -lw
# rpict's defaults set explicitly (rtrace's differ), for the real Radiance reference and single-core rpict
RADOPTS = ["-dt", ".05", "-dc", ".5", "-dr", "1", "-ds", ".25", "-dj", "0", "-dp", "512", "-lr", "7", "-ss", "1",
           "-st", ".15", "-as", "128", "-ar", "64", "-av", "0", "0", "0", "-aw", "0", "-ab", "5", "-ad", "3000",
           "-aa", "0.05", "-lw", "0.002"]
DEFAULT_PLAN = ("5:4096:cold,5:256,5:1024,5:4096,5:16384,5:4096:paper,1:4096,2:4096,3:4096,4:4096,"
                "5:0:bf,5:1024:paper,5:16384:paper")
CEILING = {"coherent": 1.35e9, "incoherent": 0.51e9}     # Warp's mesh_query_ray on the H100 (the guide)


def parse_plan(text):
    runs = []
    for entry in filter(None, text.split(",")):
        ab, ac, *mode = entry.split(":")
        runs.append((int(ab), int(ac), mode[0] if mode else "refined"))
    return runs


def at_reference(mode: str) -> bool:
    """Whether a plan mode traces the reference's own rays (atref, bf, and their combinations such as
    paper+atref)."""
    return bool(set(mode.split("+")) & {"atref", "bf"})


def header_timing(path):
    """Wall seconds and cores from a Radiance picture's TIMING= line (as docs/results' references have it)."""
    head = Path(path).read_bytes().split(b"\n\n", 1)[0].decode(errors="replace")
    m = re.search(r"TIMING=\s*wall\s+([0-9.]+)\s*s\s+on\s+(?:(\d+)\s+cores)?", head)   # (a card: no cores)
    return (float(m.group(1)), int(m.group(2) or 0)) if m else (float("nan"), 0)


def errors(picture, ref):
    """Mean radiance ratio and per-pixel relative RMS of picture against ref (same shape), as the paper reports."""
    if picture.shape != ref.shape:
        return float("nan"), float("nan")
    a, b = picture.mean(-1), ref.mean(-1)
    rel = np.abs(a - b) / np.maximum(0.5 * (a + b), 1e-3 * b.mean())
    return float(picture.mean() / ref.mean()), float(np.sqrt(np.mean(rel ** 2)))


def main():
    from bench_direct import radiance_env, start_timed, timed, tree_commit
    from rpict_gpu.picture import read_picture

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--scene", default="office", choices=["office", "hall"])
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--plan", default=DEFAULT_PLAN)
    ap.add_argument("--budget", type=float, default=480.0, help="start no rpict-gpu run after this many seconds")
    ap.add_argument("--ref-file", help="a real Radiance reference picture with TIMING= in its header")
    ap.add_argument("--ref-size", default="96x64")
    ap.add_argument("--rpict-size", default="16x11")
    ap.add_argument("--rpict-timeout", type=float, default=300.0)
    ap.add_argument("--rpict-file", help="real rpict's picture from one core of another host, with TIMING= in its "
                                         "header (docs/results/rpict-office-*.hdr), instead of running rpict")
    ap.add_argument("--host-ratio", type=float, default=1.0,
                    help="with --rpict-file: this host's single-core time over the file's host's (host_speed.py)")
    ap.add_argument("--ref-timeout", type=float, default=520.0, help="stop computing the reference after this")
    ap.add_argument("--quick", action="store_true", help="-ad 32 -as 8 everywhere: a check of this script on a CPU")
    args = ap.parse_args()
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    W, H = map(int, args.size.split("x"))
    paper, radopts = list(PAPER), list(RADOPTS)
    if args.quick:
        for opts in (paper, radopts):
            opts[opts.index("-ad") + 1], opts[opts.index("-as") + 1] = "32", "8"
    env = radiance_env()
    work = Path(tempfile.mkdtemp(prefix="bench_amb_"))
    subprocess.run([sys.executable, str(ROOT / "bench" / "make_bench_scenes.py"), str(work)], check=True,
                   stdout=subprocess.DEVNULL)
    scene = args.scene
    _, proc = timed(["oconv", f"{scene}.rad"], env, work)
    (work / f"{scene}.oct").write_bytes(proc.stdout)
    vf = f"{scene}.vf"

    ncpu = os.cpu_count() or 1
    if args.ref_file:
        ref_path = Path(args.ref_file)
        ref_s, ref_cores = header_timing(ref_path)
        ref_job = None
    else:
        fw, fh = map(int, args.ref_size.split("x"))
        ref_cores = max(1, ncpu - 2)        # two cores left for rpict and rpict-gpu's host side
        # -af: rtrace -n's processes share their records through the file (as docs/results/office-ref-256x170-ab5.hdr
        # was made); without it each process builds its own cache and the cores barely help
        ref_cmd = (f"vwrays -ff -vf {vf} -x {fw} -y {fh} | rtrace -n {ref_cores} -ffc "
                   f"$(vwrays -d -vf {vf} -x {fw} -y {fh}) {' '.join(radopts)} -af ref.amb {scene}.oct")
        ref_path = work / "ref.hdr"
        ref_job = start_timed(["sh", "-c", ref_cmd], env, work, ref_path, timeout=args.ref_timeout)
    rw, rh = map(int, args.rpict_size.split("x"))
    if args.rpict_file:
        rpict_job = None
        rh, rw = read_picture(Path(args.rpict_file).read_bytes()).pixels.shape[:2]
    else:
        rpict_job = start_timed(["rpict", "-vf", vf, "-x", str(rw), "-y", str(rh), *radopts, "-ps", "1", "-pj", "0",
                                 f"{scene}.oct"], env, work, work / "rpict_small.hdr", timeout=args.rpict_timeout)

    commit = tree_commit()
    card = "cpu"
    try:
        import warp as wp
        wp.config.quiet = True
        wp.init()
        card = wp.get_cuda_device().name if wp.is_cuda_available() else "cpu"
    except Exception:                       # noqa: BLE001 - the table is still useful without it
        pass
    cache = work / "warpcache"
    genv = dict(env, WARP_CACHE_PATH=str(cache), PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")
    results = {"card": card, "commit": commit, "scene": scene, "size": [W, H], "quick": args.quick,
               "ref": str(args.ref_file or ref_cmd), "ref_s": ref_s if args.ref_file else None,
               "ref_cores": ref_cores, "rpict_small": [rw, rh], "runs": [],
               "module_options": os.environ.get("RPICT_GPU_MODULE_OPTIONS", "")}
    rows = results["runs"]
    pics = out / "pictures"
    pics.mkdir(parents=True, exist_ok=True)

    def save():
        (out / "results.json").write_text(json.dumps(results, indent=1))

    def ref_dims():
        """The reference picture's width and height: the file's, else what vwrays makes of --ref-size."""
        if args.ref_file:
            h, w = read_picture(Path(args.ref_file).read_bytes()).pixels.shape[:2]
            return w, h
        fw, fh = map(int, args.ref_size.split("x"))
        d = subprocess.run(["vwrays", "-d", "-vf", vf, "-x", str(fw), "-y", str(fh)], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout.split()
        return int(d[d.index("-x") + 1]), int(d[d.index("-y") + 1])

    def bf_divisions(ac):
        """The brute-force run's -ad: the plan's AC, BF_AD where that is 0; at most 64 with --quick."""
        return min(ac or BF_AD, 64) if args.quick else (ac or BF_AD)

    def small(picture_path, like):
        """picture_path filtered down to the reference's size, as floats."""
        h, w = like.shape[:2]
        data = subprocess.run(["pfilt", "-1", "-x", str(w), "-y", str(h), str(picture_path)], env=env,
                              capture_output=True, check=True).stdout
        return read_picture(data).pixels.astype(np.float64)

    def ours(ab, ac, mode):
        label = (f"ab{ab}_ac{ac}_{mode.replace('+', '_')}" if mode != "bf"
                 else f"ab{ab}_bruteforce_ad{bf_divisions(ac)}")
        modes = set(mode.split("+"))
        done = sum(r["label"] == label or r["label"].startswith(label + "_run") for r in rows)
        if done:                            # the same entry again (a repeat, for the noise): a picture of its own
            label += f"_run{done + 1}"
        if mode == "bf":
            # -aa 0 at the reference's rays, AC divisions at the first bounce (BF_AD if 0), and -lw low
            # enough that no bounce's samples are refused: at -lw 0.002 Radiance's samp_hemi cuts the first
            # bounce to ~200 divisions and the deeper ones to none (docs/benchmarks.md)
            extra = ["-ab", str(ab), "-aa", "0", "-ad", str(bf_divisions(ac)), "-lw", BF_LW]
        else:
            extra = ["-ab", str(ab), "-aa", "0.1", "-ac", str(ac)]
        if "paper" in modes:
            extra += ["-au", "1"]
        if mode == "cold":
            shutil.rmtree(cache, ignore_errors=True)
        size = ["-x", str(W), "-y", str(H)]
        if at_reference(mode):              # the reference's rays: its size exactly (-pa 0), as vwrays made it
            aw, ah = ref_dims()
            size = ["-x", str(aw), "-y", str(ah), "-pa", "0"]
        p = work / f"{label}.hdr"
        t = time.perf_counter()
        pr = subprocess.run([sys.executable, "-m", "rpict_gpu", "-vf", vf, *size, *paper,
                             *extra, "-t", "1000", "-o", str(p), f"{scene}.oct"], cwd=work, env=genv,
                            capture_output=True, text=True)
        dt = time.perf_counter() - t
        r = {"label": label, "ab": ab, "ac": ac, "mode": mode, "args": extra, "wall_s": dt,
             "rc": pr.returncode, "stderr": pr.stderr[-4000:]}
        if pr.returncode == 0:
            r["stages_s"] = {k: float(v) for k, v in
                             re.findall(r"(read|scene|kernels|render|write) ([0-9.]+) s", pr.stderr)}
            m = re.search(r"; (\d+) rays in", pr.stderr)
            r["rays"] = int(m.group(1)) if m else 0
            shutil.copy(p, pics / f"{label}.hdr")
        rows.append(r)
        save()
        print(f"RUN {label} rc={pr.returncode} wall={dt:.2f}s "
              f"render={r.get('stages_s', {}).get('render', float('nan')):.2f}s", flush=True)

    for ab, ac, mode in parse_plan(args.plan):
        if time.perf_counter() - t0 > args.budget:
            print(f"budget of {args.budget:.0f} s spent: skipping the rest of the plan", flush=True)
            break
        ours(ab, ac, mode)

    # the reference and real rpict (both started at the beginning)
    if ref_job is not None:
        if not ref_job.done():
            print("waiting for the real Radiance reference ...", flush=True)
        results["ref_s"] = ref_job.result()
        if np.isfinite(results["ref_s"]):
            shutil.copy(ref_path, pics / "ref.hdr")
        else:
            print(f"the reference did not finish in {args.ref_timeout:.0f} s", flush=True)
    bf = next((r for r in rows if r["mode"] == "bf" and r["rc"] == 0), None)
    if np.isfinite(results["ref_s"]):
        ref = read_picture(ref_path.read_bytes()).pixels.astype(np.float64)
    else:                                   # no real reference: compare with the brute-force picture only
        fw, fh = map(int, args.ref_size.split("x"))
        ref = np.zeros((fh, fw, 3)) if bf is None else small(pics / f"{bf['label']}.hdr", np.zeros((fh, fw, 3)))
    rh_, rw_ = ref.shape[:2]
    if rpict_job is None:                   # another host's single-core run, carried over
        rpict_s = header_timing(args.rpict_file)[0] * args.host_ratio
    else:
        rpict_s = rpict_job.result()
    rpict_done = bool(np.isfinite(rpict_s))
    rpict_ab = int(radopts[radopts.index("-ab") + 1])      # real rpict's -ab: its times compare with that -ab only
    rpict_scaled = rpict_s / (rw * rh) * W * H if rpict_done else float("nan")
    ref_scaled = results["ref_s"] / (rw_ * rh_) * W * H      # the reference's time scaled to --size
    results.update(rpict_small_s=rpict_s, rpict_finished=rpict_done, rpict_scaled_s=rpict_scaled,
                   rpict_file=args.rpict_file, host_ratio=args.host_ratio if args.rpict_file else None,
                   ref_size=[rw_, rh_], ref_scaled_s=ref_scaled, elapsed_s=time.perf_counter() - t0)
    bf_small = small(pics / f"{bf['label']}.hdr", ref) if bf else None
    for r in rows:
        if r["rc"] != 0:
            continue
        img = small(pics / f"{r['label']}.hdr", ref)
        r["mean_ratio"], r["rel_rms"] = errors(img, ref) if np.isfinite(results["ref_s"]) else (np.nan, np.nan)
        if bf_small is not None:
            r["mean_ratio_bf"], r["rel_rms_bf"] = errors(img, bf_small)
        render = r["stages_s"].get("render", float("nan"))
        r["rays_per_s"] = r["rays"] / render if render > 0 else float("nan")
    save()

    print(f"\ncard: {card}   commit: {commit}   scene: {scene}   size: {W}x{H}"
          + ("   QUICK (-ad 32)" if args.quick else "")
          + (f"   RPICT_GPU_MODULE_OPTIONS={results['module_options']}" if results["module_options"] else ""))
    print(f"reference: {'the file ' + str(args.ref_file) if args.ref_file else 'computed in this run'}, "
          f"{rw_}x{rh_}, real Radiance on {ref_cores} cores in {results['ref_s']:.0f} s "
          f"(scaled per pixel to {W}x{H}: {ref_scaled:.0f} s)")
    where = (f"{args.rpict_file}, its time x {args.host_ratio:.2f} for this host" if args.rpict_file
             else "this run")
    print(f"real rpict, single core, {where}: " + (f"{rpict_s:.1f} s at {rw}x{rh}, scaled per pixel to {W}x{H}: "
                                                   f"{rpict_scaled:.0f} s (x floor: its time at {rw}x{rh})"
                                                   if rpict_done else
                                                   f"did not finish {rw}x{rh} in {args.rpict_timeout:.0f} s"))
    print(f"{'run':22} {'wall s':>7} {'kern s':>6} {'rend s':>7} {'x rpict':>8} {'x floor':>7} {'x ref':>6} "
          f"{'mean/ref':>8} {'rms/ref':>7} {'mean/bf':>7} {'rms/bf':>6} {'Grays/s':>7}")
    for r in rows:
        if r["rc"] != 0:
            print(f"{r['label']:22} failed rc={r['rc']}: {r['stderr'].strip().splitlines()[-1:]}")
            continue
        st = r["stages_s"]
        at = (rw_ * rh_) / (W * H) if at_reference(r["mode"]) else 1.0   # (the reference's pixels)
        # the floor: rpict's own time at its smaller size, which a picture of this run's size cannot take less;
        # both only against real rpict at the run's own -ab (rpict runs at RADOPTS' -ab 5)
        same_ab = r["ab"] == rpict_ab
        floor = rpict_s / r["wall_s"] if same_ab and at * W * H >= rw * rh else float("nan")
        speedup = rpict_scaled * at / r["wall_s"] if same_ab else float("nan")
        print(f"{r['label']:22} {r['wall_s']:7.2f} {st.get('kernels', float('nan')):6.2f} "
              f"{st.get('render', float('nan')):7.2f} {speedup:8.1f} {floor:7.1f} "
              f"{ref_scaled * at / r['wall_s']:6.1f} {r['mean_ratio']:8.4f} {r['rel_rms']:7.4f} "
              f"{r.get('mean_ratio_bf', float('nan')):7.4f} {r.get('rel_rms_bf', float('nan')):6.4f} "
              f"{r['rays_per_s'] / 1e9:7.3f}")
    print(f"(ceiling, Warp's mesh_query_ray on a 276k-triangle room, H100: {CEILING['coherent'] / 1e9:.2f} G rays/s "
          f"coherent, {CEILING['incoherent'] / 1e9:.2f} incoherent)")


if __name__ == "__main__":
    main()
