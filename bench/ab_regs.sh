#!/bin/bash
# The render module's register cap against Warp's own choice (255 registers for the render and sample kernels
# of the benchmark scenes): bench_ambient.py once per cap in one device call, each with its own kernel cache.
# The cap is Warp's cuda_max_registers module option (through RPICT_GPU_MODULE_OPTIONS): fewer registers a
# thread, more warps on an SM, and what does not fit spills to the thread's stack (bench/compile_nvrtc.py
# --ptxas shows how much, without a card).
#
#     bash bench/ab_regs.sh OUT SCENE PLAN "CAP CAP..." [bench_ambient.py's other options...]
#
# (on the device machine, after source .device/bin/setup.sh).  OUT/SCENE-CAP/results.json per cap ("none":
# Warp's choice), without the pictures; the tables are printed last.
set -u
out=$1 scene=$2 plan=$3 caps=$4
shift 4
VALUE_PREFIX='{"cuda_max_registers": ' VALUE_SUFFIX='}' \
  exec bash "$(dirname "$0")/ab_env.sh" "$out" "$scene" "$plan" RPICT_GPU_MODULE_OPTIONS "$caps" "$@"
