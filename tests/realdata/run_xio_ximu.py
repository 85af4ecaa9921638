#!/usr/bin/env python3
"""x-IMU: imports and replays without error/NaN; prints straight-line heading stability and climb.

--mag: also the magnetic heading aids against pure ZUPT (calibrated from the recording's own
stances, replayed on the raw field, --calib identity, where the calibration is refused); fails when the proposed method makes the straight line's stride-heading
std worse than pure ZUPT's by more than 5 % (large uncalibrated hard iron, disturbed field)."""
import os
import sys
from realdata_common import datasets_dir, workdir, import_and_replay, score, table, mag_compare, mag_table, report_if_aid_idle

mag = '--mag' in sys.argv[1:]
mag_rows = []

d = datasets_dir('xio_ximu')
wd = workdir('xio_ximu')
rows = []
for name in ('straightLine_CalInertialAndMag', 'stairsAndCorridor_CalInertialAndMag'):
    rec, traj, _ = import_and_replay('xio_ximu', os.path.join(d, name + '.csv'), wd)
    if mag and name.startswith('straightLine'):
        m = mag_compare(rec, wd, traj, lambda t: score.score_geometry(t)['stride_heading_std_deg'])
        m['trial'] = name.split('_')[0] + ' heading std deg'
        mag_rows.append(m)
        m = mag_compare(rec, wd, traj, lambda t: score.score_geometry(t)['max_lateral_dev_m'])
        m['trial'] = name.split('_')[0] + ' lateral dev m'
        mag_rows.append(m)
    r = score.score_geometry(traj)
    rows.append({'trial': name, 'strides': r['strides'],
                 'heading_std_deg': '%.1f' % r.get('stride_heading_std_deg', float('nan')),
                 'heading_span_deg': '%.1f' % r.get('stride_heading_span_deg', float('nan')),
                 'lateral_dev_m': '%.2f' % r.get('max_lateral_dev_m', float('nan')),
                 'chord_m': '%.1f' % r.get('chord_m', float('nan')), 'climb_m': '%.2f' % r['climb_m']})
table(rows, ['trial', 'strides', 'heading_std_deg', 'heading_span_deg', 'lateral_dev_m', 'chord_m', 'climb_m'])
if mag:
    within, _, _ = mag_table(mag_rows, 'xio_ximu straight line')
    report_if_aid_idle(mag_rows)
    sys.exit(0 if within else 1)
sys.exit(0)
