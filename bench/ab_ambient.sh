#!/bin/bash
# bench_ambient.py for two commits in one device call, the same scene and plan back to back: the base
# commit's tree unpacked into bench/_base (git archive BASE | tar x -C bench/_base, before the call), then this
# tree.  Timings of two commits compare only on one card in one run; this is that run.
#
#     bash bench/ab_ambient.sh OUT BASE SCENE PLAN [bench_ambient.py's other options...]
#
# (on the device machine, after source .device/bin/setup.sh; BENCH_COMMIT names this tree's commit).
# OUT/SCENE-BASE/ and OUT/SCENE-COMMIT/ have each run's results.json (not the pictures); both tables are
# printed last.
set -u
out=$1 base=$2 scene=$3 plan=$4
shift 4
cd "$(dirname "$0")/.."
head=${BENCH_COMMIT:?set BENCH_COMMIT to the commit sent (the device copy of .git is stale)}
for tree in base head; do
  if [[ $tree == base ]]; then script=bench/_base/bench/bench_ambient.py c=$base; else script=bench/bench_ambient.py c=$head; fi
  BENCH_COMMIT=$c python3 "$script" "$out/$scene-$c" --scene "$scene" --plan "$plan" "$@" > "$out/$scene-$c.log" 2>&1
  echo "rc $? ($scene, $c)" >> "$out/ab-summary.txt"
  rm -rf "$out/$scene-$c/pictures"      # (the errors are in results.json; the device brings back 8 files)
done
for c in "$base" "$head"; do
  echo "== $scene at $c"
  sed -n '/^card: /,$p' "$out/$scene-$c.log"
done
cat "$out/ab-summary.txt"
