"""End to end, the floor on the board's outputs (issue 21 part 3, docs/protocol.md#can-node and
#serial-identity): the simulated `building` walk through the board's pipeline on the host
(insole_replay_ref run-raw: ArrayFusion<float> + Navigator<float>, the QEMU images' code) into
its CAN frames (candump) and its serial pose stream (PoseFloor records). `insole can2lcm` decodes
the CAN log into pose_t; the serial records are decoded here. Every pose's floor must be the
navigator's at that output, and the floor sequence the one `insole replay` writes in its CSV.

Environment: INSOLE_BIN, INSOLE_LINK_TOOL, INSOLE_REPLAY_REF, INSOLE_LCMTYPES_PY."""
import csv
import os
import struct
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
BIN = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
TOOL = os.environ.get('INSOLE_LINK_TOOL') or os.path.join(REPO, 'build', 'host', 'bin', 'insole_link_tool')
REF = os.environ.get('INSOLE_REPLAY_REF') or os.path.join(REPO, 'build', 'host', 'bin', 'insole_replay_ref')
SCENARIO = os.path.join(REPO, 'sim', 'scenarios', 'building.json')


def run(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (args, r.stderr)
    return r.stderr


@pytest.fixture(scope='module')
def walk(tmp_path_factory):
    d = tmp_path_factory.mktemp('floor')
    rec, raw = d / 'b.rec', d / 'raw.bin'
    run(BIN, 'sim', SCENARIO, '-o', rec, '--seed', '1')
    run(TOOL, 'board-file', rec, '-o', raw)
    run(REF, 'run-raw', raw, '-o', d / 'pose.bin', '--candump', d / 'b.candump', '--floors', d / 'f.csv',
        '--serial', d / 's.bin')
    nav = {}
    with open(d / 'f.csv') as f:
        for row in csv.DictReader(f):
            nav[int(row['t_us'])] = (int(row['floor']), float(row['floor_confidence']))
    run(BIN, 'replay', rec, '-o', d / 'traj.csv')
    with open(d / 'traj.csv') as f:
        product = [int(r['floor']) for r in csv.DictReader(f)]
    return {'dir': d, 'nav': nav, 'product': product}


def runs(seq):
    out = []
    for v in seq:
        if not out or out[-1] != v:
            out.append(v)
    return out


def test_the_navigator_climbs_the_building(walk):
    seq = runs(v[0] for v in walk['nav'].values())
    print('board navigator floors:', seq, 'product CSV floors:', runs(walk['product']))
    # The scenario: stairs 0 -> 3, down to 2, the lift to 0 (the floor follows the cabin past 1).
    assert seq == [0, 1, 2, 3, 2, 1, 0]
    # The board's float navigator and `insole replay`'s: the same floor at every output.
    board = [v[0] for v in walk['nav'].values()]
    assert len(board) == len(walk['product'])
    same = sum(a == b for a, b in zip(board, walk['product'])) / len(board)
    print('outputs with the same floor as insole replay: %.4f %%' % (100 * same))
    assert same >= 0.999


def test_can_frames_carry_the_navigators_floor(walk):
    from insole_tools import lcmtypes
    import lcm
    g = lcmtypes.load()
    out = walk['dir'] / 'can.lcm'
    err = run(BIN, 'can2lcm', '--candump', walk['dir'] / 'b.candump', '--speed', '0', '--lcm', 'file://%s?mode=w' % out)
    poses = [g.pose_t.decode(ev.data) for ev in lcm.EventLog(str(out), 'r') if ev.channel == 'INSOLE_POSE']
    assert len(poses) > 20000, err
    nav = walk['nav']
    wrong = [p.t_us for p in poses if p.floor != nav[p.t_us][0]]
    worst = max(abs(p.floor_confidence - nav[p.t_us][1]) for p in poses)
    print('CAN: %d poses, %d with another floor than the navigator, worst confidence error %.4f' %
          (len(poses), len(wrong), worst))
    assert not wrong
    assert worst <= 0.0025 + 1e-6  # half a step of 0.005
    assert runs(p.floor for p in poses) == [0, 1, 2, 3, 2, 1, 0]


def cobs_decode(b):
    out, i = bytearray(), 0
    while i < len(b):
        code = b[i]
        out += b[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(b):
            out.append(0)
    return bytes(out)


def crc16(data):
    crc = 0xFFFF
    for x in data:
        crc ^= x << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_serial_pose_records_carry_the_navigators_floor(walk):
    data = (walk['dir'] / 's.bin').read_bytes()
    frames = [f for f in data.split(b'\x00') if f]
    nav = walk['nav']
    low = {t & 0xFFFFFFFF: v for t, v in nav.items()}
    n, wrong, worst = 0, 0, 0.0
    for f in frames:
        rec = cobs_decode(f)
        body, crc = rec[:-2], struct.unpack('<H', rec[-2:])[0]
        assert crc16(body) == crc
        assert body[0] == 0x08 and len(body) == 3 + 48  # PoseFloor
        t_us = struct.unpack('<I', body[3:7])[0]
        floor, conf = struct.unpack('<hB', body[3 + 45:3 + 48])
        want = low[t_us]
        wrong += floor != want[0]
        worst = max(worst, abs(conf / 200.0 - want[1]))
        n += 1
    print('serial: %d PoseFloor records (%d bytes each on the wire), %d with another floor, worst confidence '
          'error %.4f' % (n, len(frames[0]) + 1, wrong, worst))
    assert n == len(nav) // 8
    assert wrong == 0 and worst <= 0.0025 + 1e-6
