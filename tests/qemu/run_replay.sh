#!/usr/bin/env bash
# QEMU replay test: the Cortex-M4 image (netduinoplus2 replay variant) against the host float
# reference on the same simulated walk. Prints the largest pose difference and the navigator's
# instructions per frame; fails when a position differs by more than the tolerance. With
# --python, also checks the image's CAN output (candump via semihosting) against the host's with
# cantools (tests/qemu/check_can.py). The full 8-IMU pipeline's instruction counts (fusion
# included, per-stage breakdown, dense predict) are tests/qemu/run_bench.sh's.
#   run_replay.sh --ref BUILD/bin/insole_replay_ref [--source DIR] [--work DIR] [--seconds 60]
#                 [--build-dir DIR] [--tolerance-m 0.001] [--python VENV/bin/python] [--bit-identical]
# --bit-identical: every pose record must equal the host's bit for bit (the core's own
# deterministic math, firmware/nav/include/insole/nav/detmath.hpp, makes them so).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
ref="" work="" seconds=60 build="" tol=0.001 python="" exact=""
while [ $# -gt 0 ]; do
  case "$1" in
    --ref) ref="$2"; shift 2 ;;
    --source) src="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --build-dir) build="$2"; shift 2 ;;
    --tolerance-m) tol="$2"; shift 2 ;;
    --python) python="$2"; shift 2 ;;
    --bit-identical) exact="--bit-identical"; shift ;;
    *) echo "run_replay.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$ref" ] || { echo "run_replay.sh: --ref is required" >&2; exit 2; }
build="${build:-$src/build/stm32f405}"
work="${work:-$(mktemp -d)}"
mkdir -p "$work"

# The cross image: configure with the preset when the build tree is missing, then bring it up to date.
"$here/cross_build.sh" "$src" "$build" insole_fw_qemu_replay >/dev/null
elf="$build/bin/insole_fw_qemu_replay.elf"

"$ref" make -o "$work/imu.bin" --seconds "$seconds"
"$ref" run "$work/imu.bin" -o "$work/pose_host.bin" --candump "$work/can_host.candump"

# boot IMAGE POSE_OUT CANDUMP_OUT LOG
boot() {
  rm -f "$work/$2" "$work/$3"
  set +e
  (cd "$work" && timeout 600 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
     -icount shift=0 \
     -semihosting-config enable=on,target=native,arg=fw,arg=imu.bin,arg="$2",arg="$3" \
     -kernel "$1") > "$work/$4" 2>&1
  local rc=$?
  set -e
  cat "$work/$4"
  if [ $rc -ne 0 ]; then echo "run_replay.sh: qemu ($1) exited with $rc" >&2; exit 1; fi
}
# No heap in either image: nothing that could allocate is linked (malloc, sbrk, operator new).
nm_tool="$(dirname "$(command -v arm-none-eabi-g++)")/arm-none-eabi-nm"
for image in "$elf" "$build/bin/insole_fw_qemu_bench.elf" "$build/bin/insole_fw_qemu_pipeline.elf" "$build/bin/insole_fw_heel.elf"; do
  [ -f "$image" ] || continue
  heap_syms="$("$nm_tool" "$image" | awk '$3 ~ /^(_?malloc|_malloc_r|_sbrk|_sbrk_r|_Znwj|_Znaj|_Znwm|_Znam|calloc|realloc)$/ {print $3}' | tr '\n' ' ')"
  if [ -n "$heap_syms" ]; then echo "run_replay.sh: $(basename "$image") links heap functions: $heap_syms" >&2; exit 1; fi
  echo "heap: $(basename "$image") links no allocator (heap usage 0 B)"
done

boot "$elf" pose_qemu.bin can_qemu.candump qemu.log

# SysTick ticks -> instructions with the image's own calibration loop (2e6 instructions).
awk '/calib_ticks_per_2M_instructions/ {c=$3}
     /systick_per_frame/ {m=$4; mn=$6; mx=$8}
     END { if (c > 0) printf "instructions per navigator frame: mean %.0f, min %.0f, max %.0f (%.3f SysTick ticks per instruction)\n", m*2e6/c, mn*2e6/c, mx*2e6/c, c/2e6 }' "$work/qemu.log"

status=0
"$ref" compare "$work/pose_host.bin" "$work/pose_qemu.bin" --tolerance-m "$tol" $exact || status=1

if [ -n "$python" ]; then
  "$python" "$here/check_can.py" --dbc "$src/firmware/protocol/insole.dbc" --host "$work/can_host.candump" \
    --qemu "$work/can_qemu.candump" --poses "$work/pose_host.bin" || status=1

fi
exit $status
