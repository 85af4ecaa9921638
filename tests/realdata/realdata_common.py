"""Shared helpers for the real-data drivers: locate datasets, import, replay, score."""
import functools
import json
import math
import re
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
from insole_tools import csvio, field_stats, score  # noqa: E402,F401  (score: for the drivers; PYTHONPATH=tools/py, set by ctest)

SKIP = 77


def datasets_dir(name):
    # INSOLE_DATASETS, when set, is the only place looked at (so a test can force the skip)
    if os.environ.get('INSOLE_DATASETS'):
        cands = [os.environ['INSOLE_DATASETS']]
    else:
        cands = [os.path.join(REPO, '..', 'shared', 'datasets')]
    for c in cands:
        if os.path.isdir(os.path.join(c, name)):
            return os.path.join(c, name)
    print('SKIP: datasets not found at %s (set INSOLE_DATASETS)' % ' or '.join(
        os.path.abspath(os.path.join(c, name)) for c in cands))
    sys.exit(SKIP)


def workdir(name):
    d = os.environ.get('INSOLE_WORKDIR') or os.path.join(REPO, 'build', 'realdata')
    d = os.path.join(d, name)
    os.makedirs(d, exist_ok=True)
    return d


def insole_bin():
    b = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
    if not os.path.exists(b):
        print('FAIL: replay binary %s not found (build it, or set INSOLE_BIN)' % b)
        sys.exit(1)
    return b


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError('%s failed (exit %d):\n%s%s' % (' '.join(cmd), p.returncode, p.stdout, p.stderr))
    return p


def config_args(aid=False):
    """--config for the replays: INSOLE_CONFIG (every replay, pure ZUPT included) to try other
    parameter values without editing the defaults, or INSOLE_MAG_CONFIG (the heading-aid replays
    only, and `insole config --dump` for their sigmas)."""
    c, m = os.environ.get('INSOLE_CONFIG'), os.environ.get('INSOLE_MAG_CONFIG')
    if c and m:
        print('realdata: set INSOLE_CONFIG or INSOLE_MAG_CONFIG, not both (insole replay takes one --config)')
        sys.exit(2)
    f = c or (m if aid else None)
    return ['--config', f] if f else []


last_replay_stderr = ''  # the summary lines of import_and_replay's last replay


def start_not_still(stderr):
    """True when the replay warned that the start was not still (Navigator::gyro_bias_estimate)."""
    return 'warning: the start was not still' in stderr


def import_and_replay(dataset, src, wd):
    """Import src with the dataset's descriptor, replay it; return (rec, traj, truth or None).
    The replay's summary lines are left in last_replay_stderr."""
    stem = os.path.splitext(os.path.basename(src))[0]
    rec = os.path.join(wd, stem + '.lcmlog')
    truth = rec + '.truth.csv'
    if os.path.exists(truth):
        os.remove(truth)
    run([os.path.join(REPO, 'tools', 'import'), '--dataset', dataset, src, '-o', rec, '-q'])
    traj = os.path.join(wd, stem + '.traj.csv')
    b = insole_bin()
    cmd = [b, 'replay', rec, '-o', traj] + config_args()
    global last_replay_stderr
    last_replay_stderr = run(cmd).stderr
    csvio.read_trajectory(traj)  # header, short rows, non-numbers, NaN
    return rec, traj, truth if os.path.exists(truth) else None


def table(rows, cols):
    w = [max(len(c), max((len(str(r.get(c, ''))) for r in rows), default=0)) for c in cols]
    print('  '.join(c.ljust(x) for c, x in zip(cols, w)))
    for r in rows:
        print('  '.join(str(r.get(c, '')).ljust(x) for c, x in zip(cols, w)))


# ---- magnetic heading aid on real recordings ------------------------------------------------------

MAG_TOLERANCE = 0.05  # the proposed method may be worse than pure ZUPT by at most 5 % on any trial


def replay_method(rec, wd, method, calib=None, tag=None, config=None):
    """Replay rec with a heading aid; returns (traj, detector_csv, summary line of the aid).
    config: a --config file of the runner's own (then INSOLE_CONFIG / INSOLE_MAG_CONFIG must be
    unset: insole replay takes one --config)."""
    stem = os.path.splitext(os.path.basename(rec))[0] + '.' + (tag or method)
    traj = os.path.join(wd, stem + '.traj.csv')
    det = os.path.join(wd, stem + '.det.csv')
    b = insole_bin()
    cmd = [b, 'replay', rec, '-o', traj, '--method', method, '--detector-csv', det]
    if calib:
        cmd += ['--calib', calib]
    env_cfg = config_args(aid=True)
    if config and env_cfg:
        print('realdata: this replay has its own --config %s; unset INSOLE_CONFIG / INSOLE_MAG_CONFIG' % config)
        sys.exit(2)
    cmd += ['--config', config] if config else env_cfg
    p = run(cmd)
    csvio.read_trajectory(traj)
    aid = [ln for ln in p.stderr.splitlines() if 'heading aid' in ln]
    return traj, det, aid[-1] if aid else ''


def calibrate(rec, wd, method='ellipse'):
    """insole calibrate on the recording's own stances: (calib path or None, one-line reason).
    method None: no --method, what a user with no options gets."""
    out = os.path.join(wd, os.path.splitext(os.path.basename(rec))[0] + '.calib.json')
    if os.path.exists(out):
        os.remove(out)
    b = insole_bin()
    cmd = [b, 'calibrate', rec, '-o', out] + (['--method', method] if method else [])
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    last = (p.stderr.strip().splitlines() or [''])[-1].replace('insole calibrate: ', '')
    if p.returncode != 0 or not os.path.exists(out):
        return None, 'refused: ' + last
    return out, last


def mag_axis_check(det_csv):
    """Evidence for the magnetometer's axes from the stance features: the median inclination
    (positive down when z is right) and the slope of the magnetic against the gyro heading change
    per step (+1 when the horizontal axes have the accelerometer/gyro handedness)."""
    import numpy as np
    a = csvio.read_detector(det_csv)
    n = len(a['t'])
    if n == 0:
        return {'stances': 0}
    ok = a['valid'] > 0.5
    v = {k: c[ok] for k, c in a.items()}
    if ok.sum() < 3:
        return {'stances': int(n), 'valid': int(ok.sum())}
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    dm, dg = wrap(np.diff(v['psi_mag'])), wrap(np.diff(v['psi_gyro']))
    turn = np.abs(dg) > np.radians(20)  # only real turns say anything about the sign
    slope = float(np.sum(dm[turn] * dg[turn]) / np.sum(dg[turn] ** 2)) if turn.sum() >= 2 else float('nan')
    out = {'stances': int(n), 'valid': int(ok.sum()), 'incl_deg': float(np.degrees(np.median(v['incl']))),
           'field_ut': float(np.median(v['mag_ut'])), 'field_iqr_ut': float(np.subtract(*np.percentile(v['mag_ut'], [75, 25]))),
           'turn_slope': slope, 'turns': int(turn.sum())}
    # How quasi-static the field was, against the detector's own noise figures (field_stats.py).
    sm, si = detector_sigmas()
    out.update(field_stats.field_stats(a, 0.0, sm, si))
    T = a['glrt'][ok & (a['glrt'] > 0)]  # the proposed GLRT's statistic where its window was full
    out['glrt_min'] = float(np.min(T)) if len(T) else float('nan')
    return out


@functools.lru_cache(maxsize=None)
def detector_mag():
    """The "mag" block of `insole config --dump` the heading-aid replays run with (INSOLE_CONFIG or
    INSOLE_MAG_CONFIG overlaid as the replays do)."""
    b = insole_bin()
    cmd = [b, 'config', '--dump'] + config_args(aid=True)
    return json.loads(run(cmd).stdout)['mag']


def detector_sigmas():
    """(sigma_m uT, sigma_I rad) of the proposed GLRT the replays run with."""
    mag = detector_mag()
    return mag['sigma_mag_ut'], mag['sigma_incl_rad']


def mag_compare(rec, wd, zupt_traj, metric, methods=('proposed', 'qsf', 'iqsf')):
    """Each heading aid against pure ZUPT on one recording, with a calibration made by
    `insole calibrate` from the recording's own stances. Where the calibration is refused, the aid
    is replayed on the raw field (--calib identity): a user who replays `--method proposed` then
    gets pure ZUPT (the aid is switched off without a calibration), so the raw-field replay is the
    harder check of the detector, which must refuse the stances of an uncalibrated field itself.
    metric(traj) -> figure, lower is better. Returns a row dict."""
    calib, why = calibrate(rec, wd)
    base = metric(zupt_traj)
    row = {'zupt': base, 'calibration': 'ok' if calib else 'refused', 'calib_note': why}
    for m in methods:
        traj, det, aid = replay_method(rec, wd, m, calib or 'identity', tag=None if calib else m + '.uncal')
        row[m] = metric(traj)
        row[m + '_aid'] = aid
        if not aid:
            raise RuntimeError('%s: insole replay --method %s printed no heading-aid summary' % (rec, m))
        if m == 'proposed':
            row['axes'] = mag_axis_check(det)
            row['updates'] = aid_count(aid, 'updates')
            row['detections'] = aid_count(aid, 'detections')
    row['ratio'] = row['proposed'] / base if base > 0 else 1.0
    return row


def aid_count(aid, what):
    """A count from the replay's heading-aid summary line ('... N detections, N updates ...')."""
    u = re.search(r'(\d+) %s' % what, aid)
    if not u:
        raise RuntimeError('no "%s" count in the heading-aid summary: %s' % (what, aid))
    return int(u.group(1))


def report_if_aid_idle(rows):
    """Says so when the proposed aid, replayed, applied no heading update on any trial (its
    detector refused every stance): the bound then holds because the aid stayed off, which is
    what it must do in these fields; a detector that fired here would be judged by the bound."""
    if sum(r.get('updates', 0) for r in rows) == 0:
        cal = ', '.join(sorted({r['calibration'] for r in rows}))
        print('note: the proposed aid, replayed on %d trial(s) (calibration: %s), applied 0 heading updates; '
              'it equals pure ZUPT because its detector refused every stance' % (len(rows), cal))


def mag_table(rows, label):
    """Prints the zupt / proposed / qsf / iqsf table; returns (all within 5 %, mean better or equal)."""
    cols = ['trial', 'calibration', 'zupt', 'proposed', 'qsf', 'iqsf', 'ratio', 'detections', 'updates', 'glrt_min', 'incl_deg', 'turn_slope',
            'dm_ut', 'dI_deg', 'qs_pairs_pct', 'scatter_deg']
    out = []
    for r in rows:
        ax = r.get('axes', {})
        out.append({'trial': r['trial'], 'calibration': r['calibration'] + ('' if r['calibration'] == 'ok' else ' -> uncalibrated'),
                    'zupt': '%.3f' % r['zupt'], 'proposed': '%.3f' % r['proposed'],
                    'qsf': '%.3f' % r['qsf'] if 'qsf' in r else '-', 'iqsf': '%.3f' % r['iqsf'] if 'iqsf' in r else '-',
                    'ratio': '%.3f' % r['ratio'],
                    'detections': r.get('detections', 0), 'updates': r.get('updates', 0),
                    'glrt_min': '%.1f' % ax.get('glrt_min', float('nan')), 'incl_deg': '%.1f' % ax.get('incl_deg', float('nan')),
                    'turn_slope': '%.2f' % ax.get('turn_slope', float('nan')),
                    'dm_ut': '%.2f' % ax.get('dm_ut', float('nan')), 'dI_deg': '%.2f' % ax.get('dI_deg', float('nan')),
                    'qs_pairs_pct': '%.1f' % ax.get('qs_pairs_pct', float('nan')),
                    'scatter_deg': '%.1f' % ax.get('scatter_deg', float('nan'))})
    print('\nmagnetic heading aid (%s; lower is better; ratio = proposed / zupt; calibration: insole calibrate '
          '--method ellipse on the recording itself; where refused, the aids replay uncalibrated):' % label)
    table(out, cols)
    sm, si = detector_sigmas()
    print('  glrt_min: the smallest GLRT statistic of the proposed replay (gamma %g)' % detector_mag()['gamma'])
    print('  dm_ut, dI_deg: median step-to-step |d|m|| and |dI|; qs_pairs_pct: stance pairs with both under twice '
          'the GLRT sigmas (%.2f uT, %.2f deg); scatter_deg: stance magnetic heading vs INS heading after a '
          'hindsight hard-iron circle fit, robust std (tools/py/insole_tools/field_stats.py)' % (sm, math.degrees(si)))
    for r in rows:
        if r['calibration'] != 'ok':
            print('  %s: calibration %s' % (r['trial'], r['calib_note']))
    worst = max(r['ratio'] for r in rows)
    mean_p = sum(r['proposed'] for r in rows) / len(rows)
    mean_z = sum(r['zupt'] for r in rows) / len(rows)
    within = worst <= 1.0 + MAG_TOLERANCE
    print('proposed vs zupt: worst ratio %.3f (bound %.2f): %s; mean %.3f vs %.3f' % (
        worst, 1.0 + MAG_TOLERANCE, 'PASS' if within else 'FAIL', mean_p, mean_z))
    return within, mean_p, mean_z
