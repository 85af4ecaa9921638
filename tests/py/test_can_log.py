"""A candump log written by our C++ (insole_can_testlog) read by real clients: cantools decodes
every frame against insole.dbc to the source values within the resolution, python-can reads it,
can-utils log2asc converts it."""
import json
import math
import os
import shutil
import subprocess

import pytest

cantools = pytest.importorskip('cantools')
can = pytest.importorskip('can')

HERE = os.path.dirname(__file__)
DBC = os.environ.get('INSOLE_DBC') or os.path.join(HERE, '..', '..', 'firmware', 'protocol', 'insole.dbc')
TOOL = os.environ.get('INSOLE_CAN_TESTLOG')
ANGLES = {'roll', 'pitch', 'yaw', 'step_dpsi'}
MODULAR = {'step_index': 256, 'step_count': 65536}


@pytest.fixture(scope='module')
def log(tmp_path_factory):
    if not TOOL:
        pytest.skip('INSOLE_CAN_TESTLOG not set (run through ctest)')
    d = tmp_path_factory.mktemp('canlog')
    path, exp = str(d / 'walk.log'), str(d / 'walk.jsonl')
    subprocess.run([TOOL, path, exp], check=True)
    with open(exp) as f:
        expected = [json.loads(l) for l in f]
    return path, expected


@pytest.fixture(scope='module')
def db():
    return cantools.database.load_file(DBC)


def parse_line(line):
    ts, iface, frame = line.split()
    cid, data = frame.split('#')
    return float(ts[1:-1]), iface, int(cid, 16), bytes.fromhex(data)


def expected_value(m, s, src):
    v = src.get(s.name)
    if v is None:
        return 0.0
    if s.name in ANGLES:
        v = (v + 180.0) % 360.0 - 180.0
    if s.name in MODULAR:
        v = v % MODULAR[s.name]
    return min(max(v, s.minimum), s.maximum)


def beyond(s, v):
    # rounds to a raw value outside the signal's range (half an LSB past min/max)
    return v is not None and not (s.minimum - s.scale / 2 < v < s.maximum + s.scale / 2)


def test_cantools_decodes_every_frame_to_the_source_values(log, db):
    path, expected = log
    with open(path) as f:
        lines = f.read().splitlines()
    assert len(lines) == len(expected) > 4000
    per_msg, foreign, worst = {}, 0, {}
    for line, exp in zip(lines, expected):
        _, iface, cid, data = parse_line(line)
        assert iface == 'can0' and cid == exp['id']
        src = exp['src']
        if src.get('foreign'):
            with pytest.raises(KeyError):
                db.get_message_by_frame_id(cid)
            foreign += 1
            continue
        m = db.get_message_by_frame_id(cid)
        assert len(data) == m.length, line
        got = m.decode(data, decode_choices=False, scaling=True)
        per_msg[m.name] = per_msg.get(m.name, 0) + 1
        if m.name == 'INSOLE_POSE_ATT':
            # Derived flags, computed here from the source and the DBC ranges, not by our encoder.
            pos = next(e['src'] for e in reversed(expected[:exp['line'] - 1]) if e['id'] == 0x180)
            vel = expected[exp['line']]['src']
            pm = db.get_message_by_name('INSOLE_POSE_POS')
            vm = db.get_message_by_name('INSOLE_POSE_VEL')
            finite = all(pos[k] is not None for k in ('pos_n', 'pos_e', 'pos_d')) and \
                all(vel[k] is not None for k in ('vel_n', 'vel_e', 'vel_d'))
            src = dict(src)
            src['valid'] = int(src['valid'] and finite)
            src['pos_saturated'] = int(any(beyond(s, pos[s.name]) for s in pm.signals))
            src['vel_saturated'] = int(any(beyond(s, vel[s.name]) for s in vm.signals if s.name.startswith('vel_')))
        if m.name == 'INSOLE_POSE_VEL':
            var = src['pos_var_h']
            src = dict(src)
            src['pos_sigma_h'] = math.sqrt(var) if var is not None and var >= 0 else 1e9
        for s in m.signals:
            if s.name not in src and s.name not in ('pos_saturated', 'vel_saturated'):
                continue
            want = expected_value(m, s, src)
            err = abs(got[s.name] - want)
            tol = s.scale / 2 + 1e-9 * max(1.0, abs(want))
            # a wrapped angle may land on the other side of the +-180 seam
            if s.name in ANGLES:
                err = min(err, abs(abs(got[s.name] - want) - 360.0))
            assert err <= tol, 'line %d %s.%s: got %r want %r' % (exp['line'], m.name, s.name, got[s.name], want)
            worst[s.name] = max(worst.get(s.name, 0.0), err / s.scale)
    print('frames per message:', per_msg, 'foreign:', foreign)
    print('worst error / LSB:', {k: round(v, 3) for k, v in sorted(worst.items())})
    assert foreign == 1
    assert per_msg['INSOLE_POSE_POS'] == per_msg['INSOLE_POSE_ATT'] == per_msg['INSOLE_POSE_VEL'] > 1500
    assert per_msg['INSOLE_STEP'] >= 25 and per_msg['INSOLE_HEARTBEAT'] >= 30 and per_msg['INSOLE_CMD'] == 1
    # INSOLE_FLOOR: one a second plus one per change (-1 .. 3 over 30 s); INSOLE_IDENTITY one a second.
    assert per_msg['INSOLE_HEARTBEAT'] <= per_msg['INSOLE_FLOOR'] <= per_msg['INSOLE_HEARTBEAT'] + 8
    assert per_msg['INSOLE_IDENTITY'] == per_msg['INSOLE_HEARTBEAT']


def test_python_can_reads_the_log(log):
    path, expected = log
    msgs = list(can.CanutilsLogReader(path))
    assert len(msgs) == len(expected)
    with open(path) as f:
        lines = f.read().splitlines()
    for msg, line, exp in zip(msgs, lines, expected):
        ts, iface, cid, data = parse_line(line)
        assert msg.arbitration_id == cid == exp['id']
        assert not msg.is_extended_id
        assert bytes(msg.data) == data
        assert msg.dlc == len(data)
        assert msg.channel == iface
        assert msg.timestamp == pytest.approx(ts, abs=1e-6)
    # the generic reader picks the same reader from the extension
    assert sum(1 for _ in can.LogReader(path)) == len(msgs)


def test_log2asc_converts_the_log(log, tmp_path):
    exe = shutil.which('log2asc')
    if exe is None:
        pytest.skip('log2asc not installed (Debian package can-utils): not checked')
    path, expected = log
    out = tmp_path / 'walk.asc'
    r = subprocess.run([exe, '-I', path, '-O', str(out), 'can0'], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = [l for l in out.read_text().splitlines() if ' Rx ' in l]
    assert len(rows) == len(expected)
    first = rows[0].split()
    assert first[2] == '180' and first[5] == '8'


# ---- node ids and the host bridge (docs/protocol.md#can-node) ------------------------------------
BIN = os.environ.get('INSOLE_BIN')


def node_log(path, expected, nodes, out):
    """The single-board log as sent by several boards at once: node n's ids carry n + 1 in bits
    8..10 and its INSOLE_IDENTITY frames say (wearer, foot, n), encoded here with cantools."""
    db = cantools.database.load_file(DBC)
    ident = db.get_message_by_name('INSOLE_IDENTITY')
    with open(path) as f:
        lines = f.read().splitlines()
    rows = []
    for line, exp in zip(lines, expected):
        ts, iface, cid, data = parse_line(line)
        if exp['src'].get('foreign') or cid == 0x100:
            continue
        for node, (wearer, foot) in nodes.items():
            nid = (cid & 0xFF) | ((node + 1) << 8)
            d = data
            if cid == ident.frame_id:
                d = ident.encode({'wearer_id': wearer, 'foot': foot, 'config_source': 1, 'node': node})
            rows.append('(%.6f) %s %03X#%s' % (ts, iface, nid, d.hex().upper()))
    with open(out, 'w') as f:
        f.write('\n'.join(rows) + '\n')


def bridge(log_path, tmp_path, *extra):
    if not BIN:
        pytest.skip('INSOLE_BIN not set (run through ctest)')
    from insole_tools import lcmtypes
    import lcm
    g = lcmtypes.load()
    out = str(tmp_path / 'bridged.lcm')
    r = subprocess.run([BIN, 'can2lcm', '--candump', log_path, '--speed', '0', '--lcm', 'file://%s?mode=w' % out]
                       + list(extra), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    print(r.stderr.strip())
    chans = {}
    for ev in lcm.EventLog(out, 'r'):
        base = ev.channel.split('/')[0]
        t = {'INSOLE_POSE': g.pose_t, 'INSOLE_STEP': g.step_t, 'INSOLE_HEALTH': g.health_t}[base]
        chans.setdefault(ev.channel, []).append(t.decode(ev.data))
    return chans, r.stderr


def source_floors(expected):
    """The floor of every pose epoch, from the source values: a FLOOR frame (sent on a change and
    once a second) follows the POSE_VEL of its epoch; an epoch without one keeps the last floor."""
    floors, cur = [], None
    for e in expected:
        if e['id'] == 0x183:
            cur = floors[-1] = e['src']['floor']
        elif e['id'] == 0x182:
            floors.append(cur)
    return floors


def test_two_nodes_in_one_log_go_to_two_wearers_channels(log, tmp_path):
    path, expected = log
    two = str(tmp_path / 'two.log')
    node_log(path, expected, {1: (7, 1), 2: (9, 2)}, two)
    chans, err = bridge(two, tmp_path)
    poses = sum(1 for e in expected if e['id'] == 0x182)
    assert sorted(c for c in chans if c.startswith('INSOLE_POSE')) == ['INSOLE_POSE/7/L', 'INSOLE_POSE/9/R']
    for ch, wid, foot in (('INSOLE_POSE/7/L', 7, 1), ('INSOLE_POSE/9/R', 9, 2)):
        got = chans[ch]
        assert len(got) == poses, ch  # none lost while the bridge waited for the identity frame
        assert all(m.wearer_id == wid and m.foot == foot for m in got), ch
        # the floor of every pose is the board's, 0 / 0 only before the first FLOOR frame
        assert [m.floor for m in got] == source_floors(expected), ch
        assert {round(m.floor_confidence, 3) for m in got} == {0.6, 0.7, 0.8}
    assert len(chans['INSOLE_STEP/7/L']) == len(chans['INSOLE_STEP/9/R']) >= 25
    assert 'node 1 is wearer 7 foot L' in err and 'node 2 is wearer 9 foot R' in err


def test_host_flags_override_the_boards_identity(log, tmp_path):
    path, expected = log
    one = str(tmp_path / 'one.log')
    node_log(path, expected, {1: (7, 1)}, one)
    chans, _ = bridge(one, tmp_path, '--wearer', '12:Ortiz', '--foot', 'right')
    assert [c for c in chans if c.startswith('INSOLE_POSE')] == ['INSOLE_POSE/12/R']
    assert chans['INSOLE_POSE/12/R'][0].wearer_name == 'Ortiz'


def test_a_log_from_before_node_ids_reads_as_before(log, tmp_path):
    """A protocol-1 log: node 0's ids, no FLOOR or IDENTITY frames. Bare channels, floor 0 / 0."""
    path, expected = log
    old = str(tmp_path / 'old.log')
    with open(path) as f:
        lines = [l for l in f.read().splitlines() if parse_line(l)[2] not in (0x183, 0x1F1)]
    with open(old, 'w') as f:
        f.write('\n'.join(lines) + '\n')
    chans, _ = bridge(old, tmp_path)
    poses = sum(1 for e in expected if e['id'] == 0x182)
    assert sorted(chans) == ['INSOLE_HEALTH', 'INSOLE_POSE', 'INSOLE_STEP']
    assert len(chans['INSOLE_POSE']) == poses
    assert all(m.wearer_id == 0 and m.floor == 0 and m.floor_confidence == 0 for m in chans['INSOLE_POSE'])
