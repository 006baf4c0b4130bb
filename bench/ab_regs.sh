#!/bin/bash
# The render module's register cap against Warp's own choice (255 registers for the render and sample kernels
# of the benchmark scenes): bench_ambient.py once per cap in one device call, each with its own kernel cache.
# The cap is Warp's cuda_max_registers module option (through RPICT_GPU_MODULE_OPTIONS): fewer registers a
# thread, more warps on an SM, and what does not fit spills to the thread's stack (bench/compile_nvrtc.py
# --ptxas shows how much, without a card).
#
#     bash bench/ab_regs.sh OUT SCENE PLAN "CAP CAP..." [bench_ambient.py's other options...]
#
# (on the device machine, after source .device/bin/setup.sh).  OUT/SCENE-regsCAP/results.json per cap ("none":
# Warp's choice), without the pictures; the tables are printed last.
set -u
out=$1 scene=$2 plan=$3 caps=$4
shift 4
cd "$(dirname "$0")/.."
mkdir -p "$out"
for cap in none $caps; do
  if [[ $cap == none ]]; then unset RPICT_GPU_MODULE_OPTIONS
  else export RPICT_GPU_MODULE_OPTIONS="{\"cuda_max_registers\": $cap}"; fi
  python3 bench/bench_ambient.py "$out/$scene-regs$cap" --scene "$scene" --plan "$plan" "$@" \
    > "$out/$scene-regs$cap.log" 2>&1
  echo "rc $? ($scene, registers at most $cap)" >> "$out/regs-summary.txt"
  rm -rf "$out/$scene-regs$cap/pictures"
done
unset RPICT_GPU_MODULE_OPTIONS
for cap in none $caps; do
  echo "== $scene, registers at most $cap"
  sed -n '/^card: /,$p' "$out/$scene-regs$cap.log"
done
cat "$out/regs-summary.txt"
