"""One core's speed at real rpict, for comparing single-core times taken on different hosts.

    python bench/host_speed.py [--against RESULTS.json]

(docs/results/host-speed-dev.json: the development machine's times, for --against)

Runs, one after another on one core, the real rpict commands that bench/sweep.py times beside its pv points
(the PV row at 16 x 12, -ab 1, 2, 3 and 5, -ad 1024 -aa 0.1 and sweep.py's fixed options), and prints each
one's CPU time (user and system: what other processes on the host do not inflate, as they do its wall time).
With --against, a sweep's results.json (docs/results/sweep-pv-*.json) or another run's --out file, it also
prints the ratio of this host's times to that run's (its CPU times where it has them, else its wall times):
how a single-core rpict time measured on one host is carried over to another (say so where it is used).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_direct import radiance_env  # noqa: E402
from sweep import build, rpict_command  # noqa: E402

ABS = (1, 2, 3, 5)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--against", help="a sweep's results.json with pv's real rpict times (or --out's file)")
    ap.add_argument("--out", help="write this host's times here, in the same form")
    args = ap.parse_args()
    env = radiance_env()
    theirs = {}
    if args.against:
        theirs = json.loads(Path(args.against).read_text())["scenes"]["pv"].get("rpict", {})
    with tempfile.TemporaryDirectory() as tmp:
        oct_path = build("pv", Path(tmp), env)
        print(f"{'rpict':8} {'here s':>8} {'there s':>8} {'here/there':>10}   (CPU seconds)")
        ratios, mine = [], {}
        for ab in ABS:
            cmd = rpict_command("pv", 16, 12, ab, 1024)
            t0, r0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(cmd, cwd=oct_path.parent, env=env, check=True, stdout=subprocess.DEVNULL)
            wall, r1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
            secs = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)    # CPU time: others' load aside
            mine[str(ab)] = {"s": wall, "cpu_s": secs, "cmd": " ".join(cmd)}
            there = theirs.get(str(ab), {})
            there = there.get("cpu_s", there.get("s"))
            if there:
                ratios.append((secs, there))
            print(f"-ab {ab:<4} {secs:8.2f} {there or float('nan'):8.2f} "
                  f"{(secs / there) if there else float('nan'):10.2f}")
        if ratios:                      # of the sums: the short runs' noise weighs less
            print(f"mean ratio (this host / that one): {sum(a for a, _ in ratios) / sum(b for _, b in ratios):.2f}")
    if args.out:
        Path(args.out).write_text(json.dumps({"host": os.uname().nodename, "cores": os.cpu_count(),
                                              "scenes": {"pv": {"rpict": mine}}}, indent=1) + "\n")


if __name__ == "__main__":
    main()
