#!/usr/bin/env bash
# insole calibrate's two gates. The residual gate: the clean calibration loop passes (RMS radial
# residual well under the default 10 % of the fitted radius), the same loop walked past strong
# steel (magdisturb over most of its path) is refused with a message that names the figure and the
# limit, exits non-zero and writes nothing. The heading gate (the calibrated stance headings
# against the gyro's, default 0.7 deg RMS): the clean loop's ellipse fit passes and reports the
# figure, the paper's max/min fit of the same loop (about 2.7 deg) and the ellipse fit of a loop
# in the quiet building (quiet preset, seed 1: about 3.6 deg, residual 4 %, which the residual
# gate alone accepted) are refused naming the figure and the limit.
set -uo pipefail
B=$1; D=$2; mkdir -p "$D"; cd "$D" || exit 1
"$B" sim calibration_loop -o clean.lcm --truth clean_truth.csv 2>/dev/null || { echo "sim failed"; exit 1; }
"$B" sim calibration_loop -o steel.lcm --truth steel_truth.csv --fault magdisturb:2-21 2>/dev/null || { echo "sim failed"; exit 1; }
"$B" sim calibration_loop --environment quiet --seed 1 -o quiet.lcm 2>/dev/null || { echo "sim failed"; exit 1; }
fail=0
# The heading gate.
if ! "$B" calibrate clean.lcm -o clean_h.json 2>err.txt; then echo "FAIL clean loop refused: $(cat err.txt)"; fail=1; fi
h=$(python3 -c "import json;print(json.load(open('clean_h.json'))['gyro_heading_error_deg'])" 2>/dev/null || echo 99)
if python3 -c "import sys; sys.exit(0 if float('$h') < 0.5 else 1)" && grep -q "heading error against the gyro" err.txt; then
  echo "ok   clean loop (ellipse): heading error against the gyro $h deg"
else echo "FAIL clean loop (ellipse): heading error against the gyro $h deg (bound 0.5) or not reported: $(cat err.txt)"; fail=1; fi
for c in "clean.lcm --method paper" "quiet.lcm"; do
  rm -f h.json
  if "$B" calibrate ${c} -o h.json 2>err.txt; then echo "FAIL $c accepted: $(tail -1 err.txt)"; fail=1; continue; fi
  if ! grep -q "refusing to calibrate: the calibrated heading leaves the gyro's by .* deg RMS (limit 0.70 deg, --max-heading-error-deg" err.txt || [ -e h.json ]; then
    echo "FAIL $c: message was: $(cat err.txt)"; fail=1; continue
  fi
  echo "ok   $c refused: $(grep -o 'leaves the gyro.s by [0-9.]* deg' err.txt)"
done
"$B" calibrate quiet.lcm -o loose_h.json --max-heading-error-deg 20 2>/dev/null || { echo "FAIL loose heading limit refused"; fail=1; }
if "$B" calibrate clean.lcm -o x.json --max-heading-error-deg 0 2>err.txt || ! grep -q "max-heading-error-deg must be positive" err.txt; then
  echo "FAIL bad --max-heading-error-deg: $(cat err.txt)"; fail=1
fi
# The residual gate (the heading gate opened for the paper's method).
for m in ellipse paper; do
  rm -f clean_$m.json
  if ! "$B" calibrate clean.lcm -o clean_$m.json --method $m --max-heading-error-deg 10 2>err.txt; then
    echo "FAIL clean loop ($m) refused: $(cat err.txt)"; fail=1; continue
  fi
  pct=$(python3 -c "import json;print(json.load(open('clean_$m.json'))['radius_residual_pct'])")
  # ellipse fits the clean loop to ~0.2 %, the paper's max/min method to ~5.5 %
  if ! python3 -c "import sys; sys.exit(0 if float('$pct') < 7.0 else 1)"; then
    echo "FAIL clean loop ($m): residual $pct % (bound 7 %)"; fail=1; continue
  fi
  echo "ok   clean loop ($m): residual $pct % of the radius"
  rm -f steel_$m.json
  if "$B" calibrate steel.lcm -o steel_$m.json --method $m 2>err.txt; then
    echo "FAIL disturbed loop ($m) accepted: $(tail -1 err.txt)"; fail=1; continue
  fi
  if ! grep -q "steel.lcm: refusing to calibrate: bad fit: RMS radial residual .* % of the fitted radius .* (limit 10.0 %, --max-residual-pct)" err.txt; then
    echo "FAIL disturbed loop ($m): message was: $(cat err.txt)"; fail=1; continue
  fi
  if [ -e steel_$m.json ]; then echo "FAIL disturbed loop ($m): a calibration was written"; fail=1; continue; fi
  echo "ok   disturbed loop ($m): $(grep -o 'bad fit.*' err.txt | head -c 150)"
done
# The limit is an argument: a loose one accepts the disturbed loop, a bad value is a usage error.
"$B" calibrate steel.lcm -o loose.json --method ellipse --max-residual-pct 1000 --max-heading-error-deg 1000 2>/dev/null || { echo "FAIL loose limit refused"; fail=1; }
if "$B" calibrate clean.lcm -o x.json --max-residual-pct -1 2>err.txt || ! grep -q "max-residual-pct must be positive" err.txt; then
  echo "FAIL bad --max-residual-pct: $(cat err.txt)"; fail=1
fi
exit $fail
