"""Identity on the LCM bus (docs/protocol.md#identity), read from Python:
  - a message encoded with the previous layout (pose_v1_t, step_v1_t, health_v1_t, pose_batch_v1_t:
    an older sender) is read by lcmtypes.decode as the current type with the wearer unknown;
  - the channel convention parses and builds (INSOLE_POSE/7/L);
  - a recording made by the previous code (the baseline build named by $INSOLE_BASELINE_BIN;
    skipped without one; generated here, never committed) replays with this build to
    the same trajectory as the previous code's own replay; and what the previous code publishes on
    LCM (captured by lcm-logger in a private network namespace) reads with the wearer unknown."""
import csv
import os
import shutil
import subprocess
import time
import uuid

import pytest

lcm = pytest.importorskip('lcm')

from insole_tools import lcmtypes  # noqa: E402
from test_monitor import netns_available  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
BIN = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
# A build of the code before the identity change, given by path: no default, since a default path
# could hold a build of the current code and the comparison would then fail for no fault of it.
OLD = os.environ.get('INSOLE_BASELINE_BIN', '')
LOGGER = os.environ.get('LCM_LOGGER') or shutil.which('lcm-logger')
URL = 'udpm://239.255.76.67:7667?ttl=0'


@pytest.fixture(scope='module')
def t():
    try:
        return lcmtypes.load()
    except lcmtypes.LcmTypesError as e:
        pytest.skip(str(e))


def v1_pose(t):
    p = t.pose_v1_t()
    p.t_us = 123456
    p.position = [1.0, 2.0, -0.5]
    p.velocity = [0.1, 0.2, 0.0]
    p.quaternion = [1.0, 0.0, 0.0, 0.0]
    p.euler = [0.0, 0.0, 0.7]
    p.cov_diag = [1e-4] * 15
    p.stance = True
    p.step_count = 9
    p.distance_m = 11.5
    return p


def test_an_older_senders_pose_step_health_and_batch_read_with_the_wearer_unknown(t):
    m, version = lcmtypes.decode('pose_t', v1_pose(t).encode(), t)
    assert version == 1 and isinstance(m, t.pose_t)
    assert (m.wearer_id, m.wearer_name, m.foot, m.floor, m.floor_confidence) == (0, '', 0, 0, 0.0)
    assert m.t_us == 123456 and list(m.position) == [1.0, 2.0, -0.5] and m.step_count == 9 and m.stance
    m.encode()  # the upgraded message is a complete current one

    s = t.step_v1_t()
    s.t_us, s.index, s.dx = 5, 3, 1.25
    m, version = lcmtypes.decode('step_t', s.encode(), t)
    assert version == 1 and (m.index, m.dx, m.wearer_id, m.foot) == (3, 1.25, 0, 0)

    h = t.health_v1_t()
    h.t_us, h.zupt_updates, h.imu_alive = 7, 42, 0x7F
    m, version = lcmtypes.decode('health_t', h.encode(), t)
    assert version == 1 and (m.zupt_updates, m.imu_alive, m.wearer_id, m.battery_pct) == (42, 0x7F, 0, -1)

    b = t.pose_batch_v1_t()
    b.seq, b.n, b.samples = 4, 2, [v1_pose(t), v1_pose(t)]
    m, version = lcmtypes.decode('pose_batch_t', b.encode(), t)
    assert version == 1 and m.n == 2 and all(isinstance(x, t.pose_t) and x.wearer_id == 0 for x in m.samples)


def test_a_current_message_keeps_its_identity_and_garbage_is_a_clear_error(t):
    p = t.pose_t()
    p.wearer_id, p.wearer_name, p.foot, p.floor, p.floor_confidence = 7, 'Alvarez', 1, 2, 0.9
    m, version = lcmtypes.decode('pose_t', p.encode(), t)
    assert version == 2 and (m.wearer_id, m.wearer_name, m.foot, m.floor) == (7, 'Alvarez', 1, 2)
    with pytest.raises(ValueError, match='pose_t: neither the current layout nor the older pose_v1_t'):
        lcmtypes.decode('pose_t', b'\x00' * 40, t)
    with pytest.raises(ValueError, match='alert_t'):
        lcmtypes.decode('alert_t', b'\x01' * 12, t)


def test_channel_convention_parses_and_builds():
    assert lcmtypes.parse_channel('INSOLE_POSE/7/L') == ('INSOLE_POSE', 7, 1)
    assert lcmtypes.parse_channel('INSOLE_HEALTH/65535/R') == ('INSOLE_HEALTH', 65535, 2)
    assert lcmtypes.parse_channel('INSOLE_POSE') == ('INSOLE_POSE', 0, 0)
    for bad in ('INSOLE_POSE/7', 'INSOLE_POSE/x/L', 'INSOLE_POSE/7/Q', 'INSOLE_POSE/0/L', 'INSOLE_POSE/70000/L'):
        with pytest.raises(ValueError, match='channel'):
            lcmtypes.parse_channel(bad)
    assert lcmtypes.channel_name('INSOLE_POSE', 7, 2) == 'INSOLE_POSE/7/R'
    assert lcmtypes.channel_name('INSOLE_POSE') == 'INSOLE_POSE'


def rows(path):
    with open(path) as f:
        return [[float(x) for x in r] for r in list(csv.reader(f))[1:]]


@pytest.fixture(scope='module')
def old_recording(tmp_path_factory):
    if not OLD:
        pytest.skip('no baseline build of the previous code (set INSOLE_BASELINE_BIN to one)')
    if not os.access(OLD, os.X_OK):
        pytest.skip('baseline build of the previous code not found at %s (INSOLE_BASELINE_BIN)' % OLD)
    d = tmp_path_factory.mktemp('old')
    rec = str(d / 'old.lcm')
    r = subprocess.run([OLD, 'sim', 'straight', '-o', rec, '--seed', '5'], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return d, rec


def test_a_recording_made_before_the_change_replays_as_one_made_now(old_recording):
    """The old recording is read by this build and navigates exactly as the same walk recorded by
    this build does (the navigator itself has changed since, so the previous code's own trajectory
    is no reference: the height aid and the heading offset are new)."""
    d, rec = old_recording
    new_rec = str(d / 'new.lcm')
    r = subprocess.run([BIN, 'sim', 'straight', '-o', new_rec, '--seed', '5'], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    old_csv, new_csv = str(d / 'old.csv'), str(d / 'new.csv')
    for recording, out in ((rec, old_csv), (new_rec, new_csv)):
        r = subprocess.run([BIN, 'replay', recording, '-o', out], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
    a, b = rows(old_csv), rows(new_csv)
    assert len(a) == len(b) > 30000
    assert max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb)) < 1e-9


def test_what_the_previous_code_publishes_reads_with_the_wearer_unknown(old_recording, t):
    d, rec = old_recording
    if not LOGGER:
        pytest.skip('lcm-logger not installed')
    name = 'insole_id_%s' % uuid.uuid4().hex[:8]
    why = netns_available(name)
    if why:
        pytest.skip('network namespaces not permitted (%s)' % why)
    ns = ['ip', 'netns', 'exec', name]
    log = str(d / 'old_bus.lcmlog')
    try:
        logger = subprocess.Popen(ns + [LOGGER, '--lcm-url=' + URL + '&recv_buf_size=4194304', '-c', 'INSOLE_(POSE|STEP|HEALTH)',
                                        '-f', log], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        time.sleep(0.5)
        r = subprocess.run(ns + [OLD, 'replay', rec, '--lcm', URL, '--pose-hz', '50', '--speed', '8'],
                           capture_output=True, text=True, timeout=120)
        time.sleep(0.5)
        logger.send_signal(2)
        logger.communicate(timeout=20)
        assert r.returncode == 0, r.stderr
    finally:
        subprocess.run(['ip', 'netns', 'del', name], capture_output=True)
    kinds = {'INSOLE_POSE': 'pose_t', 'INSOLE_STEP': 'step_t', 'INSOLE_HEALTH': 'health_t'}
    n = {k: 0 for k in kinds}
    for e in lcm.EventLog(log, 'r'):
        m, version = lcmtypes.decode(kinds[e.channel], e.data, t)
        assert version == 1, e.channel  # the previous code's layout
        assert (m.wearer_id, m.wearer_name, m.foot) == (0, '', 0)
        n[e.channel] += 1
    # 102 s of walk at 50 Hz pose, 1 Hz health, 83 steps: most of it, the multicast is local
    assert n['INSOLE_POSE'] > 4000 and n['INSOLE_HEALTH'] > 80 and n['INSOLE_STEP'] > 70, n
