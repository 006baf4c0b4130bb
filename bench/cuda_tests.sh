#!/bin/bash
# Test files on the CUDA device (rpict-gpu picks it by default where there is one), against real rpict as on
# the CPU: the suite's checks of the kernels CI runs only on Warp's CPU device.
#
#     bash bench/cuda_tests.sh OUT [TEST_FILE ...]    (on the device machine, after source .device/bin/setup.sh;
#                                                     pytest's wheels in .device/whl: see bench/stiff_gpu.sh)
#
# OUT/cuda-tests.txt has pytest's report with the slowest cases' durations; a short table is printed last.
set -u
cd "$(dirname "$0")/.."
out=${1:-/tmp/cuda-tests}
shift || true
files=("$@")
[[ ${#files[@]} == 0 ]] && files=(tests/test_large_coordinates.py tests/test_stiff.py tests/test_exit_status.py
                                  tests/test_fuzz.py tests/test_rtmesh.py tests/test_calc.py tests/test_patterns.py)
mkdir -p "$out"
pyrad=$(python3 -c 'import pyradiance, os; print(os.path.dirname(pyradiance.__file__))')
export PATH="$pyrad/bin:$PATH" RAYPATH=".:$pyrad/lib"
SECONDS=0
timeout "${CUDA_TESTS_TIMEOUT:-480}" python3 -m pytest "${files[@]}" -n 8 -q -p no:cacheprovider --durations=15 \
    > "$out/cuda-tests.txt" 2>&1
rc=$?
card=$(python3 -c 'import warp as wp; wp.config.quiet=True; wp.init(); print(wp.get_cuda_device().name)')
echo "test files on $card: rc $rc in $SECONDS s"
grep -E "passed|failed|error" "$out/cuda-tests.txt" | tail -1
grep -E "^FAILED|^ERROR" "$out/cuda-tests.txt" | head -20
