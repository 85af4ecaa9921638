#!/usr/bin/env python3
"""Stance detection across gaits (docs/results.md#stance-gaits): `tools/stance-cv eval` with the
defaults on gx5_hallway (own/, own_obsolete/, llio/), pyshoe_vicon and mti_g710_foot, and one
claim per argument:
  gx5       every gx5 trial with ground-control points: steps detected within +/-3 % (at least
            +/-1) of the steps walked
  vicon     both halves of pyshoe_vicon (A: even, B: odd positions): median ARMSE <= 1.5 x that
            half's median best_error
  mti       every outdoor straight walk and run of mti_g710_foot: distance within 5 % of the
            GNSS path length
  run       the outdoor run whose back-swing passes the stance test (mti_g710_foot
            straight_run_50_foot1): distance within 5 % of the GNSS path, and at least 10
            mid-swing stances refused by the false-stance guard, named in the replay's summary
            (-33 % and 16 mid-swing stances used without the guard; docs/results.md#false-stance)
  fast      the two gx5 walks that speed up, whose rolling stances only the stride floor finds:
            own/34 at least 20 of its 24 steps, own/38 at least 48 of its 60 (the power law alone
            finds 8 and 31), and their stride-point RMSE below 3 m and 12 m (15 and 29 m without)
Exit 1 when the claim fails, 77 when the data sets are missing."""
import os
import sys

import realdata_common  # noqa: F401  (puts tools/py on the path via PYTHONPATH, set by ctest)
from realdata_common import datasets_dir, insole_bin, workdir
from insole_tools import stance_cv

claim = sys.argv[1] if len(sys.argv) > 1 else 'gx5'
sets = {'gx5': 'gx5', 'vicon': 'pyshoe', 'mti': 'mti', 'run': 'mti', 'fast': 'gx5'}.get(claim)
if sets is None:
    print('usage: run_stance_gaits.py gx5|vicon|mti|run|fast')
    sys.exit(2)
root = os.path.dirname(datasets_dir({'gx5': 'gx5_hallway', 'pyshoe': 'pyshoe_vicon', 'mti': 'mti_g710_foot'}[sets]))
recs = stance_cv.recordings(root, {sets})
# fast: (steps at least, RMSE below) per trial; measured 22 / 1.21 m and 57 / 3.06 m at the defaults
FAST = {'own/34': (20, 3.0), 'own/38': (48, 12.0)}
RUN = 'foot_run_outdoor/2022_1_12_straight_run_50_foot1'
if claim == 'run':
    recs = [r for r in recs if r[1] == RUN]
    if not recs:
        print('stance_gaits run: want mti_g710_foot %s, not found' % RUN)
        sys.exit(1)
if claim == 'fast':
    recs = [r for r in recs if r[1] in FAST]
    if len(recs) != len(FAST):
        print('stance_gaits fast: want gx5 trials %s, found %s' % (', '.join(FAST), ', '.join(r[1] for r in recs)))
        sys.exit(1)
rows = stance_cv.evaluate(insole_bin(), workdir('stance_gaits'), recs, os.environ.get('INSOLE_CONFIG'), claim)
stance_cv.print_rows(rows)
ok = True
if claim == 'gx5':
    bad = [r['name'] for r in rows if not r['steps_ok']]
    ok = len(rows) > 0 and not bad
    print('gx5: steps within +/-3 %% (at least +/-1) on %d of %d trials%s: %s' % (
        len(rows) - len(bad), len(rows), (' (outside: %s)' % ', '.join(bad)) if bad else '', 'PASS' if ok else 'FAIL'))
elif claim == 'fast':
    for r in rows:
        need, rmse = FAST[r['name']]
        good = r['detected'] >= need and r['rmse_m'] < rmse
        ok = ok and good
        print('%s: %d steps detected (at least %d of %d walked), stride-point RMSE %.2f m (bound %.0f m): %s' % (
            r['name'], r['detected'], need, r['walked'], r['rmse_m'], rmse, 'PASS' if good else 'FAIL'))
    ok = ok and len(rows) == len(FAST)
elif claim == 'vicon':
    for h, rs in sorted(stance_cv.halves(rows).items()):
        s = stance_cv.summary(rs)
        good = s['pyshoe_median_armse_m'] <= 1.5 * s['pyshoe_median_best_m']
        ok = ok and good
        print('half %s (%d trials): median ARMSE %.3f m vs 1.5 x median best_error %.3f m: %s' % (
            h, s['pyshoe_trials'], s['pyshoe_median_armse_m'], 1.5 * s['pyshoe_median_best_m'], 'PASS' if good else 'FAIL'))
elif claim == 'run':
    r = rows[0] if rows else {}
    refused = r.get('refused', 0)
    ok = 'dist_err' in r and abs(r['dist_err']) <= 0.05 and refused >= 10
    print('%s: distance %.1f m against the GNSS path %.1f m (%+.1f %%, bound 5 %%), %d mid-swing stances refused '
          '(at least 10): %s' % (RUN, r.get('distance_m', float('nan')), r.get('gnss_m', float('nan')),
                                  100 * r.get('dist_err', float('nan')), refused, 'PASS' if ok else 'FAIL'))
else:
    st = [r for r in rows if 'dist_err' in r]
    bad = [r['name'] for r in st if abs(r['dist_err']) > 0.05]
    ok = len(st) > 0 and not bad
    print('mti: distance within 5 %% of the GNSS path on %d of %d straight outdoor walks and runs%s: %s' % (
        len(st) - len(bad), len(st), (' (outside: %s)' % ', '.join(bad)) if bad else '', 'PASS' if ok else 'FAIL'))
sys.exit(0 if ok else 1)
