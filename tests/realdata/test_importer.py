"""Unit tests for tools/import bad-input handling (synthetic files in tmp; no datasets needed)."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
from insole_tools import csvio, importer, score  # noqa: E402  (PYTHONPATH=tools/py, set by ctest)

DESC = {
    'name': 'synthetic', 'format': 'csv', 'header_line': 1, 'skip_lines': 1,
    'columns': {'time': {'col': 'Time', 'unit': 's'},
                'accel': {'cols': ['ax', 'ay', 'az'], 'unit': 'g'},
                'gyro': {'cols': ['gx', 'gy', 'gz'], 'unit': 'deg/s'}, 'mag': None},
    'rate_hz': 100, 'max_gap_s': 0.5, 'axis_map': ['+x', '-y', '-z'],
    'noise': {'gyro_noise_rad_s': 0.001, 'accel_noise_m_s2': 0.01,
              'gyro_bias_rw_rad_s2': 1e-5, 'accel_bias_rw_m_s3': 1e-4},
    'policy': {'nan': 'drop', 'duplicate': 'drop', 'nonmonotonic': 'drop'},
}


def rows(n=300):
    rng = np.random.default_rng(1)
    out = []
    for i in range(n):
        # at rest, z up (like x-io): +1 g on z; small noise; a rotation burst in the middle
        gz = 90.0 if 100 <= i < 150 else 0.0
        out.append([i * 0.01, 0.001 * rng.standard_normal(), 0.001 * rng.standard_normal(),
                    1.0 + 0.001 * rng.standard_normal(), 0.1, -0.2, gz])
    return out


def write(tmp_path, data, header='Time,ax,ay,az,gx,gy,gz', desc=None, tail=''):
    src = tmp_path / 'in.csv'
    with open(src, 'w') as f:
        f.write(header + '\n')
        for r in data:
            f.write(','.join(str(x) for x in r) + '\n')
        f.write(tail)
    dp = tmp_path / 'desc.json'
    dp.write_text(json.dumps(desc or DESC))
    return str(src), str(dp)


def run_import(src, dp, out):
    return subprocess.run([os.path.join(REPO, 'tools', 'import'), '--descriptor', dp, src, '-o', out],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_roundtrip(tmp_path):
    src, dp = write(tmp_path, rows())
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    assert 'rows read' in p.stderr
    info, d = importer.read_log(out)
    assert info['first'] and info['format'] == 'insole-recording/1'
    rep = info['json']['import']
    assert rep['rows_read'] == 300 and rep['rows_written'] == 300
    assert set(info['json']['noise']) == {'gyro_noise_rad_s', 'accel_noise_m_s2',
                                          'gyro_bias_rw_rad_s2', 'accel_bias_rw_m_s3'}
    assert np.all(np.diff(d['t_us']) > 0) and d['t_us'][0] == 0
    assert np.array_equal(d['t_us'], d['utime'])
    assert d['source_row'][0] == 2  # 1-based line number, header is line 1
    acc = d['accel'].mean(0)
    assert abs(acc[2] + 9.80665) < 0.05 and abs(acc[0]) < 0.05  # z up sensor -> body z down
    # deg/s -> rad/s and y, z flipped by the axis map
    assert abs(d['gyro'][0][1] - 0.2 * math.pi / 180) < 1e-6
    assert abs(d['gyro'][120][2] + 90 * math.pi / 180) < 1e-5
    assert np.isfinite(d['accel']).all() and np.isfinite(d['gyro']).all() and np.isfinite(d['mag']).all()


def test_nan_rows_dropped_and_counted(tmp_path):
    data = rows()
    data[10][2] = 'nan'
    data[20][5] = 'NaN'
    src, dp = write(tmp_path, data)
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    assert 'dropped 2 NaN' in p.stderr
    info, d = importer.read_log(out)
    assert info['json']['import']['dropped_nan'] == 2 and len(d['t_us']) == 298
    assert 12 not in d['source_row'] and 22 not in d['source_row']


def test_nan_policy_error(tmp_path):
    data = rows()
    data[10][2] = 'nan'
    desc = dict(DESC, policy={'nan': 'error'})
    src, dp = write(tmp_path, data, desc=desc)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'in.csv:12' in p.stderr and 'NaN' in p.stderr


def test_duplicates_dropped(tmp_path):
    data = rows()
    data.insert(50, list(data[49]))
    data.insert(80, list(data[79]))
    src, dp = write(tmp_path, data)
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    info, _ = importer.read_log(out)
    assert info['json']['import']['dropped_duplicate'] == 2
    assert info['json']['import']['rows_written'] == 300


def test_nonmonotonic_dropped_or_error(tmp_path):
    data = rows()
    data[60][0] = data[58][0]  # time goes back, values differ
    src, dp = write(tmp_path, data)
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    info, d = importer.read_log(out)
    assert info['json']['import']['dropped_nonmonotonic'] == 1
    assert np.all(np.diff(d['t_us']) > 0)
    src, dp = write(tmp_path, data, desc=dict(DESC, policy={'nonmonotonic': 'error'}))
    p = run_import(src, dp, out + '2')
    assert p.returncode == 2 and 'in.csv:62' in p.stderr and 'not after' in p.stderr


def test_time_jump_is_error(tmp_path):
    data = rows()
    for r in data[150:]:
        r[0] += 5.0
    src, dp = write(tmp_path, data)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'in.csv:152' in p.stderr and 'jumps' in p.stderr


def test_missing_column(tmp_path):
    data = [r[:6] for r in rows()]
    src, dp = write(tmp_path, data, header='Time,ax,ay,az,gx,gy')
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and '"gz" not found' in p.stderr and 'in.csv' in p.stderr


def test_truncated_last_line_dropped(tmp_path):
    src, dp = write(tmp_path, rows(), tail='3.0,0.001,0.0')
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    assert '1 truncated' in p.stderr
    info, _ = importer.read_log(out)
    assert info['json']['import']['dropped_truncated'] == 1
    assert info['json']['import']['rows_written'] == 300


def test_truncated_middle_line_is_error(tmp_path):
    data = rows()
    data[100] = data[100][:3]
    src, dp = write(tmp_path, data)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'in.csv:102' in p.stderr and 'fields' in p.stderr


def test_wrong_accel_unit(tmp_path):
    desc = json.loads(json.dumps(DESC))
    desc['columns']['accel']['unit'] = 'm/s2'  # data is in g
    src, dp = write(tmp_path, rows(), desc=desc)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'in.csv' in p.stderr and 'wrong accel unit' in p.stderr


def test_wrong_gyro_unit(tmp_path):
    desc = json.loads(json.dumps(DESC))
    desc['columns']['gyro']['unit'] = 'rad/s'  # data is in deg/s: 90 "rad/s" is impossible
    src, dp = write(tmp_path, rows(), desc=desc)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'wrong gyro unit' in p.stderr


def test_bad_axis_map_rejected(tmp_path):
    src, dp = write(tmp_path, rows(), desc=dict(DESC, axis_map=['+x', '+y', '-z']))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'det +1' in p.stderr


def test_missing_file_and_help(tmp_path):
    _, dp = write(tmp_path, rows())
    p = run_import(str(tmp_path / 'nope.csv'), dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'nope.csv: no such file' in p.stderr
    h = subprocess.run([os.path.join(REPO, 'tools', 'import'), '--help'], stdout=subprocess.PIPE, text=True)
    assert h.returncode == 0 and '--dataset' in h.stdout


def test_descriptors_load():
    for name in ('pyshoe_vicon', 'gx5_hallway', 'gx5_hallway_llio', 'mti_g710_foot', 'openshoe_gx2_loop',
                 'xio_ngimu_loops', 'xio_ximu'):
        d = importer.load_descriptor(name)
        importer.axis_matrix(d['axis_map'], name)
        assert d['axis_notes'] and set(d['noise']) >= {'gyro_noise_rad_s', 'accel_noise_m_s2'}


def test_pyshoe_score_of_truth_is_zero(tmp_path):
    t = np.arange(0, 20, 0.005)
    gx, gy, gz = 2 * np.cos(0.3 * t), 1.5 * np.sin(0.3 * t), 0.1 + 0.05 * np.sin(5 * t)
    zv = (np.sin(5 * t) > 0).astype(int)
    truth = tmp_path / 'truth.csv'
    np.savetxt(truth, np.column_stack([t, gx, gy, gz, zv]), delimiter=',', header='t,x,y,z,zv', comments='')
    th = 0.7  # estimate rotated about the vertical and shifted: alignment must undo it
    ex = math.cos(th) * gx - math.sin(th) * gy + 4
    ey = math.sin(th) * gx + math.cos(th) * gy - 2
    z0 = np.zeros_like(t)
    traj = tmp_path / 'traj.csv'
    np.savetxt(traj, np.column_stack([t, ex, ey, -gz, z0, z0, z0, z0, z0, z0, zv, z0, z0]), delimiter=',',
               header=csvio.TRAJECTORY_HEADER, comments='')
    r = score.score_pyshoe(str(traj), str(truth))
    assert r['armse_m'] < 1e-3 and r['stance_agreement'] == 1.0


def test_stance_rate_recovers_a_known_sway(tmp_path):
    """tools/score stance-rate (the source of NavConfig::zaru_sigma_1s_rad_s) on a synthetic walk
    whose quiet stance samples sit off the bias by a mean of known std sigma / sqrt(their span),
    behind rotating samples the 2 deg/s gate must leave out, between two standstills."""
    rate, sigma = 200.0, 0.003
    rng = np.random.default_rng(4)
    b = np.array([0.01, -0.005, 0.003])
    gyr, st = [], []

    def add(n, w, stance):
        gyr.extend(b + w + 1e-5 * rng.standard_normal((n, 3)))
        st.extend([stance] * n)
    add(400, np.zeros(3), 1)                   # 2 s standstill
    for _ in range(200):
        add(80, np.array([0.0, 3.0, 0.0]), 0)  # swing
        add(20, np.array([0.0, 0.2, 0.0]), 1)  # heel-to-flat roll, 11 deg/s: gated
        add(40, rng.standard_normal(3) * sigma / math.sqrt(40 / rate), 1)  # quiet: passes
    add(80, np.array([0.0, 3.0, 0.0]), 0)
    add(400, np.zeros(3), 1)
    gyr, st = np.array(gyr), np.array(st)
    n = len(st)
    t_us = np.round(np.arange(n) * 1e6 / rate).astype(np.int64)
    acc = np.tile([0.0, 0.0, -9.80665], (n, 1))
    importer.write_log(str(tmp_path / 'walk.lcmlog'), 'synthetic', 'test', rate, {}, t_us, np.arange(n), acc, gyr,
                       np.zeros(n, bool), np.zeros((n, 3)))
    z = np.zeros(n)
    np.savetxt(tmp_path / 'walk.traj.csv', np.column_stack([t_us * 1e-6, z, z, z, z, z, z, z, z, z, st, z, z]),
               delimiter=',', header=csvio.TRAJECTORY_HEADER, comments='')
    r = score.stance_rate(str(tmp_path))
    assert r['trials'] == 1 and r['stances_walking'] == 200 and r['stances_standstill'] == 2
    assert abs(r['passed_fraction'] - (800 + 200 * 40) / (800 + 200 * 60)) < 1e-3
    for s in r['sigma_1s_rad_s_walking']:
        assert abs(s - sigma) < 0.15 * sigma, r
    assert max(r['sigma_1s_rad_s_standstill']) < 0.1 * sigma, r
    with open(tmp_path / 'walk.traj.csv') as f:
        head = f.readlines()[:-(n // 1000 + 5)]  # more than the frame or two (or 0.1 %) a replay may leave out
    (tmp_path / 'walk.traj.csv').write_text(''.join(head))
    with pytest.raises(score.ScoreError, match='rows'):
        score.stance_rate(str(tmp_path))


# ---- ranges of the descriptor (issue 20, "Parameters are input too"; the table is
# sim/app/param_ranges.json) and the timing counts of the summary line ("Any input rate") ------

def desc_with(**over):
    d = json.loads(json.dumps(DESC))
    for k, v in over.items():
        if k == 'noise':
            d['noise'].update(v)
        else:
            d[k] = v
    return d


def test_descriptor_noise_out_of_range_is_refused_by_name(tmp_path):
    src, dp = write(tmp_path, rows(), desc=desc_with(noise={'gyro_noise_rad_s': 1e300}))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2, p.stderr
    assert 'desc.json: descriptor noise "gyro_noise_rad_s" = 1e300 is outside [1e-5, 1] rad/s per sample' in p.stderr
    src, dp = write(tmp_path, rows(), desc=desc_with(noise={'gyro_noise': 0.01}))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'unknown descriptor noise key "gyro_noise"' in p.stderr, p.stderr


def test_descriptor_key_out_of_range_is_refused_and_far_warns(tmp_path):
    src, dp = write(tmp_path, rows(), desc=desc_with(rate_hz=20000))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2
    assert 'descriptor key "rate_hz" = 20000 is outside [10, 5000] Hz' in p.stderr, p.stderr
    src, dp = write(tmp_path, rows(), desc=desc_with(checks={'gyro_max_rad_s': 0.5}))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 2 and 'descriptor key "checks.gyro_max_rad_s" = 0.5 is outside [1, 200]' in p.stderr, p.stderr
    src, dp = write(tmp_path, rows(), desc=desc_with(max_gap_s=5))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 0, p.stderr
    assert ('import: warning: %s: descriptor key "max_gap_s" = 5 is far from the validated values [0.02, 1] s' % dp
            in p.stderr), p.stderr


def test_every_shipped_descriptor_is_inside_its_ranges():
    for name in ('gx5_hallway', 'gx5_hallway_llio', 'mti_g710_foot', 'openshoe_gx2_loop', 'pyshoe_vicon',
                 'xio_ngimu_loops', 'xio_ximu'):
        d = importer.load_descriptor(name)
        assert importer.check_descriptor_ranges(d, d['_path']) == [], name


def _llio_like(tmp_path, n=400, strides=(100, 250, 399)):
    import scipy.io
    imu = np.zeros((n, 6))
    imu[:, 2] = -9.80665
    src = tmp_path / 'SensorConnectData_99_LLIO.mat'
    scipy.io.savemat(str(src), {'imu_data': imu, 'timestamps': np.arange(n) * 0.005,
                                'strideIndex': np.array([strides], dtype=np.int64)})
    scipy.io.savemat(str(tmp_path / 'SensorConnectData_99_gcp.mat'), {
        'GCP_exist_and_correct': np.array([[1]], dtype=np.uint8), 'GCP_meters': np.array([[0.0, 0.0], [0.6, 0.0], [1.2, 0.0]]),
        'GCP_stride_numbers': np.array([[0, 1, 2]], dtype=np.uint8), 'numberOfStrides': np.array([[2]], dtype=np.uint8)})
    return src


def test_llio_export_takes_its_gcp_file_and_own_strides(tmp_path):
    src = _llio_like(tmp_path)
    out = str(tmp_path / 'o.lcmlog')
    importer.import_file(str(src), importer.load_descriptor('gx5_hallway_llio'), out, quiet=True)
    truth = np.genfromtxt(out + '.truth.csv', delimiter=',', names=True)
    assert list(truth['stride']) == [0, 1, 2] and truth['x'][2] == pytest.approx(1.2)
    st = np.genfromtxt(out + '.strides.csv', delimiter=',', names=True)
    assert list(st['source_index']) == [100, 250, 399] and st['t'][1] == pytest.approx(1.25)


def test_llio_export_refuses_a_stride_index_outside_the_samples(tmp_path):
    src = _llio_like(tmp_path, strides=(100, 400))
    p = subprocess.run([os.path.join(REPO, 'tools', 'import'), '--dataset', 'gx5_hallway_llio', str(src), '-o',
                        str(tmp_path / 'o.lcmlog')], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 2 and 'strideIndex has sample indices outside 0..399' in p.stderr, p.stderr


def test_timing_counts_are_in_the_summary_line(tmp_path):
    data = rows()
    del data[200:203]          # one gap of 4 periods
    del data[120]              # one of 2 periods
    data[60][0] += 0.002       # two jittered intervals (12 ms then 8 ms)
    data.insert(30, list(data[29]))  # a duplicate row
    data.insert(90, list(data[89]))
    src, dp = write(tmp_path, data)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 0, p.stderr
    line = [x for x in p.stderr.splitlines() if 'rows read' in x][0]
    assert '2 duplicate' in line, line
    assert '2 gaps > 1.5 periods, 2 jittered > 10 %' in line, line
    assert '100 Hz (periods 8.000-40.000 ms)' in line, line


def test_rate_outside_the_validated_range_warns(tmp_path):
    data = rows(400)
    for i, r in enumerate(data):
        r[0] = i / 40.0        # 40 Hz
    src, dp = write(tmp_path, data, desc=desc_with(rate_hz=None))
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert p.returncode == 0, p.stderr
    assert 'in.csv: input rate 40 Hz is outside the validated 50-1000 Hz' in p.stderr, p.stderr
    # a descriptor rate that the time column contradicts (a decimated file) also warns
    src, dp = write(tmp_path, data)
    p = run_import(src, dp, str(tmp_path / 'rec.lcmlog'))
    assert 'descriptor rate_hz 100 but the time column gives 40 Hz' in p.stderr, p.stderr


def test_replay_of_a_60hz_recording_warns_and_counts_duplicates_and_gaps(tmp_path):
    """The 60 Hz import replays without a window warning (the 35 ms SHOE window is 2 samples,
    33 ms, there), and insole replay's own summary counts the gaps it saw."""
    b = os.environ.get('INSOLE_BIN')
    if not b:
        pytest.skip('INSOLE_BIN not set (ctest sets it)')
    data = rows(600)
    for i, r in enumerate(data):
        r[0] = i / 60.0
    del data[300:302]
    src, dp = write(tmp_path, data, desc=desc_with(rate_hz=60))
    out = str(tmp_path / 'rec.lcmlog')
    p = run_import(src, dp, out)
    assert p.returncode == 0, p.stderr
    r = subprocess.run([b, 'replay', out, '--csv', str(tmp_path / 't.csv')], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    assert r.returncode == 0, r.stderr
    assert 'shoe.window_s' not in r.stderr, r.stderr  # 35 ms is 2 samples at 60 Hz (-5 %): no warning
    assert '1 gaps > 1.5 periods' in r.stderr, r.stderr


def test_gyro_bias_prior_from_the_descriptor(tmp_path):
    """gyro_bias: a sensor that outputs bias-corrected rates gets the tight default prior in the
    info JSON (insole replay takes it as gyro_bias_prior_rad_s), its own prior_rad_s wins, no
    block means a raw sensor (no prior: the navigator's default), and a bad block is refused by
    name."""
    def info_of(desc):
        src, dp = write(tmp_path, rows(), desc=desc)
        out = str(tmp_path / 'rec.lcmlog')
        p = run_import(src, dp, out)
        assert p.returncode == 0, p.stderr
        return importer.read_log(out)[0]['json'], p
    raw, _ = info_of(DESC)
    assert raw['gyro_bias'] == {'corrected': False}
    corr, _ = info_of(dict(DESC, gyro_bias={'corrected': True}))
    assert corr['gyro_bias'] == {'corrected': True, 'prior_rad_s': importer.CORRECTED_GYRO_BIAS_PRIOR_RAD_S}
    assert abs(importer.CORRECTED_GYRO_BIAS_PRIOR_RAD_S - 0.1 * math.pi / 180) < 1e-12
    own, _ = info_of(dict(DESC, gyro_bias={'corrected': True, 'prior_rad_s': 0.0005}))
    assert own['gyro_bias']['prior_rad_s'] == 0.0005
    far, p = info_of(dict(DESC, gyro_bias={'corrected': False, 'prior_rad_s': 0.0002}))
    assert 'gyro_bias "prior_rad_s" = 2e-4 is far from the validated values' in p.stderr, p.stderr
    for bad, msg in (({'prior_rad_s': 0.001}, 'descriptor key "gyro_bias" must be an object with "corrected"'),
                     ({'corrected': 'yes'}, 'descriptor key "gyro_bias" must be an object with "corrected"'),
                     ({'corrected': True, 'prior': 1}, 'unknown descriptor gyro_bias key "prior"'),
                     ({'corrected': True, 'prior_rad_s': 'x'}, 'gyro_bias "prior_rad_s" must be a finite number'),
                     ({'corrected': True, 'prior_rad_s': 3.0}, 'gyro_bias "prior_rad_s" = 3 is outside [0, 0.5]')):
        src, dp = write(tmp_path, rows(), desc=dict(DESC, gyro_bias=bad))
        p = run_import(src, dp, str(tmp_path / 'bad.lcmlog'))
        assert p.returncode == 2 and msg in p.stderr, (bad, p.stderr)
    # insole replay takes the prior: the alignment line's warning quotes it.
    insole = os.environ.get('INSOLE_BIN', os.path.join(REPO, 'build', 'host', 'bin', 'insole'))
    if not os.path.exists(insole):
        pytest.skip('no insole binary (set INSOLE_BIN)')
    data = rows(400)
    for r in data:
        r[4:7] = [0.0, 0.0, 1.0]  # turning at 1 deg/s about the sensor z: 2 raw priors, 10 corrected ones
    for prior, warned in ((None, False), (True, True)):
        desc = dict(DESC, gyro_bias={'corrected': True}) if prior else DESC
        src, dp = write(tmp_path, data, desc=desc)
        out = str(tmp_path / 'turn.lcmlog')
        assert run_import(src, dp, out).returncode == 0
        rep = subprocess.run([insole, 'replay', out, '-o', str(tmp_path / 'turn.csv')],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert rep.returncode == 0, rep.stderr
        assert ('warning: the start was not still' in rep.stderr) == warned, rep.stderr
        if warned:
            assert 'bias prior (the foot turned) of 0.10 deg/s' in rep.stderr, rep.stderr
