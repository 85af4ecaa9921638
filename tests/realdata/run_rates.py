#!/usr/bin/env python3
"""Input rates (issue 20, "Rates"): the PyShoe Vicon trials decimated from 200 Hz to 100 and 60 Hz
and replayed with the same defaults: the median ARMSE (PyShoe metric) at each lower rate must stay
within 1.5x of the full-rate median.

    run_rates.py [--trials N] [--rates 100,60]

Decimation models a sensor that outputs at the lower rate: each signal is first averaged over a
box of round(200 / rate) samples (the output filter of a sensor sampled that slowly), then
linearly interpolated onto the uniform grid t_k = k / rate. The Vicon truth is interpolated onto
the same grid (its zero-velocity label by nearest sample). The recording keeps its INSOLE_INFO
json (noise block included) with nominal_rate_hz set to the new rate. --trials N takes every
(28 / N)-th trial in name order (default: all 28).

Per trial it also prints the stance phases the replay found at each rate ("ph"; a running trial
that loses its stances at a low rate shows it here), and the medians of the two halves used for
cross-validation elsewhere (docs/results.md#stance-gaits: A = even, B = odd positions of the sorted
trial list), so that a default chosen on one half can be reported on the other. INSOLE_CONFIG
(realdata_common.config_args) applies to every replay, full rate and decimated.
"""
import argparse
import glob
import json
import os
import sys

import numpy as np

from realdata_common import REPO, config_args, csvio, datasets_dir, workdir, import_and_replay, insole_bin, run, score, table

from insole_tools import importer  # noqa: E402  (PYTHONPATH=tools/py, set by ctest)

BOUND = 1.5


def box(x, n):
    """Centred moving average over n samples (edges: the available samples)."""
    if n <= 1:
        return x
    k = np.ones(n) / n
    num = np.apply_along_axis(lambda c: np.convolve(c, k, mode='same'), 0, x)
    w = np.convolve(np.ones(len(x)), k, mode='same')
    return num / w[:, None]


def decimate(rec, truth, rate, out_rec, out_truth):
    info, d = importer.read_log(rec)
    t = d['t_us'] * 1e-6
    src_rate = 1.0 / float(np.median(np.diff(t)))
    n = max(1, int(round(src_rate / rate)))
    grid = np.arange(0.0, t[-1], 1.0 / rate)
    def resample(x):
        x = box(np.asarray(x, dtype=float), n)
        return np.column_stack([np.interp(grid, t, x[:, i]) for i in range(x.shape[1])])
    acc, gyr, mag = resample(d['accel']), resample(d['gyro']), resample(d['mag'])
    t_us = np.round(grid * 1e6).astype(np.int64)
    near = np.clip(np.searchsorted(t, grid), 0, len(t) - 1)
    js = dict(info['json'])
    js['decimated'] = {'from_hz': src_rate, 'to_hz': rate, 'box_samples': n, 'method': 'box mean + linear interpolation'}
    importer.write_log(out_rec, info['dataset'], info['source'], rate, js, t_us, d['source_row'][near],
                       acc, gyr, np.asarray(d['mag_valid'])[near], mag)
    gt = score.read_csv(truth, ('t', 'x', 'y', 'z', 'zv'))
    with open(out_truth, 'w') as f:
        f.write('t,x,y,z,zv\n')
        gx, gy, gz = (np.interp(grid, gt['t'], gt[k]) for k in ('x', 'y', 'z'))
        zv = np.asarray(gt['zv'])[np.clip(np.searchsorted(gt['t'], grid), 0, len(gt['t']) - 1)]
        for i in range(len(grid)):
            f.write('%.6f,%.6f,%.6f,%.6f,%d\n' % (grid[i], gx[i], gy[i], gz[i], int(zv[i])))


def stance_phases(traj):
    st = np.asarray(csvio.read_trajectory(traj)['stance'], dtype=int)
    return int(np.sum(np.diff(np.r_[0, st]) == 1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--trials', type=int, default=0, help='every (28/N)-th trial (default all)')
    ap.add_argument('--rates', default='100,60')
    a = ap.parse_args()
    rates = [float(r) for r in a.rates.split(',')]
    d = datasets_dir('pyshoe_vicon')
    wd = workdir('rates')
    files = sorted(glob.glob(os.path.join(d, '*.mat')))
    if a.trials:
        files = files[::max(1, len(files) // a.trials)][:a.trials]
    b = insole_bin()
    res = {r: [] for r in [200.0] + rates}
    rows = []
    warned = {r: 0 for r in rates}
    for f in files:
        rec, traj, truth = import_and_replay('pyshoe_vicon', f, wd)
        full = score.score_pyshoe(traj, truth)['armse_m']
        res[200.0].append(full)
        row = {'trial': os.path.basename(f), '200 Hz': '%.3f' % full, 'ph 200': stance_phases(traj)}
        for r in rates:
            stem = os.path.join(wd, '%s.%dhz' % (os.path.splitext(os.path.basename(f))[0], r))
            decimate(rec, truth, r, stem + '.lcmlog', stem + '.truth.csv')
            p = run([b, 'replay', stem + '.lcmlog', '-o', stem + '.traj.csv'] + config_args())
            warned[r] += 'input rate' in p.stderr
            e = score.score_pyshoe(stem + '.traj.csv', stem + '.truth.csv')['armse_m']
            res[r].append(e)
            row['%d Hz' % r] = '%.3f (%.2fx)' % (e, e / full)
            row['ph %d' % r] = stance_phases(stem + '.traj.csv')
        rows.append(row)
    table(rows, ['trial', '200 Hz', 'ph 200'] + [c for r in rates for c in ('%d Hz' % r, 'ph %d' % r)])
    m0 = float(np.median(res[200.0]))
    for name, sl in (('A (even positions)', slice(0, None, 2)), ('B (odd positions)', slice(1, None, 2))):
        h0 = float(np.median(res[200.0][sl]))
        print('half %s: median ARMSE %.3f m at 200 Hz; ' % (name, h0) + ', '.join(
            '%.3f m at %d Hz (%.2fx, %d of %d trials over %.1fx)' % (
                float(np.median(res[r][sl])), r, float(np.median(res[r][sl])) / h0,
                sum(e > BOUND * e0 for e, e0 in zip(res[r][sl], res[200.0][sl])), len(res[r][sl]), BOUND)
            for r in rates))
    ok = True
    for r in rates:
        m = float(np.median(res[r]))
        good = m <= BOUND * m0
        ok &= good
        over = sum(e > BOUND * e0 for e, e0 in zip(res[r], res[200.0]))
        print('%d Hz: median ARMSE %.3f m vs %.3f m at 200 Hz: %.2fx <= %.1fx: %s (%d of %d trials over %.1fx; %d of %d replays warned about the rate)' % (
            r, m, m0, m / m0, BOUND, 'PASS' if good else 'FAIL', over, len(files), BOUND, warned[r], len(files)))
    json.dump({'trials': [os.path.basename(f) for f in files], 'armse_m': {str(k): v for k, v in res.items()}},
              open(os.path.join(wd, 'rates.json'), 'w'), indent=1)
    sys.exit(0 if ok else 1)


if __name__ == '__main__':
    main()
