"""The benchmark sweep: for each bench scene, the settings that trade time for error, each point timed by stage,
with memory, rays per second against Warp's ceiling on the same scene, and errors against a converged
reference; real Radiance beside it in the same run.

    python bench/sweep.py OUT [--scenes office,hall,women,daylit,pv] [--size 512x384] [--plan PLAN]
                              [--budget S] [--quick]

Scenes: the two benchmark scenes (bench/make_bench_scenes.py); women, mesh.rif's diorama of scenes/radiance-test
(18 women of woman.rtm, scenes/standins.py's figure of 12,560 triangles, chrome and cloth, the IES fixture); daylit,
the tutorial room under gendaylit (with a fisheye view at the desk facing the window, for glare); pv, the PV row
at 10:30 on its open ground.

For each scene, in one run:
  - the converged reference: real Radiance on all but two of the host's cores (vwrays | rtrace -n, every rpict
    option set explicitly: rtrace's defaults differ), -ab 5 -ad 3000 -aa 0.05 -as 128 -lw 0.002, at
    --ref-size (rendered --ref-oversample times larger each way and filtered down by as much with pfilt, as the
    points' pictures are: one ray per pixel at 48 x 48 missed 6% of the women's light in small bright reflections),
    started first and stopped at --ref-timeout; or, with --ref-dir DIR, DIR/<scene>-<view>.hdr where it is
    there (docs/results/sweep-refs/: made on the development machine by this script with --store-refs, the
    same command, its time in the picture's TIMING= line), so that the device call spends no time on it; or,
    for the scenes of --bf-ref, rpict-gpu's converged brute force (bf_ref_command), made before the points on
    their device (the hall's: real Radiance's one ray per pixel misses its thin bright strips, and more rays
    take it hours; sweep-refs/hall-main.hdr is one, made on an H200 at 8 x 8 rays a pixel);
  - real rpict on one core at --rpict-size for each -ab of the plan, with the point's -ad and -aa 0.1, its time
    scaled per pixel to --size (said so: at a tiny size rpict shares each record among fewer pixels);
  - Warp's ray-casting ceiling on the scene's own mesh (bench_ceiling.py), in this process;
  - rpict-gpu's points, each a command line as a user runs it, in the plan's order until --budget seconds have
    passed: AB:AD:AC:MODE:SCALE with MODE cold (coverage refined, empty kernel cache), refined (the default),
    paper (-au 1: the paper's fixed -ac per level) or bf (-aa 0, brute force), SCALE times --size.
Each point: wall time; stage times from -t (read, scene, of it the BVH build, kernel compile, cache build,
final gather, write); peak host and device memory; rays per second; errors against the reference (rpict-gpu's
picture filtered down to its size): mean radiance ratio (the paper's metric), per-pixel relative RMS,
luminance-weighted mean absolute error.  Fisheye views add vertical illuminance at the eye and DGP from real
evalglare, on both pictures.
Full results: OUT/results.json (rewritten after every point), OUT/<scene>/*.hdr; a short table is printed
last.  bench/report.py turns results into docs/benchmarks.md's tables and PNG plots.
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

from bench_ambient import BF_AD, BF_LW, CEILING, errors, header_timing  # noqa: E402
from bench_direct import radiance_env, start_timed, tree_commit  # noqa: E402
from regress import ROOM_OBJECTS, ROOM_SKY, octree_of, scene_tree  # noqa: E402

# the reference's options: the paper's rpict settings, rpict's defaults set explicitly (rtrace's differ)
REFOPTS = ["-dt", ".05", "-dc", ".5", "-dr", "1", "-ds", ".25", "-dj", "0", "-dp", "512", "-lr", "7", "-ss", "1",
           "-st", ".15", "-as", "128", "-ar", "64", "-av", "0", "0", "0", "-aw", "0", "-ab", "5", "-ad", "3000",
           "-aa", "0.05", "-lw", "0.002"]
# every point's fixed options: every pixel traced once at its centre, as rtrace's reference
FIXED = ["-lw", "0.002", "-as", "128", "-ar", "64", "-dj", "0", "-ps", "1", "-pj", "0"]
DEFAULT_PLAN = ("2:1024:4096:cold:1,2:1024:4096:refined:1,1:1024:4096:refined:1,3:1024:4096:refined:1,"
                "5:1024:4096:refined:1,2:256:4096:refined:1,2:3000:4096:refined:1,2:1024:1024:refined:1,"
                "2:1024:16384:refined:1,2:1024:4096:paper:1,2:1024:1024:paper:1,2:1024:4096:refined:0.5,"
                "2:1024:4096:refined:2")

WOMEN = ("!xform -n plainclothes -s 1.5 -rx 90 -rz -80 -t 1 0 0 -a 9 -rz 40 -i 1 -t -5 2.5 0 woman.rad\n"
         "!xform -m chrome -n shiny -s 1.5 -rx 90 -rz -105 -t 1 0 0 -rz 20 -a 9 -rz 40 -i 1 -t -5 2.5 0 woman.rad\n")
PV_HOUR = "2022-01-01_1030"
PV_ROW = "objects/1axis2022-01-01_1030__C_3.03869_rtr_0.00000_tilt_29.16000_25modsx1rows_origin0,0.rad"
# name: folder under scenes/ (None: make_bench_scenes.py), files copied, files written, oconv's inputs,
# views {label: view options}
SCENES = {
    "office": (None, [], {}, ["office.rad"], {"main": ["-vf", "office.vf"]}),
    "hall": (None, [], {}, ["hall.rad"], {"main": ["-vf", "hall.vf"]}),
    "women": ("radiance-test", ["basic.mat", "chrome.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                                "rect_fixture.rad", "rect_fixture.dat", "woman.rad", "woman.rtm", "inside.vf"],
              {"women.rad": WOMEN},
              ["basic.mat", "chrome.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "women.rad",
               "rect_fixture.rad"], {"main": ["-vf", "inside.vf"]}),
    "daylit": ("tutorial-rooms/room",
               ["materials.rad", "room.rad", *ROOM_OBJECTS, "objects/Glazing.rad", "views/south.vf"],
               {"sky.rad": ROOM_SKY}, ["materials.rad", "room.rad", "objects/Glazing.rad", "sky.rad"],
               {"main": ["-vf", "views/south.vf"],
                "fisheye": ["-vth", "-vp", "3", "3", "1.2", "-vd", "0", "-1", "0", "-vu", "0", "0", "1",
                            "-vh", "180", "-vv", "180"]}),
    "pv": ("pv-row", ["materials/ground.rad", f"skies/sky2_35.05_-106.54_{PV_HOUR}.rad", PV_ROW, "objects/PVmod.rad",
                      "views/side.vp"],
           {}, ["materials/ground.rad", f"skies/sky2_35.05_-106.54_{PV_HOUR}.rad", PV_ROW],
           {"main": ["-vf", "views/side.vp"]}),
}


class StoredRef:
    """A reference picture made before (--ref-dir), standing where a reference job's future would: its
    result() is the time in its TIMING= line, and ``cores`` the cores it names."""

    def __init__(self, path: Path):
        self.secs, self.cores = header_timing(path)
        head = path.read_bytes().split(b"\n\n", 1)[0].decode(errors="replace")
        m = re.search(r"SOFTWARE=\s*(.*)", head)
        self.software = m.group(1).strip() if m else ""

    def result(self) -> float:
        return self.secs


def bf_ref_command(vargs: list, w: int, h: int, k: int, refopts: list, ad: int, oct_name: str,
                   extra: tuple = ()) -> str:
    """The converged reference by rpict-gpu's brute force (--bf-ref: where real Radiance's takes hours, as the
    hall's 64 x 36 took 10,400 s on two cores): the reference's options with -aa 0, -ad ``ad`` at the first
    bounce and -lw 1e-7, so that every bounce is sampled (bench_ambient.py's bf mode, which agrees with real
    Radiance's hall reference to 0.09% in the mean at its rays), one ray at each pixel's centre, rendered k
    times larger each way and filtered down as real Radiance's references are."""
    opts = list(refopts)
    for flag, value in (("-aa", "0"), ("-ad", str(ad)), ("-lw", BF_LW)):
        opts[opts.index(flag) + 1] = value
    return (f"{sys.executable} -m rpict_gpu {' '.join(vargs)} -x {w * k} -y {h * k} {' '.join(opts)} -ps 1 -pj 0 "
            f"{' '.join(extra)} {oct_name}" + (f" | pfilt -1 -x /{k} -y /{k}" if k > 1 else ""))


def rpict_command(name: str, w: int, h: int, ab: int, ad: int, quick: bool = False) -> list:
    """Real rpict's command line beside a scene's points: its main view, the point's -ab and -ad, -aa 0.1 and
    the fixed options (with --quick, -ad 32 -as 8); bench/host_speed.py times the pv ones."""
    ropts = ["-ab", str(ab), "-ad", str(32 if quick else ad), "-aa", "0.1", *FIXED]
    if quick:
        ropts[ropts.index("-as") + 1] = "8"
    return ["rpict", *SCENES[name][4]["main"], "-x", str(w), "-y", str(h), *ropts, f"{name}.oct"]


def parse_plan(text):
    points = []
    for entry in filter(None, text.split(",")):
        ab, ad, ac, mode, scale = entry.split(":")
        points.append({"ab": int(ab), "ad": int(ad), "ac": int(ac), "mode": mode, "scale": float(scale)})
    return points


def build(name: str, work: Path, env: dict) -> Path:
    """The scene's octree, made by real oconv in work/name from copies of its files (scenes/ with its
    stand-ins, regress.scene_tree)."""
    folder, files, extra, inputs, _ = SCENES[name]
    d = work / name
    d.mkdir(parents=True, exist_ok=True)
    if folder is None:
        subprocess.run([sys.executable, str(ROOT / "bench" / "make_bench_scenes.py"), str(d)], check=True,
                       stdout=subprocess.DEVNULL)
    return octree_of(name, scene_tree() / folder if folder else d, files, extra, inputs, d, env)


def luminance(pixels):
    """Radiance's luminance, cd/m2: 179 (0.265 R + 0.670 G + 0.065 B)."""
    return 179.0 * (pixels[..., :3] @ np.array([0.265, 0.670, 0.065]))


def lum_weighted_error(picture, ref):
    """Luminance-weighted mean absolute error: sum |L - Lref| / sum Lref (bright pixels count as they are seen)."""
    a, b = luminance(picture), luminance(ref)
    return float(np.abs(a - b).sum() / max(b.sum(), 1e-30))


def evalglare(path: Path, env: dict, view_args=()) -> dict:
    """Vertical illuminance at the eye and DGP, from real evalglare on a fisheye picture (its view given, for
    rtrace's reference, whose header has none)."""
    proc = subprocess.run(["evalglare", "-d", *view_args, str(path)], env=env, capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    m = re.search(r"dgp,.*?:\s*([-0-9.eE+ ]+)", text)
    if proc.returncode != 0 or not m:
        return {"error": text.strip().splitlines()[-1:] or [f"rc {proc.returncode}"]}
    heads = re.search(r"(dgp,[^:]*):", text).group(1).split(",")
    vals = [float(v) for v in m.group(1).split()]
    got = dict(zip((h.strip() for h in heads), vals))
    return {"dgp": got.get("dgp"), "ev": got.get("E_v")}


def stages(stderr: str) -> dict:
    """The stage times, memory and ray count from rpict-gpu's -t report."""
    st = {k: float(v) for k, v in re.findall(r"\b(read|scene|kernels|render|write) ([0-9.]+) s", stderr)}
    m = re.search(r"BVH build ([0-9.]+) s", stderr)
    if m:
        st["bvh"] = float(m.group(1))
    m = re.search(r"records 0 [0-9.]+ s, total ([0-9.]+) s", stderr)
    st["cache"] = float(m.group(1)) if m else 0.0
    if "render" in st:
        st["gather"] = st["render"] - st["cache"]
    out = {"stages_s": st}
    m = re.search(r"peak host memory (\d+) MiB", stderr)
    out["host_mib"] = int(m.group(1)) if m else None
    m = re.search(r"peak device memory (\d+) MiB", stderr)
    out["device_mib"] = int(m.group(1)) if m else None
    m = re.search(r"; (\d+) rays in ([0-9.]+) s", stderr)
    out["rays"], out["ray_s"] = (int(m.group(1)), float(m.group(2))) if m else (0, 0.0)
    m = re.search(r"level 0 uncovered: ([0-9.]+)%", stderr)
    out["uncovered0"] = float(m.group(1)) / 100 if m else None
    return out


def measure_scene_ceiling(oct_path: Path, view_args: list, W: int, H: int) -> dict:
    """Warp's mesh_query_ray ceiling on the scene's own triangles, the view's primary rays and 4-bounce paths."""
    import warp as wp

    from bench_ceiling import measure_ceiling
    from radparse.octree import read_octree
    from radparse.view import View, normaspect, parse_view_option, viewaspect
    from rpict_gpu.camera import view_to_gpu
    from rpict_gpu.compile import compile_scene
    device = wp.get_cuda_device() if wp.is_cuda_available() else wp.get_device("cpu")
    here = os.getcwd()
    os.chdir(oct_path.parent)
    try:
        oc = read_octree(oct_path.name, load_tree=False)
        compiled = compile_scene(oc.scene, device, float(oc.cusize))
        view, i = View(), 0
        while i < len(view_args):            # the view options as rpict reads them (-vf's file too)
            i += parse_view_option(view_args, i, view) or 1
        _, xr, yr = normaspect(viewaspect(view), 1.0, W, H)
        if not compiled.ntriangles:
            return {"triangles": 0}
        c = measure_ceiling(compiled, view_to_gpu(view, compiled.origin), xr, yr, device)
        c["triangles"] = compiled.ntriangles
        return c
    finally:
        os.chdir(here)


def main():
    from rpict_gpu.picture import read_picture

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?")
    ap.add_argument("--scenes", default="office,hall,women,daylit,pv")
    ap.add_argument("--size", default="512x384")
    ap.add_argument("--plan", default=DEFAULT_PLAN)
    ap.add_argument("--budget", type=float, default=480.0, help="start no point after this many seconds")
    ap.add_argument("--ref-size", default="64x48")
    ap.add_argument("--ref-oversample", type=int, default=2,
                    help="render the reference this many times larger each way, then filter it to --ref-size")
    ap.add_argument("--ref-timeout", type=float, default=400.0)
    ap.add_argument("--ref-dir", help="stored references, <scene>-<view>.hdr, used where they are there")
    ap.add_argument("--store-refs", action="store_true",
                    help="write the references this run makes into --ref-dir (with their time)")
    ap.add_argument("--bf-ref", default="", help="scenes (a comma list) whose reference is rpict-gpu's brute "
                                                 "force instead of real Radiance's (bf_ref_command)")
    ap.add_argument("--bf-ad", type=int, default=BF_AD, help="--bf-ref's first-bounce divisions")
    ap.add_argument("--rpict-size", default="16x12")
    ap.add_argument("--rpict-timeout", type=float, default=300.0)
    ap.add_argument("--quick", action="store_true", help="-ad 32 -as 8 for the reference and real rpict: "
                                                         "a check of this script on a CPU")
    args = ap.parse_args()
    if not args.out:
        ap.error("OUT is needed")
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    W, H = map(int, args.size.split("x"))
    fw, fh = map(int, args.ref_size.split("x"))
    rw, rh = map(int, args.rpict_size.split("x"))
    refopts = list(REFOPTS)
    if args.quick:
        refopts[refopts.index("-ad") + 1], refopts[refopts.index("-as") + 1] = "32", "8"
    env = radiance_env()
    pyenv = dict(env, PYTHONPATH=f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}")   # rpict-gpu from this tree
    work = Path(tempfile.mkdtemp(prefix="sweep_"))
    names = args.scenes.split(",")
    bf_scenes = set(filter(None, args.bf_ref.split(",")))
    plan = parse_plan(args.plan)
    ncpu = os.cpu_count() or 1
    commit = tree_commit()
    import warp as wp
    wp.config.quiet = True
    wp.init()
    card = wp.get_cuda_device().name if wp.is_cuda_available() else "cpu"
    results = {"card": card, "commit": commit, "size": [W, H], "ref_size": [fw, fh],
               "ref_oversample": max(1, args.ref_oversample), "rpict_size": [rw, rh],
               "quick": args.quick, "plan": args.plan, "host_cores": ncpu, "refopts": refopts, "scenes": {}}

    def save():
        (out / "results.json").write_text(json.dumps(results, indent=1))

    # start every scene's reference and real rpict runs at once: they run on the host's cores while the GPU works
    octs, jobs = {}, {}
    # the references share what the single-core rpict runs and rpict-gpu's host side leave (a sweep of one
    # scene per device call gets most of the host)
    ref_cores = max(1, (ncpu - 2 - len(names) * len({p["ab"] for p in plan})) // len(names))
    for name in names:
        octs[name] = build(name, work, env)
        d = octs[name].parent
        for label, vargs in SCENES[name][4].items():
            stored = Path(args.ref_dir) / f"{name}-{label}.hdr" if args.ref_dir else None
            if stored is not None and stored.is_file() and not args.store_refs:
                shutil.copy(stored, d / f"ref_{label}.hdr")
                jobs[name, "ref", label] = (StoredRef(stored), f"stored: {stored}")
                continue
            vw = " ".join(vargs)
            k = max(1, args.ref_oversample)
            if name in bf_scenes:                   # rpict-gpu's brute force, before the points (on their device)
                cmd = bf_ref_command(vargs, fw, fh, k, refopts, 32 if args.quick else args.bf_ad, f"{name}.oct",
                                     () if card != "cpu" else ("-n", str(ncpu)))      # the CPU: every core
                job = start_timed(["sh", "-c", cmd], pyenv, d, d / f"ref_{label}.hdr", timeout=args.ref_timeout)
                job.result()
                jobs[name, "ref", label] = (job, cmd)
                continue
            # -af: rtrace -n's processes share their records through the file; without it each builds its own
            cmd = (f"vwrays -ff {vw} -x {fw * k} -y {fh * k} | rtrace -n {ref_cores} -ffc "
                   f"$(vwrays -d {vw} -x {fw * k} -y {fh * k}) {' '.join(refopts)} -af ref_{label}.amb {name}.oct"
                   + (f" | pfilt -1 -x /{k} -y /{k}" if k > 1 else ""))
            jobs[name, "ref", label] = (start_timed(["sh", "-c", cmd], env, d, d / f"ref_{label}.hdr",
                                                    timeout=args.ref_timeout), cmd)
        for ab in sorted({p["ab"] for p in plan}):
            ad = next(p["ad"] for p in plan if p["ab"] == ab)
            cmd = rpict_command(name, rw, rh, ab, ad, args.quick)
            jobs[name, "rpict", ab] = (start_timed(cmd, env, d, d / f"rpict_ab{ab}.hdr",
                                                   timeout=args.rpict_timeout), " ".join(cmd))

    cache = work / "warpcache"
    genv = dict(pyenv, WARP_CACHE_PATH=str(cache))
    for name in names:
        d = octs[name].parent
        sc = results["scenes"].setdefault(name, {"runs": []})
        try:
            sc["ceiling"] = measure_scene_ceiling(octs[name], SCENES[name][4]["main"], W, H)
        except Exception as err:                    # noqa: BLE001 - the points are still worth having
            sc["ceiling"] = {"error": str(err)}
        (out / name).mkdir(exist_ok=True)
        views = list(SCENES[name][4].items())
        todo = [(p, "main") for p in plan] + [(plan[1] if len(plan) > 1 else plan[0], lab) for lab, _ in views[1:]]
        for p, label in todo:
            if time.perf_counter() - t0 > args.budget:
                print(f"budget of {args.budget:.0f} s spent: skipping {name}'s {p} ({label})", flush=True)
                continue
            pw, ph = int(round(W * p["scale"])), int(round(H * p["scale"]))
            if label != "main":
                pw = ph = max(pw, ph)
            tag = (f"ab{p['ab']}_ad{p['ad']}_" + ("bruteforce" if p["mode"] == "bf" else f"ac{p['ac']}_{p['mode']}")
                   + f"_{pw}x{ph}" + ("" if label == "main" else f"_{label}"))
            extra = ["-ab", str(p["ab"]), "-ad", str(p["ad"])]
            extra += ["-aa", "0"] if p["mode"] == "bf" else ["-aa", "0.1", "-ac", str(p["ac"])]
            if p["mode"] == "paper":
                extra += ["-au", "1"]
            if p["mode"] == "cold":
                shutil.rmtree(cache, ignore_errors=True)
            pic = d / f"{tag}.hdr"
            pic.unlink(missing_ok=True)
            cmd = [sys.executable, "-m", "rpict_gpu", *dict(views)[label], "-x", str(pw), "-y", str(ph), *FIXED,
                   *extra, "-t", "1000", "-o", str(pic), f"{name}.oct"]
            t = time.perf_counter()
            pr = subprocess.run(cmd, cwd=d, env=genv, capture_output=True, text=True)
            r = {"tag": tag, "view": label, **p, "size": [pw, ph], "args": extra, "wall_s": time.perf_counter() - t,
                 "rc": pr.returncode, "stderr": pr.stderr[-3000:]}
            if pr.returncode == 0:
                r.update(stages(pr.stderr))
                shutil.copy(pic, out / name / pic.name)
            sc["runs"].append(r)
            save()
            print(f"RUN {name} {tag} rc={pr.returncode} wall={r['wall_s']:.2f}s", flush=True)

    # the references and real rpict, then every point's errors
    for name in names:
        d, sc = octs[name].parent, results["scenes"][name]
        refs = {}
        for (n, kind, key), (job, cmd) in jobs.items():
            if n != name:
                continue
            secs = job.result()
            if kind == "ref":
                bf = name in bf_scenes
                cores = job.cores if isinstance(job, StoredRef) else (0 if bf else ref_cores)
                software = job.software if isinstance(job, StoredRef) else ("rpict-gpu" if bf else "RADIANCE")
                sc.setdefault("ref", {})[key] = {"s": secs, "cores": cores, "cmd": cmd, "software": software}
                if np.isfinite(secs) and args.store_refs and args.ref_dir and not isinstance(job, StoredRef):
                    Path(args.ref_dir).mkdir(parents=True, exist_ok=True)
                    on = f"{card}, {os.uname().nodename}" if bf else f"{ref_cores} cores ({os.uname().nodename})"
                    timing = f"TIMING= wall {secs:.0f} s on {on}, {cmd}"
                    (Path(args.ref_dir) / f"{name}-{key}.hdr").write_bytes(subprocess.run(
                        ["getinfo", "-a", timing], input=(d / f"ref_{key}.hdr").read_bytes(), env=env,
                        capture_output=True, check=True).stdout)
                if np.isfinite(secs):
                    shutil.copy(d / f"ref_{key}.hdr", out / name / f"ref_{key}.hdr")
                    refs[key] = read_picture((d / f"ref_{key}.hdr").read_bytes()).pixels.astype(np.float64)
                    sc["ref"][key]["size"] = [refs[key].shape[1], refs[key].shape[0]]
                    if key != "main":
                        sc["ref"][key]["glare"] = evalglare(d / f"ref_{key}.hdr", env, SCENES[name][4][key])
            else:
                sc.setdefault("rpict", {})[str(key)] = {"s": secs, "scaled_s": secs / (rw * rh) * W * H,
                                                        "cmd": cmd}
        for r in sc["runs"]:
            ray_s = r.get("ray_s") or 0.0
            r["rays_per_s"] = r.get("rays", 0) / ray_s if ray_s > 0 else float("nan")
            ref = refs.get(r["view"])
            if r["rc"] != 0 or ref is None:
                continue
            h, w = ref.shape[:2]
            small = subprocess.run(["pfilt", "-1", "-x", str(w), "-y", str(h), str(out / name / f"{r['tag']}.hdr")],
                                   env=env, capture_output=True, check=True).stdout
            img = read_picture(small).pixels.astype(np.float64)
            r["mean_ratio"], r["rel_rms"] = errors(img, ref)
            r["lum_err"] = lum_weighted_error(img, ref)
            if r["view"] != "main":
                r["glare"] = evalglare(out / name / f"{r['tag']}.hdr", env)
            rpict = sc.get("rpict", {}).get(str(r["ab"]))
            if rpict and np.isfinite(rpict["s"]):
                r["speedup"] = rpict["scaled_s"] * (r["size"][0] * r["size"][1]) / (W * H) / r["wall_s"]
    results["elapsed_s"] = time.perf_counter() - t0
    save()

    print(f"\ncard: {card}   commit: {commit}   size: {W}x{H}" + ("   QUICK" if args.quick else ""))
    print(f"reference: real Radiance on {ref_cores} cores at {fw}x{fh} ({' '.join(refopts)})"
          + (f", rpict-gpu's brute force for {args.bf_ref} (-ad {args.bf_ad})" if args.bf_ref else "")
          + (f", stored ones from {args.ref_dir}" if args.ref_dir else "")
          + f"; real rpict on one core at {rw}x{rh}, scaled per pixel")
    print(f"{'scene':7} {'point':36} {'wall s':>7} {'kern':>5} {'cache':>6} {'gath':>6} {'x rpict':>7} "
          f"{'mean/ref':>8} {'rms':>6} {'lum err':>7} {'Mray/s':>7} {'% ceil':>6} {'dev MiB':>7}")
    for name, sc in results["scenes"].items():
        ceil = sc.get("ceiling", {}).get("incoherent_rays_per_s", CEILING["incoherent"])
        for r in sc["runs"]:
            if r["rc"] != 0:
                print(f"{name:7} {r['tag']:36} failed rc={r['rc']}: {r['stderr'].strip().splitlines()[-1:]}")
                continue
            st = r["stages_s"]
            g = r.get("glare", {})
            print(f"{name:7} {r['tag']:36} {r['wall_s']:7.2f} {st.get('kernels', np.nan):5.1f} "
                  f"{st.get('cache', np.nan):6.2f} {st.get('gather', np.nan):6.2f} {r.get('speedup', np.nan):7.1f} "
                  f"{r.get('mean_ratio', np.nan):8.4f} {r.get('rel_rms', np.nan):6.3f} {r.get('lum_err', np.nan):7.3f} "
                  f"{r['rays_per_s'] / 1e6:7.1f} {100 * r['rays_per_s'] / ceil:6.1f} "
                  f"{r.get('device_mib') or 0:7d}" + (f"  DGP {g.get('dgp')} Ev {g.get('ev')}" if g else ""))
        for key, ref in sc.get("ref", {}).items():
            if "glare" in ref:
                print(f"{name:7} reference {key}: DGP {ref['glare'].get('dgp')} Ev {ref['glare'].get('ev')}")


if __name__ == "__main__":
    main()
