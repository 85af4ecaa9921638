"""tools/py/insole_tools/step_rise.py: the perturbed copy of a recording is the one asked for
(gyro shifted by whole samples, scales applied, everything else kept), and bad arguments are
refused with what was wrong."""
import os

import numpy as np
import pytest

from insole_tools import importer, step_rise


def small_log(path, n=50):
    t_us = np.arange(n) * 2500
    acc = np.column_stack([np.arange(n), np.zeros(n), np.full(n, -9.8)]).astype(float)
    gyr = np.column_stack([np.arange(n) * 0.01, np.arange(n) * -0.02, np.ones(n)]).astype(float)
    mag = np.zeros((n, 3))
    importer.write_log(path, 'synthetic', 'test', 400.0, {'note': 'test'}, t_us, np.arange(n), acc, gyr,
                       np.zeros(n, bool), mag)
    return t_us, acc, gyr


def test_gyro_shift_and_scales(tmp_path):
    src, out = str(tmp_path / 'a.lcmlog'), str(tmp_path / 'b.lcmlog')
    t_us, acc, gyr = small_log(src)
    step_rise.perturb(src, out, shift=2, gyro_scale=1.5, accel_scale=0.5)
    info, c = importer.read_log(out)
    assert info['dataset'] == 'synthetic' and info['json'] == {'note': 'test'}
    assert len(c['t_us']) == 48  # the last two samples have no gyro 2 samples later
    assert np.array_equal(c['t_us'], t_us[:48])
    assert np.allclose(c['gyro'], gyr[2:] * 1.5, atol=1e-6)
    assert np.allclose(c['accel'], acc[:48] * 0.5, atol=1e-5)
    step_rise.perturb(src, out, shift=-3)
    _, c = importer.read_log(out)
    assert np.array_equal(c['t_us'], t_us[3:])
    assert np.allclose(c['gyro'], gyr[:-3], atol=1e-6), 'a negative shift delays the gyro'


def test_bad_arguments_are_refused(tmp_path, capsys):
    assert step_rise.main([str(tmp_path / 'missing.lcmlog')]) == 2
    assert 'missing.lcmlog: no such recording' in capsys.readouterr().err
    src = str(tmp_path / 'a.lcmlog')
    small_log(src)
    with pytest.raises(SystemExit, match='--gyro-scale'):
        step_rise.main([src, '--gyro-scale', '1.0,x'])
    assert step_rise.main([src, '--gyro-shift', '0.5']) == 2
    assert 'whole number of samples' in capsys.readouterr().err
    assert step_rise.main([src, '--config', '[1]']) == 2
    assert 'not a JSON object' in capsys.readouterr().err
    with pytest.raises(SystemExit, match='too few for a shift'):
        step_rise.perturb(src, str(tmp_path / 'b.lcmlog'), shift=60)
