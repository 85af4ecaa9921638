"""The one reader of the CSV files the insole tools exchange.

The trajectory of `insole replay -o` and the truth of `insole sim --truth` / `insole synth
--truth` have exactly the header (sim/recording trajectory_csv.hpp)

    t,x,y,z,vx,vy,vz,roll,pitch,yaw,stance,qsf,floor

(t s, NED m, m/s, ZYX Euler rad, 0/1 flags; the truth's qsf is the simulator's quasi-static
label; floor the floor index, the estimate's or the truth's storey). A file with the header
before the floor column (ending ...,stance,qsf) is still read, with floor 0 on every row. The other tables (detector CSV, landmarks, ROC, a real data set's truth) are read by
read_table() with the columns they must have. Every error is a CsvError whose message names the
file, the line and the field: a bad header, a short or long row, a cell that is not a number,
a non-finite number (unless allowed), no data rows.
"""
import itertools
import math
import os
import warnings

import numpy as np

TRAJECTORY_COLUMNS = ('t', 'x', 'y', 'z', 'vx', 'vy', 'vz', 'roll', 'pitch', 'yaw', 'stance', 'qsf', 'floor')
TRAJECTORY_HEADER = ','.join(TRAJECTORY_COLUMNS)
TRAJECTORY_COLUMNS_NO_FLOOR = TRAJECTORY_COLUMNS[:-1]  # the header before the floor column
# `insole smooth -o`: the trajectory columns without the floor and the smoothed 1-sigma,
# horizontal and vertical (m).
SMOOTHED_COLUMNS = TRAJECTORY_COLUMNS_NO_FLOOR + ('sigma_h', 'sigma_v')
LANDMARK_COLUMNS = ('landmark', 'crossing', 't', 'x', 'y', 'z')  # sim/world simulate.hpp
# insole replay --detector-csv (cmd_replay.cpp); one written before the heading aid's consistency
# fall-back has no nis, suspended (read as NaN, 0).
DETECTOR_COLUMNS_V1 = ('t', 'x', 'y', 'valid', 'psi_mag', 'psi_gyro', 'psi_ins', 'incl', 'mag_ut', 'glrt', 'qsf',
                       'iqsf', 'proposed', 'applied', 'innovation')
DETECTOR_COLUMNS = DETECTOR_COLUMNS_V1 + ('nis', 'suspended')


class CsvError(ValueError):
    """Bad CSV input. path, line (1 = the header, 0 = the file as a whole) and field (a column
    name, or None) say where; str() is 'PATH: line N: field F: what was wrong'."""

    def __init__(self, path, line, what, field=None):
        self.path, self.line, self.field, self.what = path, line, field, what
        where = str(path) + (': line %d' % line if line else '') + (': field %s' % field if field else '')
        super().__init__('%s: %s' % (where, what))


def _check_header(path, names, exact, required):
    if exact is not None and tuple(names) != tuple(exact):
        for i, (got, want) in enumerate(itertools.zip_longest(names, exact)):
            if got != want:
                break
        if want is None:
            what = 'extra column "%s"' % got
        elif got is None:
            what = 'missing, expected "%s"' % want
        else:
            what = '"%s", expected "%s"' % (got, want)
        raise CsvError(path, 1, what + ' (the header must be exactly %s)' % ','.join(exact), field=str(i + 1))
    missing = [c for c in required if c not in names]
    if missing:
        raise CsvError(path, 1, 'no column %s (header: %s)' % (', '.join(missing), ','.join(names)), field=missing[0])
    dup = [c for c in names if names.count(c) > 1]
    if dup:
        raise CsvError(path, 1, 'column "%s" appears twice' % dup[0], field=dup[0])


def _parse_rows(path, f, names, text, finite):
    """Line by line, the authority on errors: lists of values per column."""
    cols = [[] for _ in names]
    numeric = [n not in text for n in names]
    for line_no, line in enumerate(f, start=2):
        s = line.rstrip('\r\n')
        if not s.strip():
            continue
        cells = s.split(',')
        if len(cells) < len(names):
            raise CsvError(path, line_no, 'missing (the row has %d fields, the header %d)' % (len(cells), len(names)),
                           field=names[len(cells)])
        if len(cells) > len(names):
            raise CsvError(path, line_no, '%d fields, the header has %d' % (len(cells), len(names)),
                           field=str(len(names) + 1))
        for i, c in enumerate(cells):
            if not numeric[i]:
                cols[i].append(c.strip())
                continue
            try:
                v = float(c)
            except ValueError:
                raise CsvError(path, line_no, '"%s" is not a number' % c.strip(), field=names[i]) from None
            if finite and not math.isfinite(v):
                raise CsvError(path, line_no, '%s is not a finite number' % c.strip(), field=names[i])
            cols[i].append(v)
    return cols


def read_table(path, required=(), exact=None, text=(), finite=True, min_rows=1):
    """A CSV with a header line -> {column: numpy array} (float; the columns named in `text` as
    str). exact: the header must be these columns in this order; required: these columns must be
    present. finite: NaN/inf are errors. min_rows: fewer data rows are an error."""
    try:
        f = open(path, newline='')
    except OSError as e:
        raise CsvError(path, 0, 'cannot read: %s' % (e.strerror or e)) from None
    with f:
        head = f.readline()
        if not head.strip():
            raise CsvError(path, 1, 'empty file: no header')
        names = [h.strip() for h in head.rstrip('\r\n').split(',')]
        _check_header(path, names, exact, required)
        data = None
        if not text:
            # Fast path (a 2.5 km walk is 0.8 M rows): numpy's C parser. Any trouble, and the
            # line-by-line parser below finds the line and the field.
            start = f.tell()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter('ignore', UserWarning)  # "input contained no data"
                    data = np.loadtxt(f, delimiter=',', ndmin=2, dtype=float, comments=None)
            except ValueError:
                data = None
            if data is not None and (data.shape[1] != len(names) if data.size else False):
                data = None
            if data is not None and finite and data.size and not np.isfinite(data).all():
                data = None
            if data is None:
                f.seek(start)
        if data is None:
            cols = _parse_rows(path, f, names, text, finite)
            out = {n: np.array(c, dtype=object if n in text else float) for n, c in zip(names, cols)}
        else:
            if data.size == 0:
                data = np.zeros((0, len(names)))
            out = {n: data[:, i] for i, n in enumerate(names)}
    rows = len(out[names[0]])
    if rows < min_rows:
        raise CsvError(path, 0, '%d data rows, at least %d needed' % (rows, min_rows) if rows else 'no data rows')
    return out


def _first_line(path):
    """The header line, or '' when the file cannot be read (read_table reports that)."""
    try:
        with open(path, newline='') as f:
            return f.readline().rstrip('\r\n')
    except OSError:
        return ''


def read_trajectory(path, finite=True, min_rows=1):
    """A trajectory CSV of `insole replay -o` (or a simulator truth, the same columns), one written
    before the floor column (read with floor 0), or of `insole smooth -o` (the columns before the
    floor, and sigma_h, sigma_v; read with floor 0)."""
    first = _first_line(path)
    for cols in (SMOOTHED_COLUMNS, TRAJECTORY_COLUMNS_NO_FLOOR):
        if first == ','.join(cols):
            out = read_table(path, exact=cols, finite=finite, min_rows=min_rows)
            out['floor'] = np.zeros(len(out['t']))
            return out
    return read_table(path, exact=TRAJECTORY_COLUMNS, finite=finite, min_rows=min_rows)


def read_truth(path, min_rows=1):
    """The truth of `insole sim --truth` / `insole synth --truth`: the trajectory columns, its
    qsf the simulator's quasi-static label."""
    return read_trajectory(path, min_rows=min_rows)


def read_detector(path):
    """The per-stance CSV of `insole replay --detector-csv`: may have no rows (no stance with
    magnetic data), and an invalid stance's features may be NaN. One written before the
    consistency fall-back (no nis, suspended) is read with nis NaN and suspended 0."""
    if _first_line(path) == ','.join(DETECTOR_COLUMNS_V1):
        out = read_table(path, exact=DETECTOR_COLUMNS_V1, finite=False, min_rows=0)
        out['nis'] = np.full(len(out['t']), np.nan)
        out['suspended'] = np.zeros(len(out['t']))
        return out
    return read_table(path, exact=DETECTOR_COLUMNS, finite=False, min_rows=0)


def read_landmarks(path):
    """The landmark crossings `insole sim --truth` writes beside the truth (TRUTH_landmarks.csv)."""
    return read_table(path, required=('landmark', 't', 'x', 'y'), text=('landmark',), min_rows=0)


def landmarks_beside(truth_path):
    """TRUTH_landmarks.csv beside TRUTH.csv (what `insole sim --truth` writes), or None."""
    if not truth_path:
        return None
    base, ext = os.path.splitext(truth_path)
    p = (base if ext == '.csv' else truth_path) + '_landmarks.csv'
    return p if os.path.exists(p) else None
