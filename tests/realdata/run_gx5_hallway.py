#!/usr/bin/env python3
"""GX5 hallway: per-trial stride-point RMSE against the ground-control points (no bound; fails on
import/replay errors or NaN). Also fails unless the replay's "start was not still" warning
(docs/algorithms.md#coarse-alignment) flags trial 33, whose first second is fidgeting, and not the still
starts of trials 31 and 36.

--mag: also the magnetic heading aids against pure ZUPT on every trial with GCPs (calibrated from
the trial's own stances, replayed on the raw field, --calib identity, where the calibration is refused); fails when the proposed method is worse than pure ZUPT by more than 5 %
on any trial. --mag-better: also fails unless it is better on average. --mag-all: qsf and iqsf
too (not in the ctest, to keep it short)."""
import glob
import json
import os
import sys
import realdata_common
from realdata_common import datasets_dir, workdir, import_and_replay, score, table, mag_compare, mag_table, report_if_aid_idle

mag = bool({'--mag', '--mag-better', '--mag-all'} & set(sys.argv[1:]))
need_better = '--mag-better' in sys.argv[1:]
mag_rows = []

d = datasets_dir('gx5_hallway')
wd = workdir('gx5_hallway')
rows, failed = [], False
starts = {}
for f in sorted(glob.glob(os.path.join(d, 'own', '*.csv')) + glob.glob(os.path.join(d, 'own_obsolete', '*.csv'))):
    name = os.path.basename(f)
    trial = name.replace('SensorConnectData_', '').replace('.csv', '')
    try:
        rec, traj, truth = import_and_replay('gx5_hallway', f, wd)
    except Exception as e:  # noqa: BLE001 - report and go on with the other trials
        print('FAIL %s: %s' % (name, e))
        failed = True
        continue
    start = 'not still' if realdata_common.start_not_still(realdata_common.last_replay_stderr) else 'still'
    starts[trial] = start
    if truth is None:
        r = score.score_loop(traj)
        rows.append({'trial': name, 'start': start, 'gcps': 0, 'note': 'no valid GCPs; stance phases %d' % r['strides']})
        continue
    r = score.score_gx5(traj, truth)
    if mag:
        try:
            m = mag_compare(rec, wd, traj, lambda t, g=truth: score.score_gx5(t, g)['rmse_m'],
                            ('proposed', 'qsf', 'iqsf') if '--mag-all' in sys.argv[1:] else ('proposed',))
            m['trial'] = trial
            mag_rows.append(m)
        except Exception as e:  # noqa: BLE001
            print('FAIL %s (magnetic aids): %s' % (name, e))
            failed = True
    rows.append({'trial': name, 'start': start, 'gcps': '%d/%d' % (r['gcps_matched'], r['gcps']), 'stances': r['stance_phases'],
                 'max_stride': r['max_gcp_stride'], 'rmse_m': '%.3f' % r['rmse_m'],
                 'final_m': '%.3f' % r['final_error_m'], 'rmse_allfit_m': '%.3f' % r['rmse_allfit_m']})
table(rows, ['trial', 'start', 'gcps', 'stances', 'max_stride', 'rmse_m', 'final_m', 'rmse_allfit_m', 'note'])
want = {'33': 'not still', '31': 'still', '36': 'still'}
got = {t: starts.get(t, 'missing') for t in want}
ok_start = got == want
print('alignment warning on the fidgeting start (33) and not on the still ones (31, 36): %s (%s)' % (
    'PASS' if ok_start else 'FAIL', ', '.join('%s %s' % kv for kv in sorted(got.items()))))
failed = failed or not ok_start
if mag and mag_rows:
    within, mean_p, mean_z = mag_table(mag_rows, 'gx5_hallway, stride-point RMSE in m')
    better = mean_p < mean_z
    print('proposed better than zupt on average: %s%s' % ('PASS' if better else 'FAIL', '' if need_better else ' (not asserted without --mag-better)'))
    failed = failed or not within or (need_better and not better)
    report_if_aid_idle(mag_rows)
sys.exit(1 if failed else 0)
