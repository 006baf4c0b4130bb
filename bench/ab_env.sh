#!/bin/bash
# bench_ambient.py once per environment setting, in one device call, each with its own kernel cache: an A/B
# of a code path chosen by an environment variable (the first run is "none": no variable set).
#
#     bash bench/ab_env.sh OUT SCENE PLAN VAR "VALUE VALUE..." [bench_ambient.py's other options...]
#
# e.g. `bash bench/ab_env.sh OUT office 5:256:cold RPICT_GPU_INLINE_PATH 1 --ref-file docs/results/office-ref-256x170-ab5.hdr`
# (trace_path inlined into its two kernels against out of line).  On the device machine, after source
# .device/bin/setup.sh.  OUT/SCENE-VALUE/results.json per setting, without the pictures; the tables are printed
# last.  bench/ab_regs.sh is this with RPICT_GPU_MODULE_OPTIONS's register caps.
set -u
out=$1 scene=$2 plan=$3 var=$4 values=$5
shift 5
cd "$(dirname "$0")/.."
mkdir -p "$out"
tag() { [[ $1 == none ]] && echo "$scene-none" || echo "$scene-$(echo "$1" | tr -c 'A-Za-z0-9\n' '_')"; }
for value in none $values; do
  if [[ $value == none ]]; then unset "$var"; else export "$var=${VALUE_PREFIX:-}$value${VALUE_SUFFIX:-}"; fi
  t=$(tag "$value")
  python3 bench/bench_ambient.py "$out/$t" --scene "$scene" --plan "$plan" "$@" > "$out/$t.log" 2>&1
  echo "rc $? ($scene, $var=${!var:-unset})" >> "$out/ab-summary.txt"
  rm -rf "$out/$t/pictures"
done
unset "$var"
for value in none $values; do
  echo "== $scene, $var: $value"
  sed -n '/^card: /,$p' "$out/$(tag "$value").log"
done
cat "$out/ab-summary.txt"
