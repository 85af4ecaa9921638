#!/usr/bin/env bash
# The proposed detector's advantage on a shortened mall (one loop of 827 m, seed 2, calibration by
# 'insole calibrate' on calibration_loop): ROC Pd >= 0.8 at Pfa <= 0.05 against the truth labels,
# iQSF's Pd on curved steps under half the proposed one's, and the proposed aid's mean landmark
# error <= 1.5 m and under half of pure ZUPT's. 'insole mag-noise' (robust mode) on the clean
# calibration field gives less than half the noise of the labelled indoor stances. The aid's
# figures are the detector's, with the consistency fall-back off (fall.json): its warm-up (the first
# 16 fixes only tested) lets the early gyro drift into the learnt offset, 0.93 -> 1.41 m on this
# loop (docs/results.md#new-user-path); the default's figure is printed beside.
set -euo pipefail
B=$1; SRC=$2; D=$3; mkdir -p "$D"; cd "$D"
echo '{"mag":{"declination_rad":0.05235987755982989}}' > decl.json
echo '{"mag":{"declination_rad":0.05235987755982989,"consistency_window":0}}' > fall.json
python3 -c "
import json; s=json.load(open('$SRC/sim/scenarios/mall.json')); s['name']='mall_1loop'; s['path']['loops']=1
s.pop('expect', None); json.dump(s, open('mall_1loop.json','w'))"
"$B" sim calibration_loop -o cal.lcm 2>/dev/null
"$B" calibrate cal.lcm -o cal.json --method ellipse --config decl.json 2>/dev/null
"$B" sim mall_1loop.json --seed 2 -o m.lcm --truth m_truth.csv 2>/dev/null
for m in zupt proposed; do
  "$B" replay m.lcm -o m_$m.csv --method $m --calib cal.json --config fall.json 2>/dev/null
  "$B" eval --truth m_truth.csv m_$m.csv -o m_$m.json >/dev/null 2>&1
done
"$B" replay m.lcm -o m_default.csv --method proposed --calib cal.json --config decl.json 2>/dev/null
"$B" eval --truth m_truth.csv m_default.csv -o m_default.json >/dev/null 2>&1
"$B" roc m.lcm --truth m_truth.csv -o . --calib cal.json --config decl.json >/dev/null 2>roc.txt
"$B" mag-noise cal.lcm --calib cal.json --config decl.json -o noise.json >/dev/null 2>>roc.txt  # robust, no truth
cat roc.txt
python3 - <<'PY'
import json, math
r = json.load(open('roc.json')); z = json.load(open('m_zupt.json')); p = json.load(open('m_proposed.json'))
n = r['noise_from_labelled_stances']; c = json.load(open('noise.json'))['mag']
pd, pdc, ipc = r['proposed']['pd_at_pfa_bound'], r['proposed']['pd_curved_at_pfa_bound'], r['iqsf']['pd_curved_at_pfa_bound']
print('ROC at Pfa<=0.05: proposed Pd %.3f (curved %.3f), iqsf curved %.3f' % (pd, pdc, ipc))
print('landmarks mean: zupt %.2f m, proposed %.2f m (max %.2f m); with the consistency fall-back (the default) %.2f m' % (
    z['landmark_mean_m'], p['landmark_mean_m'], p['landmark_max_m'], json.load(open('m_default.json'))['landmark_mean_m']))
assert pd >= 0.8, 'proposed Pd %.3f < 0.8 at Pfa <= 0.05' % pd
assert ipc < 0.5 * pdc, 'iQSF does not collapse on curves: %.3f vs %.3f' % (ipc, pdc)
assert p['landmark_mean_m'] <= 1.5, 'proposed mean landmark error %.2f m > 1.5 m' % p['landmark_mean_m']
assert p['landmark_mean_m'] < 0.5 * z['landmark_mean_m'], 'proposed not under half of zupt'
assert 0.2 < math.degrees(n['sigma_psi_rad']) < 3 and 0 < n['sigma_mag_ut'] < 2, 'labelled noise implausible: %s' % n
# the clean calibration field is far quieter than the indoor quasi-static stances
assert 0 < c['sigma_psi_rad'] < 0.5 * n['sigma_psi_rad'], 'robust clean-field noise implausible: %s' % c
PY
