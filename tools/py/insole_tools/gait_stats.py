"""Gait statistics of the simulator against real foot-mounted recordings.

One definition, applied identically to the simulated `straight` walk and to the walking trials of
the real sets (pyshoe_vicon, gx5_hallway):

  signals   the fused body-frame specific force and angular rate of the recording (simulated raw
            8-IMU frames are decoded and averaged exactly as the board's decode block says),
            block-averaged to a common 200 Hz so that the peak values do not depend on the
            recording rate (the real sets are 200 Hz)
  stance    the `stance` column of `insole replay` with the stride floor off (STANCE_CONFIG):
            the power-law SHOE detector's stances, the ones that take a full-weight ZUPT and the
            ZARU. The floor (on by default) adds floor-only samples at the edges of a stance and
            in slow swings, weighed as weak ZUPTs; counted as stance they moved the simulated
            stance fraction 0.222 -> 0.337 and the heel-strike window off the strike
  stride    from one stance onset to the next; strides longer than 2.5 s (stops, turns on the
            spot, the rests at both ends) are left out
  walking   a trial whose median stride period is at least 0.9 s (running: under 0.86 s), with
            10 strides or more
  stance fraction   stance samples in the stride / samples in the stride
  stride period     s
  peak angular rate max |gyro| in the stride, deg/s
  heel-strike force max |specific force| from 0.15 s before to 0.05 s after the stance onset, g

Each figure is the median over all strides (the real column pools the strides of every walking
trial of both sets). Exit 1 when any simulated median is more than 30 % off the real one, 77 when
the data sets are absent, 2 on bad arguments.
"""
import argparse
import glob
import json
import os
import subprocess
import sys

import numpy as np

from . import csvio, lcmtypes
from .cli import output_option

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..'))
SKIP = 77
G = 9.80665
RATE = 200.0
MAX_STRIDE_S = 2.5
TOLERANCE = 0.30
STATS = [('stance_fraction', 'stance fraction', '%.3f'),
         ('stride_period_s', 'stride period (s)', '%.3f'),
         ('peak_gyro_dps', 'peak angular rate (deg/s)', '%.0f'),
         ('heel_strike_g', 'peak heel-strike specific force (g)', '%.2f')]
# pyshoe_vicon holds walking, running and mixed trials without a label (the motion-capture foot
# speed does not separate them: its glitches and the small capture volume blur it). A trial is
# "walking" when its own median stride period is at least WALK_MIN_PERIOD_S: running cadence is
# above 140 steps/min (stride < 0.86 s; the running trials here are 0.74-0.80 s), walking below
# 130 (stride > 0.92 s). Trials with fewer than MIN_STRIDES strides (mostly standing) are left out.
WALK_MIN_PERIOD_S = 0.9
MIN_STRIDES = 10


def log(msg):
    print('gait-stats: ' + msg, file=sys.stderr, flush=True)


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit('gait-stats: %s failed (exit %d):\n%s%s' % (' '.join(cmd), p.returncode, p.stdout, p.stderr))
    return p


def lcm_types():
    """The generated Python LCM types (insole_tools.lcmtypes: INSOLE_LCMTYPES_PY)."""
    try:
        t = lcmtypes.load()
    except lcmtypes.LcmTypesError as e:
        raise SystemExit('gait-stats: %s' % e)
    return t.imu_sample_t, t.raw_frame_t, t.recording_info_t


def read_recording(path):
    """(t s, accel m/s^2 N x 3, gyro rad/s N x 3) of a canonical or a raw (simulated) recording."""
    import lcm
    imu_sample_t, raw_frame_t, recording_info_t = lcm_types()
    ev_log = lcm.EventLog(path, 'r')
    info, t, acc, gyr = None, [], [], []
    raw_t, raw_a, raw_g, raw_ok = [], [], [], []
    for ev in ev_log:
        if ev.channel == 'INSOLE_INFO' and info is None:
            info = json.loads(recording_info_t.decode(ev.data).json)
        elif ev.channel == 'INSOLE_IMU':
            s = imu_sample_t.decode(ev.data)
            t.append(s.t_us)
            acc.append(s.accel)
            gyr.append(s.gyro)
        elif ev.channel == 'INSOLE_RAW':
            r = raw_frame_t.decode(ev.data)
            raw_t.append(r.t_us)
            raw_a.append(r.accel)
            raw_g.append(r.gyro)
            raw_ok.append(r.imu_status)
    ev_log.close()
    if raw_t:
        return (np.array(raw_t) * 1e-6,) + decode_raw(info, np.array(raw_a, float), np.array(raw_g, float),
                                                       np.array(raw_ok))
    return np.array(t) * 1e-6, np.array(acc, float), np.array(gyr, float)


def decode_raw(info, acc_lsb, gyr_lsb, status):
    """Average of the live IMUs in body axes: the board's ranges and mountings (lever arms ignored)."""
    b = info['board']
    a_scale = G * b['accel_range_g'] / 32768.0
    # MPU9250 datasheet sensitivities (as sim/world/src/board.cpp): not 32768/range for the gyro
    g_scale = np.radians(1.0 / {250: 131.0, 500: 65.5, 1000: 32.8, 2000: 16.4}[int(b['gyro_range_dps'])])
    m = np.array([imu['mounting_bs'] for imu in b['imus']], float)  # 8 x 3 x 3, sensor -> body
    live = (status & 1).astype(float)  # imu_status bit0: the IMU answered
    if not live.any():
        live = np.ones_like(live)
    n = np.maximum(live.sum(axis=1, keepdims=True), 1.0)
    acc = np.einsum('kij,nkj,nk->ni', m, acc_lsb * a_scale, live) / n
    gyr = np.einsum('kij,nkj,nk->ni', m, gyr_lsb * g_scale, live) / n
    return acc, gyr


def to_rate(t, *cols):
    """Block-average onto a common RATE grid (an ideal sensor at RATE would integrate the same)."""
    edges = np.arange(t[0], t[-1], 1.0 / RATE)
    idx = np.searchsorted(edges, t, side='right') - 1
    cnt = np.bincount(idx, minlength=len(edges)).astype(float)
    keep = cnt > 0
    out = [edges[keep] + 0.5 / RATE]
    for c in cols:
        s = np.stack([np.bincount(idx, weights=c[:, k], minlength=len(edges)) for k in range(c.shape[1])], axis=1)
        out.append(s[keep] / cnt[keep, None])
    return out


def read_stance(traj_csv):
    try:
        d = csvio.read_trajectory(traj_csv)
    except csvio.CsvError as e:
        raise SystemExit('gait-stats: %s' % e)
    return d['t'], d['stance'] > 0.5


def stride_stats(t, acc, gyr, t_st, stance):
    """Per-stride statistics (dict of arrays) by the definition in the module docstring."""
    t, acc, gyr = to_rate(t, acc, gyr)
    st = np.interp(t, t_st, stance.astype(float)) > 0.5  # replay rows -> the common grid
    on = np.flatnonzero(st[1:] & ~st[:-1]) + 1           # stance onsets
    fn = np.linalg.norm(acc, axis=1) / G
    wn = np.degrees(np.linalg.norm(gyr, axis=1))
    out = {k: [] for k, _, _ in STATS}
    for a, b in zip(on[:-1], on[1:]):
        period = t[b] - t[a]
        if period > MAX_STRIDE_S or period < 0.3:
            continue
        out['stance_fraction'].append(float(st[a:b].mean()))
        out['stride_period_s'].append(float(period))
        out['peak_gyro_dps'].append(float(wn[a:b].max()))
        w = (t >= t[b] - 0.15) & (t <= t[b] + 0.05)
        out['heel_strike_g'].append(float(fn[w].max()))
    return {k: np.array(v) for k, v in out.items()}


def insole_bin():
    b = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
    if not os.path.exists(b):
        raise SystemExit('gait-stats: insole binary %s not found (build it, or set INSOLE_BIN)' % b)
    return b


# The stance definition of these statistics (and of stance-realism): the power-law detector alone.
STANCE_CONFIG = {'shoe': {'floor_factor': 0}}


def stance_config_file(directory):
    path = os.path.join(directory, 'stance_config.json')
    with open(path, 'w') as f:
        json.dump(STANCE_CONFIG, f)
    return path


def replay(rec, traj):
    run([insole_bin(), 'replay', rec, '-o', traj, '--config', stance_config_file(os.path.dirname(os.path.abspath(traj)))])


def sim_stats(scenario, wd, seed):
    rec = os.path.join(wd, scenario + '.lcm')
    truth = os.path.join(wd, scenario + '.truth.csv')
    traj = os.path.join(wd, scenario + '.traj.csv')
    log('simulating %s' % scenario)
    run([insole_bin(), 'sim', scenario, '-o', rec, '--truth', truth, '--seed', str(seed)])
    replay(rec, traj)
    t, acc, gyr = read_recording(rec)
    return stride_stats(t, acc, gyr, *read_stance(traj))


def datasets_root():
    root = os.environ.get('INSOLE_DATASETS') or os.path.join(REPO, '..', 'shared', 'datasets')
    return os.path.abspath(root)


def real_trials(root):
    trials = [('pyshoe_vicon', m) for m in sorted(glob.glob(os.path.join(root, 'pyshoe_vicon', '*.mat')))]
    for sub in ('own', 'own_obsolete'):
        for csv in sorted(glob.glob(os.path.join(root, 'gx5_hallway', sub, '*.csv'))):
            trials.append(('gx5_hallway', csv))
    return trials


def real_stats(root, wd):
    """Per set: walking trials, strides pooled; and the trials left out with the reason."""
    per_set, left_out = {}, []
    trials = real_trials(root)
    for i, (ds, src) in enumerate(trials):
        stem = os.path.splitext(os.path.basename(src))[0]
        rec = os.path.join(wd, ds, stem + '.lcmlog')
        traj = os.path.join(wd, ds, stem + '.traj.csv')
        os.makedirs(os.path.dirname(rec), exist_ok=True)
        log('[%d/%d] %s %s' % (i + 1, len(trials), ds, stem))
        if not (os.path.exists(rec) and os.path.getmtime(rec) >= os.path.getmtime(src)):
            run([os.path.join(REPO, 'tools', 'import'), '--dataset', ds, src, '-o', rec, '-q'])
        replay(rec, traj)
        t, acc, gyr = read_recording(rec)
        s = stride_stats(t, acc, gyr, *read_stance(traj))
        n = len(s['stride_period_s'])
        if n < MIN_STRIDES:
            left_out.append('%s %s: %d strides' % (ds, stem, n))
            continue
        period = float(np.median(s['stride_period_s']))
        if period < WALK_MIN_PERIOD_S:
            left_out.append('%s %s: running (median stride %.2f s)' % (ds, stem, period))
            continue
        acc_set = per_set.setdefault(ds, {'trials': 0, 'stats': {k: [] for k, _, _ in STATS}})
        acc_set['trials'] += 1
        for k in s:
            acc_set['stats'][k].extend(s[k].tolist())
    return {ds: {'trials': v['trials'], 'stats': {k: np.array(x) for k, x in v['stats'].items()}}
            for ds, v in per_set.items()}, left_out


def main(argv=None):
    ap = argparse.ArgumentParser(prog='gait-stats', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--scenario', default='straight', help='simulated scenario (default straight)')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--workdir', default=os.environ.get('INSOLE_WORKDIR') or os.path.join(REPO, 'build', 'gait-stats'))
    output_option(ap, 'also write the table as JSON to this file', required=False, old=('--json',))
    a = ap.parse_args(argv)
    root = datasets_root()
    missing = [d for d in ('pyshoe_vicon', 'gx5_hallway') if not os.path.isdir(os.path.join(root, d))]
    if missing:
        print('SKIP: datasets %s not found under %s (set INSOLE_DATASETS)' % (', '.join(missing), root))
        return SKIP
    os.makedirs(a.workdir, exist_ok=True)
    sim = sim_stats(a.scenario, a.workdir, a.seed)
    real, left_out = real_stats(root, a.workdir)
    for why in left_out:
        print('left out: ' + why)
    pooled = {k: np.concatenate([real[ds]['stats'][k] for ds in real]) for k, _, _ in STATS}
    sets = sorted(real)
    head = ['statistic', 'sim %s' % a.scenario] + ['%s (%d)' % (ds, real[ds]['trials']) for ds in sets] + \
        ['real median', 'sim / real', '']
    rows, ok, result = [], True, {}
    for k, label, fmt in STATS:
        s, r = float(np.median(sim[k])), float(np.median(pooled[k]))
        ratio = s / r if r else float('inf')
        good = abs(ratio - 1.0) <= TOLERANCE
        ok &= good
        rows.append([label, fmt % s] + [fmt % float(np.median(real[ds]['stats'][k])) for ds in sets] +
                    [fmt % r, '%.2f' % ratio, 'ok' if good else 'OFF'])
        result[k] = {'sim': s, 'real': r, 'ratio': ratio, 'ok': good,
                     'per_set': {ds: float(np.median(real[ds]['stats'][k])) for ds in sets}}
    strides = ['strides', str(len(sim['stride_period_s']))] + [str(len(real[ds]['stats']['stride_period_s']))
                                                               for ds in sets] + [str(len(pooled['stride_period_s'])), '', '']
    rows.append(strides)
    w = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    print('| ' + ' | '.join(h.ljust(x) for h, x in zip(head, w)) + ' |')
    print('|' + '|'.join('-' * (x + 2) for x in w) + '|')
    for r in rows:
        print('| ' + ' | '.join(str(c).ljust(x) for c, x in zip(r, w)) + ' |')
    if a.output:
        with open(a.output, 'w') as f:
            json.dump(result, f, indent=1)
    if not ok:
        print('FAIL: a simulated median is more than %d %% off the real one' % round(100 * TOLERANCE))
        return 1
    print('PASS: every simulated median within %d %% of the real one' % round(100 * TOLERANCE))
    return 0


if __name__ == '__main__':
    sys.exit(main())
