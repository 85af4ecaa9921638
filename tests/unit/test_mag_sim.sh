#!/usr/bin/env bash
# Magnetic heading aid on the simulator: calibration walk -> calibration (ellipse fit <= 2 deg RMS
# against the true heading), refusal on too little coverage, invalid calib file, then a short
# office run where 'proposed' ends with a smaller heading error than 'zupt'.
set -euo pipefail
B=$1; D=$2; mkdir -p "$D"; cd "$D"
echo '{"mag":{"declination_rad":0.05235987755982989}}' > decl.json
"$B" sim calibration_loop -o cal.lcm --truth cal_truth.csv 2>/dev/null
"$B" calibrate cal.lcm -o cal.json --method ellipse --config decl.json --truth cal_truth.csv --min-stances 10
rms=$(python3 -c "import json;print(json.load(open('cal.json'))['truth_heading_error']['calibrated_rms_deg'])")
python3 -c "import sys; sys.exit(0 if $rms <= 2.0 else 1)" || { echo "ellipse heading RMS $rms > 2 deg"; exit 1; }
# The paper's max/min method and the 3-D ellipsoid fit beside it, on the same loop: the paper
# reports its method within 5 deg of the gyro heading; the constrained ellipse fit is the best.
for m in paper ellipsoid; do
  # (the paper's method leaves about 2.7 deg against the gyro, over the default heading gate)
  "$B" calibrate cal.lcm -o cal_$m.json --method $m --config decl.json --truth cal_truth.csv --min-stances 10 \
    --max-heading-error-deg 10 2>/dev/null
done
python3 - "$rms" <<'PY'
import json, sys
e = float(sys.argv[1])
p, q = (json.load(open('cal_%s.json' % m))['truth_heading_error']['calibrated_rms_deg'] for m in ('paper', 'ellipsoid'))
print('calibration_loop heading error after calibration: ellipse %.2f deg, paper %.2f deg, ellipsoid %.2f deg RMS' % (e, p, q))
assert p <= 5.0, 'paper method %.2f deg > 5 deg' % p
assert e <= p and e <= q, 'the ellipse fit is not the best'
PY
if "$B" calibrate cal.lcm -o x.json --min-coverage-deg 359 --min-stances 10 2>err.txt; then echo "no refusal"; exit 1; fi
grep -q "refusing to calibrate" err.txt
echo '{"format":"insole-magcal/1","kind":"planar","offset_ut":[1]}' > bad.json
if "$B" replay cal.lcm -o x.csv --calib bad.json 2>err.txt; then echo "bad calib accepted"; exit 1; fi
grep -q "invalid calibration file" err.txt
"$B" sim office -o office.lcm --truth office_truth.csv 2>/dev/null
for m in zupt proposed; do
  "$B" replay office.lcm -o office_$m.csv --method $m --calib cal.json --config decl.json 2>/dev/null
  "$B" eval --truth office_truth.csv office_$m.csv -o office_$m.json >/dev/null 2>&1
done
python3 - <<'PY'
import json
z = abs(json.load(open('office_zupt.json'))['final_heading_error_deg'])
p = abs(json.load(open('office_proposed.json'))['final_heading_error_deg'])
print('office final heading error: zupt %.2f deg, proposed %.2f deg' % (z, p))
assert p < z, 'proposed does not beat zupt'
PY
# Start heading unknown (a guess 69 deg off): with mag.initial_heading_from_mag the first
# quasi-static stance sets it and the run ends as if the start heading had been known; without,
# every later heading measurement fails the gate and the guess stays.
for on in true false; do
  echo "{\"initial_yaw_rad\":1.2,\"mag\":{\"declination_rad\":0.05235987755982989,\"initial_heading_from_mag\":$on}}" > init_$on.json
  "$B" replay office.lcm -o office_init_$on.csv --method proposed --calib cal.json --config init_$on.json 2>init_$on.err
  "$B" eval --truth office_truth.csv office_init_$on.csv -o office_init_$on.json >/dev/null 2>&1
done
grep -q "start heading set from the magnetometer" init_true.err || { echo "no start heading from the magnetometer"; cat init_true.err; exit 1; }
python3 - <<'PY'
import json
ref = json.load(open('office_proposed.json'))
on, off = json.load(open('office_init_true.json')), json.load(open('office_init_false.json'))
print('start heading 69 deg off: with initial_heading_from_mag final heading %.2f deg, landmarks mean %.3f m; '
      'without %.2f deg, %.3f m; start heading known: %.3f m' % (
          on['final_heading_error_deg'], on['landmark_mean_m'], off['final_heading_error_deg'],
          off['landmark_mean_m'], ref['landmark_mean_m']))
assert abs(on['final_heading_error_deg']) <= 2.0, 'heading not recovered'
assert on['landmark_mean_m'] <= 1.5 * ref['landmark_mean_m'] + 0.1, 'landmarks worse than with a known start heading'
assert abs(off['final_heading_error_deg']) > 30.0, 'without the option the guess should stay'
PY
