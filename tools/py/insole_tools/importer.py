#!/usr/bin/env python3
"""Import a foot-mounted IMU recording into the canonical insole recording (an LCM event log).

    tools/import --dataset NAME INPUT -o OUT [--truth TRUTH]
    tools/import --descriptor FILE INPUT -o OUT
    tools/import --dataset NAME --all INPUT_DIR OUT_DIR

The descriptor (tools/datasets/NAME.json, format documented in tools/datasets/README.md) says how
to read the source file, the units, and the signed axis permutation into the body frame
(x toe, y right, z down). Output: first event INSOLE_INFO (insole.recording_info_t), then one
INSOLE_IMU event (insole.imu_sample_t) per kept sample, event timestamp = t_us.

Errors (missing file/column, malformed row in the middle of a file, wrong unit, time running
backwards when the descriptor says so, ...) print `import: FILE:ROW: problem` and exit 2.
Recoverable defects (NaN rows, duplicate rows, non-monotonic rows, a truncated last line) are
dropped and counted according to the descriptor; the counts go to the one-line summary on stderr
and to the `import` block of the info JSON.
"""
import argparse
import fnmatch
import glob
import json
import math
import os
import re
import sys

import numpy as np

G0 = 9.80665
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..', '..'))
DESCRIPTOR_DIR = os.path.join(REPO, 'tools', 'datasets')

UNIT_SCALE = {
    'accel': {'m/s2': 1.0, 'm/s^2': 1.0, 'g': G0, 'mg': G0 * 1e-3},
    'gyro': {'rad/s': 1.0, 'deg/s': math.pi / 180.0, 'mrad/s': 1e-3},
    'mag': {'uT': 1.0, 'gauss': 100.0, 'mgauss': 0.1, 'T': 1e6, 'nT': 1e-3},
    'time': {'s': 1.0, 'ms': 1e-3, 'us': 1e-6, 'ns': 1e-9},
}


class ImportError_(Exception):
    """An import problem that stops the import (message already names file/row)."""


def fail(msg):
    raise ImportError_(msg)


# ----------------------------------------------------------------------------------------------
# descriptor

def load_descriptor(name=None, path=None):
    if path is None:
        path = os.path.join(DESCRIPTOR_DIR, name + '.json')
    if not os.path.isfile(path):
        avail = sorted(f[:-5] for f in os.listdir(DESCRIPTOR_DIR) if f.endswith('.json'))
        fail('%s: no such descriptor (available: %s)' % (path, ', '.join(avail)))
    with open(path, 'rb') as f:
        raw = f.read()
    try:
        d = json.loads(raw.decode('utf-8'))
    except UnicodeDecodeError as e:
        fail('%s: not UTF-8 text: %s' % (path, e))
    except (json.JSONDecodeError, RecursionError) as e:
        fail('%s: invalid JSON: %s' % (path, e))
    if not isinstance(d, dict):
        fail('%s: the descriptor must be a JSON object' % path)
    d.setdefault('name', os.path.splitext(os.path.basename(path))[0])
    if not isinstance(d['name'], str):
        fail('%s: descriptor key "name" must be a string' % path)
    for key in ('format', 'columns', 'axis_map', 'noise'):
        if key not in d:
            fail('%s: descriptor lacks required key "%s"' % (path, key))
    d['_path'] = path
    return d


def axis_matrix(spec, where):
    """Signed permutation ["+x","-y","-z"] (body axis i = sign * sensor axis) or a 3x3 matrix."""
    if isinstance(spec, list) and len(spec) == 3 and all(isinstance(s, str) for s in spec):
        m = np.zeros((3, 3))
        for i, s in enumerate(spec):
            mm = re.fullmatch(r'([+-]?)([xyz])', s.strip())
            if not mm:
                fail('%s: bad axis_map entry "%s" (want e.g. "+x", "-z")' % (where, s))
            m[i, 'xyz'.index(mm.group(2))] = -1.0 if mm.group(1) == '-' else 1.0
    else:
        try:
            m = np.array(spec, dtype=float)
        except (ValueError, TypeError):
            fail('%s: axis_map must be 3 signed axes or a 3x3 matrix of numbers: %s' % (where, json.dumps(spec)[:80]))
        if m.shape != (3, 3) or not np.isfinite(m).all():
            fail('%s: axis_map must be 3 signed axes or a 3x3 matrix' % where)
    if not np.allclose(m @ m.T, np.eye(3), atol=1e-6) or np.linalg.det(m) < 0:
        fail('%s: axis_map must be a proper rotation (orthonormal, det +1): %s' % (where, m.tolist()))
    return m


def scale_of(kind, unit, scale, where):
    if unit not in UNIT_SCALE[kind]:
        fail('%s: unknown %s unit "%s" (known: %s)' % (where, kind, unit, ', '.join(UNIT_SCALE[kind])))
    return UNIT_SCALE[kind][unit] * (1.0 if scale is None else float(scale))


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def validate_descriptor(d, where):
    """Check the type and range of every descriptor key the import reads (after the per-file
    overrides), so that a wrong descriptor gets a message naming the key, not a traceback."""
    def bad(key, want):
        fail('%s: descriptor key "%s" must be %s (got %s)' % (where, key, want, json.dumps(d.get(key))[:80]))
    if d.get('format') not in ('csv', 'whitespace', 'mat'):
        bad('format', '"csv", "whitespace" or "mat"')
    for key in ('skip_lines',):
        if key in d and not (_is_int(d[key]) and d[key] >= 0):
            bad(key, 'an integer >= 0')
    if d.get('header_line') is not None and not (_is_int(d['header_line']) and d['header_line'] >= 1):
        bad('header_line', 'null or an integer >= 1')
    if 'header_separator' in d and d['header_separator'] is not None and not (
            isinstance(d['header_separator'], str) and d['header_separator'] != ''):
        bad('header_separator', 'null or a non-empty string')
    for key, lo in (('rate_hz', 0.0), ('max_gap_s', 0.0)):
        if key in d and d[key] is not None and not (_is_num(d[key]) and d[key] >= lo):
            bad(key, 'a finite number >= %g' % lo)
    if 'mag_fresh' in d and d['mag_fresh'] not in ('all', 'change'):
        bad('mag_fresh', '"all" or "change"')
    if not isinstance(d.get('noise'), dict):
        bad('noise', 'an object')
    if 'gyro_bias' in d:
        gb = d['gyro_bias']
        if not isinstance(gb, dict) or not isinstance(gb.get('corrected'), bool):
            bad('gyro_bias', 'an object with "corrected": true or false (and optionally "prior_rad_s")')
        for k in gb:
            if k not in ('corrected', 'prior_rad_s', 'notes'):
                fail('%s: unknown descriptor gyro_bias key "%s" (known: corrected, prior_rad_s, notes)' % (where, k))
        if 'prior_rad_s' in gb and not _is_num(gb['prior_rad_s']):
            fail('%s: descriptor gyro_bias "prior_rad_s" must be a finite number (got %s)' % (
                where, json.dumps(gb['prior_rad_s'])[:80]))
    if 'mag_calibration' in d:
        mc = d['mag_calibration']
        if not isinstance(mc, dict) or not isinstance(mc.get('factory'), bool):
            bad('mag_calibration', 'an object with "factory": true or false')
        for k in mc:
            if k not in ('factory', 'notes'):
                fail('%s: unknown descriptor mag_calibration key "%s" (known: factory, notes)' % (where, k))
        if mc['factory'] and d.get('columns', {}).get('mag') is None:
            fail('%s: descriptor mag_calibration "factory": true, but columns "mag" is null (no magnetometer)' % where)
    for key in ('policy', 'checks', 'mat', 'file_overrides', 'truth', 'scoring'):
        if key in d and not isinstance(d[key], dict):
            bad(key, 'an object')
    for k, v in d.get('policy', {}).items():
        if k not in ('nan', 'duplicate', 'nonmonotonic') or v not in ('drop', 'error'):
            fail('%s: descriptor policy "%s": "%s" (want nan/duplicate/nonmonotonic: "drop" or "error")' % (
                where, k, v))
    for k, v in d.get('checks', {}).items():
        if not (_is_num(v) and v > 0):
            fail('%s: descriptor checks "%s" must be a finite number > 0' % (where, k))
    if 'data_key' in d.get('mat', {}) and not isinstance(d['mat']['data_key'], str):
        fail('%s: descriptor mat "data_key" must be a string' % where)
    cols = d.get('columns')
    if not isinstance(cols, dict):
        bad('columns', 'an object')
    mat = d['format'] == 'mat'
    def col_ref(v):
        return (_is_int(v) and 0 <= v < 100000) or (isinstance(v, str) and v != '')
    for what in ('time', 'accel', 'gyro', 'mag'):
        c = cols.get(what)
        if c is None and what in ('time', 'mag'):
            continue
        if not isinstance(c, dict):
            fail('%s: descriptor columns "%s" must be an object%s' % (
                where, what, '' if what in ('accel', 'gyro') else ' or null'))
        if what == 'time':
            if mat:
                if not isinstance(c.get('key'), str):
                    fail('%s: descriptor columns "time" needs "key" (a variable name)' % where)
            elif not col_ref(c.get('col')):
                fail('%s: descriptor columns "time" needs "col" (an index >= 0 or a column name)' % where)
        else:
            ix = c.get('cols')
            if not (isinstance(ix, list) and len(ix) == 3 and
                    all((_is_int(i) and 0 <= i < 100000) if mat else col_ref(i) for i in ix)):
                fail('%s: descriptor columns "%s" needs "cols": 3 column %s' % (
                    where, what, 'indices >= 0' if mat else 'indices >= 0 or names'))
        unit = c.get('unit', 's' if what == 'time' else None)
        kind = 'accel' if what == 'accel' else 'gyro' if what == 'gyro' else what
        if not isinstance(unit, str) or unit not in UNIT_SCALE[kind]:
            fail('%s: descriptor columns "%s" unit %s unknown (known: %s)' % (
                where, what, json.dumps(unit), ', '.join(UNIT_SCALE[kind])))
        if c.get('scale') is not None and not (_is_num(c['scale']) and c['scale'] != 0):
            fail('%s: descriptor columns "%s" scale must be a finite non-zero number' % (where, what))


# ----------------------------------------------------------------------------------------------
# ranges (issue 20, "Parameters are input too"): the one table sim/app/param_ranges.json, shared
# with `insole` (which compiles it in; `insole config --ranges` prints it, docs/parameters.md)

RANGES_PATH = os.path.join(REPO, 'sim', 'app', 'param_ranges.json')
_ranges_cache = {}


def param_ranges(block):
    """Rows {key, min, max, warn_min, warn_max, unit, why[, off]} of one block of the table."""
    if not _ranges_cache:
        try:
            with open(RANGES_PATH) as f:
                _ranges_cache.update(json.load(f))
        except (OSError, ValueError) as e:
            fail('%s: cannot read the parameter range table: %s' % (RANGES_PATH, e))
    return {r['key']: r for r in _ranges_cache[block]}


def fmt_num(v):
    """Short number as `insole` prints it: 1e8, 2.5e-5, 0.035."""
    v = float(v)
    if not math.isfinite(v):
        return repr(v)
    a = abs(v)
    if v != 0 and (a >= 1e5 or a < 1e-3):
        m, e = ('%.6e' % v).split('e')
        m = m.rstrip('0').rstrip('.') if '.' in m else m
        return '%se%d' % (m, int(e))
    return '%.6g' % v


def check_range(row, v, where, shown):
    """Refuse (fail) outside [min, max]; return a warning text outside [warn_min, warn_max]."""
    unit = (' ' + row['unit']) if row.get('unit') else ''
    if not _is_num(v):
        fail('%s: %s = %s must be a finite number in [%s, %s]%s' % (
            where, shown, json.dumps(v)[:40], fmt_num(row['min']), fmt_num(row['max']), unit))
    if v < row['min'] or v > row['max']:
        fail('%s: %s = %s is outside [%s, %s]%s (\'insole config --ranges\' lists every parameter)' % (
            where, shown, fmt_num(v), fmt_num(row['min']), fmt_num(row['max']), unit))
    if 'off' in row and v == row['off']:
        return None
    if v < row['warn_min'] or v > row['warn_max']:
        return '%s: %s = %s is far from the validated values [%s, %s]%s; results there are untested' % (
            where, shown, fmt_num(v), fmt_num(row['warn_min']), fmt_num(row['warn_max']), unit)
    return None


def check_descriptor_ranges(d, where):
    """Range of every numeric descriptor key (after the per-file overrides): a list of warnings;
    fail() on a value outside its valid range. The noise block is the navigator's, checked
    against the config table's noise.* rows, and must hold exactly its four keys."""
    rows = param_ranges('descriptor')
    warns = []
    def one(key, v, shown=None):
        w = check_range(rows[key], v, where, 'descriptor key "%s"' % (shown or key))
        if w:
            warns.append(w)
    if d.get('rate_hz') is not None:
        one('rate_hz', d['rate_hz'])
    if 'max_gap_s' in d:
        one('max_gap_s', d['max_gap_s'])
    for k, v in d.get('checks', {}).items():
        if 'checks.' + k not in rows:
            fail('%s: unknown descriptor checks key "%s" (known: %s)' % (
                where, k, ', '.join(r[7:] for r in rows if r.startswith('checks.'))))
        one('checks.' + k, v)
    for what in ('time', 'accel', 'gyro', 'mag'):
        c = d.get('columns', {}).get(what)
        if isinstance(c, dict) and c.get('scale') is not None:
            one('columns.*.scale', c['scale'], 'columns.%s.scale' % what)
    cfg = param_ranges('config')
    if 'prior_rad_s' in d.get('gyro_bias', {}):
        w = check_range(cfg['gyro_bias_prior_rad_s'], d['gyro_bias']['prior_rad_s'], where,
                        'descriptor gyro_bias "prior_rad_s"')
        if w:
            warns.append(w)
    known = sorted(k[6:] for k in cfg if k.startswith('noise.'))
    for k, v in d['noise'].items():
        if 'noise.' + k not in cfg:
            fail('%s: unknown descriptor noise key "%s" (known: %s)' % (where, k, ', '.join(known)))
        w = check_range(cfg['noise.' + k], v, where, 'descriptor noise "%s"' % k)
        if w:
            warns.append(w)
    return warns


# The prior std of a sensor that outputs bias-corrected rates (descriptor gyro_bias.corrected
# without its own prior_rad_s): 0.1 deg/s, what such a sensor's in-run compensation leaves, an
# order of magnitude under a raw MEMS gyro's turn-on bias (the navigator's default, 0.5 deg/s).
# Not fitted to a recording.
CORRECTED_GYRO_BIAS_PRIOR_RAD_S = 0.1 * math.pi / 180.0


def gyro_bias_prior(desc):
    """The info JSON's gyro_bias block: {"corrected", "prior_rad_s"} (prior_rad_s absent: the
    navigator's default), from the descriptor's gyro_bias block (absent: a raw sensor)."""
    gb = desc.get('gyro_bias', {'corrected': False})
    out = {'corrected': gb['corrected']}
    if 'prior_rad_s' in gb:
        out['prior_rad_s'] = gb['prior_rad_s']
    elif gb['corrected']:
        out['prior_rad_s'] = CORRECTED_GYRO_BIAS_PRIOR_RAD_S
    return out


def timing_counts(t, rate):
    """Gaps (interval > 1.5 periods) and jitter (off the period by more than 10 %, not a gap) of
    the kept time stamps, against the nominal rate, or the median period without one."""
    dt = np.diff(t)
    period = 1.0 / rate if rate > 0 else float(np.median(dt))
    gaps = int(np.sum(dt > 1.5 * period))
    jitter = int(np.sum((np.abs(dt - period) > 0.1 * period) & ~(dt > 1.5 * period)))
    return gaps, jitter


def rate_warning(rate, where):
    """The measured (or nominal) rate against the validated range (descriptor row rate_hz)."""
    row = param_ranges('descriptor')['rate_hz']
    if not (row['warn_min'] <= rate <= row['warn_max']):
        return ('%s: input rate %s Hz is outside the validated %s-%s Hz; detector windows and noise figures '
                'are untested there' % (where, fmt_num(rate), fmt_num(row['warn_min']), fmt_num(row['warn_max'])))
    return None


def descriptor_for_file(desc, path):
    """Apply per-file overrides (desc['file_overrides'] = {glob: {key: value}})."""
    d = dict(desc)
    overrides = desc.get('file_overrides', {})
    if not isinstance(overrides, dict):
        fail('%s: descriptor key "file_overrides" must be an object' % desc['_path'])
    for pat, over in overrides.items():
        if not isinstance(over, dict):
            fail('%s: descriptor file_overrides "%s" must be an object' % (desc['_path'], pat))
        if fnmatch.fnmatch(os.path.basename(path), pat):
            d.update(over)
    return d


# ----------------------------------------------------------------------------------------------
# reading the source into a float table

def read_text(path, desc):
    """Return (header names or None, list of (line_no, [tokens])) and count of truncated lines."""
    fmt = desc['format']
    skip = int(desc.get('skip_lines', 0))
    header_line = desc.get('header_line')  # 1-based line number holding column names, or null
    with open(path, 'r', errors='replace') as f:
        lines = f.read().split('\n')
    if lines and lines[-1] == '':
        lines.pop()
        ends_with_newline = True
    else:
        ends_with_newline = False
    names = None
    if header_line:
        if len(lines) < header_line:
            fail('%s: file ends before the header line %d' % (path, header_line))
        raw = lines[header_line - 1]
        names = [s.strip() for s in (raw.split(',') if fmt == 'csv' else
                                      raw.split(desc.get('header_separator', None)))]
        names = [n for n in names if n != '']
    rows = []
    for i in range(skip, len(lines)):
        s = lines[i].strip()
        if s == '' or s.startswith('#'):
            continue
        toks = [t.strip() for t in s.split(',')] if fmt == 'csv' else s.split()
        rows.append((i + 1, toks))
    return names, rows, ends_with_newline


def parse_float(tok):
    t = tok.lower().lstrip('+')
    if t in ('nan', '-nan', ''):
        return math.nan
    if t.startswith('0x') or t.startswith('-0x'):
        v = int(t, 16)  # ValueError on a bad digit, reported as "not a number"
        return float(v) if abs(v) < 2 ** 1000 else math.inf
    return float(tok)


def column_index(names, spec, path, what):
    """spec: int (0-based index) or a column name (fnmatch pattern allowed)."""
    if isinstance(spec, int):
        return spec
    if names is None:
        fail('%s: column "%s" (%s) given by name but the descriptor has no header_line' % (path, spec, what))
    hits = [i for i, n in enumerate(names) if n == spec]
    if not hits:
        hits = [i for i, n in enumerate(names) if fnmatch.fnmatch(n, spec)]
    if len(hits) != 1:
        fail('%s: %s column "%s" %s in header %s' % (
            path, what, spec, 'not found' if not hits else 'is ambiguous', names))
    return hits[0]


def load_table(path, desc):
    """Return dict with t (s or None), acc, gyr (sensor units), mag (or None), rows (source row),
    and counts of dropped truncated lines."""
    fmt = desc['format']
    cols = desc['columns']
    stats = {'dropped_truncated': 0}
    if fmt == 'mat':
        import scipy.io as sio
        try:
            m = sio.loadmat(path)
        except Exception as e:  # noqa: BLE001 - scipy raises many types on damaged files
            fail('%s: cannot read MATLAB file: %s' % (path, e))
        mat = desc.get('mat', {})
        def get(key):
            if key not in m:
                fail('%s: variable "%s" missing (have: %s)' % (
                    path, key, ', '.join(k for k in m if not k.startswith('__'))))
            return np.asarray(m[key], dtype=float)
        data = get(mat.get('data_key', 'imu'))
        if data.ndim != 2:
            fail('%s: "%s" is not a 2-D array' % (path, mat.get('data_key', 'imu')))
        n = data.shape[0]
        def take(spec, what):
            idx = spec['cols']
            if max(idx) >= data.shape[1]:
                fail('%s: %s column %d beyond the %d columns of "%s"' % (
                    path, what, max(idx), data.shape[1], mat.get('data_key', 'imu')))
            return data[:, idx]
        t = None
        if cols.get('time'):
            t = get(cols['time']['key']).ravel()
            if t.size != n:
                fail('%s: time "%s" has %d values but %d samples' % (path, cols['time']['key'], t.size, n))
        return {'t': t, 'acc': take(cols['accel'], 'accel'), 'gyr': take(cols['gyro'], 'gyro'),
                'mag': take(cols['mag'], 'mag') if cols.get('mag') else None,
                'rows': np.arange(n, dtype=np.int64), 'mat': m}, stats

    names, rows, ends_nl = read_text(path, desc)
    if not rows:
        fail('%s: no data rows' % path)
    wanted = []  # (key, [indices])
    if cols.get('time'):
        wanted.append(('t', [column_index(names, cols['time']['col'], path, 'time')]))
    for key, what in (('acc', 'accel'), ('gyr', 'gyro'), ('mag', 'mag')):
        if cols.get(what):
            wanted.append((key, [column_index(names, c, path, what) for c in cols[what]['cols']]))
    ncols_expected = max(len(names) if names else 0, 1 + max(max(ix) for _, ix in wanted))
    need = 1 + max(max(ix) for _, ix in wanted)
    out = {k: [] for k, _ in wanted}
    srow = []
    for j, (line_no, toks) in enumerate(rows):
        last = j == len(rows) - 1
        short = len(toks) < (ncols_expected if names else need)
        if short:
            if last:
                stats['dropped_truncated'] += 1
                continue
            fail('%s:%d: row has %d fields, expected %d (malformed or truncated row)' % (
                path, line_no, len(toks), ncols_expected))
        try:
            vals = {k: [parse_float(toks[i]) for i in ix] for k, ix in wanted}
        except ValueError as e:
            if last and not ends_nl:
                stats['dropped_truncated'] += 1
                continue
            fail('%s:%d: not a number (%s)' % (path, line_no, e))
        for k in vals:
            out[k].append(vals[k])
        srow.append(line_no)
    if not srow:
        fail('%s: no data rows (the only row is truncated)' % path)
    res = {k: np.array(v, dtype=float).reshape(-1, len(ix)) for (k, ix) in wanted for v in [out[k]]}
    t = res['t'][:, 0] if 't' in res else None
    return {'t': t, 'acc': res['acc'], 'gyr': res['gyr'], 'mag': res.get('mag'),
            'rows': np.array(srow, dtype=np.int64)}, stats


# ----------------------------------------------------------------------------------------------
# cleaning

def stillest_window(acc, gyr, n_win):
    """Index range of the window with the lowest gyro-norm mean (a rest period)."""
    w = np.linalg.norm(gyr, axis=1)
    if len(w) <= n_win:
        return 0, len(w)
    c = np.concatenate([[0.0], np.cumsum(w)])
    means = (c[n_win:] - c[:-n_win]) / n_win
    i = int(np.argmin(means))
    return i, i + n_win


def convert_file(path, desc):
    """Read, clean and convert one source file (no output written): a dict with the descriptor in
    effect for the file, the table, the kept rows, t (s, from 0), t_us, the body-frame samples,
    the mag validity and the import report. Raises ImportError_ naming file and row."""
    desc = descriptor_for_file(desc, path)
    validate_descriptor(desc, desc['_path'])
    warnings = check_descriptor_ranges(desc, desc['_path'])
    where = desc['_path']
    if not os.path.isfile(path):
        fail('%s: no such file' % path)
    tab, stats = load_table(path, desc)
    cols = desc['columns']
    rows_read = int(len(tab['rows']) + stats['dropped_truncated'])
    acc = tab['acc'] * scale_of('accel', cols['accel']['unit'], cols['accel'].get('scale'), where)
    gyr = tab['gyr'] * scale_of('gyro', cols['gyro']['unit'], cols['gyro'].get('scale'), where)
    mag = None
    if tab['mag'] is not None:
        mag = tab['mag'] * scale_of('mag', cols['mag']['unit'], cols['mag'].get('scale'), where)
    rows = tab['rows']
    rate = float(desc.get('rate_hz', 0) or 0)
    t = None
    time_source = 'nominal %.6g Hz' % rate
    if tab['t'] is not None:
        t = tab['t'] * scale_of('time', cols['time'].get('unit', 's'), cols['time'].get('scale'), where)
        time_source = 'column %s' % cols['time'].get('col', cols['time'].get('key'))
    elif rate <= 0:
        fail('%s: no time column and no rate_hz' % where)

    keep = np.ones(len(rows), dtype=bool)
    policy = desc.get('policy', {})
    # NaN in the inertial channels: the whole row goes (or error)
    bad = ~np.isfinite(acc).all(1) | ~np.isfinite(gyr).all(1)
    if t is not None:
        bad |= ~np.isfinite(t)
    n_nan = int(bad.sum())
    if n_nan and policy.get('nan', 'drop') == 'error':
        i = int(np.argmax(bad))
        fail('%s:%d: NaN/inf in time, accel or gyro' % (path, rows[i]))
    keep &= ~bad
    # NaN only in the magnetometer: keep the row, mark the mag sample invalid
    mag_valid = np.zeros(len(rows), dtype=bool)
    n_mag_nan = 0
    if mag is not None:
        finite = np.isfinite(mag).all(1)
        n_mag_nan = int((~finite & keep).sum())
        fresh = desc.get('mag_fresh', 'all')
        if fresh == 'all':
            mag_valid = finite.copy()
        else:  # 'change' (validate_descriptor allows no other value)
            ch = np.ones(len(rows), dtype=bool)
            ch[1:] = np.any(mag[1:] != mag[:-1], axis=1)
            mag_valid = finite & ch
        mag = np.where(finite[:, None], mag, 0.0)
    # duplicates: identical to the previous kept row in every value read
    sig = [acc, gyr] + ([mag] if mag is not None else []) + ([t[:, None]] if t is not None else [])
    allv = np.hstack(sig)
    n_dup = 0
    n_nonmono = 0
    idx = np.flatnonzero(keep)
    keep_idx = []
    prev = None
    max_gap = float(desc.get('max_gap_s', 0.5))
    for i in idx:
        if prev is not None and np.array_equal(allv[i], allv[prev]):
            n_dup += 1
            if policy.get('duplicate', 'drop') == 'error':
                fail('%s:%d: duplicate of row %d' % (path, rows[i], rows[prev]))
            continue
        if t is not None and prev is not None:
            dt = t[i] - t[prev]
            if dt <= 0:
                n_nonmono += 1
                if policy.get('nonmonotonic', 'drop') == 'error':
                    fail('%s:%d: time %.6f s is not after the previous kept row %d (%.6f s)' % (
                        path, rows[i], t[i], rows[prev], t[prev]))
                continue
            if dt > max_gap:
                fail('%s:%d: time jumps by %.3f s from row %d (max_gap_s %.3f in the descriptor)' % (
                    path, rows[i], dt, rows[prev], max_gap))
        keep_idx.append(i)
        prev = i
    keep_idx = np.array(keep_idx, dtype=np.int64)
    if len(keep_idx) < 10:
        fail('%s: only %d usable rows' % (path, len(keep_idx)))
    acc, gyr, rows = acc[keep_idx], gyr[keep_idx], rows[keep_idx]
    mag_valid = mag_valid[keep_idx]
    if mag is not None:
        mag = mag[keep_idx]
    if t is not None:
        t = t[keep_idx] - t[keep_idx][0]
    else:
        t = np.arange(len(keep_idx)) / rate
    if not (abs(float(t[-1])) < 1e7):
        fail('%s: the kept samples span %.3g s: implausible time column or time unit/scale in %s' % (
            path, float(t[-1]), where))
    period = float(np.median(np.diff(t)))
    if not (period >= 1e-6):
        fail('%s: median sample period %.3g s is below 1 us: wrong time unit or rate_hz in %s' % (
            path, period, where))
    gaps, jitter = timing_counts(t, rate)
    if rate > 0 and abs(rate * period - 1.0) > 0.1:
        warnings.append('%s: descriptor rate_hz %s but the time column gives %s Hz (median period); the '
                        'navigator sizes its windows by rate_hz' % (path, fmt_num(rate), fmt_num(1.0 / period)))
    if rate <= 0:
        rate = 1.0 / period
    w = rate_warning(1.0 / period, path)
    if w:
        warnings.append(w)

    # unit sanity: at rest |accel| must be about 1 g; gyro peaks below any MEMS full scale
    chk = desc.get('checks', {})
    n_win = max(5, int(round(chk.get('rest_window_s', 0.5) * rate)))
    a0, a1 = stillest_window(acc, gyr, n_win)
    rest_g = float(np.linalg.norm(acc[a0:a1].mean(0)))
    tol = float(chk.get('rest_accel_tol', 0.15))
    if abs(rest_g / G0 - 1.0) > tol:
        fail('%s:%d: accel magnitude at rest is %.3f m/s^2 (%.3f g) after scaling by unit "%s"; '
             'expected about 9.81 m/s^2: wrong accel unit or scale in %s' % (
                 path, rows[a0], rest_g, rest_g / G0, cols['accel']['unit'], where))
    gmax = float(np.abs(gyr).max())
    if gmax > float(chk.get('gyro_max_rad_s', 45.0)):
        fail('%s:%d: angular rate %.1f rad/s exceeds any plausible full scale: wrong gyro unit '
             '"%s" in %s?' % (path, rows[int(np.argmax(np.abs(gyr).max(1)))], gmax,
                             cols['gyro']['unit'], where))
    rest_gyro = float(np.linalg.norm(gyr[a0:a1].mean(0)))
    if rest_gyro > float(chk.get('rest_gyro_max_rad_s', 0.2)):
        fail('%s:%d: no rest period found (lowest mean angular rate %.3f rad/s): wrong gyro unit?' % (
            path, rows[a0], rest_gyro))

    # body frame
    M = axis_matrix(desc['axis_map'], where)
    acc_b = acc @ M.T
    gyr_b = gyr @ M.T
    mag_b = mag @ M.T if mag is not None else np.zeros_like(acc_b)
    rest_acc_body = acc_b[a0:a1].mean(0)
    if not (np.isfinite(acc_b).all() and np.isfinite(gyr_b).all() and np.isfinite(mag_b).all()):
        fail('%s: internal error: non-finite value after conversion' % path)

    t_us = np.round(t * 1e6).astype(np.int64)
    if np.any(np.diff(t_us) <= 0):
        i = int(np.argmax(np.diff(t_us) <= 0)) + 1
        fail('%s:%d: two samples within the same microsecond' % (path, rows[i]))

    report = {
        'source': os.path.abspath(path),
        'rows_read': rows_read,
        'rows_written': int(len(t_us)),
        'dropped_nan': n_nan,
        'dropped_duplicate': n_dup,
        'dropped_nonmonotonic': n_nonmono,
        'dropped_truncated': stats['dropped_truncated'],
        'mag_nan_rows': n_mag_nan,
        'mag_valid_samples': int(mag_valid.sum()),
        'time_source': time_source,
        'period_median_s': period,
        'period_min_s': float(np.min(np.diff(t))),
        'period_max_s': float(np.max(np.diff(t))),
        'gaps_over_1p5_periods': gaps,
        'jitter_over_10pct': jitter,
        'duration_s': float(t[-1]),
        'axis_mapping': M.astype(int).tolist() if np.allclose(M, np.round(M)) else M.tolist(),
        'axis_map_spec': desc['axis_map'],
        'rest_window_rows': [int(rows[a0]), int(rows[a1 - 1])],
        'rest_accel_body_m_s2': [round(float(x), 4) for x in rest_acc_body],
        'rest_gyro_norm_rad_s': rest_gyro,
    }

    return {'desc': desc, 'where': where, 'tab': tab, 'keep_idx': keep_idx, 't': t, 't_us': t_us,
            'rows': rows, 'acc_b': acc_b, 'gyr_b': gyr_b, 'mag_valid': mag_valid, 'mag_b': mag_b,
            'rate': rate, 'report': report, 'rest_acc_body': rest_acc_body, 'warnings': warnings}


def import_file(path, desc, out_path, truth_path=None, quiet=False):
    c = convert_file(path, desc)
    desc, where, t, t_us, report = c['desc'], c['where'], c['t'], c['t_us'], c['report']
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    truth_meta = {}
    if desc.get('truth', {}).get('kind', 'none') != 'none':
        truth_path = truth_path or (out_path + '.truth.csv')
        truth_meta = write_truth(path, desc, c['tab'], c['keep_idx'], t, truth_path)
    info_json = {
        'dataset': desc['name'],
        'descriptor': os.path.relpath(where, REPO) if where.startswith(REPO) else where,
        'sensor': desc.get('sensor', ''),
        'body_frame': 'x toe, y right, z down; SI units (m/s^2, rad/s, uT)',
        'noise': desc['noise'],
        'gyro_bias': gyro_bias_prior(desc),
        # The magnetometer's field calibrated at the source (factory hard/soft iron): a heading
        # aid may run on it without 'insole calibrate' (insole replay --calib, docs/usage.md).
        'mag_calibration': {'factory': bool(desc.get('mag_calibration', {}).get('factory', False))},
        'axis_notes': desc.get('axis_notes', ''),
        'import': report,
        'truth': truth_meta,
        'scoring': desc.get('scoring', {}),
    }
    if 'best_error' in truth_meta:
        info_json['scoring'] = dict(info_json['scoring'], best_error_m=truth_meta['best_error'],
                                    trial_error_m=truth_meta['trial_error'])
    write_log(out_path, desc['name'], os.path.basename(path), c['rate'], info_json,
              t_us, c['rows'], c['acc_b'], c['gyr_b'], c['mag_valid'], c['mag_b'])
    summary = ('import: %s -> %s: %d rows read, %d written, dropped %d NaN, %d duplicate, '
               '%d non-monotonic, %d truncated; %d mag-NaN; time %s, %.1f s; %s; rest accel body %s' % (
                   os.path.basename(path), out_path, report['rows_read'], len(t_us), report['dropped_nan'],
                   report['dropped_duplicate'], report['dropped_nonmonotonic'], report['dropped_truncated'],
                   report['mag_nan_rows'], report['time_source'], t[-1], timing_text(report),
                   '[%.2f %.2f %.2f]' % tuple(c['rest_acc_body'])))
    for w in c['warnings']:
        print('import: warning: %s' % w, file=sys.stderr)
    if not quiet:
        print(summary, file=sys.stderr)
    return info_json


def timing_text(report):
    """The timing clause of the summary line: rate, period spread, gaps and jitter."""
    return ('%.6g Hz (periods %.3f-%.3f ms), %d gaps > 1.5 periods, %d jittered > 10 %%' % (
        1.0 / report['period_median_s'], 1e3 * report['period_min_s'], 1e3 * report['period_max_s'],
        report['gaps_over_1p5_periods'], report['jitter_over_10pct']))


# ----------------------------------------------------------------------------------------------
# ground truth

def write_truth(path, desc, tab, keep_idx, t, truth_path):
    kind = desc['truth']['kind']
    meta = {'kind': kind}
    if kind == 'pyshoe_gt':
        m = tab['mat']
        gt = np.asarray(m[desc['truth'].get('gt_key', 'gt')], dtype=float)
        zv = np.asarray(m[desc['truth'].get('zv_key', 'zv_vicon_opt')]).ravel()
        if gt.shape[0] != len(tab['rows']) or zv.size != len(tab['rows']):
            fail('%s: gt/zv length differs from imu length' % path)
        gt, zv = gt[keep_idx], zv[keep_idx]
        if not np.isfinite(gt).all():
            fail('%s: ground truth contains NaN at kept samples' % path)
        with open(truth_path, 'w') as f:
            f.write('t,x,y,z,zv\n')
            for i in range(len(t)):
                f.write('%.6f,%.6f,%.6f,%.6f,%d\n' % (t[i], gt[i, 0], gt[i, 1], gt[i, 2], int(zv[i])))
        meta['best_error'] = float(np.ravel(m['best_error'])[0])
        meta['trial_error'] = [float(x) for x in np.ravel(m['trial_error'])]
        if 'best_detector' in m:
            meta['best_detector'] = str(np.ravel(m['best_detector'])[0])
        meta['frame'] = 'Vicon, z up, metres'
        meta['file'] = truth_path
        with open(truth_path + '.json', 'w') as f:
            json.dump(meta, f, indent=1)
    elif kind == 'gx5_gcp':
        import scipy.io as sio
        stem = os.path.splitext(path)[0]
        # The ground-control file shares the source's stem, or (truth.gcp_replace = [old, new])
        # the stem with old replaced by new (the LLIO export: *_LLIO.mat -> *_gcp.mat).
        rep = desc['truth'].get('gcp_replace')
        if rep is not None:
            if not (isinstance(rep, list) and len(rep) == 2 and all(isinstance(x, str) and x for x in rep)):
                fail('%s: descriptor truth "gcp_replace" must be two non-empty strings [old, new]' % desc['_path'])
            base = os.path.basename(stem)
            if rep[0] not in base:
                fail('%s: truth gcp_replace: "%s" is not in the file name %s' % (path, rep[0], base))
            mpath = os.path.join(os.path.dirname(stem), base.replace(rep[0], rep[1])) + '.mat'
        else:
            mpath = stem + '.mat'
        if os.path.abspath(mpath) == os.path.abspath(path):
            fail('%s: the ground-control file is the source itself (set truth.gcp_replace)' % path)
        if not os.path.isfile(mpath):
            fail('%s: ground-control file %s missing' % (path, mpath))
        m = sio.loadmat(mpath)
        ok = int(np.ravel(m.get('GCP_exist_and_correct', [0]))[0])
        meta['gcp_exist_and_correct'] = ok
        meta['number_of_strides'] = int(np.ravel(m.get('numberOfStrides', [-1]))[0])
        if ok == 1:
            gcp = np.asarray(m['GCP_meters'], dtype=float)
            sn = np.ravel(m['GCP_stride_numbers']).astype(int)
            with open(truth_path, 'w') as f:
                f.write('stride,x,y\n')
                for k, (x, y) in zip(sn, gcp):
                    f.write('%d,%.4f,%.4f\n' % (k, x, y))
            meta['file'] = truth_path
            meta['gcp_count'] = int(len(sn))
        else:
            meta['file'] = None
            meta['note'] = 'GCP_exist_and_correct is 0: no usable ground truth'
        sdir = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(path))), 'strides')
        spath = os.path.join(sdir, os.path.basename(stem) + '_LLIO_nontraining_data.mat')
        skey = desc['truth'].get('strides_key')  # the source .mat carries the strides itself
        if skey is not None and not (isinstance(skey, str) and skey):
            fail('%s: descriptor truth "strides_key" must be a non-empty string' % desc['_path'])
        if skey is not None and 'mat' not in tab:
            fail('%s: truth strides_key needs a .mat source (format "mat")' % desc['_path'])
        if skey is not None and skey not in tab['mat']:
            fail('%s: variable "%s" (truth strides_key) missing' % (path, skey))
        if skey is not None or os.path.isfile(spath):
            s = tab['mat'] if skey is not None else sio.loadmat(spath)
            si = np.ravel(s[skey or 'strideIndex']).astype(np.int64)
            if si.size and (si.min() < 0 or si.max() >= len(tab['rows'])):
                fail('%s: %s has sample indices outside 0..%d' % (path, skey or 'strideIndex', len(tab['rows']) - 1))
            # strideIndex counts samples of the source file from 0 (its last value is N-1);
            # map it to the kept samples (t in s since the first kept sample)
            pos = np.searchsorted(keep_idx, si)
            pos = np.clip(pos, 0, len(t) - 1)
            sp = truth_path[:-len('.truth.csv')] + '.strides.csv' if truth_path.endswith('.truth.csv') \
                else truth_path + '.strides.csv'
            with open(sp, 'w') as f:
                f.write('stride,source_index,t\n')
                for k, (a, p) in enumerate(zip(si, pos)):
                    f.write('%d,%d,%.6f\n' % (k, a, t[p]))
            meta['strides_file'] = sp
    else:
        fail('%s: unknown truth kind "%s"' % (desc['_path'], kind))
    return meta


# ----------------------------------------------------------------------------------------------
# LCM output

def lcm_types():
    from . import lcmtypes
    try:
        t = lcmtypes.load()
    except lcmtypes.LcmTypesError as e:
        fail(str(e))
    return t.imu_sample_t, t.recording_info_t


def write_log(out_path, dataset, source, rate, info_json, t_us, rows, acc, gyr, mag_valid, mag):
    imu_sample_t, recording_info_t = lcm_types()
    import lcm
    d = os.path.dirname(os.path.abspath(out_path))
    os.makedirs(d, exist_ok=True)
    tmp = out_path + '.partial'
    log = lcm.EventLog(tmp, 'w', overwrite=True)
    info = recording_info_t()
    info.format = 'insole-recording/1'
    info.dataset = dataset
    info.source = source
    info.nominal_rate_hz = float(rate)
    info.json = json.dumps(info_json, sort_keys=True)
    log.write_event(0, 'INSOLE_INFO', info.encode())
    s = imu_sample_t()
    acc = acc.astype(np.float32).tolist()
    gyr = gyr.astype(np.float32).tolist()
    mag = mag.astype(np.float32).tolist()
    for i in range(len(t_us)):
        s.t_us = int(t_us[i])
        s.source_row = int(rows[i])
        s.accel = acc[i]
        s.gyro = gyr[i]
        s.mag_valid = bool(mag_valid[i])
        s.mag = mag[i]
        log.write_event(int(t_us[i]), 'INSOLE_IMU', s.encode())
    log.close()
    os.replace(tmp, out_path)


def read_log(path):
    """Read a recording back: (info dict incl. parsed json, dict of numpy arrays)."""
    imu_sample_t, recording_info_t = lcm_types()
    import lcm
    log = lcm.EventLog(path, 'r')
    info = None
    cols = {'t_us': [], 'utime': [], 'source_row': [], 'accel': [], 'gyro': [], 'mag_valid': [], 'mag': []}
    for ev in log:
        if ev.channel == 'INSOLE_INFO':
            r = recording_info_t.decode(ev.data)
            info = {'format': r.format, 'dataset': r.dataset, 'source': r.source,
                    'nominal_rate_hz': r.nominal_rate_hz, 'json': json.loads(r.json),
                    'first': info is None and not cols['t_us']}
        elif ev.channel == 'INSOLE_IMU':
            s = imu_sample_t.decode(ev.data)
            cols['t_us'].append(s.t_us)
            cols['utime'].append(ev.timestamp)
            cols['source_row'].append(s.source_row)
            cols['accel'].append(s.accel)
            cols['gyro'].append(s.gyro)
            cols['mag_valid'].append(s.mag_valid)
            cols['mag'].append(s.mag)
    log.close()
    return info, {k: np.array(v) for k, v in cols.items()}


# ----------------------------------------------------------------------------------------------

def dataset_files(desc, directory):
    pats = desc.get('files', ['*'])
    out = []
    for p in pats:
        out += glob.glob(os.path.join(directory, p))
    return sorted(set(out))


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog='tools/import',
        description='Import a foot-mounted IMU recording into the canonical insole LCM log '
                    '(INSOLE_INFO + INSOLE_IMU, body frame x toe / y right / z down, SI units).',
        epilog='Descriptors live in tools/datasets/*.json (format: tools/datasets/README.md). '
               'Exit status: 0 ok, 2 import error (message names file, row and problem).')
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument('--dataset', metavar='NAME', help='descriptor tools/datasets/NAME.json')
    g.add_argument('--descriptor', metavar='FILE', help='descriptor JSON file')
    ap.add_argument('input', metavar='INPUT', help='source file (or directory with --all)')
    ap.add_argument('-o', '--output', metavar='OUT', help='output LCM log (with --all: output directory)')
    ap.add_argument('--truth', metavar='TRUTH', help='ground-truth CSV path (default OUT.truth.csv)')
    ap.add_argument('--all', action='store_true',
                    help='INPUT is the dataset directory: import every trial listed by the '
                         'descriptor\'s "files" patterns into OUT/<stem>.lcmlog')
    ap.add_argument('-q', '--quiet', action='store_true', help='no summary line')
    a = ap.parse_args(argv)
    try:
        desc = load_descriptor(a.dataset, a.descriptor)
        if not a.output:
            fail('missing -o OUT')
        if a.all:
            if not os.path.isdir(a.input):
                fail('%s: not a directory (--all wants the dataset directory)' % a.input)
            files = dataset_files(desc, a.input)
            if not files:
                fail('%s: no files match %s' % (a.input, desc.get('files')))
            for f in files:
                stem = os.path.splitext(os.path.basename(f))[0]
                import_file(f, desc, os.path.join(a.output, stem + '.lcmlog'), None, a.quiet)
        else:
            if os.path.isdir(a.input):
                fail('%s: is a directory (give a file, or use --all)' % a.input)
            import_file(a.input, desc, a.output, a.truth, a.quiet)
    except ImportError_ as e:
        print('import: error: %s' % e, file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
