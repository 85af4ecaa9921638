#!/usr/bin/env python3
"""PyShoe Vicon set: median ARMSE (PyShoe metric) <= 1.5 x median best_error; stance vs zv_vicon_opt >= 90 %."""
import glob
import json
import os
import sys
import numpy as np
from realdata_common import datasets_dir, workdir, import_and_replay, score, table

d = datasets_dir('pyshoe_vicon')
wd = workdir('pyshoe_vicon')
rows, armse, best = [], [], []
agree = total = 0
for f in sorted(glob.glob(os.path.join(d, '*.mat'))):
    _, traj, truth = import_and_replay('pyshoe_vicon', f, wd)
    r = score.score_pyshoe(traj, truth)
    be = json.load(open(truth + '.json'))['best_error']
    armse.append(r['armse_m']); best.append(be)
    agree += r['stance_agree_samples']; total += r['samples']
    rows.append({'trial': os.path.basename(f), 'ARMSE_m': '%.3f' % r['armse_m'], 'best_error_m': '%.3f' % be,
                 'ratio': '%.2f' % (r['armse_m'] / be), 'stance_agree': '%.1f%%' % (100 * r['stance_agreement'])})
table(rows, ['trial', 'ARMSE_m', 'best_error_m', 'ratio', 'stance_agree'])
ma, mb, ag = float(np.median(armse)), float(np.median(best)), agree / total
ok1, ok2 = ma <= 1.5 * mb, ag >= 0.90
check = sys.argv[1] if len(sys.argv) > 1 else 'all'  # armse | stance | all
print('median ARMSE %.3f m vs 1.5 x median best_error %.3f m: %s (mean %.3f m, not bounded)' % (
    ma, 1.5 * mb, 'PASS' if ok1 else 'FAIL', float(np.mean(armse))))
print('SHOE stance agreement with zv_vicon_opt (pooled, %d samples) %.1f%% >= 90%%: %s' % (
    total, 100 * ag, 'PASS' if ok2 else 'FAIL'))
sys.exit(0 if {'armse': ok1, 'stance': ok2, 'all': ok1 and ok2}[check] else 1)
