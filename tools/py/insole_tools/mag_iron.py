#!/usr/bin/env python3
"""The shoe's iron from the gyro, with no model of the field's magnitude or direction.

`insole calibrate` fits a circle to levelled stance fields, which needs stances at every heading
(270 deg of coverage): a straight walk has one heading. The swing, though, turns the sensor
through 60-90 deg of pitch at every step. Within a short window (WINDOW_S, about one stride) the
field in the navigation frame is taken as constant, h_j, and the gyro gives the sensor's rotation
R_k from the window's start, so each fresh magnetometer sample is

    m_k = T R_k' h_j + b                       (body frame, uT)

with the iron shared by every window: b the hard iron, T the soft iron (det T = 1: the field's
scale is not observable this way and stays the sensor's own). Linear in (h_j) for a given (T, b)
and in (T, b) for given (h_j): alternating least squares from T = I, b = 0. `--hard-only` keeps
T = I (3 parameters instead of 12).

The residual says how far the field is from constant over a stride once the iron is removed: a
clean field with a fixed iron fits to the sensor noise; a field that changes with the foot's
position does not, whatever the iron. Printed: the RMS residual (uT and % of the median |h_j|),
and the median window-to-window change of |h_j| (the field's magnitude change from one stride to
the next, iron removed).

`-o CALIB.json` writes the fit as an `insole replay --calib` file (kind spatial: m_cal = matrix
(m - offset)). `--apply CALIB.json` fits only the fields h_j of the given recordings with that
iron and prints the same figures (a calibration fitted on one recording, judged on another).

Diagnostic: nothing of it runs on the board."""
import argparse
import json
import math
import sys

import numpy as np

WINDOW_S = 1.0
MIN_SAMPLES = 20  # fresh magnetometer samples a window needs


def rotation_series(t, gyro):
    """R_k (body at k to body at 0) by integrating the gyro (rad/s) with the exact exponential."""
    R = np.empty((len(t), 3, 3))
    R[0] = np.eye(3)
    for k in range(1, len(t)):
        th = gyro[k - 1] * (t[k] - t[k - 1])
        a = float(np.linalg.norm(th))
        K = np.array([[0, -th[2], th[1]], [th[2], 0, -th[0]], [-th[1], th[0], 0]])
        if a < 1e-12:
            E = np.eye(3) + K
        else:
            E = np.eye(3) + math.sin(a) / a * K + (1 - math.cos(a)) / (a * a) * (K @ K)
        R[k] = R[k - 1] @ E
    return R


def windows(t, gyro, mag_valid, mag, window_s=WINDOW_S):
    """[(R_k for the window's fresh samples, m_k)] over consecutive windows of window_s."""
    out = []
    i0 = 0
    n = len(t)
    while i0 < n - 1:
        i1 = int(np.searchsorted(t, t[i0] + window_s))
        i1 = min(max(i1, i0 + 2), n)
        sel = np.where(mag_valid[i0:i1])[0]
        if len(sel) >= MIN_SAMPLES:
            R = rotation_series(t[i0:i1], gyro[i0:i1])
            out.append((R[sel], mag[i0:i1][sel]))
        i0 = i1
    return out


def fit_fields(W, T, b):
    """h_j for each window given the iron."""
    H = []
    for R, M in W:
        A = np.einsum('ij,kjl->kil', T, np.transpose(R, (0, 2, 1))).reshape(-1, 3)  # T R_k'
        H.append(np.linalg.lstsq(A, (M - b).reshape(-1), rcond=None)[0])
    return H


def residual(W, T, b, H):
    r = [M - (np.einsum('kji,j->ki', R, h) @ T.T + b) for (R, M), h in zip(W, H)]
    return np.vstack(r)


def fit(W, hard_only=False, iterations=50):
    """(T, b, H) by alternating least squares."""
    T, b = np.eye(3), np.zeros(3)
    H = fit_fields(W, T, b)
    for _ in range(iterations):
        U = np.vstack([np.einsum('kji,j->ki', R, h) for (R, _), h in zip(W, H)])  # R_k' h_j
        Mall = np.vstack([M for _, M in W])
        if hard_only:
            b = (Mall - U).mean(0)
        else:
            X = np.c_[U, np.ones(len(U))]
            sol = np.linalg.lstsq(X, Mall, rcond=None)[0]
            T, b = sol[:3].T, sol[3]
            d = np.linalg.det(T)
            if not d > 0:
                raise ValueError('soft-iron fit is degenerate (det %.3g): too little rotation; try --hard-only' % d)
            T = T / np.cbrt(d)
        H = fit_fields(W, T, b)
    return T, b, H


def figures(W, T, b, H):
    r = residual(W, T, b, H)
    hn = np.linalg.norm(np.array(H), axis=1)
    rms = float(np.sqrt(np.mean(np.sum(r * r, 1))))
    return {'windows': len(W), 'samples': int(sum(len(M) for _, M in W)), 'residual_ut': rms,
            'residual_pct': 100.0 * rms / float(np.median(hn)), 'field_ut': float(np.median(hn)),
            'field_change_pct': float(100.0 * np.median(np.abs(np.diff(hn)) / hn[:-1])) if len(hn) > 1 else float('nan')}


def load(path):
    from .importer import read_log
    _, c = read_log(path)
    if len(c['t_us']) < 2:
        raise ValueError('no INSOLE_IMU samples (not an imported recording?)')
    t = (c['t_us'] - c['t_us'][0]) * 1e-6
    return t, c['gyro'], c['mag_valid'].astype(bool), c['mag']


def calib_json(T, b, source):
    """insole-magcal/1, kind spatial: m_cal = matrix (m - offset), the matrix the inverse of T."""
    return {'format': 'insole-magcal/1', 'kind': 'spatial', 'method': 'gyro-iron', 'recording': source,
            'offset_ut': [float(x) for x in b], 'matrix': [float(x) for x in np.linalg.inv(T).reshape(-1)]}


def read_calib(path):
    try:
        j = json.load(open(path))
    except json.JSONDecodeError as e:
        raise ValueError('%s: not JSON: %s' % (path, e)) from None
    if j.get('kind') != 'spatial' or len(j.get('matrix', [])) != 9 or len(j.get('offset_ut', [])) != 3:
        raise ValueError('%s: not a spatial calibration (kind, offset_ut[3], matrix[9])' % path)
    return np.linalg.inv(np.array(j['matrix'], float).reshape(3, 3)), np.array(j['offset_ut'], float)


def main(argv=None):
    ap = argparse.ArgumentParser(prog='mag-iron', description=__doc__.split('\n\n')[0])
    ap.add_argument('recordings', nargs='+', help='imported recordings (LCM logs) with a magnetometer')
    ap.add_argument('-o', dest='out', help='write the fit as an insole replay --calib file')
    ap.add_argument('--apply', help='judge this calibration on the recordings instead of fitting one')
    ap.add_argument('--hard-only', action='store_true', help='hard iron only (T = I)')
    ap.add_argument('--window-s', type=float, default=WINDOW_S, help='window length, s (default %(default)s)')
    ap.add_argument('--json', action='store_true', help='print the figures as JSON')
    a = ap.parse_args(argv)
    W = []
    for p in a.recordings:
        try:
            t, g, v, m = load(p)
        except Exception as e:  # noqa: BLE001 - lcm and the decoders raise many types on damaged files
            print('mag-iron: error: %s: %s' % (p, e), file=sys.stderr)
            return 3
        if not v.any():
            print('mag-iron: error: %s: no fresh magnetometer sample' % p, file=sys.stderr)
            return 3
        W += windows(t, g, v, m, a.window_s)
    if len(W) < 3:
        print('mag-iron: error: %d windows with %d+ fresh magnetometer samples (need 3)' % (len(W), MIN_SAMPLES), file=sys.stderr)
        return 3
    try:
        if a.apply:
            T, b = read_calib(a.apply)
            H = fit_fields(W, T, b)
        else:
            T, b, H = fit(W, a.hard_only)
    except (ValueError, OSError) as e:
        print('mag-iron: error: %s' % e, file=sys.stderr)
        return 3
    f = figures(W, T, b, H)
    f.update({'hard_iron_ut': [float(x) for x in b], 'soft_iron': [float(x) for x in T.reshape(-1)]})
    if a.out:
        with open(a.out, 'w') as fo:
            json.dump(calib_json(T, b, ' '.join(a.recordings)), fo, indent=2)
    if a.json:
        print(json.dumps(f))
    else:
        print('windows %d (%d samples); residual %.2f uT = %.1f %% of the median field %.1f uT; field change per '
              'window %.1f %%; hard iron [%s] uT' % (f['windows'], f['samples'], f['residual_ut'], f['residual_pct'],
                                                     f['field_ut'], f['field_change_pct'], ' '.join('%.1f' % x for x in b)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
