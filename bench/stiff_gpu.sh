#!/bin/bash
# The stiff-case suite's GPU pass: tests/test_stiff.py on the CUDA device (rpict-gpu picks it by default),
# at the suite's size and at 8 times it in each direction (RPICT_GPU_STIFF_SCALE), each case against real
# rpict or the analytic value as the test states.  At scale 8 the -aa 1e-3 case is left out: real rpict
# takes far longer than one device command's 10 minutes for it.
#
#     bash bench/stiff_gpu.sh OUT        (on the device machine, after source .device/bin/setup.sh)
#
# The device machine needs pytest there: put the wheels of pytest, pytest-xdist, execnet, pluggy, iniconfig,
# packaging, hypothesis, attrs and sortedcontainers for Python 3.12 into .device/whl before the first call
# (pip download --no-deps --only-binary=:all: --python-version 3.12 -d .device/whl ...).
#
# OUT/stiff-S.txt has pytest's report with the slowest cases' durations; a short table is printed last.
set -u
cd "$(dirname "$0")/.."
out=${1:-/tmp/stiff}
mkdir -p "$out"
pyrad=$(python3 -c 'import pyradiance, os; print(os.path.dirname(pyradiance.__file__))')
export PATH="$pyrad/bin:$PATH" RAYPATH=".:$pyrad/lib"
for scale in 1 8; do
  sel=()
  [[ $scale != 1 ]] && sel=(-k "not aa1e-3")
  SECONDS=0
  RPICT_GPU_STIFF_SCALE=$scale timeout "${STIFF_TIMEOUT:-240}" python3 -m pytest tests/test_stiff.py -n 8 -q \
      -p no:cacheprovider --durations=0 "${sel[@]}" > "$out/stiff-$scale.txt" 2>&1
  rc=$?
  echo "scale $scale: rc $rc in $SECONDS s" >> "$out/summary.txt"
done
echo "stiff-case suite on $(python3 -c 'import warp as wp; wp.config.quiet=True; wp.init(); print(wp.get_cuda_device().name)')"
for scale in 1 8; do
  echo "scale $scale: $(tail -1 "$out/stiff-$scale.txt")"
done
cat "$out/summary.txt"
