"""The board's identity over the serial link (docs/protocol.md#serial-identity), host only:
`insole_link_tool board` runs the board's own BoardLink and config-sector code on a pty, over a
fake flash sector kept in a file; `insole link set-identity / show-identity` talks to it, and
`insole live --serial --forward-pose` publishes on the board's wearer's channels with its floor.

Environment: INSOLE_BIN, INSOLE_LINK_TOOL, INSOLE_LCMTYPES_PY (default: build/host/...)."""
import os
import subprocess
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
BIN = os.environ.get('INSOLE_BIN') or os.path.join(REPO, 'build', 'host', 'bin', 'insole')
TOOL = os.environ.get('INSOLE_LINK_TOOL') or os.path.join(REPO, 'build', 'host', 'bin', 'insole_link_tool')


class Board:
    def __init__(self, tmp, flash, *extra, seconds=30):
        self.link = str(tmp / ('board%d.tty' % time.monotonic_ns()))
        self.p = subprocess.Popen([TOOL, 'board', '--link', self.link, '--flash', str(flash), '--seconds', str(seconds)]
                                  + list(extra), stderr=subprocess.PIPE, text=True)
        for _ in range(100):
            if os.path.lexists(self.link):
                break
            time.sleep(0.05)

    def __enter__(self):
        return self

    def __exit__(self, *a):
        self.p.terminate()
        self.err = self.p.communicate(timeout=10)[1]
        print(self.err)

    def run(self, *args, timeout=30):
        return subprocess.run([BIN] + list(args) + ['--serial', self.link], capture_output=True, text=True,
                              timeout=timeout)


def test_set_identity_is_kept_across_a_restart(tmp_path):
    flash = tmp_path / 'flash.bin'
    with Board(tmp_path, flash) as b:
        r = b.run('link', 'show-identity')
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == "wearer 0 '' foot U, CAN node 0 (blank config sector, defaults)"
        r = b.run('link', 'set-identity', '--wearer', '7:Baker', '--foot', 'left')
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == "wearer 7 'Baker' foot L, CAN node 1 (flash)"
    assert os.path.getsize(flash) == 4096
    with Board(tmp_path, flash) as b:  # a power cycle: the identity comes from the sector
        r = b.run('link', 'show-identity')
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == "wearer 7 'Baker' foot L, CAN node 1 (flash)"
    assert 'config sector: flash; wearer 7' in b.err


def test_bad_values_are_refused_by_field_name(tmp_path):
    flash = tmp_path / 'flash.bin'
    with Board(tmp_path, flash) as b:
        assert b.run('link', 'set-identity', '--wearer', '7:Baker', '--foot', 'left').returncode == 0
        for args, field in [(['--wearer', '7:Baker', '--foot', '3'], 'foot'),
                            (['--wearer', '7:' + 'x' * 32], 'name'),
                            (['--wearer', '7:a\tb'], 'name'),
                            (['--wearer', '7:Baker', '--can-node', '7'], 'can_node'),
                            (['--wearer', '0:Baker'], 'wearer_id')]:
            r = b.run('link', 'set-identity', '--unchecked', *args)
            assert r.returncode == 1, (args, r.stderr)
            assert "the board refused field '%s'" % field in r.stderr, (args, r.stderr)
            assert "in force: wearer 7 'Baker' foot L" in r.stderr, r.stderr  # unchanged
        # The host's own checks refuse them before the link (exit 2, the option named).
        for args, msg in [(['--wearer', '7:' + 'x' * 32], 'longer than 31 bytes'),
                          (['--wearer', '7', '--foot', 'up'], "--foot 'up'"),
                          (['--wearer', '7', '--can-node', '9'], '--can-node 9')]:
            r = b.run('link', 'set-identity', *args)
            assert r.returncode == 2 and msg in r.stderr, (args, r.stderr)


def test_a_corrupt_or_unwritable_sector_gives_the_unknown_wearer_and_says_so(tmp_path):
    flash = tmp_path / 'flash.bin'
    with Board(tmp_path, flash) as b:
        assert b.run('link', 'set-identity', '--wearer', '9:Ng', '--foot', 'right').returncode == 0
    data = bytearray(flash.read_bytes())
    data[14] ^= 0x01  # one bit of the name: the CRC no longer holds
    flash.write_bytes(bytes(data))
    with Board(tmp_path, flash) as b:
        r = b.run('link', 'show-identity')
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == "wearer 0 '' foot U, CAN node 0 (corrupt config sector, defaults)"
    with Board(tmp_path, tmp_path / 'rom.bin', '--flash-ignore-writes') as b:
        r = b.run('link', 'set-identity', '--wearer', '9:Ng', '--foot', 'right')
        assert r.returncode == 1
        assert "refused field 'flash'" in r.stderr and '(set over the link, not saved' in r.stderr, r.stderr


def read_lcm(path):
    from insole_tools import lcmtypes
    import lcm
    g = lcmtypes.load()
    out = {}
    for ev in lcm.EventLog(path, 'r'):
        if ev.channel.startswith('INSOLE_POSE'):
            out.setdefault(ev.channel, []).append(g.pose_t.decode(ev.data))
    return out


def test_live_forwards_on_the_boards_channels_with_its_floor(tmp_path):
    flash = tmp_path / 'flash.bin'
    with Board(tmp_path, flash) as b:
        assert b.run('link', 'set-identity', '--wearer', '7:Baker', '--foot', 'left').returncode == 0
        out = str(tmp_path / 'live.lcm')
        r = b.run('live', '--forward-pose', '--duration', '3.5', '--lcm', 'file://%s?mode=w' % out)
        assert r.returncode == 0, r.stderr
        assert "the board says wearer 7 'Baker' foot L: publishing on INSOLE_POSE/7/L" in r.stderr, r.stderr
        got = read_lcm(out)
        assert list(got) == ['INSOLE_POSE/7/L'], list(got)  # not one pose on the bare channel
        poses = got['INSOLE_POSE/7/L']
        assert len(poses) >= 100
        assert all(p.wearer_id == 7 and p.wearer_name == 'Baker' and p.foot == 1 for p in poses)
        # The board's floor is (k // 50) % 3 for its k-th pose record, confidence 0.9.
        k0 = round(poses[0].position[0] / 0.01)
        assert [p.floor for p in poses] == [((k0 + i) // 50) % 3 for i in range(len(poses))]
        assert len({p.floor for p in poses}) >= 3
        assert all(abs(p.floor_confidence - 0.9) < 1e-6 for p in poses)
        # --wearer on the host overrides the board's.
        out2 = str(tmp_path / 'live2.lcm')
        r = b.run('live', '--forward-pose', '--duration', '1.5', '--wearer', '12:Ortiz', '--foot', 'right',
                  '--lcm', 'file://%s?mode=w' % out2)
        assert r.returncode == 0, r.stderr
        assert list(read_lcm(out2)) == ['INSOLE_POSE/12/R']
