"""The regression mode: rpict-gpu on Warp's CPU device at tiny sizes over the repository's scenes/, against pictures
real Radiance made once and stored in tests/regress/ (this script makes them again).

    python bench/regress.py               # render every case with rpict-gpu, compare, print a table
    python bench/regress.py --update      # remake the stored pictures with real rpict (pyradiance's)
    python bench/regress.py --case NAME   # one case

Each case is a scene of scenes/ with its stand-ins (scenes/standins.py, built in a scratch folder), a view
and rpict's options; -ab 0 with every pixel traced at its centre (-ps 1 -pj 0 -dj 0) and rough specular not
sampled (-st 1), where Radiance is deterministic, so the stored picture is what rpict computes and not one
draw of its noise.  Tolerances (TOLERANCE): mean radiance within 1% in every channel, radcompare's per-pixel
test (-rel 0.007 -rms 0.1 -max 1.5) with at most MAX_OUTLIERS of the pixels beyond its maximum.
tests/test_regress.py runs the same comparison in CI.  The stored pictures carry rpict's command line and
version in their headers (getinfo).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STORE = ROOT / "tests" / "regress"
TOLERANCE = 0.01            # mean radiance, relative, every channel
MAX_OUTLIERS = 0.005        # pixels beyond radcompare's per-pixel maximum, at most this fraction
COMMON = ["-x", "32", "-y", "32", "-ps", "1", "-pj", "0", "-dj", "0", "-st", "1", "-ab", "0"]
SUNSET_SKY = ("!gensky -ang 1 69.5 -s\nskyfunc glow sky_glow 0 0 4 1 1 1 0\n"
              "sky_glow source sky 0 0 4 0 0 1 180\nvoid light sol_light 0 0 3 2.5e4 2.5e4 2.5e4\n"
              "sol_light source bigsun 0 0 4 -9.338e-01 -3.5e-01 1e-03 1\n")
ROOM_SKY = ("!gendaylit 3 21 10 -a 40.78 -o 73.97 -m 75 -W 700 80\n"
            "skyfunc glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
            "skyfunc glow ground_glow 0 0 4 1 1 1 0\nground_glow source ground 0 0 4 0 0 -1 180\n")

# the tutorial room's room.rad includes these (!xform)
ROOM_OBJECTS = [f"objects/{n}.rad" for n in ("Ground", "ExteriorWalls", "Floor", "InteriorWall", "Ceiling")]

# name: (folder under scenes/, files copied, extra files written {name: text}, oconv inputs, view args)
CASES = {
    # (the view shifted a little: pixel centres on the box's diagonal edges would be ties between two walls)
    "cornell": ("cornell-box", ["cornell.rad", "cornell.vf"], {}, ["cornell.rad"],
                ["-vf", "cornell.vf", "-vs", ".013", "-vl", ".007"]),
    "goldball": ("goldball", ["examp"], {}, ["examp"],
                 ["-vp", "3", "2", "5", "-vd", "-0.268328", "-0.357771", "-0.894427", "-vu", "0", "1", "0",
                  "-vh", "45", "-vv", "45"]),
    "tutorial-room": ("tutorial-rooms/room",
                      ["materials.rad", "room.rad", *ROOM_OBJECTS, "objects/Glazing.rad", "views/south.vf"],
                      {"sky.rad": ROOM_SKY}, ["materials.rad", "room.rad", "objects/Glazing.rad", "sky.rad"],
                      ["-vf", "views/south.vf"]),
    "pv-row": ("pv-row", ["materials/ground.rad", "skies/sky2_35.05_-106.54_2022-01-01_1030.rad",
                          "objects/1axis2022-01-01_1030__C_3.03869_rtr_0.00000_tilt_29.16000_25modsx1rows_origin0,0.rad",
                          "objects/PVmod.rad", "views/side.vp"], {},
               ["materials/ground.rad", "skies/sky2_35.05_-106.54_2022-01-01_1030.rad",
                "objects/1axis2022-01-01_1030__C_3.03869_rtr_0.00000_tilt_29.16000_25modsx1rows_origin0,0.rad"],
               ["-vf", "views/side.vp"]),
    # inst.rif: its lights (spotlights, the IES fixture's brightdata, glowing bulbs) in its diorama and its
    # porsches (porsche.octf instances: the first car's texfunc-smoothed mixture of metals, the second one's
    # materials replaced by ashik2)
    "radiance-test-inst": ("radiance-test", ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                                             "porsches.rad", "porsche.octf", "spotlights.rad", "rect_fixture.rad",
                                             "rect_fixture.dat", "glowbulb.rad", "inside.vf"], {},
                           ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "porsches.rad",
                            "spotlights.rad", "rect_fixture.rad", "glowbulb.rad"], ["-vf", "inside.vf"]),
    "radiance-test-mirror": ("radiance-test", ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                                               "glass_pane.rad", "antimatter_portal.rad", "bubble_in_cube.rad",
                                               "mirror.rad", "fish.vf"], {"sky.rad": SUNSET_SKY},
                             ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "glass_pane.rad",
                              "antimatter_portal.rad", "bubble_in_cube.rad", "mirror.rad", "sky.rad"],
                             ["-vf", "fish.vf"]),
}


def radiance_env() -> dict:
    """The environment real Radiance (pyradiance's binaries) runs in: its bin/ on PATH, its lib/ and the
    scene's own folder on RAYPATH."""
    import pyradiance
    base = Path(pyradiance.__file__).parent
    env = dict(os.environ)
    env["PATH"] = f"{base / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["RAYPATH"] = os.pathsep.join([".", str(base / "lib")])
    return env


def build(name: str, work: Path) -> Path:
    """The case's octree, made with real oconv in ``work`` from copies of its files."""
    folder, files, extra, inputs, _ = CASES[name]
    return octree_of(name, scene_tree() / folder, files, extra, inputs, work, radiance_env())


def scene_tree() -> Path:
    """scenes/ with the stand-ins of its large binaries, made by real Radiance tools (scenes/standins.py)."""
    sys.path.insert(0, str(ROOT / "scenes"))
    from standins import scene_tree as tree
    return tree()


def octree_of(name: str, src: Path, files, extra: dict, inputs, work: Path, env: dict) -> Path:
    """work/name.oct, made with real (frozen) oconv of ``inputs`` after copying ``files`` from src and
    writing ``extra`` ({file: text}) in work.  oconv's warnings stop it: a missing file's objects would
    otherwise be left out without a word."""
    for f in files:
        (work / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src / f, work / f)
    for f, text in extra.items():
        (work / f).write_text(text)
    oct_path = work / f"{name}.oct"
    proc = subprocess.run(["oconv", "-f", *inputs], cwd=work, env=env, capture_output=True, check=True)
    if b"warning" in proc.stderr:
        raise RuntimeError(f"oconv of {name}: {proc.stderr.decode(errors='replace').strip()}")
    oct_path.write_bytes(proc.stdout)
    return oct_path


def args_of(name: str) -> list[str]:
    return [*CASES[name][4], *COMMON, "-w-"]


def render_radiance(name: str, work: Path) -> bytes:
    """Real rpict's picture of the case (with -dt 0: every shadow ray, the expectation rpict-gpu computes)."""
    oct_path = build(name, work)
    return subprocess.run(["rpict", *args_of(name), "-dt", "0", oct_path.name], cwd=work, env=radiance_env(),
                          capture_output=True, check=True).stdout


def render_ours(name: str, work: Path) -> np.ndarray:
    """rpict-gpu's picture of the case, on the CPU device."""
    from rpict_gpu.cli import run as rpict_gpu
    from rpict_gpu.picture import read_picture
    oct_path = build(name, work)
    out = work / f"{name}-ours.hdr"
    here = os.getcwd()
    os.chdir(work)
    try:
        rc = rpict_gpu(["-g-", *args_of(name), "-o", str(out), oct_path.name])     # the CPU device
    finally:
        os.chdir(here)
    if rc != 0:
        raise RuntimeError(f"rpict-gpu failed on {name} ({rc})")
    return read_picture(out).pixels


def compare(ours: np.ndarray, theirs: np.ndarray) -> dict:
    """The regression's measures: the worst channel's relative mean difference, radcompare's per-pixel RMS,
    the fraction of pixels beyond its maximum, and whether all are within the tolerances."""
    sys.path.insert(0, str(ROOT / "tests"))
    import radcompare
    if ours.shape != theirs.shape:
        return {"ok": False, "why": f"sizes differ: {ours.shape} vs {theirs.shape}"}
    m1, m2 = radcompare.mean_radiance(ours), radcompare.mean_radiance(theirs)
    mean_err = float(np.max(np.abs(m1 - m2) / np.maximum(m2, 1e-9)))
    e = radcompare.errors(ours, theirs)
    rms = float(np.sqrt(np.mean(e * e)))
    outliers = float((e > 1.5).mean())
    ok = mean_err <= TOLERANCE and rms <= 0.1 and outliers <= MAX_OUTLIERS
    return {"ok": ok, "mean_err": mean_err, "rms": rms, "outliers": outliers,
            "why": "" if ok else f"mean {mean_err:.4f} (<= {TOLERANCE}), rms {rms:.4f} (<= 0.1), "
                                 f"outliers {outliers:.4f} (<= {MAX_OUTLIERS})"}


def stored(name: str) -> np.ndarray:
    from rpict_gpu.picture import read_picture
    return read_picture((STORE / f"{name}.hdr").read_bytes()).pixels


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--update", action="store_true", help="remake tests/regress/ with real rpict")
    ap.add_argument("--case", action="append", choices=sorted(CASES))
    args = ap.parse_args()
    names = args.case or sorted(CASES)
    sys.path.insert(0, str(ROOT))
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory(prefix=f"regress_{name}_") as d:
            t = time.perf_counter()
            if args.update:
                STORE.mkdir(parents=True, exist_ok=True)
                (STORE / f"{name}.hdr").write_bytes(render_radiance(name, Path(d)))
                rows.append((name, time.perf_counter() - t, None))
                continue
            r = compare(render_ours(name, Path(d)), stored(name))
            rows.append((name, time.perf_counter() - t, r))
    print(f"{'case':24} {'s':>6} {'mean err':>9} {'rms':>7} {'outliers':>9}  result")
    bad = 0
    for name, dt, r in rows:
        if r is None:
            print(f"{name:24} {dt:6.1f}  stored {STORE / (name + '.hdr')}")
            continue
        bad += not r["ok"]
        print(f"{name:24} {dt:6.1f} {r.get('mean_err', float('nan')):9.4f} {r.get('rms', float('nan')):7.4f} "
              f"{r.get('outliers', float('nan')):9.4f}  {'ok' if r['ok'] else 'FAIL ' + r['why']}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
