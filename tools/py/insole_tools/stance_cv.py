"""Stance detection across gaits, and its defaults chosen by cross-validation.

    tools/stance-cv eval [--insole BIN] [--config C.json] [--sets gx5,pyshoe,mti] [--json OUT]
    tools/stance-cv fit  [--insole BIN] [--grid G.json] [-o RESULT.json]

`eval` imports every recording that has a stance truth (cached under --work, default
build/stance-cv), replays it with `insole replay` and the given --config, and prints per recording:
- gx5_hallway own/, own_obsolete/ and llio/ (every trial with ground-control points): steps
  detected (stance phases - 1, the navigator's rule) against steps walked (stride points - 1); the
  bound is +/-3 % (at least +/-1); stride-point RMSE; where the publisher's strideIndex exists
  (own_obsolete/, llio/), stride recall and false stances (stride_match);
- pyshoe_vicon (28 trials): ARMSE (PyShoe metric) against best_error; per-sample stance recall
  (share of zv_vicon_opt stance samples called stance) and false stances (share of the label's
  swing samples called stance);
- mti_g710_foot: steps; on the outdoor straight walks and runs the horizontal distance walked
  (sum of the stance-point steps) against the GNSS path length (the integral of the receiver's
  Doppler ground speed over the fixes, more precise than the 1.5-7.5 m positions); on the stairs
  the height against the barometer (about 12 Pa per metre, 50 Hz, 1 s means at both ends).

`fit` is the cross-validation of the stance defaults: a grid of --config overlays (G.json:
{"shoe.KEY": [values], ...}; default the grid below); the pyshoe trials and the gx5 trials are each
split into halves (A: even positions of the sorted list, B: odd); every grid point is scored on
both halves; the point best on A is reported on B and the point best on B on A. The loss of a half
is median(ARMSE / best_error) of its pyshoe trials + the mean over its gx5 trials of
|steps detected - steps walked| / steps walked. mti_g710_foot is never used to choose anything: it
is reported for the chosen points (leave-one-set-out).
"""
import argparse
import glob
import itertools
import json
import math
import os
import re
import subprocess
import sys

import numpy as np

from . import score

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..'))

# The default grid of `fit` (the parameters of the SHOE detector that are fitted to data).
# The stride floor's two parameters and the weight of the stances only the floor admits; the grid
# also holds the point with the floor switched off (OFF_POINT), so that "off" can win. The grid
# of docs/results.md#stance-weighted.
DEFAULT_GRID = {
    'shoe.floor_factor': [2.0, 3.0],
    'shoe.valley_ratio': [30.0, 50.0, 100.0],
    'zupt_floor_sigma_gain': [0.0, 10.0, 100.0, 10000.0],
}
OFF_POINT = {'shoe.floor_factor': 0.0}


class EvalError(Exception):
    pass


def datasets_root(arg):
    for c in ([arg] if arg else []) + ([os.environ['INSOLE_DATASETS']] if os.environ.get('INSOLE_DATASETS') else []) + [
            os.path.join(REPO, '..', 'shared', 'datasets')]:
        if c and os.path.isdir(c):
            return os.path.abspath(c)
    raise EvalError('datasets not found (give --datasets or set INSOLE_DATASETS)')


def recordings(root, sets):
    """(set, name, descriptor, source path) of every recording with a stance truth."""
    out = []
    if 'gx5' in sets:
        for sub, desc, pat in (('own', 'gx5_hallway', '*.csv'), ('own_obsolete', 'gx5_hallway', '*.csv'),
                               ('llio', 'gx5_hallway_llio', '*_LLIO.mat')):
            for f in sorted(glob.glob(os.path.join(root, 'gx5_hallway', sub, pat))):
                t = re.search(r'_(\d+)', os.path.basename(f)).group(1)
                out.append(('gx5', '%s/%s' % (sub, t), desc, f))
    if 'pyshoe' in sets:
        for f in sorted(glob.glob(os.path.join(root, 'pyshoe_vicon', '*.mat'))):
            out.append(('pyshoe', os.path.splitext(os.path.basename(f))[0], 'pyshoe_vicon', f))
    if 'mti' in sets:
        for f in sorted(glob.glob(os.path.join(root, 'mti_g710_foot', 'foot_*', '*_imu.csv'))):
            name = os.path.basename(os.path.dirname(f)) + '/' + os.path.basename(f)[:-len('_imu.csv')]
            out.append(('mti', name, 'mti_g710_foot', f))
    return out


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise EvalError('%s failed (exit %d): %s' % (' '.join(cmd), p.returncode, p.stderr.strip()[-500:]))
    return p


def import_cached(work, rec):
    """The canonical recording of one source (imported once into work/imports)."""
    kind, name, desc, src = rec
    d = os.path.join(work, 'imports', kind)
    os.makedirs(d, exist_ok=True)
    out = os.path.join(d, name.replace('/', '_') + '.lcmlog')
    if not os.path.exists(out) or os.path.getmtime(out) < os.path.getmtime(src):
        run([os.path.join(REPO, 'tools', 'import'), '--dataset', desc, src, '-o', out, '-q'])
    truth = out + '.truth.csv'
    strides = out + '.strides.csv'
    return out, truth if os.path.exists(truth) else None, strides if os.path.exists(strides) else None


REFUSED = re.compile(r'\((\d+) stances early in a swing at speed refused\)')


def replay(insole, lcmlog, traj, config):
    """The trajectory, and the stances the false-stance guard refused (the replay's summary)."""
    cmd = [insole, 'replay', lcmlog, '-o', traj] + (['--config', config] if config else [])
    m = REFUSED.search(run(cmd).stderr)
    return score.read_traj(traj), int(m.group(1)) if m else 0


def stride_match(tr, strides_csv, tol_s=0.3):
    """(found, strides, false): the publisher's strideIndex marks the end of each stance (it
    falls 0-0.3 s after our stance release on the trials checked). Each stride is matched one to
    one to the nearest unmatched end of a detected stance phase within tol_s; false stances are the
    detected phases, ending inside the strides' time span, that match no stride."""
    s = score.read_csv(strides_csv, ('stride', 'source_index', 't'))
    ts = np.asarray(s['t'], dtype=float)
    t = tr['t']
    ends = np.array([t[b - 1] for a, b in score.stance_phases(tr)])
    used = np.zeros(len(ends), dtype=bool)
    found = 0
    for x in ts:
        if not len(ends):
            break
        d = np.where(used, np.inf, np.abs(ends - x))
        j = int(np.argmin(d))
        if d[j] <= tol_s:
            used[j] = True
            found += 1
    inside = (ends >= ts.min() - tol_s) & (ends <= ts.max() + tol_s) if len(ts) else np.zeros(len(ends), bool)
    return found, len(ts), int(np.sum(inside & ~used))


def gnss_path(gnss_csv):
    """Horizontal GNSS path length (m): integral of gSpeed over the 3-D fixes (trapezoid)."""
    g = np.genfromtxt(gnss_csv, delimiter=',', names=True)
    ok = (g['fixType'] >= 3) & (g['hAcc_m'] < 50)
    if ok.sum() < 4:
        return None
    t, v = g['t_s'][ok], g['gSpeed_mps'][ok]
    dt = np.diff(t)
    good = dt < 1.0  # fixes 0.25 s apart; a longer hole is not bridged
    return float(np.sum(0.5 * (v[1:] + v[:-1])[good] * dt[good]))


def baro_height(baro_csv, span_s=1.0):
    """Height gained (m, up) from the first to the last span_s of the pressure record."""
    b = np.genfromtxt(baro_csv, delimiter=',', names=True)
    t, p = b['t_s'], b['pressure_Pa']
    p0 = p[t <= t[0] + span_s].mean()
    p1 = p[t >= t[-1] - span_s].mean()
    return float((p0 - p1) / 12.0)


def eval_one(insole, work, rec, config, tag):
    kind, name, desc, src = rec
    lcmlog, truth, strides = import_cached(work, rec)
    tdir = os.path.join(work, 'replays', tag, kind)
    os.makedirs(tdir, exist_ok=True)
    traj = os.path.join(tdir, name.replace('/', '_') + '.traj.csv')
    tr, refused = replay(insole, lcmlog, traj, config)
    row = {'set': kind, 'name': name, 'refused': refused}
    if kind == 'gx5':
        if truth is None:
            return None  # no valid ground-control points: no steps walked to compare with
        r = score.score_gx5(traj, truth)
        # steps walked: the stride points - 1 = the last stride number (stride 0 is the start;
        # own_obsolete/ has ground-control points at a few of the strides only)
        walked = r['max_gcp_stride']
        det = r['stance_phases'] - 1
        row.update(walked=walked, detected=det, rmse_m=r['rmse_m'],
                   steps_ok=abs(det - walked) <= max(1, math.floor(0.03 * walked)))
        if strides:
            f, n, fa = stride_match(tr, strides)
            row.update(stride_found=f, strides=n, false_stances=fa)
    elif kind == 'pyshoe':
        r = score.score_pyshoe(traj, truth)
        be = json.load(open(truth + '.json'))['best_error']
        gt = score.read_csv(truth, ('t', 'x', 'y', 'z', 'zv'))
        lab, ours = gt['zv'] > 0.5, tr['stance'] > 0.5
        row.update(armse_m=r['armse_m'], best_error_m=be, ratio=r['armse_m'] / be,
                   recall=float(np.mean(ours[lab])) if lab.any() else float('nan'),
                   false_rate=float(np.mean(ours[~lab])) if (~lab).any() else float('nan'))
    else:
        base = src[:-len('_imu.csv')]
        loop = score.score_loop(traj)
        row.update(detected=loop['strides'] - 1, distance_m=loop['distance_steps_m'])
        if 'straight' in name and 'outdoor' in name:
            gp = gnss_path(base + '_gnss.csv')
            if gp:
                row.update(gnss_m=gp, dist_err=loop['distance_steps_m'] / gp - 1.0)
        if 'stair' in name and os.path.exists(base + '_baro.csv'):
            up = -(tr['z'][-1] - tr['z'][0])
            row.update(height_m=float(up), baro_m=baro_height(base + '_baro.csv'))
    return row


def evaluate(insole, work, recs, config, tag):
    rows = []
    for rec in recs:
        r = eval_one(insole, work, rec, config, tag)
        if r is not None:
            rows.append(r)
    return rows


def halves(rows):
    """A/B split within each set: even / odd positions of the sorted names."""
    out = {'A': [], 'B': []}
    for kind in ('gx5', 'pyshoe', 'mti'):
        rs = sorted((r for r in rows if r['set'] == kind), key=lambda r: r['name'])
        for i, r in enumerate(rs):
            out['AB'[i % 2]].append(r)
    return out


def summary(rows):
    """The figures of one set of rows (one half, or all)."""
    s = {}
    py = [r for r in rows if r['set'] == 'pyshoe']
    if py:
        s['pyshoe_median_armse_m'] = float(np.median([r['armse_m'] for r in py]))
        s['pyshoe_median_best_m'] = float(np.median([r['best_error_m'] for r in py]))
        s['pyshoe_armse_over_best'] = s['pyshoe_median_armse_m'] / s['pyshoe_median_best_m']
        s['pyshoe_median_ratio'] = float(np.median([r['ratio'] for r in py]))
        s['pyshoe_recall'] = float(np.mean([r['recall'] for r in py]))
        s['pyshoe_false_rate'] = float(np.mean([r['false_rate'] for r in py]))
        s['pyshoe_trials'] = len(py)
    gx = [r for r in rows if r['set'] == 'gx5']
    if gx:
        s['gx5_step_err'] = float(np.mean([abs(r['detected'] - r['walked']) / r['walked'] for r in gx]))
        s['gx5_steps_ok'] = sum(r['steps_ok'] for r in gx)
        s['gx5_trials'] = len(gx)
        s['gx5_median_rmse_m'] = float(np.median([r['rmse_m'] for r in gx]))
        st = [r for r in gx if 'strides' in r]
        if st:
            s['gx5_stride_recall'] = sum(r['stride_found'] for r in st) / sum(r['strides'] for r in st)
            s['gx5_false_stances'] = sum(r['false_stances'] for r in st)
    mt = [r for r in rows if r['set'] == 'mti' and 'dist_err' in r]
    if mt:
        s['mti_max_abs_dist_err'] = float(max(abs(r['dist_err']) for r in mt))
        s['mti_within_5pct'] = sum(abs(r['dist_err']) <= 0.05 for r in mt)
        s['mti_straight'] = len(mt)
    return s


def loss(s):
    return s.get('pyshoe_median_ratio', 0.0) + s.get('gx5_step_err', 0.0)


def print_rows(rows, out=sys.stdout):
    for r in rows:
        if r['set'] == 'gx5':
            extra = ('  strides %d/%d, false %d' % (r['stride_found'], r['strides'], r['false_stances'])
                     if 'strides' in r else '')
            out.write('gx5    %-16s steps %3d / %3d walked %s  RMSE %6.2f m%s\n' % (
                r['name'], r['detected'], r['walked'], 'ok ' if r['steps_ok'] else 'OUT', r['rmse_m'], extra))
        elif r['set'] == 'pyshoe':
            out.write('pyshoe %-20s ARMSE %.3f m  best %.3f m  x%.2f  recall %.3f  false %.3f\n' % (
                r['name'], r['armse_m'], r['best_error_m'], r['ratio'], r['recall'], r['false_rate']))
        else:
            extra = ''
            if 'gnss_m' in r:
                extra += '  GNSS %.1f m  %+.1f %%' % (r['gnss_m'], 100 * r['dist_err'])
            if 'baro_m' in r:
                extra += '  height %+.2f m  baro %+.2f m' % (r['height_m'], r['baro_m'])
            out.write('mti    %-45s steps %3d  distance %6.1f m%s\n' % (r['name'], r['detected'], r['distance_m'], extra))


def overlay(base_cfg, point, path):
    cfg = json.loads(json.dumps(base_cfg))
    for k, v in point.items():
        d = cfg
        parts = k.split('.')
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = v
    with open(path, 'w') as f:
        json.dump(cfg, f, indent=1)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(prog='stance-cv', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('verb', choices=('eval', 'fit'))
    ap.add_argument('--insole', default=os.path.join(REPO, 'build', 'host', 'bin', 'insole'))
    ap.add_argument('--datasets', help='data sets root (default $INSOLE_DATASETS or ../shared/datasets)')
    ap.add_argument('--work', default=os.path.join(REPO, 'build', 'stance-cv'), help='imports and replays')
    ap.add_argument('--config', help='(eval) parameter overlay for insole replay')
    ap.add_argument('--sets', default='gx5,pyshoe,mti', help='comma list of gx5, pyshoe, mti')
    ap.add_argument('--grid', help='(fit) JSON {"shoe.KEY": [values]} (default: the grid in --help)')
    ap.add_argument('--json', help='write the rows and summaries as JSON')
    ap.add_argument('-q', '--quiet', action='store_true', help='summaries only')
    a = ap.parse_args(argv)
    try:
        if not os.path.exists(a.insole):
            raise EvalError('insole binary %s not found (build it or give --insole)' % a.insole)
        root = datasets_root(a.datasets)
        sets = set(a.sets.split(','))
        bad = sets - {'gx5', 'pyshoe', 'mti'}
        if bad:
            raise EvalError('--sets: unknown set(s) %s' % ', '.join(sorted(bad)))
        recs = recordings(root, sets)
        if a.verb == 'eval':
            rows = evaluate(a.insole, a.work, recs, a.config, 'eval')
            if not a.quiet:
                print_rows(rows)
            res = {'all': summary(rows)}
            res.update({h: summary(rs) for h, rs in halves(rows).items()})
            for h in ('all', 'A', 'B'):
                print('%-3s %s' % (h, json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in res[h].items()})))
            if a.json:
                json.dump({'rows': rows, 'summary': res}, open(a.json, 'w'), indent=1)
            return 0
        grid = json.load(open(a.grid)) if a.grid else DEFAULT_GRID
        if not isinstance(grid, dict) or not grid or not all(isinstance(v, list) and v for v in grid.values()):
            raise EvalError('--grid: want {"shoe.KEY": [values, ...], ...}')
        keys = sorted(grid)
        off = [{**dict(zip(keys, [grid[k][0] for k in keys])), **OFF_POINT}] if set(OFF_POINT) <= set(keys) else []
        fit_recs = [r for r in recs if r[0] != 'mti']
        base = json.load(open(a.config)) if a.config else {}
        os.makedirs(os.path.join(a.work, 'grid'), exist_ok=True)
        points = []
        todo = off + [dict(zip(keys, vals)) for vals in itertools.product(*(grid[k] for k in keys))]
        for i, point in enumerate(todo):
            cfg = overlay(base, point, os.path.join(a.work, 'grid', 'p%03d.json' % i))
            rows = evaluate(a.insole, a.work, fit_recs, cfg, 'grid')
            hs = halves(rows)
            sa, sb = summary(hs['A']), summary(hs['B'])
            points.append({'point': point, 'config': cfg, 'A': sa, 'B': sb, 'loss_A': loss(sa), 'loss_B': loss(sb)})
            print('%3d %s  loss A %.3f  B %.3f' % (i, json.dumps(point), loss(sa), loss(sb)), flush=True)
        res = {'grid': grid, 'points': points}
        for train, test in (('A', 'B'), ('B', 'A')):
            best = min(points, key=lambda p: p['loss_' + train])
            allrows = evaluate(a.insole, a.work, recs, best['config'], 'best' + train)
            mti = summary([r for r in allrows if r['set'] == 'mti'])
            res['tuned_on_' + train] = {'point': best['point'], 'train': best[train], 'test': best[test], 'mti': mti}
            print('tuned on %s: %s\n  train %s\n  test  %s\n  mti (never tuned on) %s' % (
                train, json.dumps(best['point']), json.dumps(best[train]), json.dumps(best[test]), json.dumps(mti)))
        if a.json:
            json.dump(res, open(a.json, 'w'), indent=1)
        return 0
    except (EvalError, score.ScoreError, OSError, ValueError) as e:
        print('stance-cv: error: %s' % e, file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
