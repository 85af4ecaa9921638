"""How still the simulated stances are, against the real feet (docs/results.md#stance-motion).

    stance-realism real DIR [--half odd|even]        the stance-rate figures of replayed real
                                                     recordings (tools/score stance-rate), or of
                                                     every other trial of them
    stance-realism sim --scenario S --seeds 1 2 [--stance JSON]
                                                     the same figures of `insole sim S` replayed
                                                     (JSON: a "gait.stance" object to use instead
                                                     of the scenario's)
    stance-realism fit --real DIR                    the grid of stance-motion parameters on
                                                     `straight`, fitted on the odd trials of DIR
                                                     and reported on the even ones, and the other
                                                     way round
    stance-realism check --real DIR                  `straight` and `office` as shipped against
                                                     DIR: exit 1 when the zero-rate gate passes
                                                     less than 10 % or more than 60 % of the
                                                     stance samples, or one of the first four
                                                     walking-stance figures is more than 30 % off
                                                     (77: DIR absent)

The figures compared are the walking stances' (stances shorter than 1 s: the rests at the two
ends of a simulated walk and the standstills of a real trial are left out, their share differs):
the share of samples the 2 deg/s gate passes, the median |w - b| and its quartiles, its RMS per
axis, and sigma_1s (the zero-rate update's noise per second). The real DIR is a folder of
replayed recordings as the real-data drivers leave them (REC.lcmlog beside REC.traj.csv).
Prints JSON on stdout (-o FILE writes it there). Exit 2 on bad arguments or a failed command.
"""
import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile

from . import gait_stats, score
from .cli import output_option

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..'))
TOLERANCE = 0.30
GATE_RANGE = (0.10, 0.60)
# The figures compared (key of score.stance_rate, index or None), with a name. `check` asserts
# the first four (the distribution of |w - b| the zero-rate gate acts on); the RMS per axis and
# sigma_1s are printed beside them: the fitted model leaves them 20-40 % low (the real stances
# have heavier tails), docs/results.md#stance-motion.
FIGURES = [('passed_fraction_walking', None, 'gate pass, walking stances'),
           ('median_walking_stance_rate_deg_s', None, 'median |w - b| (deg/s)'),
           ('walking_stance_rate_quartiles_deg_s', 0, 'first quartile (deg/s)'),
           ('walking_stance_rate_quartiles_deg_s', 1, 'third quartile (deg/s)'),
           ('walking_stance_rate_rms_deg_s', 0, 'RMS roll axis (deg/s)'),
           ('walking_stance_rate_rms_deg_s', 1, 'RMS pitch axis (deg/s)'),
           ('walking_stance_rate_rms_deg_s', 2, 'RMS yaw axis (deg/s)'),
           ('sigma_1s_rad_s_walking', 'mean', 'sigma_1s walking (rad/s)')]
ASSERTED = 4
SKIP = 77
# The grid of `fit` (sway RMS rate s per axis s * SWAY_AXES; pivot_fraction, heel_roll_s,
# heel_rise_s and the sway band are not fitted: straight has no turns, and the time scales are
# set from the real stance profile by eye).
SWAY_AXES = (1.0, 1.0, 0.6)
GRID = {'sway': (3.0, 5.0, 7.0), 'sway_spread': (0.5, 1.0), 'heel_roll_deg': (2.0, 5.0),
        'heel_rise_deg': (2.0, 5.0)}
FIXED = {'sway_band_hz': [2.0, 10.0], 'heel_roll_s': 0.03, 'heel_rise_s': 0.08}


class Error(Exception):
    pass


def figure(stats, key, idx):
    v = stats.get(key)
    if v is None:
        return None
    if idx == 'mean':
        return sum(v) / len(v)
    return v if idx is None else v[idx]


def compare(sim, real):
    """[(name, sim, real, sim / real)] over FIGURES."""
    rows = []
    for key, idx, name in FIGURES:
        s, r = figure(sim, key, idx), figure(real, key, idx)
        rows.append((name, s, r, (s / r) if (s is not None and r) else None))
    return rows


def loss(sim, real):
    """Sum of squared log ratios over FIGURES (a missing figure costs as much as a factor 10)."""
    out = 0.0
    for _, s, r, q in compare(sim, real):
        out += math.log(q) ** 2 if q and q > 0 else math.log(10.0) ** 2
    return out


def trial_half(half):
    """select() of score.stance_rate: every other trial in name order (odd = 1st, 3rd, ...)."""
    if half in (None, 'all'):
        return None, None
    names = {}

    def select(base):
        return names[base] % 2 == (1 if half == 'odd' else 0)
    return select, names


def real_stats(d, half=None):
    import glob
    select, names = trial_half(half)
    if names is not None:
        recs = [os.path.basename(r) for r in sorted(glob.glob(os.path.join(d, '*.lcmlog')))
                if os.path.exists(r[:-len('.lcmlog')] + '.traj.csv')]
        if not recs:
            raise Error('%s: no replayed recording (REC.lcmlog beside REC.traj.csv)' % d)
        for i, r in enumerate(recs):
            names[r] = i + 1
    try:
        return score.stance_rate(d, select=select)
    except score.ScoreError as e:
        raise Error(str(e))


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise Error('%s failed (exit %d): %s' % (' '.join(cmd), p.returncode, p.stderr.strip()[-500:]))


# The realistic stance is opt-in (the shipped scenarios keep the still foot until the simulated
# tables are regenerated): what check() and fit() add to each scenario's gait. straight's stance
# fraction and heel-strike transient are its re-tune for the moving stance (tools/gait-stats).
REALISTIC = {'straight': ({'stance_fraction': 0.34, 'impact_g': 1.8}, {'preset': 'fitted', 'heel_roll_s': 0.05}),
             'office': ({}, {'preset': 'fitted'})}


def sim_stats(insole, scenario, seeds, stance=None, gait=None):
    """score.stance_rate of `insole sim SCENARIO --seed S` replayed, pooled over the seeds, with
    `gait` and `stance` (gait.stance) merged over the scenario file's own."""
    with tempfile.TemporaryDirectory(prefix='stance-realism-') as tmp:
        scen = scenario
        if stance is not None or gait:
            src = scenario if scenario.endswith('.json') else os.path.join(REPO, 'sim', 'scenarios', scenario + '.json')
            with open(src) as f:
                j = json.load(f)
            g = j.setdefault('gait', {})
            g.update(gait or {})
            if stance is not None:
                g['stance'] = dict(g.get('stance', {}), **stance)
            scen = os.path.join(tmp, 'scenario.json')
            with open(scen, 'w') as f:
                json.dump(j, f)
        for s in seeds:
            rec = os.path.join(tmp, 's%d.lcmlog' % s)
            run([insole, 'sim', scen, '--seed', str(s), '-o', rec])
            run([insole, 'replay', rec, '-o', os.path.join(tmp, 's%d.traj.csv' % s),
                 '--config', gait_stats.stance_config_file(tmp)])
        try:
            return score.stance_rate(tmp)
        except score.ScoreError as e:
            raise Error(str(e))


def grid_points():
    keys = sorted(GRID)
    for values in itertools.product(*(GRID[k] for k in keys)):
        p = dict(zip(keys, values))
        st = dict(FIXED)
        st['sway_rate_dps'] = [round(p['sway'] * a, 3) for a in SWAY_AXES]
        st['sway_spread'] = p['sway_spread']
        st['heel_roll_deg'] = p['heel_roll_deg']
        st['heel_rise_deg'] = p['heel_rise_deg']
        yield st


def fit(insole, real_dir, seeds, log):
    halves = {h: real_stats(real_dir, h) for h in ('odd', 'even')}
    tried = []
    for st in grid_points():
        s = sim_stats(insole, 'straight', seeds, dict(st, preset='still'))
        tried.append((st, s))
        log('stance %s: loss odd %.3f even %.3f' % (json.dumps(st), loss(s, halves['odd']), loss(s, halves['even'])))
    out = {'seeds': seeds, 'grid': GRID, 'fixed': FIXED, 'sway_axes': SWAY_AXES, 'points': len(tried), 'fits': {}}
    for fit_half, test_half in (('odd', 'even'), ('even', 'odd')):
        st, s = min(tried, key=lambda x: loss(x[1], halves[fit_half]))
        out['fits'][fit_half] = {
            'stance': st, 'loss_fitted': loss(s, halves[fit_half]), 'loss_held_out': loss(s, halves[test_half]),
            'fitted_half': [list(r) for r in compare(s, halves[fit_half])],
            'held_out_half': [list(r) for r in compare(s, halves[test_half])]}
    return out


def check(insole, real_dir, seeds):
    real = real_stats(real_dir)
    out = {'real': real_dir, 'scenarios': {}, 'ok': True}
    for sc, sd in (('straight', seeds), ('office', seeds[:1])):
        s = sim_stats(insole, sc, sd, REALISTIC[sc][1], REALISTIC[sc][0])
        rows = compare(s, real)
        bad = [r[0] for r in rows[:ASSERTED] if r[3] is None or abs(r[3] - 1.0) > TOLERANCE]
        out.setdefault('not_asserted_off_by_more_than_30_percent', {})[sc] = [
            r[0] for r in rows[ASSERTED:] if r[3] is None or abs(r[3] - 1.0) > TOLERANCE]
        gate_ok = GATE_RANGE[0] <= s['passed_fraction'] <= GATE_RANGE[1]
        out['scenarios'][sc] = {'seeds': sd, 'passed_fraction': s['passed_fraction'], 'gate_in_range': gate_ok,
                                'figures': [list(r) for r in rows], 'off_by_more_than_30_percent': bad}
        out['ok'] = out['ok'] and gate_ok and not bad
    return out


def default_insole():
    return os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')


def main(argv=None):
    ap = argparse.ArgumentParser(prog='stance-realism', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='cmd', metavar='SUBCOMMAND')
    p = sub.add_parser('real', help='stance-rate figures of replayed real recordings')
    p.add_argument('dir', metavar='DIR')
    p.add_argument('--half', choices=('odd', 'even', 'all'), default='all')
    p = sub.add_parser('sim', help='the same of simulated walks')
    p.add_argument('--scenario', default='straight')
    p.add_argument('--seeds', type=int, nargs='+', default=[1, 2])
    p.add_argument('--stance', help='JSON object for gait.stance (default: the scenario\'s)')
    for name, seeds in (('fit', [1]), ('check', [1, 2])):
        p = sub.add_parser(name)
        p.add_argument('--real', required=True, metavar='DIR',
                       help='replayed pyshoe_vicon recordings (check: exit 77 when DIR is absent)')
        p.add_argument('--seeds', type=int, nargs='+', default=seeds)
    for p in sub.choices.values():
        p.add_argument('--insole', default=default_insole(), help='the insole binary (default build/host/bin/insole)')
        output_option(p, 'write the JSON object here instead of stdout', required=False)
    a = ap.parse_args(argv)
    if not a.cmd:
        ap.print_help(sys.stderr)
        return 2
    if a.cmd != 'real' and not os.access(a.insole, os.X_OK):
        print('stance-realism: error: %s is not an executable (--insole)' % a.insole, file=sys.stderr)
        return 2
    log = lambda m: print('stance-realism: ' + m, file=sys.stderr, flush=True)  # noqa: E731
    if a.cmd == 'check' and not os.path.isdir(a.real):
        log('%s: no replayed pyshoe_vicon recordings here (run the realdata tests first): skipped' % a.real)
        return SKIP
    try:
        if a.cmd == 'real':
            r = real_stats(a.dir, a.half)
        elif a.cmd == 'sim':
            st = None
            if a.stance:
                try:
                    st = json.loads(a.stance)
                except ValueError as e:
                    raise Error('--stance: not JSON: %s' % e)
            r = sim_stats(a.insole, a.scenario, a.seeds, st)
        elif a.cmd == 'fit':
            r = fit(a.insole, a.real, a.seeds, log)
        else:
            r = check(a.insole, a.real, a.seeds)
    except (Error, OSError, ValueError) as e:
        print('stance-realism: error: %s' % e, file=sys.stderr)
        return 2
    text = json.dumps(r, indent=1)
    if a.output:
        with open(a.output, 'w') as f:
            f.write(text + '\n')
    else:
        print(text)
    if a.cmd == 'check':
        for sc, v in r['scenarios'].items():
            log('%s: gate passes %.1f %% of stance samples (%s); off by more than 30 %%: %s (not asserted: %s)' % (
                sc, 100 * v['passed_fraction'], 'in 10-60 %' if v['gate_in_range'] else 'OUT of 10-60 %',
                ', '.join(v['off_by_more_than_30_percent']) or 'none',
                ', '.join(r['not_asserted_off_by_more_than_30_percent'][sc]) or 'none'))
        return 0 if r['ok'] else 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
