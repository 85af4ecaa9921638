"""The one trajectory/truth CSV reader of the Python tools (insole_tools.csvio): every error names
the file, the line and the field; good files read the same through the fast and the slow path."""
import os
import subprocess
import sys

import numpy as np
import pytest

from insole_tools import csvio  # noqa: E402  (PYTHONPATH=tools/py, set by ctest)

HEADER = 't,x,y,z,vx,vy,vz,roll,pitch,yaw,stance,qsf,floor'
ROW = '0.0025,1.5,-2.25,0.125,0.5,0,0,0.01,-0.02,3.1,1,0,2'


def write(tmp_path, text, name='traj.csv'):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def error_of(path, reader=csvio.read_trajectory, **kw):
    with pytest.raises(csvio.CsvError) as e:
        reader(path, **kw)
    return e.value


def test_a_good_trajectory_reads_every_column(tmp_path):
    p = write(tmp_path, HEADER + '\n' + ROW + '\n' + ROW.replace('0.0025', '0.005') + '\n')
    d = csvio.read_trajectory(p)
    assert list(d) == list(csvio.TRAJECTORY_COLUMNS)
    assert d['t'].tolist() == [0.0025, 0.005]
    assert d['y'][0] == -2.25 and d['yaw'][1] == 3.1 and d['stance'].tolist() == [1, 1]


def test_the_floor_column_and_the_header_before_it(tmp_path):
    d = csvio.read_trajectory(write(tmp_path, HEADER + '\n' + ROW + '\n'))
    assert d['floor'].tolist() == [2]
    old = write(tmp_path, HEADER[:-len(',floor')] + '\n' + ROW[:-len(',2')] + '\n', name='old.csv')
    d = csvio.read_trajectory(old)
    assert list(d) == list(csvio.TRAJECTORY_COLUMNS) and d['floor'].tolist() == [0]


def test_wrong_header_names_line_1_and_the_field(tmp_path):
    e = error_of(write(tmp_path, HEADER.replace(',y,', ',q,') + '\n' + ROW + '\n'))
    assert e.line == 1 and e.field == '3'
    assert str(e).startswith(os.path.join(str(tmp_path), 'traj.csv') + ': line 1: field 3: "q", expected "y"'), str(e)
    e = error_of(write(tmp_path, 't,x,y\n1,2,3\n'))
    assert e.line == 1 and e.field == '4' and 'missing, expected "z"' in str(e)
    e = error_of(write(tmp_path, HEADER + ',extra\n' + ROW + ',1\n'))
    assert e.line == 1 and 'extra column "extra"' in str(e)
    e = error_of(write(tmp_path, ''))
    assert e.line == 1 and 'empty file' in str(e)


def test_short_row_names_its_line_and_the_first_missing_field(tmp_path):
    p = write(tmp_path, HEADER + '\n' + ROW + '\n' + ROW + '\n' + ','.join(ROW.split(',')[:7]) + '\n')
    e = error_of(p)
    assert (e.line, e.field) == (4, 'roll'), str(e)
    assert str(e) == '%s: line 4: field roll: missing (the row has 7 fields, the header 13)' % p


def test_long_row_is_an_error_too(tmp_path):
    e = error_of(write(tmp_path, HEADER + '\n' + ROW + ',9\n'))
    assert e.line == 2 and '14 fields, the header has 13' in str(e)


def test_non_number_names_line_field_and_cell(tmp_path):
    bad = ROW.split(',')
    bad[9] = 'north'
    p = write(tmp_path, HEADER + '\n' + ROW + '\n' + ','.join(bad) + '\n')
    e = error_of(p)
    assert (e.line, e.field) == (3, 'yaw')
    assert str(e) == '%s: line 3: field yaw: "north" is not a number' % p


def test_nan_is_an_error_unless_allowed(tmp_path):
    p = write(tmp_path, HEADER + '\n' + ROW + '\n' + ROW.replace('1.5', 'nan') + '\n')
    e = error_of(p)
    assert (e.line, e.field) == (3, 'x') and 'not a finite number' in str(e)
    d = csvio.read_trajectory(p, finite=False)
    assert np.isnan(d['x'][1])


def test_no_rows_and_missing_file(tmp_path):
    e = error_of(write(tmp_path, HEADER + '\n'))
    assert 'no data rows' in str(e)
    e = error_of(str(tmp_path / 'absent.csv'))
    assert 'absent.csv: cannot read' in str(e)
    e = error_of(write(tmp_path, HEADER + '\n' + ROW + '\n'), min_rows=2)
    assert '1 data rows, at least 2 needed' in str(e)


def test_tables_with_required_columns_and_text(tmp_path):
    p = write(tmp_path, 'landmark,crossing,t,x,y,z\nL01,0,5.0,7.0,3.0,0\nL02,0,10,0,20,0\n', 'lm.csv')
    d = csvio.read_landmarks(p)
    assert d['landmark'].tolist() == ['L01', 'L02'] and d['y'].tolist() == [3.0, 20.0]
    e = error_of(write(tmp_path, 'landmark,t,x\nL01,1,2\n', 'lm2.csv'), csvio.read_landmarks)
    assert e.line == 1 and e.field == 'y' and 'no column y' in str(e)
    e = error_of(write(tmp_path, 'landmark,crossing,t,x,y,z\nL01,0,5.0,seven,3.0,0\n', 'lm3.csv'), csvio.read_landmarks)
    assert (e.line, e.field) == (2, 'x')


def test_a_detector_csv_may_be_empty(tmp_path):
    p = write(tmp_path, ','.join(csvio.DETECTOR_COLUMNS) + '\n', 'det.csv')
    assert len(csvio.read_detector(p)['t']) == 0


def test_the_detector_csv_with_the_fall_back_columns_and_the_one_before(tmp_path):
    new = tmp_path / 'new.det.csv'
    new.write_text(','.join(csvio.DETECTOR_COLUMNS) + '\n' + ','.join(['1'] * 15) + ',3.5,1\n')
    d = csvio.read_detector(str(new))
    assert d['nis'][0] == 3.5 and d['suspended'][0] == 1
    old = tmp_path / 'old.det.csv'
    old.write_text(','.join(csvio.DETECTOR_COLUMNS_V1) + '\n' + ','.join(['1'] * 15) + '\n')
    d = csvio.read_detector(str(old))
    assert np.isnan(d['nis'][0]) and d['suspended'][0] == 0 and d['innovation'][0] == 1
    bad = tmp_path / 'bad.det.csv'
    bad.write_text(','.join(csvio.DETECTOR_COLUMNS_V1) + ',nis\n')
    with pytest.raises(csvio.CsvError, match='line 1'):
        csvio.read_detector(str(bad))


def test_a_tool_reports_the_reader_error_and_fails(tmp_path):
    """Through a CLI (score loop): the one-line error names the file, the line and the field."""
    p = write(tmp_path, HEADER + '\n' + ROW + '\n' + ROW.replace('0.5', 'x') + '\n')
    r = subprocess.run([sys.executable, '-m', 'insole_tools', 'score', 'loop', p], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == 'score: error: %s: line 3: field vx: "x" is not a number' % p, r.stderr


if __name__ == '__main__':
    sys.exit(pytest.main([__file__, '-q']))
