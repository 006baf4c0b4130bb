"""How many records' boxes contain a lookup point, by the records' level: what a sumambient query walks.

    python bench/record_boxes.py AMBIENT_FILE [--aa 0.1] [--points 2000]

Reads a Radiance ambient file (rpict-gpu's or real Radiance's -af), makes each record's box as
cache._record_bounds does (the ellipse of radii rad * aa, and as deep along the normal), and for up to
--points record positions of each level (points on the surfaces where that level's lookups are made) counts
the boxes that contain them, per level of the box, and how many of those sumambient's level test could accept
(levels 0..al).  Runs anywhere, on the host: numpy and rpict-gpu's ambient-file reader.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> int:
    from rpict_gpu.ambient.ambfile import read_records
    ap = argparse.ArgumentParser()
    ap.add_argument("ambfile")
    ap.add_argument("--aa", type=float, default=0.1)
    ap.add_argument("--points", type=int, default=2000)
    a = ap.parse_args()
    r = read_records(a.ambfile)
    pos, u, w, lvl = r["pos"].astype(np.float64), r["udir"], r["ndir"], r["lvl"]
    v = np.cross(w, u)
    rr = r["rad"] * a.aa
    ext = np.sqrt((u * rr[:, :1]) ** 2 + (v * rr[:, 1:]) ** 2 + (w * rr[:, :1]) ** 2) * 1.0001 + 1e-6
    lo, hi = pos - ext, pos + ext
    levels = int(lvl.max()) + 1
    print(f"{len(lvl)} records, by level: {np.bincount(lvl).tolist()}")
    print("| lookup at level | boxes containing the point, by level | of them acceptable (levels 0..al) |")
    print("|---|---|---|")
    rng = np.random.default_rng(1)
    for al in range(levels):
        idx = np.flatnonzero(lvl == al)
        if len(idx) == 0:
            continue
        pts = pos[rng.choice(idx, min(a.points, len(idx)), replace=False)]
        counts = np.zeros((len(pts), levels))
        for s in range(0, len(pts), 200):
            inside = np.all((pts[s:s + 200, None] >= lo[None]) & (pts[s:s + 200, None] <= hi[None]), axis=2)
            for g in range(levels):
                counts[s:s + 200, g] = inside[:, lvl == g].sum(1)
        mean = counts.mean(0)
        print(f"| {al} | {', '.join(f'{m:.1f}' for m in mean)} | {mean[:al + 1].sum():.1f} of {mean.sum():.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
