"""Checks the QEMU replay image's CAN output (a candump log written through semihosting) against
the host reference run: byte-identical logs, every frame decodes with cantools against
insole.dbc, the schedule (pose 50 Hz in 3 frames, health + board health + heartbeat 1 Hz, a step
frame per step), and the decoded pose against the host's pose records within half a resolution.

  check_can.py --dbc insole.dbc --host host.candump --qemu qemu.candump --poses pose_host.bin
Exit 0 when all checks pass, 1 otherwise (each failure is printed)."""
import argparse
import math
import struct
import sys

import cantools


def read_log(path):
    frames = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            parts = line.split()
            if len(parts) != 3 or not parts[0].startswith('(') or '#' not in parts[2]:
                raise SystemExit('%s:%d: not a candump line: %r' % (path, n, line))
            t_us = round(float(parts[0][1:-1]) * 1e6)
            ident, data = parts[2].split('#')
            frames.append((n, t_us, int(ident, 16), bytes.fromhex(data)))
    return frames


def read_poses(path):
    with open(path, 'rb') as f:
        raw = f.read()
    magic, _ver, size, count = struct.unpack_from('<8sIII', raw, 0)
    assert magic == b'INSPOS01' and size == 48, path
    poses = {}
    for k in range(count):
        rec = struct.unpack_from('<q9fI', raw, 32 + 48 * k)
        poses[rec[0]] = rec
    return poses


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--dbc', required=True)
    ap.add_argument('--host', required=True)
    ap.add_argument('--qemu', required=True)
    ap.add_argument('--poses', required=True)
    a = ap.parse_args()
    errors = []
    db = cantools.database.load_file(a.dbc, strict=True)
    host, qemu = read_log(a.host), read_log(a.qemu)
    with open(a.host, 'rb') as f1, open(a.qemu, 'rb') as f2:
        identical = f1.read() == f2.read()
    if not identical:
        first = next((q for h, q in zip(host, qemu) if h != q), None)
        errors.append('QEMU and host candump logs differ (%d vs %d frames, first differing QEMU line %s)'
                      % (len(qemu), len(host), first[0] if first else 'past the end'))
    counts = {}
    decoded = []
    for n, t, ident, data in qemu:
        try:
            msg = db.get_message_by_frame_id(ident)
            decoded.append((n, t, msg.name, msg.decode(data, decode_choices=False)))
        except Exception as e:  # noqa: BLE001 - report any decode failure with its line
            errors.append('%s:%d: does not decode: %s' % (a.qemu, n, e))
            continue
        counts[msg.name] = counts.get(msg.name, 0) + 1
    duration_s = (qemu[-1][1] - qemu[0][1]) / 1e6 if qemu else 0.0
    epochs = counts.get('INSOLE_POSE_POS', 0)
    if not (counts.get('INSOLE_POSE_ATT') == epochs == counts.get('INSOLE_POSE_VEL')):
        errors.append('pose frames not in threes: %s' % counts)
    if abs(epochs - duration_s * 50) > 2:
        errors.append('%d pose epochs over %.1f s, expected 50 Hz' % (epochs, duration_s))
    for name in ('INSOLE_HEALTH', 'INSOLE_BOARD_HEALTH', 'INSOLE_HEARTBEAT'):
        if abs(counts.get(name, 0) - duration_s) > 2:
            errors.append('%d %s over %.1f s, expected 1 Hz' % (counts.get(name, 0), name, duration_s))
    poses = read_poses(a.poses)
    worst = 0.0
    for n, t, name, v in decoded:
        if name == 'INSOLE_POSE_POS':
            p = poses.get(t)
            if p is None:
                errors.append('%s:%d: pose at t=%d us has no host pose record' % (a.qemu, n, t))
                continue
            for key, ref in zip(('pos_n', 'pos_e', 'pos_d'), p[1:4]):
                worst = max(worst, abs(v[key] - ref))
        if name == 'INSOLE_BOARD_HEALTH' and (v['overruns'] or v['nav_dropped'] or v['can_tx_dropped']):
            errors.append('%s:%d: board health reports %s' % (a.qemu, n, v))
    if worst > 0.005 + 1e-9:
        errors.append('decoded pose differs from the host pose records by %.4f m (> half of 0.01 m)' % worst)
    steps = counts.get('INSOLE_STEP', 0)
    last_hb = [v for _, _, name, v in decoded if name == 'INSOLE_HEARTBEAT'][-1:]
    print('check_can: %d frames (%s), %s with the host log, %d steps, pose vs host records max %.4f m'
          % (len(qemu), ', '.join('%s %d' % (k[7:].lower(), c) for k, c in sorted(counts.items())),
             'byte-identical' if identical else 'DIFFERENT', steps, worst))
    if last_hb and steps and last_hb[0]['step_count'] > steps:
        errors.append('heartbeat step_count %d > %d step frames' % (last_hb[0]['step_count'], steps))
    for e in errors:
        print('check_can: FAIL ' + e)
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
