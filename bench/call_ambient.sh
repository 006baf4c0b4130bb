#!/bin/bash
# One device call of the ambient benchmarks (docs/benchmarks.md), each step under its own timeout, so that one
# step's overrun still leaves the others' results:
#   1. bench/host_speed.py: real rpict's pv commands on one core of this host (for carrying single-core rpict
#      times measured on another host over to this one);
#   2. with INLINE_VALUES=1: trace_path inlined against out of line (bench/ab_env.sh
#      RPICT_GPU_INLINE_PATH), the office at -ab 5 -ac 256, cold kernel cache each: compile and render time;
#   3. the hall's error against run time (bench_ambient.py, HALL_PLAN, against its real Radiance reference
#      docs/results/hall-ref-64x36-ab5.hdr), default: -ab 1-4 at -ac 256, and -ab 5 at -ac 1024 and 16384;
#   4. the office's (OFFICE_PLAN, against docs/results/office-ref-256x170-ab5.hdr), default -ab 1-4 at -ac 256; real rpict's
#      single-core time from docs/results/rpict-office-64x43-dev.hdr, carried over by step 1's ratio;
#   5. with REGS_CAPS set ("128 168"): the register cap's A/B on the office (bench/ab_regs.sh);
#   6. with DEEP_AU_VALUES set ("0.05 1"): -au for the levels below the first bounce against -au itself
#      (bench/ab_env.sh RPICT_GPU_DEEP_AU), the hall at -ab 5 -ac 256, at the reference's rays and 1024 x 768.
#   7. with MISSES_VALUES set ("0"): the deeper levels' cost rule (MISSES_PER_RECORD, the default) against
#      refinement to -au whatever the records cost (bench/ab_env.sh RPICT_GPU_MISSES_PER_RECORD), the hall and
#      the office at -ab 5 -ac 256, at the reference's rays and at 1024 x 768 (MISSES_PLAN; MISSES_SIZE: another
#      size than 1024 x 768).
# A step whose plan is set empty is skipped.
#
#     bash bench/call_ambient.sh OUT     (on the device machine, after source .device/bin/setup.sh)
#
# OUT/*.json: each run's results.json under a name of its own (the device tool brings back 8 files, a
# folder's own first); the tables are printed last.
set -u
out=$1
cd "$(dirname "$0")/.."
mkdir -p "$out"
timeout "${HOST_TIMEOUT:-30}" python3 bench/host_speed.py \
  --against docs/results/host-speed-dev.json > "$out/host.log" 2>&1
echo "rc $? (host speed)" >> "$out/summary.txt"
# real rpict on one core of the development machine, carried over by the host speed just measured
ratio=$(sed -n 's/^mean ratio (this host \/ that one): //p' "$out/host.log")
office_rpict=()
f=docs/results/rpict-office-64x43-dev.hdr
[[ -f $f ]] && office_rpict=(--rpict-file "$f" --host-ratio "${ratio:-1}")
inline_values=${INLINE_VALUES-}
if [[ -n $inline_values ]]; then
  timeout "${INLINE_TIMEOUT:-150}" bash bench/ab_env.sh "$out/inline" office 5:256:cold RPICT_GPU_INLINE_PATH \
    "$inline_values" --ref-file docs/results/office-ref-256x170-ab5.hdr --rpict-timeout 5 ${office_rpict[@]+"${office_rpict[@]}"} \
    > "$out/inline.log" 2>&1
  echo "rc $? (inline)" >> "$out/summary.txt"
fi
hall_plan=${HALL_PLAN-1:256,2:256,3:256,4:256,5:1024,5:16384}
if [[ -n $hall_plan ]]; then
  timeout "${HALL_TIMEOUT:-270}" python3 bench/bench_ambient.py "$out/hall" --scene hall \
    --ref-file docs/results/hall-ref-64x36-ab5.hdr --plan "$hall_plan" \
    --budget "${HALL_BUDGET:-210}" --rpict-timeout 20 > "$out/hall.log" 2>&1
  echo "rc $? (hall)" >> "$out/summary.txt"
fi
office_plan=${OFFICE_PLAN-1:256,2:256,3:256,4:256}
if [[ -n $office_plan ]]; then
  timeout "${OFFICE_TIMEOUT:-110}" python3 bench/bench_ambient.py "$out/office" --scene office \
    --ref-file docs/results/office-ref-256x170-ab5.hdr --plan "$office_plan" ${office_rpict[@]+"${office_rpict[@]}"} \
    --budget "${OFFICE_BUDGET:-70}" --rpict-timeout 20 > "$out/office.log" 2>&1
  echo "rc $? (office)" >> "$out/summary.txt"
fi
if [[ -n ${REGS_CAPS:-} ]]; then
  timeout "${REGS_TIMEOUT:-240}" bash bench/ab_regs.sh "$out/regs" office 5:256:cold "$REGS_CAPS" \
    --ref-file docs/results/office-ref-256x170-ab5.hdr --rpict-timeout 5 > "$out/regs.log" 2>&1
  echo "rc $? (register caps)" >> "$out/summary.txt"
fi
if [[ -n ${DEEP_AU_VALUES:-} ]]; then
  timeout "${DEEP_AU_TIMEOUT:-400}" bash bench/ab_env.sh "$out/deepau" hall 5:256:atref,5:256 RPICT_GPU_DEEP_AU \
    "$DEEP_AU_VALUES" --ref-file docs/results/hall-ref-64x36-ab5.hdr --rpict-timeout 5 > "$out/deepau.log" 2>&1
  echo "rc $? (deeper levels' -au)" >> "$out/summary.txt"
fi
if [[ -n ${MISSES_VALUES:-} ]]; then
  misses_plan=${MISSES_PLAN:-5:256:atref,5:256} misses_size=(${MISSES_SIZE:+--size "$MISSES_SIZE"})
  timeout "${MISSES_HALL_TIMEOUT:-330}" bash bench/ab_env.sh "$out/misses" hall "$misses_plan" \
    RPICT_GPU_MISSES_PER_RECORD "$MISSES_VALUES" --ref-file docs/results/hall-ref-64x36-ab5.hdr --rpict-timeout 5 \
    ${misses_size[@]+"${misses_size[@]}"} \
    > "$out/misses-hall.log" 2>&1
  echo "rc $? (the cost rule, hall)" >> "$out/summary.txt"
  timeout "${MISSES_OFFICE_TIMEOUT:-150}" bash bench/ab_env.sh "$out/misses" office "$misses_plan" \
    RPICT_GPU_MISSES_PER_RECORD "$MISSES_VALUES" --ref-file docs/results/office-ref-256x170-ab5.hdr --rpict-timeout 5 \
    ${misses_size[@]+"${misses_size[@]}"} \
    > "$out/misses-office.log" 2>&1
  echo "rc $? (the cost rule, office)" >> "$out/summary.txt"
fi
for d in "$out"/regs/*/ "$out"/inline/*/ "$out"/deepau/*/ "$out"/misses/*/ "$out/hall/" "$out/office/"; do
  rel=${d#"$out"/}
  [[ -f $d/results.json ]] && cp "$d/results.json" "$out/$(echo "${rel%/}" | tr / -).json"
done
cat "$out/host.log"
[[ -f $out/inline.log ]] && tail -n 30 "$out/inline.log"
[[ -f $out/regs.log ]] && tail -n 30 "$out/regs.log"
[[ -f $out/deepau.log ]] && tail -n 30 "$out/deepau.log"
for s in hall office; do [[ -f $out/misses-$s.log ]] && tail -n 30 "$out/misses-$s.log"; done
for s in hall office; do
  [[ -f $out/$s.log ]] && sed -n '/^card: /,$p' "$out/$s.log"
done
cat "$out/summary.txt"
