#!/usr/bin/env bash
# Uninitialised reads, which AddressSanitizer and UBSan do not see: the navigator's whole data path
# (array fusion, strapdown, EKF, SHOE, stance magnetic features with the array spread, the three
# detectors with the gradient term on, the start heading set from the magnetometer, the heading
# update) and the calibration, under valgrind memcheck on the optimised host build. A short
# simulated walk that starts in a stance (as every recording does) and a calibration loop.
#   test_memcheck.sh INSOLE_BIN WORKDIR
# Exit 77 (ctest: skipped) without valgrind; tools/bootstrap installs it.
set -euo pipefail
bin="${1:?usage: test_memcheck.sh INSOLE_BIN WORKDIR}"
work="${2:?usage: test_memcheck.sh INSOLE_BIN WORKDIR}"
if ! command -v valgrind >/dev/null; then
  echo "SKIP: valgrind not installed (apt-get install valgrind; tools/bootstrap does)"
  exit 77
fi
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/sim/scenarios/straight.json"
mkdir -p "$work"
cd "$work"
# The straight scenario cut to 36 m (30 strides, about 35 s): valgrind runs the navigator some
# 50 times slower, and the 100 m walk made this the longest test of the host stage.
# (the path, its landmarks at 50 and 100 m and the expected distance, all halved or more)
sed -e 's/"length_m": 100.0/"length_m": 36.0/' -e 's/"at_m": 50.0/"at_m": 18.0/' -e 's/"at_m": 100.0/"at_m": 36.0/' \
    -e 's/"distance_m": 100.0/"distance_m": 36.0/' "$src" > straight36.json
[ "$(grep -c -e '"length_m": 36.0' -e '"at_m": 18.0' -e '"at_m": 36.0' -e '"distance_m": 36.0' straight36.json)" -eq 4 ] ||
  { echo "FAIL: could not shorten $src (its length or landmarks changed?)"; exit 1; }
"$bin" sim straight36.json -o walk.lcm --truth walk_truth.csv
"$bin" sim calibration_loop -o cal.lcm --truth cal_truth.csv 2>/dev/null
echo '{"mag": {"gradient_term": true, "initial_heading_from_mag": true, "declination_rad": 0.05235987755982989}}' > grad.json
vg=(valgrind -q --error-exitcode=99 --track-origins=yes)
fail=0
check() {  # name, then the insole command line
  local name="$1"
  shift
  local rc=0
  "${vg[@]}" "$bin" "$@" > "$name.out" 2> "$name.err" || rc=$?
  if [ "$rc" -eq 99 ] || grep -q '^==[0-9]*== ' "$name.err"; then
    echo "FAIL $name: valgrind reports:"
    grep '^==[0-9]*== ' "$name.err" | head -30
    fail=1
  elif [ "$rc" -ne 0 ]; then
    echo "FAIL $name: exit $rc"
    tail -5 "$name.err"
    fail=1
  else
    echo "ok   $name"
  fi
}
check calibrate calibrate cal.lcm -o calib.json --method ellipse --config grad.json
check replay_double replay walk.lcm -o walk.csv --method proposed --calib calib.json --config grad.json \
  --detector-csv walk_det.csv
check replay_float replay walk.lcm -o walk_f.csv --method proposed --calib calib.json --config grad.json --float
# The walk must have exercised the spread: stances with magnetic features.
stances=$(($(wc -l < walk_det.csv) - 1))
if [ "$stances" -lt 20 ]; then
  echo "FAIL: only $stances stances with magnetic features in walk_det.csv"
  fail=1
fi
[ "$fail" -eq 0 ] && echo "memcheck: no uninitialised read or invalid access in calibrate and replay ($stances stances)"
exit "$fail"
