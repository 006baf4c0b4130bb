"""docs/benchmarks.md's sweep section and its PNG plots, from bench/sweep.py's results.

    python bench/report.py RESULTS_DIR [RESULTS_DIR ...] [--docs docs] [--check]

Each RESULTS_DIR is a sweep's OUT (results.json beside <scene>/*.hdr, as the device tool brings it back).
Writes, under docs/img/: sweep-<scene>.png (error against run time: per-pixel relative RMS and |mean ratio - 1|
of every point against the reference, wall time on a log axis, real rpict's scaled single-core time as a line),
sweep-speedup.png (speedup over single-core rpict against -ab, per scene) and sweep-<scene>-pictures.png (the
base point's picture beside the reference, both filtered to its size, and their luminance error map).  Then
replaces the text between the markers <!-- sweep:begin --> and <!-- sweep:end --> in docs/benchmarks.md with
one table per scene (card, commit, command); --keep-others replaces only the given sweeps' scenes there (a
sweep of one scene updates its table and plots, the others stay).  --check only reads and prints, writing nothing.
Needs matplotlib (pip install '.[bench]').
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
BEGIN, END = "<!-- sweep:begin -->", "<!-- sweep:end -->"


def load(dirs):
    """Every (results, folder, scene name, scene results) of the given sweep folders."""
    for d in map(Path, dirs):
        res = json.loads((d / "results.json").read_text())
        for name, sc in res["scenes"].items():
            yield res, d, name, sc


def _ok(runs):
    return [r for r in runs if r.get("rc") == 0 and r.get("view") == "main"]


def plot_error_time(res, name, sc, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs = [r for r in _ok(sc["runs"]) if "rel_rms" in r]
    if not runs:
        return False                        # no reference finished: nothing to plot
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    marks = {"cold": "o", "refined": "o", "paper": "s", "bf": "D"}
    for ax, key, title in ((axes[0], "rel_rms", "per-pixel relative RMS"),
                           (axes[1], "mean_ratio", "|mean radiance ratio - 1|")):
        for r in runs:
            y = r[key] if key == "rel_rms" else abs(r[key] - 1.0)
            ax.scatter(r["wall_s"], y, marker=marks.get(r["mode"], "o"),
                       facecolors="none" if r["mode"] == "cold" else None, color="C0" if r["mode"] != "paper"
                       else "C1")
            ax.annotate(f"ab{r['ab']} ad{r['ad']} ac{r['ac']}" + ("" if r["scale"] == 1 else f" x{r['scale']:g}"),
                        (r["wall_s"], y), fontsize=6, xytext=(3, 2), textcoords="offset points")
        for ab, rp in sc.get("rpict", {}).items():
            if math.isfinite(rp["s"]):
                ax.axvline(rp["scaled_s"], color="grey", lw=0.6, ls="--")
                ax.text(rp["scaled_s"], ax.get_ylim()[1] * 0.95, f"rpict ab{ab}", fontsize=6, rotation=90,
                        va="top", color="grey")
        ax.set_xscale("log")
        ax.set_xlabel("wall time, s (real rpict: one core, scaled per pixel)")
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"{name}: error against run time ({res['card']}, {res['commit']}, "
                 f"{res['size'][0]}x{res['size'][1]}; circles refined, squares the paper's -ac)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def plot_speedup(entries, path):
    lines = {}
    for res, _, name, sc in entries:
        pts = sorted((r["ab"], r["speedup"]) for r in _ok(sc["runs"])
                     if r.get("speedup") and r["mode"] == "refined" and r["scale"] == 1 and r["ad"] == 1024
                     and r["ac"] == 4096)
        if pts:
            lines[name] = pts
    if not lines:
        return False                        # real rpict finished nowhere
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for name, pts in lines.items():
        ax.plot(*zip(*pts), marker="o", label=name)
    ax.set_yscale("log")
    ax.set_xlabel("-ab")
    ax.set_ylabel("speedup over real rpict (one core)", fontsize=8)
    ax.set_title("real rpict's small-picture time scaled per pixel: an upper bound", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def tonemap(pixels):
    """A display picture: luminance compressed (L / (1 + L) about the median), gamma 2.2."""
    lum = pixels @ np.array([0.265, 0.670, 0.065])
    key = max(float(np.median(lum[lum > 0])) if np.any(lum > 0) else 1.0, 1e-9)
    x = lum / key
    scale = np.where(lum > 0, (x / (1 + x)) / np.maximum(lum, 1e-30), 0.0)
    return np.clip(pixels * scale[..., None] * 1.6, 0, 1) ** (1 / 2.2)


def plot_pictures(d, name, sc, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rpict_gpu.picture import read_picture
    ref_path = d / name / "ref_main.hdr"
    base = next((r for r in _ok(sc["runs"]) if r["mode"] == "refined" and r["scale"] == 1), None)
    if base is None or not ref_path.exists():
        return False
    import subprocess

    from bench_direct import radiance_env
    ref = read_picture(ref_path.read_bytes()).pixels.astype(np.float64)
    ours_path = d / name / f"{base['tag']}.hdr"
    ours = read_picture(ours_path.read_bytes()).pixels.astype(np.float64)
    h, w = ref.shape[:2]
    # filtered down as sweep.py filters it for its errors (pfilt's box: the sizes need not divide evenly)
    small = read_picture(subprocess.run(["pfilt", "-1", "-x", str(w), "-y", str(h), str(ours_path)], env=radiance_env(),
                                        capture_output=True, check=True).stdout).pixels.astype(np.float64)
    la, lb = small @ np.array([0.265, 0.670, 0.065]), ref @ np.array([0.265, 0.670, 0.065])
    err = np.abs(la - lb) / np.maximum(0.5 * (la + lb), 1e-3 * lb.mean())
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    axes[0].imshow(tonemap(ours))
    axes[0].set_title(f"rpict-gpu {base['tag']}", fontsize=8)
    axes[1].imshow(tonemap(ref))
    who = "rpict-gpu brute force" if _by_rpict_gpu(sc.get("ref", {}).get("main", {})) else "real Radiance"
    axes[1].set_title(f"{who} reference {w}x{h}", fontsize=8)
    im = axes[2].imshow(err, vmin=0, vmax=0.5, cmap="magma")
    axes[2].set_title("|L - Lref| / mean(L, Lref), rpict-gpu filtered to the reference's size", fontsize=7)
    fig.colorbar(im, ax=axes[2], fraction=0.04)
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _by_rpict_gpu(ref: dict) -> bool:
    """Whether a sweep's reference was made by rpict-gpu's brute force (sweep.py --bf-ref), not real Radiance."""
    return "rpict-gpu" in ref.get("software", "")


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _glare(g: dict) -> str:
    """evalglare's DGP and vertical illuminance, as the table prints them."""
    dgp, ev = g.get("dgp"), g.get("ev")
    return (f"DGP {dgp:.3f}" if _finite(dgp) else f"DGP {dgp}") + (f", Ev {ev:.0f} lx" if _finite(ev) else f", Ev {ev}")


def _picture_size(path: str):
    """A stored reference's width and height, where the picture is still there (relative to the project)."""
    from rpict_gpu.picture import read_picture
    for p in (Path(path), ROOT / path, ROOT / "docs" / "results" / "sweep-refs" / Path(path).name):
        if p.is_file():
            h, w = read_picture(p.read_bytes()).pixels.shape[:2]
            return [w, h]
    return None


def table(res, name, sc):
    f = lambda v, p=3: "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{p}f}"  # noqa
    ceil = sc.get("ceiling", {})
    refs = sc.get("ref", {})
    k = res.get("ref_oversample", 1)
    size = f"{res['ref_size'][0]}x{res['ref_size'][1]}" + (f" (rendered {k}x larger, filtered down)" if k > 1 else "")
    main_ref = refs.get("main") or next(iter(refs.values()), {})
    stored = main_ref.get("cmd", "").startswith("stored: ")
    who = "rpict-gpu's brute force (-aa 0, sweep.py --bf-ref)" if _by_rpict_gpu(main_ref) else "real Radiance"
    if stored:                  # sweep.py --ref-dir: made before, with its own size and time
        path = main_ref["cmd"][len("stored: "):]
        own = main_ref.get("size") or _picture_size(path)
        on = f"{main_ref.get('cores')} cores" if main_ref.get("cores") else "one device"
        reference = (f"reference: {who}, stored ({Path(path).name}"
                     + (f", {own[0]}x{own[1]}" if own else "")
                     + f", {f(main_ref.get('s'), 0)} s on {on})")
    elif refs:
        where = f"{main_ref['cores']} cores" if main_ref.get("cores") else "one device"
        opts = (main_ref["cmd"].split(" -m ", 1)[-1] if _by_rpict_gpu(main_ref)
                else " ".join(res["refopts"]))               # (the brute force: its own command)
        reference = f"reference: {who} on {where} at {size}, `{opts}`"
    else:
        reference = (f"reference: real Radiance at {size}, `{' '.join(res['refopts'])}`, "
                     "not finished in this run, so no error columns")
    lines = [f"**{name}** ({ceil.get('triangles', '?')} triangles): card {res['card']}, commit {res['commit']}, "
             f"`python bench/sweep.py OUT --scenes {name} --size {res['size'][0]}x{res['size'][1]}` "
             f"({reference}; Warp's ceiling on this "
             f"scene: {f(ceil.get('coherent_rays_per_s', float('nan')) / 1e9, 2)} G rays/s coherent, "
             f"{f(ceil.get('incoherent_rays_per_s', float('nan')) / 1e9, 2)} incoherent)", "",
             "| point | size | wall s | kernels s | BVH s | cache s | gather s | x rpict | mean/ref | rel RMS | "
             "lum err | M rays/s | % ceiling | device MiB | host MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    inc = ceil.get("incoherent_rays_per_s") or float("nan")
    for r in sc["runs"]:
        if r.get("rc") != 0:
            lines.append(f"| {r['tag']} | | failed (rc {r.get('rc')}) | | | | | | | | | | | | |")
            continue
        st = r.get("stages_s", {})
        g = r.get("glare")
        rays_per_s = r.get("rays_per_s", r["rays"] / r["ray_s"] if r.get("ray_s") else float("nan"))
        lines.append(
            f"| {r['tag']} | {r['size'][0]}x{r['size'][1]} | {f(r['wall_s'], 2)} | {f(st.get('kernels'), 1)} | "
            f"{f(st.get('bvh'), 2)} | {f(st.get('cache'), 2)} | {f(st.get('gather'), 2)} | {f(r.get('speedup'), 1)} | "
            f"{f(r.get('mean_ratio'))} | {f(r.get('rel_rms'))} | {f(r.get('lum_err'))} | "
            f"{f(rays_per_s / 1e6, 0)} | {f(100 * rays_per_s / inc, 1)} | "
            f"{r.get('device_mib') or ''} | {r.get('host_mib') or ''} |"
            + (f" {_glare(g)}" if g else ""))
    for key, ref in sc.get("ref", {}).items():
        if ref.get("glare"):
            lines.append(f"\nreference ({key} view): {_glare(ref['glare'])}")
    rw, rh = res["rpict_size"]
    rp = ", ".join(f"-ab {ab}: {f(v['s'], 1)} s at {rw}x{rh} ({f(v['scaled_s'], 0)} s scaled)"
                   if _finite(v.get("s")) else f"-ab {ab}: did not finish {rw}x{rh}"
                   for ab, v in sc.get("rpict", {}).items())
    lines.append(f"\nreal rpict, one core, this run: {rp or 'did not finish'}")
    return "\n".join(lines)


def merge_scenes(old: str, new: str) -> str:
    """The section's text with each scene of ``new`` (blocks opening with "**name** (") in place of that
    scene's block in ``old``; the other scenes' blocks kept, in their order."""
    def blocks(text):
        found = {}
        for part in re.split(r"(?m)^(?=\*\*\w+\*\* \()", text.strip()):
            m = re.match(r"\*\*(\w+)\*\* \(", part)
            if m:
                found[m.group(1)] = part.strip()
        return found
    merged = blocks(old)
    merged.update(blocks(new))
    return "\n\n".join(merged.values())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--docs", default=str(ROOT / "docs"))
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--keep-others", action="store_true",
                    help="replace only the given sweeps' scenes in the section, keeping the other scenes' tables "
                         "(and the speed-up plot, which needs every scene)")
    args = ap.parse_args()
    entries = list(load(args.dirs))
    docs = Path(args.docs)
    img = docs / "img"
    parts = []
    for res, d, name, sc in entries:
        parts.append(table(res, name, sc))
        if args.check:
            continue
        img.mkdir(parents=True, exist_ok=True)
        if plot_error_time(res, name, sc, img / f"sweep-{name}.png"):
            parts.append(f"\n![{name}: error against run time](img/sweep-{name}.png)")
        if plot_pictures(d, name, sc, img / f"sweep-{name}-pictures.png"):
            parts.append(f"\n![{name}: rpict-gpu, the reference and the error](img/sweep-{name}-pictures.png)")
    if not args.check and not args.keep_others and entries and plot_speedup(entries, img / "sweep-speedup.png"):
        parts.append("\n![speedup against -ab](img/sweep-speedup.png)")
    text = "\n\n".join(parts)
    if args.check:
        print(text)
        return
    md = docs / "benchmarks.md"
    body = md.read_text()
    if args.keep_others and BEGIN in body and END in body:
        text = merge_scenes(body[body.index(BEGIN) + len(BEGIN):body.index(END)], text)
    block = f"{BEGIN}\n{text}\n{END}"
    if BEGIN in body and END in body:
        body = body[:body.index(BEGIN)] + block + body[body.index(END) + len(END):]
    else:
        body = body.rstrip() + "\n\n## The benchmark sweep (bench/sweep.py)\n\n" + block + "\n"
    md.write_text(body)
    plots = sorted(img.glob("sweep-*.png")) if img.is_dir() else []
    if img.is_dir() and not any(img.iterdir()):
        img.rmdir()                         # made for plots that had nothing to show
    print(f"wrote {md}" + (f" and {len(plots)} plots under {img}" if plots else " (no plots: no errors, no speed-ups)"))


if __name__ == "__main__":
    main()
