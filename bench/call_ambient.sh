#!/bin/bash
# One device call of the ambient benchmarks, as run on 2026-12-24 (docs/benchmarks.md): the register cap's
# A/B on the office (bench/ab_regs.sh, cold kernel cache each), then the hall's error against run time with
# the converged reference (bench_ambient.py: bf, and refined and the paper's method at the reference's rays).
# Each step under its own timeout, so that one step's overrun still leaves the other's results.
#
#     bash bench/call_ambient.sh OUT     (on the device machine, after source .device/bin/setup.sh, with
#                                         ../shared/refs/office-256-ab5.hdr copied into bench/)
#
# OUT/*.json: each run's results.json under a name of its own (the device tool brings back 8 files, a
# folder's own first); the tables are printed last.
set -u
out=$1
cd "$(dirname "$0")/.."
mkdir -p "$out"
timeout "${REGS_TIMEOUT:-240}" bash bench/ab_regs.sh "$out/regs" office 5:256:cold "${REGS_CAPS:-128 168}" \
  --ref-file bench/office-256-ab5.hdr --rpict-timeout 5 > "$out/regs.log" 2>&1
echo "rc $? (register caps)" >> "$out/summary.txt"
timeout "${HALL_TIMEOUT:-320}" python3 bench/bench_ambient.py "$out/hall" --scene hall \
  --ref-file docs/results/hall-ref-64x36-ab5.hdr --plan "${HALL_PLAN:-5:0:bf,5:256:atref,5:256:paper+atref,5:256}" \
  --budget "${HALL_BUDGET:-220}" --rpict-timeout 20 > "$out/hall.log" 2>&1
echo "rc $? (hall)" >> "$out/summary.txt"
for d in "$out"/regs/*/ "$out/hall/"; do
  [[ -f $d/results.json ]] && cp "$d/results.json" "$out/$(basename "$d").json"
done
tail -n 30 "$out/regs.log"
sed -n '/^card: /,$p' "$out/hall.log"
cat "$out/summary.txt"
