#!/usr/bin/env python3
"""mti_g710_foot stairs against the barometer (issue 21: height gained within 10 % of the
barometer's; docs/results.md#mti-stairs).

Every stair recording of the set is imported with tools/datasets/mti_g710_foot.json and replayed
with the defaults. The barometer (50 Hz, 1 Pa steps) gives the height by the hypsometric formula
h = (R T / g) ln(p_start / p) at T = 288.15 K (the standard atmosphere's; 5 K of air temperature
moves every barometer rise by 1.7 %), smoothed by a 1 s centred mean. A flight is start to end for
the recordings that only go up or only go down; a down-and-up recording is split at the
barometer's extremum into its two flights. The navigator's height at an instant is the mean of
its stance samples within +/-0.5 s of it (all samples if it has no stance there), the
barometer's the 1 s mean there. Prints one markdown row per flight (navigator rise, barometer
rise, ratio) and the barometer's own noise and closure.

  run_mti_stairs.py          all flights; exit 1 unless the bound is met on every one (open)
  run_mti_stairs.py --met    only the flights in MET (the ones that met the bound when the runner
                             was written): a regression guard, exit 1 when one of them misses
  run_mti_stairs.py --flat   the level recordings (straight walks and runs, the hallway walk): the
                             navigator's end height above its start, the barometer's beside it;
                             exit 1 unless every walk in FLAT_MET ends within FLAT_BOUND of its
                             start level (the others are printed: open)

Exit 77 when the data set is missing."""
import glob
import math
import os
import re
import sys

import numpy as np

import realdata_common
from realdata_common import datasets_dir, workdir, import_and_replay
from insole_tools import csvio

BOUND = 0.10
R_D, G, T_K = 287.05, 9.80665, 288.15  # dry air J/(kg K), m/s^2, standard atmosphere at sea level
SPAN_S = 1.0
# Flights that meet the bound with the defaults (--met asserts them). Written with 5; the
# false-stance guard (NavConfig::false_stance_swing_s, docs/results.md#false-stance) brought the
# four walked-up flights below in (ratios 0.78-0.55 before, 0.96-1.06 with it) and moved one out:
# stair_walk_down_up_foot1:up, 1.000 -> 1.116 (its down flight 0.61 -> 0.74).
MET = ('foot_run_outdoor/2022_1_12_stair_run_downup_foot1:down', 'foot_run_outdoor/2022_1_12_stair_run_downup_foot1:up',
       'foot_run_outdoor/2022_1_12_stair_run_up_foot1:up', 'foot_run_outdoor/2022_1_12_stair_up_run_foot2:up',
       'foot_walk_indoor/2022_1_14_stair_walk_up_foot1:up', 'foot_walk_indoor/2022_1_14_stair_walk_up_foot2:up',
       'foot_walk_outdoor/2022_1_12_stair_up_walk_foot2:up', 'foot_walk_outdoor/2022_1_12_stair_walk_up_foot1:up')

# Level recordings: they start and end on the same floor or street (the barometer's own end-minus-
# start over them is 0.02-0.51 m, its drift over a minute). FLAT_MET: the walks that ended within
# FLAT_BOUND when the lone-ramp rule (height.ramp_confirm_steps) came in; the 70 m walk ended
# 0.33-0.81 m up before it (docs/notes/height-aid.md). The indoor run foot1 met it too with the
# stride floor off (+0.03 m), not with it on (+0.54 m, docs/results.md#mti-flat).
FLAT_BOUND = 0.30
FLAT_MET = ('foot_walk_outdoor/2022_1_12_straight_walk_70_foot1', 'foot_walk_indoor/2022_1_13_straight_walk_foot1',
            'foot_walk_indoor/2022_1_13_straight_walk_foot2')


def baro_series(path):
    b = csvio.read_table(path, exact=('t_s', 'pressure_Pa'), min_rows=int(4 * 50 * SPAN_S))
    t, p = b['t_s'], b['pressure_Pa']
    if np.any(p <= 0.0):
        i = int(np.flatnonzero(p <= 0.0)[0])
        raise csvio.CsvError(path, i + 2, 'pressure_Pa %g is not a pressure' % p[i])
    h = R_D * T_K / G * np.log(p[0] / p)
    n = max(1, int(round(SPAN_S / np.median(np.diff(t)))))
    k = np.ones(n) / n
    # centred 1 s mean, the ends from the samples there are
    hs = np.convolve(h, k, mode='same') / np.convolve(np.ones_like(h), k, mode='same')
    return t, h, hs


def at(t, v, t0, stance=None):
    """Mean of v within +/- SPAN_S / 2 of t0 (clipped to the record), over stance samples if any."""
    lo = min(max(t0, t[0] + SPAN_S / 2), t[-1] - SPAN_S / 2)
    m = (t >= lo - SPAN_S / 2) & (t <= lo + SPAN_S / 2)
    if stance is not None and np.any(m & stance):
        m &= stance
    return float(np.mean(v[m]))


def flights(name, tb, hs):
    """[(label, t0, t1)]: start to end, or two legs split at the barometer's extremum."""
    t0, t1 = tb[0], tb[-1]
    if 'down_up' in name or 'downup' in name:
        inner = (tb > t0 + 2.0) & (tb < t1 - 2.0)
        tm = float(tb[inner][np.argmin(hs[inner])])
        return [('down', t0, tm), ('up', tm, t1)]
    return [('up' if '_up' in name else 'down', t0, t1)]


def flat(d, wd):
    srcs = sorted(glob.glob(os.path.join(d, 'foot_*', '*straight*_imu.csv')) + glob.glob(os.path.join(d, '*_imu.csv')))
    if not srcs:
        print('FAIL: no level recordings (*straight*_imu.csv) under %s' % d)
        return 1
    print('| recording | steps | level / ramp / stair steps | navigator end height (m) | barometer (m) | within %.2f m |' % FLAT_BOUND)
    print('|---|---|---|---|---|---|')
    bad, seen = [], []
    for src in srcs:
        base = src[:-len('_imu.csv')]
        rel = os.path.relpath(base, d)
        baro = base + '_baro.csv'
        if not os.path.exists(baro):
            print('FAIL: %s has no barometer file %s' % (src, baro))
            return 1
        tb, _, hs = baro_series(baro)
        _, traj, _ = import_and_replay('mti_g710_foot', src, wd)
        tr = csvio.read_trajectory(traj)
        t, hn, st = tr['t'] - tr['t'][0], -tr['z'], tr['stance'] > 0.5
        nav = at(t, hn, t[-1], st) - at(t, hn, 0.0, st)
        bar = at(tb, hs, tb[-1]) - at(tb, hs, tb[0])
        counts = steps_line()
        ok = abs(nav) <= FLAT_BOUND
        print('| %s | %s | %+.2f | %+.2f | %s |' % (rel, counts, nav, bar, 'met' if ok else '**missed**'))
        seen.append(rel)
        if rel in FLAT_MET and not ok:
            bad.append(rel)
    missing = [k for k in FLAT_MET if k not in seen]
    if missing:
        print('FAIL: recordings of FLAT_MET not found: %s' % ', '.join(missing))
        return 1
    print('mti level walks (--flat): %d of %d in FLAT_MET within %.2f m of their start level%s: %s' % (
        len(FLAT_MET) - len(bad), len(FLAT_MET), FLAT_BOUND, (' (outside: %s)' % ', '.join(bad)) if bad else '',
        'PASS' if not bad else 'FAIL'))
    return 0 if not bad else 1


def steps_line():
    """'N | L / R / S' from the last replay's height summary line."""
    m = re.search(r'(\d+) level, (\d+) stair \(.*?\), (\d+) ramp steps', realdata_common.last_replay_stderr or '')
    if not m:
        raise csvio.CsvError('insole replay', 0, 'no height summary line in its output')
    lv, stair, ramp = (int(g) for g in m.groups())
    return '%d | %d / %d / %d' % (lv + stair + ramp, lv, ramp, stair)


def main():
    d = datasets_dir('mti_g710_foot')
    if '--flat' in sys.argv[1:]:
        return flat(d, workdir('mti_flat'))
    met_only = '--met' in sys.argv[1:]
    wd = workdir('mti_stairs')
    srcs = sorted(glob.glob(os.path.join(d, 'foot_*', '*stair*_imu.csv')))
    if not srcs:
        print('FAIL: no stair recordings (*stair*_imu.csv) under %s' % d)
        return 1
    rows, bad = [], []
    print('| recording | flight | navigator rise (m) | barometer rise (m) | ratio | within 10 % |')
    print('|---|---|---|---|---|---|')
    noise, closure = [], []
    for src in srcs:
        base = src[:-len('_imu.csv')]
        name = os.path.basename(os.path.dirname(src)) + '/' + os.path.basename(base)
        baro = base + '_baro.csv'
        if not os.path.exists(baro):
            print('FAIL: %s has no barometer file %s' % (src, baro))
            return 1
        tb, hb, hs = baro_series(baro)
        # The barometer at rest: the raw samples' std over the first second, and its 1 s means'.
        first = tb <= tb[0] + SPAN_S
        noise.append((name, float(np.std(hb[first])), float(np.std(hb[first]) / math.sqrt(first.sum()))))
        _, traj, _ = import_and_replay('mti_g710_foot', src, wd)
        tr = csvio.read_trajectory(traj)
        t, hn, st = tr['t'] - tr['t'][0], -tr['z'], tr['stance'] > 0.5
        fl = flights(name, tb, hs)
        if len(fl) == 2:  # down and back up: the start-to-end of both, which should close
            closure.append((name, at(t, hn, t[-1], st) - at(t, hn, 0.0, st), at(tb, hs, tb[-1]) - at(tb, hs, tb[0])))
        for label, a, b in fl:
            nav = at(t, hn, b, st) - at(t, hn, a, st)
            bar = at(tb, hs, b) - at(tb, hs, a)
            ratio = nav / bar if abs(bar) > 0.5 else float('nan')
            ok = math.isfinite(ratio) and abs(ratio - 1.0) <= BOUND
            key = '%s:%s' % (name, label)
            rows.append((key, ok))
            print('| %s | %s | %+.2f | %+.2f | %.3f | %s |' % (name, label, nav, bar, ratio, 'met' if ok else '**missed**'))
            if (not met_only or key in MET) and not ok:
                bad.append(key)
    print()
    print('barometer at rest (first %.0f s): raw std %.2f-%.2f m, of a 1 s mean %.3f-%.3f m' % (
        SPAN_S, min(n[1] for n in noise), max(n[1] for n in noise), min(n[2] for n in noise), max(n[2] for n in noise)))
    for name, nav, bar in closure:
        print('closure of %s (start to end, down and back up): navigator %+.2f m, barometer %+.2f m' % (name, nav, bar))
    n_ok = sum(ok for _, ok in rows)
    if met_only:
        checked = [k for k, _ in rows if k in MET]
        missing = [k for k in MET if k not in checked]
        if missing:
            print('FAIL: flights of MET not found: %s' % ', '.join(missing))
            return 1
        print('mti stairs (--met): %d of %d flights that met the bound still within %.0f %%%s: %s' % (
            len(checked) - len(bad), len(checked), 100 * BOUND, (' (outside: %s)' % ', '.join(bad)) if bad else '',
            'PASS' if not bad else 'FAIL'))
        return 0 if checked and not bad else 1
    print('mti stairs: %d of %d flights within %.0f %% of the barometer%s: %s' % (
        n_ok, len(rows), 100 * BOUND, (' (outside: %s)' % ', '.join(bad)) if bad else '', 'PASS' if not bad else 'FAIL'))
    return 0 if not bad else 1


if __name__ == '__main__':
    try:
        sys.exit(main())
    except csvio.CsvError as e:
        print('FAIL: %s' % e)
        sys.exit(1)
