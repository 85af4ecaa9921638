"""Publish-to-draw latency of tools/monitor under a crew's load: a Python publisher of S pose
streams (S/2 wearers x 2 feet) at 50 Hz, each pose stamped with the wall clock in t_us, plus a
health message per stream per second, over UDP multicast in a private network namespace; the
headless monitor redraws the commander's view every 0.1 s and records, for every message, the
wall time when the first frame that shows it has been drawn (`--stats-json`, `--latency-ref
epoch`). Bound: the 95th percentile <= 200 ms (issue 24) and no message lost.

    python tests/py/test_monitor_latency.py --streams 80 --duration 60   (docs/results.md#monitor)
    python tests/py/test_monitor_latency.py --streams 80 --duration 60 --in-process   (its CPU cost)
    ... --priority fifo   the publisher at SCHED_FIFO 15 and the monitor at 10 (chrt; root), for a
                          computer shared with builds: what the monitor does with its processor,
                          not what the other processes leave it (tests/tools/crew_load.py has the same)

ctest: py_test_monitor_latency runs 8 streams for 10 s as a functional check (no loss, figures
reported); the latency bound is this benchmark's, printed by main()."""
import argparse
import json
import math
import os
import subprocess
import sys
import time
import uuid

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, '..', '..', 'tools', 'py'))

PUBLISHER = r'''
import math, sys, time
import lcm
from insole import pose_t, health_t
url, streams, hz, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
lc = lcm.LCM(url)
msgs = []
for i in range(streams):
    wid, foot = 1 + i // 2, 1 + i % 2
    m = pose_t()
    m.quaternion, m.euler, m.cov_diag = [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e-4] * 15
    m.wearer_id, m.wearer_name, m.foot, m.floor, m.floor_confidence = wid, 'W%02d' % wid, foot, 0, 0.8
    h = health_t()
    h.mode, h.imu_alive, h.wearer_id, h.wearer_name, h.foot, h.battery_pct = 1, -1, wid, 'W%02d' % wid, foot, 90
    msgs.append(('INSOLE_POSE/%d/%s' % (wid, 'LR'[foot - 1]), m, 'INSOLE_HEALTH/%d/%s' % (wid, 'LR'[foot - 1]), h))
start = time.time()
k = 0
sent = 0
while True:
    t = start + k / hz
    if t - start >= duration:
        break
    wait = t - time.time()
    if wait > 0:
        time.sleep(wait)
    for i, (ch, m, hch, h) in enumerate(msgs):
        a = 0.2 * (k / hz) + i
        r = 5.0 + i % 7
        m.position = [r * math.cos(a) + 30 * (i // 16), r * math.sin(a) + 30 * (i % 16 // 2), 0.0]
        m.velocity = [-r * 0.2 * math.sin(a), r * 0.2 * math.cos(a), 0.0]
        m.stance = (k % 55) < 30
        m.step_count = k // 55
        m.t_us = int(time.time() * 1e6)   # the publisher's wall clock: publish time
        lc.publish(ch, m.encode())
        sent += 1
        if k % int(hz) == 0:
            h.t_us = m.t_us
            lc.publish(hch, h.encode())
    k += 1
print('sent %d poses' % sent, flush=True)
'''


PRIORITY = {'none': ([], []), 'nice': (['nice', '-n', '-15'], ['nice', '-n', '-15']),
            'fifo': (['chrt', '-f', '15'], ['chrt', '-f', '10'])}  # (publisher, monitor)


def run_load(streams=80, duration=20.0, hz=50.0, frame_s=0.1, workdir='/tmp', priority='none'):
    """Set up a network namespace, run the monitor and the publisher in it; the monitor's stats."""
    from test_monitor import LCMPY, PY, REPO, netns_available, stop
    url = 'udpm://239.255.76.67:7667?ttl=0'
    name = 'insole_lat_%s' % uuid.uuid4().hex[:8]
    why = netns_available(name)
    if why:
        return None, why
    env = dict(os.environ, INSOLE_LCMTYPES_PY=LCMPY, MPLBACKEND='Agg',
               PYTHONPATH=os.pathsep.join([os.path.join(REPO, 'tools', 'py'), LCMPY]))
    stats = os.path.join(workdir, 'latency_%s.json' % name)
    ns = ['ip', 'netns', 'exec', name]
    mon = pub = None
    try:
        pub_prio, mon_prio = PRIORITY[priority]
        mon = subprocess.Popen(ns + mon_prio + [PY, '-m', 'insole_tools', 'monitor', '--lcm', url, '--duration', str(duration + 3),
                                     '--stats-json', stats, '--latency-ref', 'epoch', '--frame-s', str(frame_s),
                                     '--ready', '--link-timeout', '5'],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = mon.stderr.readline()
        if 'listening' not in line:
            raise AssertionError(line + mon.stderr.read())
        pub = subprocess.run(ns + pub_prio + [PY, '-c', PUBLISHER, url, str(streams), str(hz), str(duration)],
                             capture_output=True, text=True, env=env, timeout=duration + 120)
        if pub.returncode != 0:
            raise AssertionError(pub.stderr)
        out, err = mon.communicate(timeout=duration + 120)
        if mon.returncode != 0:
            raise AssertionError(err)
        with open(stats) as f:
            rep = json.load(f)
        rep['sent'] = int(pub.stdout.split()[1])
        rep['monitor_stdout_tail'] = out.splitlines()[-1:]
        return rep, None
    finally:
        if mon is not None:
            stop(mon)
        subprocess.run(['ip', 'netns', 'del', name], capture_output=True)


def cost_in_process(streams=80, seconds=60.0, hz=50.0, frame_s=0.1):
    """The monitor's CPU cost without the bus: the poses of the load publisher, pre-encoded,
    ingested at their stream time, a tick and a frame of the live view every frame_s."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from insole_tools import lcmtypes, monitor, monitor_draw
    T = lcmtypes.load()
    clock = [0.0]
    mon = monitor.Monitor(None, clock=lambda: clock[0])
    per_frame = int(round(streams * hz * frame_s))
    data = []
    for k in range(int(seconds * hz)):
        for i in range(streams):
            m = T.pose_t()
            m.quaternion, m.euler, m.cov_diag = [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e-4] * 15
            m.wearer_id, m.foot = 1 + i // 2, 1 + i % 2
            m.wearer_name = 'W%02d' % m.wearer_id
            a, r = 0.2 * k / hz + i, 5.0 + i % 7
            m.position = [r * math.cos(a) + 30 * (i // 16), r * math.sin(a) + 30 * (i % 16 // 2), 0.0]
            m.t_us, m.stance, m.step_count = int(k * 1e6 / hz), (k % 55) < 30, k // 55
            data.append((k / hz, 'INSOLE_POSE/%d/%s' % (m.wearer_id, 'LR'[i % 2]), m.encode()))
    fig = plt.figure(figsize=(13, 7.5))
    view = monitor_draw.FastView(fig, mon)
    ingest, frames = 0.0, []
    for j in range(0, len(data), per_frame):
        c = time.process_time()
        for t, ch, d in data[j:j + per_frame]:
            mon.ingest(ch, d, t)
        ingest += time.process_time() - c
        clock[0] = data[j][0]
        c = time.process_time()
        mon.tick(clock[0])
        view.update()
        frames.append(time.process_time() - c)
    frames.sort()
    return {'ingest_us': 1e6 * ingest / len(data), 'frame_p50_ms': 1e3 * frames[len(frames) // 2],
            'frame_p95_ms': 1e3 * frames[int(0.95 * (len(frames) - 1))],
            'cpu_s_per_s': (ingest + sum(frames)) / seconds}


def test_monitor_draws_every_stream_of_a_crew_and_reports_its_latency(tmp_path):
    """Functional, not a timing bound: 8 streams (4 wearers x 2 feet) at 50 Hz for 10 s reach the
    monitor without a loss and the latency figures come out finite and ordered. The 200 ms bound on
    80 streams is a benchmark (main() below, docs/results.md#monitor): a timed ctest would measure
    the machine's load, not the monitor."""
    import pytest
    pytest.importorskip('lcm')
    from test_monitor import LCMPY
    if not os.path.isdir(os.path.join(LCMPY, 'insole')):
        pytest.skip('generated LCM Python types not found in %s' % LCMPY)
    rep, why = run_load(8, 10.0, workdir=str(tmp_path))
    if rep is None:
        pytest.skip('network namespaces not permitted (%s)' % why)
    print(json.dumps({k: v for k, v in rep.items() if k != 'frames_log'}, indent=1))
    assert rep['wearers'] == 4 and rep['tracks'] == 8
    assert rep['pose_messages'] == rep['sent'], 'messages lost: %d of %d' % (rep['sent'] - rep['pose_messages'], rep['sent'])
    for k in ('latency_p50_ms', 'latency_p95_ms', 'latency_max_ms'):
        assert rep[k] is not None and math.isfinite(rep[k]) and rep[k] >= 0.0, (k, rep)
    assert rep['latency_p50_ms'] <= rep['latency_p95_ms'] <= rep['latency_max_ms'], rep


def _pose_bytes(T, wid, foot, k, hz=50.0):
    m = T.pose_t()
    m.quaternion, m.euler, m.cov_diag = [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e-4] * 15
    m.wearer_id, m.foot, m.wearer_name = wid, foot, 'W%02d' % wid
    m.position = [0.1 * k, 0.0, 0.0]
    m.t_us, m.stance, m.step_count = int(k * 1e6 / hz), False, k // 55
    return 'INSOLE_POSE/%d/%s' % (wid, 'LR'[foot - 1]), m.encode()


def test_live_state_counts_the_poses_missed_and_keeps_the_track_bounded():
    """The live view's state (track_hz): a 50 Hz stream with 37 poses left out in 5 gaps is
    counted 37 missed, its clean twin 0; the newest pose is the stream's last while the kept track
    grows at 5 poses a second, not 50; the link rate reads 50 Hz."""
    import pytest
    pytest.importorskip('lcm')
    from insole_tools import lcmtypes, monitor
    T = lcmtypes.load()
    mon = monitor.Monitor(None, track_hz=monitor.LIVE_TRACK_HZ)
    gone = set(range(100, 101)) | set(range(300, 305)) | set(range(500, 510)) | set(range(700, 720)) | {900}
    n = 1500  # 30 s
    for k in range(n):
        t = k / 50.0
        for foot in (1, 2):
            if foot == 1 and k in gone:
                continue
            ch, data = _pose_bytes(T, 1, foot, k)
            mon.ingest(ch, data, t)
    left, right = mon.tracks[(1, 1)], mon.tracks[(1, 2)]
    assert left.missed == len(gone) == 37 and right.missed == 0, (left.missed, right.missed)
    assert mon.poses_missed == 37
    assert abs(right.last[0] - (n - 1) / 50.0) < 1e-9 and abs(right.last[1] - 0.1 * (n - 1)) < 1e-9
    assert abs(len(right.rows) - 30 * monitor.LIVE_TRACK_HZ) <= 2, len(right.rows)
    row = mon.status_rows()[0]
    assert abs(row['pose_hz'] - 50.0) < 0.5, row


def test_missed_count_forgives_a_late_sender_that_catches_up():
    """A sender stamping its send time, 25 ms late once and then on time again (an interval of 45
    ms, then one of 15 ms and one of ~0): nothing was lost, nothing is counted."""
    import pytest
    pytest.importorskip('lcm')
    from insole_tools import lcmtypes, monitor
    T = lcmtypes.load()
    mon = monitor.Monitor(None, track_hz=monitor.LIVE_TRACK_HZ)
    ts = [0.02 * k for k in range(200)]
    ts[100] += 0.045  # late by 45 ms: 2 periods late, then the next two are sent at once
    ts[101] = ts[100] + 0.0001
    ts[102] = ts[101] + 0.0001
    for k, t in enumerate(ts):
        ch, data = _pose_bytes(T, 3, 1, k)
        m = T.pose_t.decode(data)
        m.t_us = int(round(t * 1e6))
        mon.ingest(ch, m.encode(), t)
    assert mon.poses_missed == 0, mon.tracks[(3, 1)].missed


def test_latency_histogram_percentiles():
    """Latency keeps 1 ms bins: the percentiles of 1 000 known latencies to the bin."""
    from insole_tools import monitor
    now = [1000.0]
    lat = monitor.Latency('epoch', wall=lambda: now[0])
    for i in range(1000):  # latencies 0.5, 1.5, ... 999.5 ms
        lat.received('X', int((now[0] - (i + 0.5) * 1e-3) * 1e6))
    lat.drawn(lat.take(), 0.01)
    rep = lat.report()
    assert rep['messages'] == 1000 and rep['frames'] == 1
    assert abs(rep['latency_p50_ms'] - 500.0) <= 1.0, rep
    assert abs(rep['latency_p95_ms'] - 950.0) <= 1.0, rep
    assert abs(rep['latency_max_ms'] - 999.5) <= 0.01, rep


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--streams', type=int, default=80)
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--hz', type=float, default=50.0)
    ap.add_argument('--frame-s', type=float, default=0.1)
    ap.add_argument('--in-process', action='store_true', help='the CPU cost without the bus (no namespace)')
    ap.add_argument('--priority', choices=sorted(PRIORITY), default='none',
                    help='run the publisher and the monitor at raised priority (root; default none)')
    a = ap.parse_args()
    if a.in_process:
        c = cost_in_process(a.streams, a.duration, a.hz, a.frame_s)
        print('%d streams x %.0f Hz, %.0f s in process: %.1f us a message, frame p50 %.1f ms, p95 %.1f ms: '
              '%.2f CPU-s per second' % (a.streams, a.hz, a.duration, c['ingest_us'], c['frame_p50_ms'],
                                         c['frame_p95_ms'], c['cpu_s_per_s']))
        return 0
    rep, why = run_load(a.streams, a.duration, a.hz, a.frame_s, priority=a.priority)
    if rep is None:
        print('cannot run: %s' % why, file=sys.stderr)
        return 2
    print(json.dumps({k: v for k, v in rep.items() if k != 'frames_log'}, indent=1))
    lost = rep['sent'] - rep['pose_messages']
    print('%d streams x %.0f Hz for %.0f s: %d poses sent, %d lost; publish-to-draw latency p50 %s ms, p95 %s ms, '
          'max %s ms; draw p95 %s ms over %d frames' % (a.streams, a.hz, a.duration, rep['sent'], lost,
                                                        rep['latency_p50_ms'], rep['latency_p95_ms'],
                                                        rep['latency_max_ms'], rep['draw_p95_ms'], rep['frames']))
    return 0 if rep['latency_p95_ms'] <= 200.0 and lost == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
