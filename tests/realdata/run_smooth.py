#!/usr/bin/env python3
"""The after-the-mission smoother (insole smooth) against the causal navigator on real recordings
(docs/results.md#smoother): the causal track is the smoother's own forward pass (--causal-csv,
identical to insole replay -o), so both come from one run.

  run_smooth.py ngimu   x-io NGIMU short and long walk, horizontal start-to-end (no check-in)
  run_smooth.py vicon   PyShoe Vicon, median ARMSE of the trials sorted by name, first and second
                        half (14 + 14), smoothed against causal; target: >= 30 % lower on both
  ... --zupt-heading navigator   the same with the ZUPT in the navigator's form (insole smooth's
                        option; the default is its own, constrained)

Exit 0 when the targets are met, 1 when not (the figures are printed either way)."""
import glob
import os
import sys
import numpy as np
from realdata_common import datasets_dir, workdir, insole_bin, run, score, table, REPO, config_args

SMOOTH_ARGS = []  # what main() passes on to insole smooth (--zupt-heading)


def smooth(dataset, src, wd):
    stem = os.path.splitext(os.path.basename(src))[0]
    rec = os.path.join(wd, stem + '.lcmlog')
    run([os.path.join(REPO, 'tools', 'import'), '--dataset', dataset, src, '-o', rec, '-q'])
    causal, smoothed = os.path.join(wd, stem + '.causal.csv'), os.path.join(wd, stem + '.smooth.csv')
    p = run([insole_bin(), 'smooth', rec, '-o', smoothed, '--causal-csv', causal] + config_args() + SMOOTH_ARGS)
    cost = [ln for ln in p.stderr.splitlines() if 'cost:' in ln]
    return rec, causal, smoothed, (cost[-1] if cost else '')


def ngimu():
    d, wd = datasets_dir('xio_ngimu_loops'), workdir('smooth_xio_ngimu')
    rows, ok = [], True
    for name, target in (('short_walk', 0.082), ('long_walk', 0.421)):
        _, c, s, _ = smooth('xio_ngimu_loops', os.path.join(d, name + '.csv'), wd)
        rc, rs = score.score_loop(c), score.score_loop(s)
        ok &= rs['end_error_h_m'] <= target
        rows.append({'trial': name, 'causal_h_m': '%.3f' % rc['end_error_h_m'], 'smoothed_h_m': '%.3f' % rs['end_error_h_m'],
                     'target_m': target, 'result': 'met' if rs['end_error_h_m'] <= target else 'NOT met'})
    table(rows, ['trial', 'causal_h_m', 'smoothed_h_m', 'target_m', 'result'])
    return ok


def vicon():
    d, wd = datasets_dir('pyshoe_vicon'), workdir('smooth_pyshoe_vicon')
    files = sorted(glob.glob(os.path.join(d, '*.mat')))
    rows, c_all, s_all = [], [], []
    for i, f in enumerate(files):
        rec, c, s, _ = smooth('pyshoe_vicon', f, wd)
        truth = rec + '.truth.csv'
        ac, as_ = score.score_pyshoe(c, truth)['armse_m'], score.score_pyshoe(s, truth)['armse_m']
        c_all.append(ac)
        s_all.append(as_)
        rows.append({'trial': 'trial %02d' % (i + 1), 'half': 1 + (i >= len(files) // 2), 'causal_m': '%.3f' % ac,
                     'smoothed_m': '%.3f' % as_, 'ratio': '%.2f' % (as_ / ac)})
    table(rows, ['trial', 'half', 'causal_m', 'smoothed_m', 'ratio'])
    ok, h = True, len(files) // 2
    for name, sl in (('first half', slice(0, h)), ('second half', slice(h, None)), ('all', slice(None))):
        mc, ms = float(np.median(c_all[sl])), float(np.median(s_all[sl]))
        red = 1 - ms / mc
        if name != 'all':
            ok &= red >= 0.30
        print('%-12s median ARMSE causal %.3f m, smoothed %.3f m: %.0f %% lower (target >= 30 %%)' % (name, mc, ms, 100 * red))
    return ok


if __name__ == '__main__':
    args = sys.argv[1:]
    if '--zupt-heading' in args:
        i = args.index('--zupt-heading')
        if i + 1 >= len(args):
            print('run_smooth.py: --zupt-heading needs a value (constrained or navigator)')
            sys.exit(2)
        SMOOTH_ARGS += args[i:i + 2]
        del args[i:i + 2]
    which = args[0] if args else 'ngimu'
    if which not in ('ngimu', 'vicon'):
        print("run_smooth.py: unknown set '%s' (ngimu or vicon)" % which)
        sys.exit(2)
    ok = {'ngimu': ngimu, 'vicon': vicon}[which]()
    sys.exit(0 if ok else 1)
