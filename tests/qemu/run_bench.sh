#!/usr/bin/env bash
# QEMU instruction-count benchmark of the full 8-IMU pipeline (issue 5): a simulated walk's raw
# frames (the insole_v1 board: eight rotated MPU9250s at their lever arms, each with its own
# noise, biases and AK8963 hard iron) go through ArrayFusion<float> + Navigator<float> on the
# Cortex-M4 image under -icount shift=0, where SysTick counts instructions. Two images:
# insole_fw_qemu_pipeline (the product's code, the figure of record) and insole_fw_qemu_bench
# (the core's stage hooks compiled in: the per-stage breakdown and the dense predict). Both
# images' pose records must equal the host float reference's bit for bit. Fails when the
# pipeline's mean or max instructions per frame exceed the targets or the navigation state's RAM
# exceeds its budget (the counts are deterministic under -icount: no timing noise).
#   run_bench.sh --insole BIN --link-tool BIN --ref BIN [--scenario JSON] [--seconds 60]
#                [--source DIR] [--build-dir DIR] [--work DIR]
#                [--max-mean 12000] [--max-frame 40000] [--max-state-bytes 16384]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
insole="" tool="" ref="" scenario="" seconds=60 build="" work=""
max_mean=12000 max_frame=40000 max_state=16384
while [ $# -gt 0 ]; do
  case "$1" in
    --insole) insole="$2"; shift 2 ;;
    --link-tool) tool="$2"; shift 2 ;;
    --ref) ref="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --source) src="$2"; shift 2 ;;
    --build-dir) build="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --max-mean) max_mean="$2"; shift 2 ;;
    --max-frame) max_frame="$2"; shift 2 ;;
    --max-state-bytes) max_state="$2"; shift 2 ;;
    *) echo "run_bench.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$insole" ] && [ -n "$tool" ] && [ -n "$ref" ] || { echo "run_bench.sh: --insole, --link-tool and --ref are required" >&2; exit 2; }
scenario="${scenario:-$src/sim/scenarios/office.json}"
build="${build:-$src/build/stm32f405}"
work="${work:-$(mktemp -d)}"
mkdir -p "$work"

"$here/cross_build.sh" "$src" "$build" insole_fw_qemu_pipeline insole_fw_qemu_bench >/dev/null
"$insole" sim "$scenario" -o "$work/walk.lcm" >/dev/null 2>"$work/sim.log" || { cat "$work/sim.log" >&2; exit 1; }
"$tool" board-file "$work/walk.lcm" -o "$work/raw.bin" --seconds "$seconds"
"$ref" run-raw "$work/raw.bin" -o "$work/pose_host.bin"

# boot IMAGE POSE_OUT LOG
boot() {
  rm -f "$work/$2"
  set +e
  (cd "$work" && timeout 600 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
     -icount shift=0 -semihosting-config enable=on,target=native,arg=fw,arg=raw.bin,arg="$2" \
     -kernel "$1") > "$work/$3" 2>&1
  local rc=$?
  set -e
  if [ $rc -ne 0 ]; then cat "$work/$3"; echo "run_bench.sh: qemu ($1) exited with $rc" >&2; exit 1; fi
}
boot "$build/bin/insole_fw_qemu_pipeline.elf" pose_pipeline.bin pipeline.log
boot "$build/bin/insole_fw_qemu_bench.elf" pose_bench.bin bench.log
status=0
for im in pipeline bench; do
  echo "$im image against the host reference:"
  "$ref" compare "$work/pose_host.bin" "$work/pose_$im.bin" --bit-identical || status=1
done
grep -h "^bench: \(hooks\|fusion frames\|stack\)" "$work/pipeline.log"

# SysTick ticks -> instructions with each image's own calibration loop (2e6 instructions).
awk -v max_mean="$max_mean" -v max_frame="$max_frame" -v max_state="$max_state" '
  /calib_ticks_per_2M_instructions/ { k = 2e6 / $3 }
  /systick_per_frame/ { mean = $4 / 1000 * k; mx = $8 * k }
  /nav_bytes/ { nav = $7; fus = $9 }
  END {
    if (k <= 0) { print "run_bench.sh: no figures from the pipeline image"; exit 1 }
    printf "full 8-IMU pipeline (raw frame -> fused sample -> navigator), instructions per frame: mean %.0f, max %.0f (targets: mean <= %d, max <= %d)\n", mean, mx, max_mean, max_frame
    printf "navigation state RAM: Navigator<float> %d B + ArrayFusion<float> %d B = %d B (target <= %d B)\n", nav, fus, nav + fus, max_state
    bad = 0
    if (mean > max_mean) { printf "run_bench.sh: FAIL mean %.0f > %d instructions per frame\n", mean, max_mean; bad = 1 }
    if (mx > max_frame) { printf "run_bench.sh: FAIL max %.0f > %d instructions per frame\n", mx, max_frame; bad = 1 }
    if (nav + fus > max_state) { printf "run_bench.sh: FAIL navigation state %d B > %d B\n", nav + fus, max_state; bad = 1 }
    exit bad }' "$work/pipeline.log" || status=1

awk 'BEGIN {n=0}
     /calib_ticks_per_2M_instructions/ {c=$3}
     /systick_per_frame/ {tot=$4/1000}
     / stage / {name[n]=$3; mean[n]=$5/1000; max[n]=$7; n++}
     /predict_dense/ {dn=$4; sm=$6/1000; sx=$8; dm=$10/1000; dx=$12}
     END { if (c <= 0 || n == 0) exit 1; k = 2e6 / c
           printf "per-stage instructions per frame (benchmark image, hooks compiled in; mean over all frames, max of one frame):\n"
           printf "  %-14s %8s %8s\n", "stage", "mean", "max"
           for (i = 0; i < n; i++) { printf "  %-14s %8.0f %8.0f\n", name[i], mean[i]*k, max[i]*k; s += mean[i] }
           printf "  %-14s %8.0f %8s   (navigator bookkeeping, output, the hooks themselves)\n", "other", (tot - s)*k, "-"
           printf "  %-14s %8.0f %8s\n", "total", tot*k, "-"
           printf "predict on %d frames: structured mean %.0f max %.0f, dense mean %.0f max %.0f instructions: dense/structured %.2f\n", dn, sm*k, sx*k, dm*k, dx*k, (sm > 0 ? dm/sm : 0) }' \
  "$work/bench.log" || { echo "run_bench.sh: no per-stage figures in $work/bench.log" >&2; status=1; }
exit $status
