"""Why -au refinement leaves points uncovered: every hemisphere the record maker gets, classified.

    python bench/diag_refine.py OUT [--scene hall] [--size 1024x768] [--args "-ab 5 -ac 4096"]

On the device machine (after source .device/bin/setup.sh) or here, on the CPU device at small sizes.  One
render with rpict-gpu's command line (the paper's settings of bench_ambient.py, then --args), in process, with
two wrappers and nothing in rpict_gpu changed:
- RecordMaker.launch: for each hemisphere of each record pass, whether makeambient stored its record and, if
  not, why: fewer than MINADIV divisions, samples refused (rayorigin: -lw, -lr), a non-finite sample value,
  a non-finite position or normal, or none of these (then the gradients or radii were non-finite);
  with the nearest sample hit of stored and of refused hemispheres;
- _refine: each pass's uncovered placement points and records made, and whether the records made cover
  their own placement points; after each level, for up to 500 of its uncovered measured points, the furthest
  of sumambient's tests that any record passes (level, direction, behind, ellipse: with how many records'
  reaches away the nearest one is).
OUT/diag_refine.json has the counts (the picture is not kept); a table is printed last.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import io
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))



def furthest_test(recs: dict, p, n, rweight: float, level: int, aa: float, minarad: float) -> str:
    """The last of cache.sumambient's tests that some record passes at point p (normal n), in numpy."""
    from rpict_gpu.ambient.cache import MINANGLE
    ok = (recs["lvl"] < level) | ((recs["lvl"] == level) & (recs["weight"] >= 0.9 * rweight))
    if not ok.any():
        return "0 no record of the level"
    maxangle = MINANGLE + aa
    if rweight < 0.6:
        maxangle = (maxangle - np.pi / 2) * rweight ** 0.13 + np.pi / 2
    w = recs["ndir"]
    d = w @ n
    ok &= (d > 0) & (np.maximum(2 - 2 * d, 0) < maxangle ** 2)
    if not ok.any():
        return "1 level, not direction"
    ck0 = p - recs["pos"]
    dz = np.einsum("ij,ij->i", ck0, w)
    ok &= dz >= -minarad * aa
    if not ok.any():
        return "2 direction, not behind"
    r0, r1 = recs["rad"][:, 0], recs["rad"][:, 1]
    u = recs["udir"]
    v = np.cross(w, u)
    t2 = (dz / r0) ** 2 + (np.einsum("ij,ij->i", ck0, u) / r0) ** 2 + (np.einsum("ij,ij->i", ck0, v) / r1) ** 2
    near = ok & ((dz / r0) ** 2 < aa * aa)
    ok &= t2 < aa * aa
    if not ok.any():
        best = np.sqrt(t2[near].min()) / aa if near.any() else float("inf")     # in reaches (aa x radius)
        if best < 10:
            return f"3 behind, not ellipse (nearest at {best:.0f}x reach)"
        return "3 behind, not ellipse (none within 10x reach)"
    return "4 ellipse, not extrapolation (or all: a float32 difference)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("--scene", default="hall")
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--args", default="-ab 5 -aa 0.1 -ac 4096")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    import os
    import tempfile
    from sweep import build
    from bench_ambient import PAPER
    from bench_direct import radiance_env
    work = Path(tempfile.mkdtemp(prefix="diag_refine_"))      # (not under OUT: the device brings back 8 files)
    os.environ.update(radiance_env())                          # (real oconv and gensky on PATH, RAYPATH)
    octree = build(a.scene, work, dict(os.environ))
    from rpict_gpu import cli
    from rpict_gpu.ambient import irradiance as irr
    from rpict_gpu.ambient.hemisphere import MINADIV

    counts = collections.Counter()              # (level, outcome) -> hemispheres
    nearest = collections.defaultdict(list)     # (level, stored?) -> nearest sample hit distances
    passes = []                                 # per refinement pass: level, uncovered placement points, made...
    plain_launch = irr.RecordMaker.launch

    def launch(self, q, r0, nreq, offs, frame_seed, h):
        before = int(self.count.numpy()[0])
        plain_launch(self, q, r0, nreq, offs, frame_seed, h)
        after = min(int(self.count.numpy()[0]), self.store.capacity)
        pos = q.pos.numpy()[r0:r0 + nreq]
        nrm = q.onrm.numpy()[r0:r0 + nreq]
        ns = q.ns.numpy()[r0:r0 + nreq]
        of = offs.numpy()[:nreq + 1]
        okf, val, xval, xok, dinv = (getattr(h, k).numpy() for k in ("okf", "val", "xval", "xok", "dinv"))
        made = {p.tobytes() for p in self.store.cache.pos.numpy()[before:after]}
        lv = self.level
        for i in range(nreq):
            s = slice(of[i], of[i] + ns[i] * ns[i])
            nok = int((okf[s] != 0).sum())
            sv = (val[s] + xval[s]) / (1.0 + xok[s][:, None])
            stored = pos[i].tobytes() in made
            if stored:
                why = "stored"
            elif not (np.isfinite(pos[i]).all() and np.isfinite(nrm[i]).all()
                      and abs(np.linalg.norm(nrm[i]) - 1) < 1e-3):
                why = "position or normal not finite or not unit"
            elif ns[i] < MINADIV:
                why = "n < MINADIV"
            elif nok == 0:
                why = "every sample refused (rayorigin)"
            elif nok < ns[i] * ns[i]:
                why = "some samples refused (rayorigin)"
            elif not np.isfinite(sv).all():
                why = "a sample value not finite"
            elif not np.isfinite(dinv[s]).all():
                why = "a hit distance's inverse not finite"
            else:
                why = "other (gradients or radii not finite)"
            counts[(lv, why)] += 1
            d = dinv[s][okf[s] != 0]
            if len(d):
                nearest[(lv, stored)].append(float(1.0 / max(d.max(), 1e-30)))

    plain_refine = irr._refine

    def refine(compiled, opts, ropts, store, hemis, query, lv, wt, ns, before, k, alpha, minarad, maxarad,
               kernels, counter, device, *rest, **kw):
        plain_add = irr._add_records

        def add(compiled_, opts_, store_, hemis_, pts, *rest, **kw):
            n0 = store_.count
            plain_add(compiled_, opts_, store_, hemis_, pts, *rest, **kw)
            rweight = 1.0 if lv == 0 else wt
            own = irr._covered(store_, pts.pos, pts.nrm, rweight, lv, device)
            passes.append({"level": lv, "placed": len(pts), "made": store_.count - n0,
                           "own_point_covered": float(own.mean()) if len(own) else None,
                           "minarad": minarad, "maxarad": maxarad})
        irr._add_records = add
        try:
            out = plain_refine(compiled, opts, ropts, store, hemis, query, lv, wt, ns, before, k, alpha, minarad,
                               maxarad, kernels, counter, device, *rest, **kw)
        finally:
            irr._add_records = plain_add
        measured = query[0]
        rweight = 1.0 if lv == 0 else wt
        cov = irr._covered(store, measured.pos, measured.nrm, rweight, lv, device) if len(measured) else []
        miss = np.flatnonzero(np.asarray(cov) == 0)
        recs = store.numpy()
        stages = collections.Counter(furthest_test(recs, measured.pos[i], measured.nrm[i], rweight, lv,
                                                   float(ropts.aa), store.cache.minarad) for i in miss[:500])
        # (of 500 of them at most: the furthest of sumambient's tests that any record passed)
        uncovered_why.append({"level": lv, "measured": len(measured), "uncovered": len(miss),
                              "furthest_test": dict(stages)})
        return out

    uncovered_why = []                          # per level, after refinement: why measured points are uncovered
    irr.RecordMaker.launch = launch
    irr._refine = refine
    w, h = a.size.split("x")
    argv = ["-vf", str(octree.parent / f"{a.scene}.vf"), "-x", w, "-y", h, *PAPER, *a.args.split(), "-t", "1000",
            "-o", str(work / "diag.hdr"), str(octree)]
    err = io.StringIO()
    t = time.perf_counter()
    with contextlib.redirect_stderr(err):
        rc = cli.run(argv)
    wall = time.perf_counter() - t
    res = {"argv": argv, "rc": rc, "wall_s": wall, "stderr": err.getvalue()[-6000:],
           "outcomes": [{"level": lv, "why": why, "hemispheres": n} for (lv, why), n in sorted(counts.items())],
           "nearest_hit": {f"{lv} {'stored' if st else 'refused'}": {
               "n": len(v), "min": min(v), "p1": float(np.percentile(v, 1)), "median": float(np.median(v))}
               for (lv, st), v in sorted(nearest.items())},
           "passes": passes, "uncovered_why": uncovered_why}
    (a.out / "diag_refine.json").write_text(json.dumps(res, indent=1))
    print(err.getvalue()[-3000:])
    print(f"rc {rc}, {wall:.1f} s")
    print("refinement passes (level: placed -> made, own point covered):")
    for p in passes:
        print(f"  {p['level']}: {p['placed']} -> {p['made']}, {p['own_point_covered']}")
    print("| level | outcome | hemispheres |\n|---|---|---|")
    for o in res["outcomes"]:
        print(f"| {o['level']} | {o['why']} | {o['hemispheres']} |")
    for u in uncovered_why:
        print(f"level {u['level']}: {u['uncovered']} of {u['measured']} measured points uncovered; furthest test "
              f"passed: {u['furthest_test']}")
    for key, s in res["nearest_hit"].items():
        print(f"nearest hit, level {key}: {s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
