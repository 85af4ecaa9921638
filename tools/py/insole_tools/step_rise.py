#!/usr/bin/env python3
"""How much a flat walk's steps rise, and what the sensor's timing and scale do to it.

For each imported recording (an `insole-recording/1` LCM log, as `tools/import` writes) and each
perturbation, a copy of the recording is written with the perturbation applied to its samples,
replayed by `insole replay` with the height aid off (`{"height": {"aid": false}}`, so every step
keeps the rise the mechanization gave it), and the mean rise per step of its `--steps-csv` is
printed (cm, up positive): one markdown row per perturbation, one column per recording.

Perturbations (each a comma-separated list; every value is one row):
  --gyro-shift=K    the gyro leads by K samples: sample i takes the gyro of sample i + K (K > 0
                    undoes a gyro that lags the accelerometer by K sample periods)
  --gyro-scale S    every gyro axis times S
  --accel-scale S   every accelerometer axis times S
  --config J        a JSON object merged into the replay's parameters (e.g. '{"gravity_m_s2": 9.80}')
The first row is always the recording as imported.

On a level walk each step should rise 0: a per-step rise that one timing or scale value removes
on every recording of a sensor says what that sensor's error is (docs/notes/vertical-drift.md).
Diagnostic: nothing of it runs on the board."""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from . import csvio, importer


def perturb(src, out, shift=0, gyro_scale=1.0, accel_scale=1.0):
    info, c = importer.read_log(src)
    if info is None:
        raise SystemExit('step-rise: error: %s: no INSOLE_INFO event (not an insole recording)' % src)
    n = len(c['t_us'])
    if n <= abs(shift) + 1:
        raise SystemExit('step-rise: error: %s: %d samples, too few for a shift of %d' % (src, n, shift))
    idx = np.arange(n)
    keep = (idx + shift >= 0) & (idx + shift < n)
    gyr = c['gyro'][idx[keep] + shift] * gyro_scale
    acc = c['accel'][keep] * accel_scale
    importer.write_log(out, info['dataset'], info['source'], info['nominal_rate_hz'], info['json'],
                       c['t_us'][keep], c['source_row'][keep], acc, gyr, c['mag_valid'][keep], c['mag'][keep])


def mean_rise(insole, rec, cfg, wd):
    steps = os.path.join(wd, 'steps.csv')
    conf = os.path.join(wd, 'config.json')
    with open(conf, 'w') as f:
        json.dump(cfg, f)
    r = subprocess.run([insole, 'replay', rec, '-o', os.path.join(wd, 'traj.csv'), '--steps-csv', steps,
                        '--config', conf], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit('step-rise: error: insole replay %s failed (exit %d): %s' % (rec, r.returncode, r.stderr.strip()))
    tab = csvio.read_table(steps, required=('rise',), min_rows=1)
    return float(np.mean(tab['rise'])) * 100.0, len(tab['rise'])


def floats(text, what):
    try:
        return [float(x) for x in text.split(',') if x.strip()]
    except ValueError:
        raise SystemExit('step-rise: error: %s: %r is not a comma-separated list of numbers' % (what, text))


def main(argv=None):
    ap = argparse.ArgumentParser(prog='step-rise', description=__doc__.split('\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument('recordings', nargs='+', help='imported recordings (tools/import -o REC.lcmlog)')
    ap.add_argument('--insole', default=os.environ.get('INSOLE_BIN', 'build/host/bin/insole'))
    ap.add_argument('--gyro-shift', default='', help='samples, e.g. --gyro-shift=-2,-1,1,2 (with = when the list starts with a minus)')
    ap.add_argument('--gyro-scale', default='', help='e.g. 0.98,1.02')
    ap.add_argument('--accel-scale', default='', help='e.g. 0.99,1.01')
    ap.add_argument('--config', action='append', default=[], help='JSON object merged into the parameters (repeatable: one row each)')
    a = ap.parse_args(argv)
    for r in a.recordings:
        if not os.path.exists(r):
            print('step-rise: error: %s: no such recording' % r, file=sys.stderr)
            return 2
    rows = [('as imported', {}, {})]
    for k in floats(a.gyro_shift, '--gyro-shift'):
        if k != int(k):
            print('step-rise: error: --gyro-shift: %g is not a whole number of samples' % k, file=sys.stderr)
            return 2
        rows.append(('gyro leads by %+d samples' % k, {'shift': int(k)}, {}))
    for s in floats(a.gyro_scale, '--gyro-scale'):
        rows.append(('gyro x %g' % s, {'gyro_scale': s}, {}))
    for s in floats(a.accel_scale, '--accel-scale'):
        rows.append(('accel x %g' % s, {'accel_scale': s}, {}))
    for j in a.config:
        try:
            extra = json.loads(j)
        except ValueError as e:
            print('step-rise: error: --config %r: not JSON (%s)' % (j, e), file=sys.stderr)
            return 2
        if not isinstance(extra, dict):
            print('step-rise: error: --config %r: not a JSON object' % j, file=sys.stderr)
            return 2
        rows.append(('config %s' % json.dumps(extra, sort_keys=True), {}, extra))
    names = [os.path.basename(r).split('.')[0] for r in a.recordings]
    print('| perturbation | ' + ' | '.join(names) + ' |')
    print('|---|' + '---|' * len(names))
    with tempfile.TemporaryDirectory(prefix='step_rise_') as wd:
        for label, p, extra in rows:
            cells = []
            for r in a.recordings:
                rec = r
                if p:
                    rec = os.path.join(wd, 'perturbed.lcmlog')
                    perturb(r, rec, **p)
                cfg = json.loads(json.dumps(extra))
                h = cfg.setdefault('height', {})
                if not isinstance(h, dict):
                    print('step-rise: error: --config: "height" must be an object', file=sys.stderr)
                    return 2
                h['aid'] = False
                m, n = mean_rise(a.insole, rec, cfg, wd)
                cells.append('%+.1f' % m)
            print('| %s | %s |' % (label, ' | '.join(cells)), flush=True)
    print('(mean rise per step, cm, up positive; height aid off)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
