#!/usr/bin/env bash
# Fixed-point detectors against the float ones on the simulated mall.
#   run_fixed_agree.sh --insole BIN --agree BIN [--source DIR] [--work DIR] [--loops 3] [--seed 1]
#                      [--qemu] [--build-dir DIR] [--vectors FILE] [--config PARAMS.json]
# Simulates the mall (its first LOOPS loops; 3 = the whole scenario), runs insole_fixed_agree on
# the host (asserts >= 99.9 % agreement of the SHOE decisions over samples and of the proposed
# GLRT over steps), and with --qemu replays the same vectors on the Cortex-M4 image
# insole_fw_qemu_fixed under qemu-system-arm -M netduinoplus2, which asserts the same bounds and
# bit-identity of its fixed-point decisions with the host's. --vectors FILE: skip the simulation and
# the host check and replay FILE (written by an earlier run) on the Cortex-M4. --config: detector
# parameters for both (e.g. the gradient term on); the vectors carry them to the Cortex-M4.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
insole="" agree="" work="" loops=3 seed=1 qemu=0 build="" vectors="" config=()
while [ $# -gt 0 ]; do
  case "$1" in
    --insole) insole="$2"; shift 2 ;;
    --agree) agree="$2"; shift 2 ;;
    --source) src="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --loops) loops="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --qemu) qemu=1; shift ;;
    --build-dir) build="$2"; shift 2 ;;
    --vectors) vectors="$2"; shift 2 ;;
    --config) config=(--config "$2"); shift 2 ;;
    *) echo "run_fixed_agree.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$vectors" ] || { [ -n "$insole" ] && [ -n "$agree" ]; } || { echo "run_fixed_agree.sh: --insole and --agree are required" >&2; exit 2; }
work="${work:-$(mktemp -d)}"
mkdir -p "$work"

if [ -n "$vectors" ]; then
  [ -s "$vectors" ] || { echo "run_fixed_agree.sh: $vectors: no vectors (run without --vectors first)" >&2; exit 1; }
  cp "$vectors" "$work/mall_fixed.bin"
  qemu=1
else
scen="$work/mall_${loops}loops.json"
sed "s/\"loops\": 3,/\"loops\": $loops,/" "$src/sim/scenarios/mall.json" > "$scen"
grep -q "\"loops\": $loops," "$scen" || { echo "run_fixed_agree.sh: could not set loops in mall.json" >&2; exit 1; }
"$insole" sim "$scen" -o "$work/mall.lcm" --seed "$seed" 2>&1 | grep -v '% simulated' || true
[ -s "$work/mall.lcm" ] || { echo "run_fixed_agree.sh: insole sim wrote no recording" >&2; exit 1; }
"$agree" "$work/mall.lcm" --export "$work/mall_fixed.bin" "${config[@]}"
fi
[ "$qemu" = 1 ] || exit 0

build="${build:-$src/build/stm32f405}"
"$here/cross_build.sh" "$src" "$build" insole_fw_qemu_fixed >/dev/null
elf="$build/bin/insole_fw_qemu_fixed.elf"
set +e
(cd "$work" && timeout 600 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
   -icount shift=0 \
   -semihosting-config enable=on,target=native,arg=fw,arg=mall_fixed.bin \
   -kernel "$elf") > "$work/qemu.log" 2>&1
rc=$?
set -e
cat "$work/qemu.log"
# SysTick ticks -> instructions with the image's own calibration loop (2e6 instructions).
awk '/calib_ticks_per_2M_instructions/ {c=$3}
     /ticks_per_call/ {n[$3]=$5}
     END { if (c > 0) for (k in n) printf "instructions per call on the Cortex-M4: %s %.0f\n", k, n[k]*2e6/c }' "$work/qemu.log" | sort
if [ $rc -ne 0 ]; then echo "run_fixed_agree.sh: qemu exited with $rc" >&2; exit 1; fi
grep -q "fixed: PASS" "$work/qemu.log" || { echo "run_fixed_agree.sh: the Cortex-M4 check did not pass" >&2; exit 1; }
