#!/usr/bin/env python3
"""OpenShoe GX2 loop: start-to-end horizontal distance <= 0.3 % of distance walked.

--mag: instead, the magnetic heading aids against pure ZUPT on the loop closure (calibrated from
the recording's own stances, replayed on the raw field, --calib identity, where the calibration is refused); fails when the proposed method is worse than pure ZUPT by more than
5 %. --mag-better: also fails unless it is better."""
import os
import sys
from realdata_common import datasets_dir, workdir, import_and_replay, score, table, mag_compare, mag_table, report_if_aid_idle

d = datasets_dir('openshoe_gx2_loop')
rec, traj, _ = import_and_replay('openshoe_gx2_loop', os.path.join(d, 'data_inert.txt'), workdir('openshoe_gx2_loop'))
r = score.score_loop(traj)
table([{'trial': 'data_inert', 'end_h_m': '%.3f' % r['end_error_h_m'], 'end_3d_m': '%.3f' % r['end_error_3d_m'],
        'walked_m': '%.1f' % r['distance_steps_m'], 'path_m': '%.1f' % r['distance_path_m'],
        'strides': r['strides'], 'ratio': '%.3f%%' % r['end_error_percent']}],
      ['trial', 'end_h_m', 'end_3d_m', 'walked_m', 'path_m', 'strides', 'ratio'])
if '--mag' in sys.argv[1:] or '--mag-better' in sys.argv[1:]:
    need_better = '--mag-better' in sys.argv[1:]
    m = mag_compare(rec, workdir('openshoe_gx2_loop'), traj, lambda t: score.score_loop(t)['end_error_h_m'])
    m['trial'] = 'data_inert'
    within, mean_p, mean_z = mag_table([m], 'openshoe_gx2_loop, horizontal start-to-end in m')
    better = mean_p < mean_z
    print('proposed better than zupt: %s%s' % ('PASS' if better else 'FAIL', '' if need_better else ' (not asserted without --mag-better)'))
    report_if_aid_idle([m])
    sys.exit(0 if within and (better or not need_better) else 1)
ok = r['end_error_percent'] <= 0.3
print('start-to-end %.3f%% of distance walked <= 0.3%%: %s' % (r['end_error_percent'], 'PASS' if ok else 'FAIL'))
sys.exit(0 if ok else 1)
