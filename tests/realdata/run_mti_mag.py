#!/usr/bin/env python3
"""The heading aid on mti_g710_foot's real magnetometer (Xsens MTi-G-710 on the shoe; issue 22).

  field    every recording: import with the magnetometer (tools/datasets/mti_g710_foot.json),
           `insole calibrate` with no options, replay pure ZUPT and `--method proposed` (with the
           calibration where accepted, uncalibrated where refused), and the per-stance field
           statistics against the proposed GLRT's noise figures and threshold (`insole config
           --dump`): median step-to-step |d|m|| (uT and % of |m|), |dI|, |d_k| (the change of
           psi_mag - psi_gyro), each as a multiple of its sigma, the median GLRT statistic and the
           share of ready stances under gamma. Asserts that the aid is never worse than pure ZUPT
           by more than 5 % where there is a figure to judge it by (the outdoor straight walks'
           end heading against the GNSS course), and that it applies no heading update where
           there is none (a track nobody can score must not be changed by a field this disturbed).
  outdoor  the straight outdoor walks and runs with +0.1 deg/s on the sensor's z axis (the body z,
           tilted with the foot: about 16 deg from the vertical in stance) from t = 3 s on: the end
           heading error against the GNSS course for pure ZUPT, the proposed aid as shipped, the
           aid on every stance (no detector: what any detector threshold could at best give), and
           the stance magnetic heading's own course change against the GNSS's. Asserts what is met.

Usage: run_mti_mag.py field|outdoor [--bias DEG_S] (default 0.1; INSOLE_BIN, INSOLE_DATASETS, INSOLE_WORKDIR as the other
drivers; docs/results.md#mti-mag)."""
import csv
import json
import math
import os
import re
import sys

import numpy as np

from realdata_common import (REPO, datasets_dir, workdir, insole_bin, run, calibrate, csvio, mag_axis_check,
                             replay_method, aid_count, detector_mag)
from insole_tools import mag_iron

W10 = 10.0  # metres at each end of a straight walk over which its course is taken
BIAS_DPS = 0.1
BIAS_FROM_S = 3.0  # after the start's alignment (0.5 s still), which would otherwise learn it
TOL = 0.05
# The clean-field check's absolute floor (deg): a tenth of the 2.1-2.6 deg the bias adds over the walks.
CLEAN_FLOOR_DEG = 0.25
STRAIGHT = ['foot_walk_outdoor/2022_1_12_straight_walk_70_foot1', 'foot_walk_outdoor/2022_1_12_straight_walk_foot2',
            'foot_run_outdoor/2022_1_12_straight_run_50_foot1', 'foot_run_outdoor/2022_1_12_straight_run_foot2']


def wrapd(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def circmean_deg(a):
    a = np.radians(a)
    return math.degrees(math.atan2(np.mean(np.sin(a)), np.mean(np.cos(a))))


def end_masks(x, y):
    """Masks of the first and last min(10 m, a third) of a path, by distance along it."""
    d = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    L = d[-1]
    s = min(W10, L / 3.0)
    return d <= s, d >= L - s, L


def seg_course(x, y, m):
    """Course (deg, from north = x) between the first and last point of the masked part (NED x, y)."""
    i = np.where(m)[0]
    return math.degrees(math.atan2(y[i[-1]] - y[i[0]], x[i[-1]] - x[i[0]]))


def gnss_path(stem):
    """North, east (m) of the fixes while moving (fixType 3, hAcc < 20 m, gSpeed > 0.5 m/s)."""
    g = list(csv.DictReader(open(stem + '_gnss.csv')))
    g = [r for r in g if int(r['fixType']) >= 3 and float(r['hAcc_m']) < 20]
    lat = np.array([float(r['lat_deg']) for r in g])
    lon = np.array([float(r['lon_deg']) for r in g])
    sp = np.array([float(r['gSpeed_mps']) for r in g])
    mv = np.where(sp > 0.5)[0]
    lat, lon = lat[mv[0]:mv[-1] + 1], lon[mv[0]:mv[-1] + 1]
    n = (lat - lat[0]) * 111320.0
    e = (lon - lon[0]) * 111320.0 * math.cos(math.radians(lat[0]))
    return n, e


def course_change(x, y):
    """Course change first to last 10 m of a path (deg) and its length (m)."""
    f, l, L = end_masks(x, y)
    return float(wrapd(seg_course(x, y, l) - seg_course(x, y, f))), L


def imu_csv_with_bias(src, dst, bias_dps, attitude=None):
    """A copy of the recording's IMU CSV with bias_dps added about the body z axis (= -sensor z,
    the descriptor's axis map) from BIAS_FROM_S on. attitude (a trajectory: t, roll, pitch, yaw):
    every fresh magnetometer sample replaced by CLEAN_FIELD_UT seen at that attitude, a field with
    no disturbance and no iron."""
    b = math.radians(bias_dps)
    with open(src) as fi, open(dst, 'w', newline='') as fo:
        r = csv.DictReader(fi)
        w = csv.DictWriter(fo, r.fieldnames)
        w.writeheader()
        for row in r:
            t = float(row['t_s'])
            if t >= BIAS_FROM_S:
                row['gz_rps'] = repr(float(row['gz_rps']) - b)
            if attitude is not None and row['mx_au'] != '':
                m = clean_field_au(attitude, t)
                row['mx_au'], row['my_au'], row['mz_au'] = (repr(float(v)) for v in m)
            w.writerow(row)


CLEAN_FIELD_UT = np.array([54.5 * math.cos(math.radians(59.0)), 0.0, 54.5 * math.sin(math.radians(59.0))])  # NED


def clean_field_au(traj, t):
    """CLEAN_FIELD_UT in the sensor frame, in the set's unit, at the trajectory's attitude at t."""
    r, p, y = (float(np.interp(t, traj['t'], traj[k])) for k in ('roll', 'pitch', 'yaw'))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    C = np.array([[cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy],
                  [cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy],
                  [-sp, sr * cp, cr * cp]])  # body to NED, ZYX
    body = C.T @ CLEAN_FIELD_UT
    return np.array([body[0], -body[1], -body[2]]) / 54.5  # sensor = diag(1, -1, -1) body (the axis map)


def import_rec(src, rec):
    run([os.path.join(REPO, 'tools', 'import'), '-q', '--dataset', 'mti_g710_foot', src, '-o', rec])


def replay(rec, tag, method='zupt', calib=None, config=None):
    """realdata_common.replay_method next to the recording; (traj, detector rows, updates, det path)."""
    traj, det, aid = replay_method(rec, os.path.dirname(rec), method, calib, tag, config)
    updates = 0 if method == 'zupt' else aid_count(aid, 'updates')
    return csvio.read_trajectory(traj), csvio.read_detector(det), updates, det


def stance_terms(det, mc):
    """The GLRT's per-step terms over consecutive valid stances, and the statistic where ready."""
    ok = det['valid'] > 0.5
    idx = np.where(ok)[0]
    pairs = idx[1:][np.diff(idx) == 1]  # a stance and the valid one before it
    prev = pairs - 1
    wr = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    dpsi = wr(wr(det['psi_mag'][pairs] - det['psi_gyro'][pairs]) - wr(det['psi_mag'][prev] - det['psi_gyro'][prev]))
    di = det['incl'][pairs] - det['incl'][prev]
    dm = det['mag_ut'][pairs] - det['mag_ut'][prev]
    T = det['glrt'][ok & (det['glrt'] > 0)]
    return {'valid': int(ok.sum()), 'pairs': int(len(pairs)),
            'mag_ut': float(np.median(det['mag_ut'][ok])) if ok.any() else float('nan'),
            'incl_deg': float(np.degrees(np.median(det['incl'][ok]))) if ok.any() else float('nan'),
            'dm_ut': float(np.median(np.abs(dm))) if len(pairs) else float('nan'),
            'dm_pct': float(100 * np.median(np.abs(dm) / det['mag_ut'][prev])) if len(pairs) else float('nan'),
            'dI_deg': float(np.degrees(np.median(np.abs(di)))) if len(pairs) else float('nan'),
            'dpsi_deg': float(np.degrees(np.median(np.abs(dpsi)))) if len(pairs) else float('nan'),
            'dm_sig': float(np.median(np.abs(dm)) / mc['sigma_mag_ut']) if len(pairs) else float('nan'),
            'dI_sig': float(np.median(np.abs(di)) / mc['sigma_incl_rad']) if len(pairs) else float('nan'),
            'dpsi_sig': float(np.median(np.abs(dpsi)) / mc['sigma_psi_rad']) if len(pairs) else float('nan'),
            'T_med': float(np.median(T)) if len(T) else float('nan'),
            'T_min': float(np.min(T)) if len(T) else float('nan'),
            'pass_pct': float(100 * np.mean(T < mc['gamma'])) if len(T) else float('nan'),
            'detections': int((det['proposed'] > 0.5).sum())}


def session(stem):
    """(day, foot) of a recording's name: one shoe on one day."""
    day = re.match(r'2022_1[-_](\d+)', stem)
    foot = re.search(r'foot_?(\d)', stem)
    return (day.group(1) if day else '?', foot.group(1) if foot else '?')


def short_reason(why):
    m = re.search(r'refusing to calibrate: (.*)', why)
    t = m.group(1) if m else why
    c = re.search(r'cover only (\d+) deg', t)
    return 'refused: coverage %s deg' % c.group(1) if c else 'refused: ' + t.split(':')[0][:40]


def recordings(D):
    out = []
    for sub in sorted(os.listdir(D)):
        p = os.path.join(D, sub)
        names = sorted(os.listdir(p)) if os.path.isdir(p) else ([sub] if sub.endswith('_imu.csv') else [])
        for n in names:
            if n.endswith('_imu.csv'):
                out.append(os.path.join(p, n) if os.path.isdir(p) else p)
    return out


def heading_error(traj, gnss_change):
    c, _ = course_change(traj['x'], traj['y'])
    return float(wrapd(c - gnss_change))


def session_iron(stem, iron_windows, wd):
    """mag-iron fitted on the other recordings of the same day and foot (of the same day when the
    recording names no foot), written as a --calib file; (path, figures on this recording)."""
    others = [w for k, w in iron_windows.items() if k != stem and session(k) == session(stem)] or \
             [w for k, w in iron_windows.items() if k != stem and session(k)[0] == session(stem)[0]]
    T, b, _ = mag_iron.fit([x for w in others for x in w])
    f = mag_iron.figures(iron_windows[stem], T, b, mag_iron.fit_fields(iron_windows[stem], T, b))
    f['iron_ut'] = float(np.linalg.norm(b))
    path = os.path.join(wd, stem + '.iron.json')
    json.dump(mag_iron.calib_json(T, b, 'the other recordings of its session'), open(path, 'w'))
    return path, f


def field(D, wd):
    mc = detector_mag()
    rows, bad = [], []
    srcs = recordings(D)
    recs, iron_windows = {}, {}
    for src in srcs:  # every recording's stride windows first: each one's iron comes from the others
        stem = os.path.basename(src)[:-len('_imu.csv')]
        recs[stem] = os.path.join(wd, stem + '.lcmlog')
        import_rec(src, recs[stem])
        iron_windows[stem] = mag_iron.windows(*mag_iron.load(recs[stem]))
    for src in srcs:
        stem = os.path.basename(src)[:-len('_imu.csv')]
        rec = recs[stem]
        calib, why = calibrate(rec, wd, method=None)
        tz, dz, _, dzp = replay(rec, 'zupt')
        tp, _, up, _ = replay(rec, 'proposed', 'proposed', calib)  # the factory-calibrated field where refused
        cj, fi = session_iron(stem, iron_windows, wd)
        ti, di, ui, _ = replay(rec, 'iron', 'proposed', cj)
        r = {'recording': stem, 'calibration': 'ok' if calib else short_reason(why), 'updates': up, 'iron_updates': ui,
             **stance_terms(dz, mc), 'iron': fi, 'iron_terms': stance_terms(di, mc), 'axes': mag_axis_check(dzp)}
        straight = [w for w in STRAIGHT if src.endswith(w + '_imu.csv')]
        if straight:
            g, _ = course_change(*gnss_path(os.path.join(D, straight[0])))
            e = [abs(heading_error(t, g)) for t in (tz, tp, ti)]
            r['score'] = '%.2f / %.2f / %.2f' % tuple(e)
            for name, v in (('proposed', e[1]), ('proposed with the session iron', e[2])):
                if v > e[0] * (1 + TOL) + 1e-9:
                    bad.append('%s: %s end heading error %.2f deg > pure ZUPT %.2f deg + 5 %%' % (stem, name, v, e[0]))
        else:
            diff = max(float(np.max(np.hypot(tz['x'] - t['x'], tz['y'] - t['y']))) if len(tz['x']) == len(t['x'])
                       else float('inf') for t in (tp, ti))
            r['score'] = 'tracks differ by %.3f m' % diff
            for name, u in (('', up), (' with the session iron', ui)):
                if u > 0:
                    bad.append('%s: %d heading updates%s on a recording with nothing to judge them by' % (stem, u, name))
        rows.append(r)
    print('GLRT: sigma_m %.2f uT, sigma_I %.2f deg, sigma_psi %.2f deg, gamma %.2f, W %d. (x N): the median |step change| '
          'over sigma; turn slope: the stance magnetic heading change against the gyro\'s on steps turning > 20 deg (+1 when the axes are right). Iron: mag-iron fitted on the other recordings of the session, its residual on this one. Last '
          'column: outdoor straight walks |end heading error| vs the GNSS course, pure ZUPT / proposed / proposed with '
          'the session iron (deg); the others: the largest distance of the aided tracks from pure ZUPT\'s' % (
              mc['sigma_mag_ut'], math.degrees(mc['sigma_incl_rad']), math.degrees(mc['sigma_psi_rad']), mc['gamma'],
              mc['window_steps']))
    print('| recording | stances | median \\|m\\| (uT) | median I (deg), turn slope (turns) | \\|d\\|m\\|\\| uT (% of \\|m\\|, x sigma_m) | '
          '\\|dI\\| deg (x sigma_I) | \\|d_k\\| deg (x sigma_psi) | GLRT T median / min | ready under gamma | '
          'insole calibrate | updates | session iron (uT): stride residual, field change per stride | with it: T median / min, updates | '
          'pure ZUPT / proposed / with iron |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        f, it = r['iron'], r['iron_terms']
        ax = r['axes']
        slope = '%.2f (%d)' % (ax['turn_slope'], ax['turns']) if ax.get('turns', 0) >= 2 else '-'
        print('| %s | %d | %.1f | %.1f, %s | %.2f (%.1f %%, %.0f) | %.2f (%.0f) | %.2f (%.1f) | %.0f / %.1f | %.1f %% | %s | %d | '
              '%.1f: %.1f %%, %.1f %% | %.0f / %.1f, %d | %s |' % (
                  r['recording'], r['valid'], r['mag_ut'], r['incl_deg'], slope, r['dm_ut'], r['dm_pct'], r['dm_sig'], r['dI_deg'],
                  r['dI_sig'], r['dpsi_deg'], r['dpsi_sig'], r['T_med'], r['T_min'], r['pass_pct'], r['calibration'],
                  r['updates'], f['iron_ut'], f['residual_pct'], f['field_change_pct'], it['T_med'], it['T_min'],
                  r['iron_updates'], r['score']))
    tmin = min(min(r['T_min'], r['iron_terms']['T_min']) for r in rows)
    print('smallest GLRT statistic over every stance of every recording, with or without the iron: %.1f (gamma %.1f)' % (
        tmin, mc['gamma']))
    if bad:
        print('FAIL:\n  ' + '\n  '.join(bad))
        return 1
    print('PASS: on every recording the aid is within 5 %% of pure ZUPT where the GNSS course judges it, and applies no '
          'update where nothing does (%d recordings; %d updates, %d with the session iron)' % (
              len(rows), sum(r['updates'] for r in rows), sum(r['iron_updates'] for r in rows)))
    return 0


def gait(wk):
    return 'runs' if '_run' in wk else 'walks'


def noise_fit(recs, wd, name):
    """The GLRT's sigmas as `insole mag-noise` gives them on these recordings (robust, every stance
    pair), averaged: a --config with the detector's noise model fitted to them (gamma unchanged)."""
    sig = []
    for rec in recs:
        out = os.path.join(wd, os.path.basename(rec) + '.noise.json')
        run([insole_bin(), 'mag-noise', rec, '-o', out])
        sig.append(json.load(open(out))['mag'])
    cfg = {k: float(np.mean([x[k] for x in sig])) for k in ('sigma_psi_rad', 'sigma_incl_rad', 'sigma_mag_ut')}
    path = os.path.join(wd, 'noise_%s.json' % name)
    json.dump({'mag': cfg}, open(path, 'w'))
    return path, cfg


def outdoor(D, wd):
    every = os.path.join(wd, 'every_stance.json')  # no detector: every valid stance is a fix
    json.dump({'mag': {'gamma': 1e6}}, open(every, 'w'))  # the largest gamma allowed: above every T here
    recs = {}
    for wk in STRAIGHT:
        for bias in (0.0, BIAS_DPS):
            src = os.path.join(wd, '%s_b%g_imu.csv' % (os.path.basename(wk), bias))
            imu_csv_with_bias(os.path.join(D, wk) + '_imu.csv', src, bias)
            recs[wk, bias] = os.path.join(wd, '%s_b%g.lcmlog' % (os.path.basename(wk), bias))
            import_rec(src, recs[wk, bias])
            os.remove(src)
    # the same walks with the magnetometer replaced by a clean field at the bias-free pure-ZUPT attitude
    for wk in STRAIGHT:
        t0, _, _, _ = replay(recs[wk, 0.0], 'zupt')
        src = os.path.join(wd, '%s_clean_imu.csv' % os.path.basename(wk))
        imu_csv_with_bias(os.path.join(D, wk) + '_imu.csv', src, BIAS_DPS, attitude=t0)
        recs[wk, 'clean'] = os.path.join(wd, '%s_clean.lcmlog' % os.path.basename(wk))
        import_rec(src, recs[wk, 'clean'])
        os.remove(src)
    # a detector noise model fitted on one gait (the bias-free recordings), judged on the other
    fits = {g: noise_fit([recs[wk, 0.0] for wk in STRAIGHT if gait(wk) == g], wd, g) for g in ('walks', 'runs')}
    rows, fails = [], []
    for wk in STRAIGHT:
        stem = os.path.basename(wk)
        g, L = course_change(*gnss_path(os.path.join(D, wk)))
        r = {'walk': stem, 'L': L, 'gnss': g}
        tz, _, _, _ = replay(recs[wk, 0.0], 'zupt')
        r['zupt_b0'] = heading_error(tz, g)
        rec = recs[wk, BIAS_DPS]
        tz, dz, _, _ = replay(rec, 'zupt')
        r['zupt'] = heading_error(tz, g)
        tp, _, r['prop_up'], _ = replay(rec, 'proposed', 'proposed')
        r['prop'] = heading_error(tp, g)
        te, _, r['every_up'], _ = replay(rec, 'every', 'proposed', None, every)
        r['every'] = heading_error(te, g)
        own, other = gait(wk), 'runs' if gait(wk) == 'walks' else 'walks'
        for k, fit in (('train', own), ('test', other)):
            t, _, r[k + '_up'], _ = replay(rec, 'fit_' + fit, 'proposed', None, fits[fit][0])
            r[k] = heading_error(t, g)
        tc, _, r['clean_up'], _ = replay(recs[wk, 'clean'], 'proposed', 'proposed')
        r['clean'] = heading_error(tc, g)
        # the stance magnetic heading's own course change, first to last 10 m of the track
        ok = dz['valid'] > 0.5
        f, l, _ = end_masks(dz['x'][ok], dz['y'][ok])
        psi = np.degrees(dz['psi_mag'][ok])
        r['mag'] = float(wrapd(wrapd(circmean_deg(psi[l]) - circmean_deg(psi[f])) - g)) if f.sum() and l.sum() else float('nan')
        r['mag_n'] = '%d/%d' % (f.sum(), l.sum())
        rows.append(r)
    for g, (_, c) in fits.items():
        print('noise model fitted on the %s (insole mag-noise, mean of the recordings): sigma_psi %.1f deg, sigma_I %.1f deg, '
              'sigma_m %.1f uT' % (g, math.degrees(c['sigma_psi_rad']), math.degrees(c['sigma_incl_rad']), c['sigma_mag_ut']))
    print('| walk | GNSS path (m) | GNSS course change (deg) | pure ZUPT, no bias | pure ZUPT | proposed (updates) | '
          'GLRT noise fitted on the same gait: train (updates) | on the other gait: test (updates) | '
          'aid on every stance (updates) | stance magnetic heading change vs GNSS (stances first/last) | '
          'proposed in a clean synthetic field (updates) |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        print('| %s | %.1f | %+.1f | %+.1f | %+.1f | %+.1f (%d) | %+.1f (%d) | %+.1f (%d) | %+.1f (%d) | %+.1f (%s) | %+.1f (%d) |' % (
            r['walk'], r['L'], r['gnss'], r['zupt_b0'], r['zupt'], r['prop'], r['prop_up'], r['train'], r['train_up'],
            r['test'], r['test_up'], r['every'], r['every_up'], r['mag'], r['mag_n'], r['clean'], r['clean_up']))
    print('(end heading error against the GNSS course, deg; +%.1f deg/s on the sensor z axis from t = %.0f s on in every column '
          'but the first)' % (BIAS_DPS, BIAS_FROM_S))
    for r in rows:
        if abs(r['prop']) > abs(r['zupt']) * (1 + TOL) + 1e-9:
            fails.append('%s: proposed %.2f deg worse than pure ZUPT %.2f deg by more than 5 %%' % (r['walk'], r['prop'], r['zupt']))
        # The clean field is made at the bias-free pure-ZUPT attitude, so its reference is that
        # track's heading (column 4), not the GNSS course: an aid that follows the field moves the
        # biased track towards it, whichever side of the GNSS course it lies.
        # An absolute floor of CLEAN_FLOOR_DEG beside the 5 %: the consistency fall-back (on by
        # default) applies no fix before its first 16, half of these 33-39 s walks, so the aid
        # moves the end heading by tenths of a degree either way (+0.11 deg on straight_walk_foot2).
        if abs(r['clean'] - r['zupt_b0']) > max(abs(r['zupt'] - r['zupt_b0']) * (1 + TOL), abs(r['zupt'] - r['zupt_b0']) + CLEAN_FLOOR_DEG) + 1e-9:
            fails.append('%s: in a clean synthetic field the aid ends %.2f deg from the field\'s reference (the bias-free '
                         'pure ZUPT), further than pure ZUPT %.2f deg by more than 5 %% and %.2f deg' % (
                             r['walk'], r['clean'] - r['zupt_b0'], r['zupt'] - r['zupt_b0'], CLEAN_FLOOR_DEG))
    met = [r['walk'] for r in rows if abs(r['prop']) <= 3.0]
    print('within 3 deg of the GNSS course with +%.1f deg/s (proposed): %d of %d (%s)' % (
        BIAS_DPS, len(met), len(rows), ', '.join(met) or '-'))
    if fails:
        print('FAIL:\n  ' + '\n  '.join(fails))
        return 1
    print('PASS: the proposed aid is never worse than pure ZUPT by more than 5 %% on the straight outdoor walks (%d updates), '
          'in their field against the GNSS course, and in a clean synthetic one by at most 5 %% or %.2f deg against its '
          'reference (%d updates)' % (sum(r['prop_up'] for r in rows), CLEAN_FLOOR_DEG,
                                                                        sum(r['clean_up'] for r in rows)))
    return 0


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else ''
    if mode not in ('field', 'outdoor'):
        print(__doc__)
        return 2
    global BIAS_DPS
    if '--bias' in sys.argv:
        BIAS_DPS = float(sys.argv[sys.argv.index('--bias') + 1])
    D = datasets_dir('mti_g710_foot')
    wd = workdir('mti_mag_' + mode + ('' if BIAS_DPS == 0.1 else '_%g' % BIAS_DPS))
    return field(D, wd) if mode == 'field' else outdoor(D, wd)


if __name__ == '__main__':
    sys.exit(main())
