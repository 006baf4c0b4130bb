"""Error against run time from bench_ambient.py's results, as an SVG (no plotting library needed).

    python bench/plot_ambient.py [--at-ref] OUT.svg RESULTS.json [RESULTS.json ...]

One panel per metric (per-pixel relative RMS and |mean ratio - 1| against the real Radiance reference), wall time
on a log axis; each scene's rpict-gpu runs as points labelled by -ab/-ac, real rpict (single core, scaled per
pixel) and the real Radiance reference (its cores, scaled per pixel) as vertical lines at their times.
--at-ref: only the runs at the reference's own rays (modes atref and bf: a point-sampled reference such as the
hall's is not compared with a larger picture filtered down), with the reference's own time, unscaled.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from bench_ambient import at_reference

COLOURS = {"office": "#1f77b4", "hall": "#d62728"}
MARK = {"refined": "circle", "cold": "circle", "paper": "square", "bf": "diamond"}
PW, PH, ML, MR, MT, MB = 460, 300, 60, 20, 30, 45


def _panel(x0, title, runs, metric, lines, tmin, tmax, ymax):
    def sx(t):
        return x0 + ML + (math.log10(t) - math.log10(tmin)) / (math.log10(tmax) - math.log10(tmin)) * (PW - ML - MR)

    def sy(v):
        return MT + (1 - min(v, ymax) / ymax) * (PH - MT - MB)

    s = [f'<text x="{x0 + PW / 2}" y="18" text-anchor="middle" font-size="13">{title}</text>',
         f'<rect x="{x0 + ML}" y="{MT}" width="{PW - ML - MR}" height="{PH - MT - MB}" fill="none" stroke="#444"/>']
    for e in range(math.floor(math.log10(tmin)), math.ceil(math.log10(tmax)) + 1):
        t = 10.0 ** e
        if tmin <= t <= tmax:
            s.append(f'<line x1="{sx(t):.1f}" x2="{sx(t):.1f}" y1="{MT}" y2="{PH - MB}" stroke="#ddd"/>'
                     f'<text x="{sx(t):.1f}" y="{PH - MB + 14}" text-anchor="middle" font-size="10">{t:g}</text>')
    for k in range(5):
        v = ymax * k / 4
        s.append(f'<text x="{x0 + ML - 4}" y="{sy(v) + 3:.1f}" text-anchor="end" font-size="10">{v:.2f}</text>')
    s.append(f'<text x="{x0 + PW / 2}" y="{PH - 8}" text-anchor="middle" font-size="11">wall time, s (log)</text>')
    for t, colour, text in lines:
        if tmin <= t <= tmax:
            s.append(f'<line x1="{sx(t):.1f}" x2="{sx(t):.1f}" y1="{MT}" y2="{PH - MB}" stroke="{colour}" '
                     f'stroke-dasharray="4,3"/><text x="{sx(t) - 3:.1f}" y="{MT + 12}" font-size="9" '
                     f'text-anchor="end" fill="{colour}">{text}</text>')
    for scene, r in runs:
        v = r.get(metric)
        if v is None or not math.isfinite(v):
            continue
        if metric == "mean_ratio":
            v = abs(v - 1)
        x, y, c = sx(r["wall_s"]), sy(v), COLOURS.get(scene, "#000")
        mark = MARK.get(r["mode"].split("+")[0])
        if mark == "square":
            s.append(f'<rect x="{x - 3.5:.1f}" y="{y - 3.5:.1f}" width="7" height="7" fill="none" stroke="{c}"/>')
        elif mark == "diamond":
            s.append(f'<path d="M{x:.1f},{y - 5:.1f} l5,5 l-5,5 l-5,-5 z" fill="none" stroke="{c}"/>')
        else:
            s.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3.5" fill="{c}"/>')
        tag = "bf" if r["mode"] == "bf" else f"{r['ab']}/{r['ac']}"
        s.append(f'<text x="{x + 5:.1f}" y="{y - 4:.1f}" font-size="8" fill="{c}">{tag}</text>')
    return s


def main():
    args = sys.argv[1:]
    at_ref = "--at-ref" in args
    out, *files = [a for a in args if a != "--at-ref"]
    runs, lines = [], []
    for f in files:
        res = json.loads(Path(f).read_text())
        c = COLOURS.get(res["scene"], "#000")
        runs += [(res["scene"], r) for r in res["runs"] if r.get("rc") == 0 and "wall_s" in r
                 and (at_reference(r["mode"]) or not at_ref)]
        if res.get("rpict_finished") and not at_ref:
            lines.append((res["rpict_scaled_s"], c, f"rpict 1 core ({res['scene']})"))
        lines.append((res["ref_s"] if at_ref else res["ref_scaled_s"], c,
                      f"rtrace -n {res['ref_cores']} ({res['scene']})"))
    times = [r["wall_s"] for _, r in runs] + [t for t, _, _ in lines]
    tmin, tmax = 10 ** math.floor(math.log10(min(times))), 10 ** math.ceil(math.log10(max(times)))
    ymax = max([r.get("rel_rms", 0) for _, r in runs if math.isfinite(r.get("rel_rms", math.nan))] + [0.1]) * 1.1
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * PW}" height="{PH + 20}" font-family="sans-serif">',
           '<rect width="100%" height="100%" fill="white"/>']
    svg += _panel(0, "per-pixel relative RMS vs real Radiance -ab 5", runs, "rel_rms", lines, tmin, tmax, ymax)
    svg += _panel(PW, "|mean radiance ratio - 1| vs real Radiance", runs, "mean_ratio", lines, tmin, tmax,
                  max([abs(r.get("mean_ratio", 1) - 1) for _, r in runs
                       if math.isfinite(r.get("mean_ratio", math.nan))] + [0.02]) * 1.1)
    svg.append(f'<text x="10" y="{PH + 14}" font-size="10">filled: refined cache (-au 0.5%), square: -au 1 '
               f'(paper), diamond: -aa 0; labels -ab/-ac; colours: office blue, hall red; dashed: real Radiance '
               + ("(at the reference\'s rays)" if at_ref else "times scaled per pixel") + '</text>')
    svg.append("</svg>")
    Path(out).write_text("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
