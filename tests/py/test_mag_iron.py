"""tools/py/insole_tools/mag_iron.py on synthetic strides: a known iron in a constant field is
recovered to the noise, and a field that changes along the walk leaves a residual no iron removes."""
import math

import numpy as np

from insole_tools import mag_iron


def strides(field_of_t, T, b, seconds=12.0, rate=400.0, noise_ut=0.1, seed=1):
    """A foot that pitches +-60 deg at every 1.1 s stride while it turns slowly about the vertical."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / rate)
    w = np.zeros((len(t), 3))
    w[:, 1] = math.radians(60) * 2 * math.pi / 1.1 * np.cos(2 * math.pi * t / 1.1)  # pitch swing
    w[:, 0] = math.radians(20) * 2 * math.pi / 0.7 * np.cos(2 * math.pi * t / 0.7)  # roll
    w[:, 2] = math.radians(30)  # 30 deg/s of turn
    R = mag_iron.rotation_series(t, w)  # body at k to body at 0 (= the nav frame here)
    valid = (np.arange(len(t)) % 4) == 0
    m = np.zeros((len(t), 3))
    for k in np.where(valid)[0]:
        m[k] = T @ (R[k].T @ field_of_t(t[k])) + b + noise_ut * rng.standard_normal(3)
    return t, w, valid, m


T0 = np.array([[1.05, 0.04, -0.02], [0.03, 0.97, 0.05], [-0.01, 0.02, 1.0]])
T0 = T0 / np.cbrt(np.linalg.det(T0))
B0 = np.array([-19.0, 4.0, 8.0])
H0 = np.array([20.0, -3.0, 45.0])


def test_a_fixed_iron_in_a_constant_field_is_recovered():
    t, w, v, m = strides(lambda s: H0, T0, B0)
    W = mag_iron.windows(t, w, v, m)
    T, b, H = mag_iron.fit(W)
    f = mag_iron.figures(W, T, b, H)
    assert np.allclose(b, B0, atol=0.3), b
    assert np.allclose(T, T0, atol=0.01), T
    assert f['residual_ut'] < 0.3, f  # the 0.1 uT per-axis noise: 0.17 uT RMS of the vector
    assert f['field_change_pct'] < 0.5, f


def test_hard_only_leaves_the_soft_iron_in_the_residual():
    t, w, v, m = strides(lambda s: H0, T0, B0)
    W = mag_iron.windows(t, w, v, m)
    T, b, H = mag_iron.fit(W, hard_only=True)
    assert np.allclose(T, np.eye(3))
    assert mag_iron.figures(W, T, b, H)['residual_ut'] > 0.5


def test_a_field_that_changes_along_the_walk_is_not_explained_by_any_iron():
    # 10 % of the field, changing over 0.5 s: the foot's position-dependent field, not an iron
    t, w, v, m = strides(lambda s: H0 * (1 + 0.1 * math.sin(2 * math.pi * s / 0.5)), T0, B0)
    W = mag_iron.windows(t, w, v, m)
    T, b, H = mag_iron.fit(W)
    assert mag_iron.figures(W, T, b, H)['residual_pct'] > 3.0


def test_a_calibration_file_round_trips(tmp_path):
    p = tmp_path / 'c.json'
    import json
    json.dump(mag_iron.calib_json(T0, B0, 'r'), open(p, 'w'))
    T, b = mag_iron.read_calib(str(p))
    assert np.allclose(T, T0) and np.allclose(b, B0)
