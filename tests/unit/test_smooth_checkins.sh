#!/usr/bin/env bash
# Two check-ins must make the pure-ZUPT track better, not worse (issue 23; docs/results.md#smoother,
# docs/notes/smoother.md): the simulated office (insole_v1, seed 1, 12 minutes, three loops that end
# at the start), check-ins at the origin at t = 0 and at the true end position (sigma 5 cm), smoothed
# with the default (the observability-constrained ZUPT) and with --zupt-heading navigator, the form
# that made the mall worse. Measured: landmark mean 1.06 m causal, 0.82 navigator form, 0.33
# constrained; max 2.98, 1.58, 0.85 m.
set -euo pipefail
B=$1; D=$2; mkdir -p "$D"; cd "$D"
"$B" sim office --seed 1 -o office.lcm --truth office_truth.csv 2>/dev/null
python3 - office_truth.csv checkins.csv <<'PY'
import sys
last = open(sys.argv[1]).read().strip().splitlines()[-1].split(',')
with open(sys.argv[2], 'w') as f:
    f.write('t_s,north_m,east_m,down_m,sigma_n_m,sigma_e_m,sigma_d_m,label\n')
    f.write('0,0,0,0,0.05,0.05,0.05,start\n')
    f.write('%s,%s,%s,%s,0.05,0.05,0.05,end\n' % tuple(last[:4]))
PY
"$B" smooth office.lcm -o constrained.csv --causal-csv causal.csv --checkins checkins.csv 2>/dev/null
"$B" smooth office.lcm -o navigator.csv --checkins checkins.csv --zupt-heading navigator 2>/dev/null
# Without check-ins the default is the constrained form too (results.md#smoother-choice): the same
# track as asking for it. Measured on this walk: landmark mean 1.25 m, against 1.06 causal and
# 1.09 in the navigator form (worse here; the choice was made on the mall's seeds 6-10).
"$B" smooth office.lcm -o nocheckin_default.csv 2>/dev/null
"$B" smooth office.lcm -o nocheckin_constrained.csv --zupt-heading constrained 2>/dev/null
cmp -s nocheckin_default.csv nocheckin_constrained.csv \
  || { echo "FAIL: without check-ins the default is not the constrained ZUPT"; exit 1; }
for k in causal navigator constrained nocheckin_default; do
  "$B" eval --truth office_truth.csv $k.csv -o $k.json >/dev/null 2>&1
done
# A bad --zupt-heading is refused by name (exit 2), before any output is written.
rc=0; "$B" smooth office.lcm -o bad.csv --zupt-heading sideways 2>bad.err || rc=$?
[ "$rc" = 2 ] && grep -q -- "--zupt-heading must be 'constrained' or 'navigator', got 'sideways'" bad.err && [ ! -e bad.csv ] \
  || { echo "FAIL: --zupt-heading sideways: exit $rc, $(cat bad.err)"; exit 1; }
rc=0; "$B" smooth office.lcm -o bad.csv --heading-offset later 2>bad.err || rc=$?
[ "$rc" = 2 ] && grep -q -- "--heading-offset must be 'final' or 'causal', got 'later'" bad.err && [ ! -e bad.csv ] \
  || { echo "FAIL: --heading-offset later: exit $rc, $(cat bad.err)"; exit 1; }
rm -f office.lcm ./*.csv
python3 - <<'PY'
import json, sys
r = {k: json.load(open(k + '.json')) for k in ('causal', 'navigator', 'constrained', 'nocheckin_default')}
for k, j in r.items():
    print('%-12s landmark mean %.2f m, max %.2f m, final heading error %+.2f deg'
          % (k, j['landmark_mean_m'], j['landmark_max_m'], j['final_heading_error_deg']))
c, n, s = r['causal'], r['navigator'], r['constrained']
ok = True
# The issue's own bars: mean at least 25 % and max at least 50 % below causal with the check-ins.
if not s['landmark_mean_m'] <= 0.75 * c['landmark_mean_m']:
    print('FAIL: constrained mean not 25 % below causal'); ok = False
if not s['landmark_max_m'] <= 0.5 * c['landmark_max_m']:
    print('FAIL: constrained max not 50 % below causal'); ok = False
if not s['landmark_mean_m'] < n['landmark_mean_m']:
    print('FAIL: the constrained ZUPT is not better than the navigator form'); ok = False
sys.exit(0 if ok else 1)
PY
