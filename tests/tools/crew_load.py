#!/usr/bin/env python3
"""Across-machines load test of the crew bus (issue 24), transport side.

Two network namespaces joined by a veth pair stand for the hub (publisher side) and the truck's
laptop (receiver side); multicast with ttl=1 crosses the pair and nothing leaves the machine (the
namespaces have no other interface). On the hub side stock `lcm-logplayer` plays `insole
crew-sim`'s crew log at real time (every wearer's pose at 50 Hz, steps, health at 1 Hz, on the
per-wearer channels); on the truck side stock `lcm-logger` records it. Then every message sent in
the played window is matched to the received ones by channel and t_us, and the loss is counted per
wearer (and per wearer and foot); the target is <= 0.1 % for every wearer.

    tests/tools/crew_load.py --crew DIR [--duration 600] [--out DIR] [--bin build/host/bin/insole]
        --crew DIR     an `insole crew-sim` output folder (crew.lcmlog); made with
                       `insole crew-sim 40 -o DIR --seed 1` when it does not exist
        --duration S   seconds of real time to play (default 600); the log's first S seconds
        --priority P   run lcm-logplayer, lcm-logger and the monitor at raised priority: 'fifo'
                       (SCHED_FIFO with chrt: the logger 20, the player 15, the monitor 10), 'nice'
                       (nice -n -15) or 'none' (default); needs root.
                       Stock lcm-logger (1.3) keeps LCM's default queue of 30 messages per
                       subscription, about 7 ms of a 4 000 message/s crew: a logger that waits longer
                       than that for a processor drops messages in its own process (the kernel's UDP
                       counters show none dropped). On a computer shared with builds that is most of
                       the loss; the priority says the bus is fine when the receiver gets its share.
        --monitor-cpu F  hold the monitor to a fraction F of one processor (a SIGSTOP/SIGCONT duty
                       cycle, as cpulimit does) to show that its latency stays bounded when starved

The monitor (`tools/monitor --stats-json F`, headless, a frame every 0.1 s) runs on the truck side
too: its publish-to-draw latency, frame rate and the messages it missed are printed (`--no-monitor`
leaves it out). Exit 0 when every wearer's loss is <= 0.1 % and the
monitor's p95 latency <= 200 ms, 1 otherwise, 2 when the namespaces cannot be made (root and iproute2 needed).
"""
import argparse
import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import time
import uuid

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, '..', '..'))
sys.path.insert(0, os.path.join(REPO, 'tools', 'py'))
from insole_tools import lcmtypes  # noqa: E402

GROUP = '239.255.76.67'
URL = 'udpm://%s:7667?ttl=1' % GROUP
TARGET_PCT = 0.1
LATENCY_TARGET_MS = 200.0
# --priority: the command prefix per process. With fifo the logger, which needs little processor
# but must never wait 7 ms, is above the player, and both above the monitor (whose frames are long)
PRIORITY = {'none': {}, 'nice': {r: ['nice', '-n', '-15'] for r in ('logger', 'player', 'monitor')},
            'fifo': {'logger': ['chrt', '-f', '20'], 'player': ['chrt', '-f', '15'], 'monitor': ['chrt', '-f', '10']}}


def sh(*cmd, check=True):
    r = subprocess.run(list(cmd), capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError('%s: %s' % (' '.join(cmd), r.stderr.strip() or 'exit %d' % r.returncode))
    return r


class Namespaces:
    """hub <-veth-> truck, each with lo and its end of the pair, multicast routed on the pair."""

    def __init__(self):
        tag = uuid.uuid4().hex[:6]
        self.hub, self.truck = 'insole_hub_' + tag, 'insole_truck_' + tag
        self.veth_h, self.veth_t = 'vh' + tag, 'vt' + tag

    def __enter__(self):
        try:
            sh('ip', 'netns', 'add', self.hub)
            sh('ip', 'netns', 'add', self.truck)
            sh('ip', 'link', 'add', self.veth_h, 'netns', self.hub, 'type', 'veth', 'peer', 'name', self.veth_t,
               'netns', self.truck)
            for ns, dev, addr in ((self.hub, self.veth_h, '10.199.76.1/30'), (self.truck, self.veth_t, '10.199.76.2/30')):
                x = ['ip', 'netns', 'exec', ns]
                sh(*x, 'ip', 'link', 'set', 'lo', 'up')
                sh(*x, 'ip', 'addr', 'add', addr, 'dev', dev)
                sh(*x, 'ip', 'link', 'set', dev, 'up', 'multicast', 'on')
                sh(*x, 'ip', 'route', 'add', '224.0.0.0/4', 'dev', dev)
        except Exception:
            self.__exit__(None, None, None)
            raise
        return self

    def exec(self, ns):
        return ['ip', 'netns', 'exec', ns]

    def __exit__(self, *exc):
        for ns in (self.hub, self.truck):
            sh('ip', 'netns', 'del', ns, check=False)  # deletes the veth pair with it


def events_by_channel(path, end_us=None):
    """{channel: [t_us of each pose/step/health message]} of a log (the message's own t_us: the
    first member of pose_t, step_t and health_t, big-endian after the 8-byte fingerprint; read
    directly, since decoding millions of messages in Python takes minutes)."""
    import lcm
    bases = ('INSOLE_POSE', 'INSOLE_STEP', 'INSOLE_HEALTH')
    out, t0 = {}, None
    for ev in lcm.EventLog(path, 'r'):
        if t0 is None:
            t0 = ev.timestamp
        if end_us is not None and ev.timestamp - t0 > end_us:
            break
        base = ev.channel.split('/', 1)[0]
        if base not in bases or len(ev.data) < 16:
            continue
        out.setdefault(ev.channel, []).append(struct.unpack('>q', ev.data[8:16])[0])
    return out


def read_int(path, default):
    try:
        with open(path) as f:
            return int(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return default


class Throttle:
    """Hold a process (its session) to a fraction of one processor, as cpulimit does: SIGSTOP for
    (1 - F) and SIGCONT for F of every 100 ms, from a thread of this script."""

    PERIOD_S = 0.1

    def __init__(self, pid, fraction):
        import threading
        self.pgid, self.fraction, self.done = os.getpgid(pid), fraction, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.done.is_set():
            os.killpg(self.pgid, signal.SIGCONT)
            time.sleep(self.PERIOD_S * self.fraction)
            if self.done.is_set():
                break
            os.killpg(self.pgid, signal.SIGSTOP)
            time.sleep(self.PERIOD_S * (1.0 - self.fraction))
        try:
            os.killpg(self.pgid, signal.SIGCONT)
        except ProcessLookupError:
            pass

    def stop(self):
        self.done.set()
        self.thread.join()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--crew', required=True, help='insole crew-sim output folder')
    ap.add_argument('--duration', type=float, default=600.0)
    ap.add_argument('--out', help='folder for the received log and the figures (default: --crew)')
    ap.add_argument('--bin', default=os.path.join(REPO, 'build', 'host', 'bin', 'insole'))
    ap.add_argument('--wearers', type=int, default=40, help='crew size when the crew must be made (default 40)')
    ap.add_argument('--priority', choices=sorted(PRIORITY), default='none',
                    help='run the player, the logger and the monitor at raised priority (default none)')
    ap.add_argument('--no-monitor', action='store_true', help='leave the monitor out (transport only)')
    ap.add_argument('--monitor-cpu', type=float, metavar='F',
                    help='hold the monitor to this fraction of a processor (0 < F < 1)')
    a = ap.parse_args(argv)
    if a.monitor_cpu is not None and not 0.0 < a.monitor_cpu < 1.0:
        ap.error('--monitor-cpu must be in (0, 1)')
    if os.geteuid() != 0 or not shutil.which('ip'):
        print('crew_load: network namespaces need root and iproute2', file=sys.stderr)
        return 2
    for tool in ('lcm-logplayer', 'lcm-logger'):
        if not shutil.which(tool):
            print('crew_load: %s not installed' % tool, file=sys.stderr)
            return 2
    crew_log = os.path.join(a.crew, 'crew.lcmlog')
    if not os.path.isfile(crew_log):
        print('crew_load: making the crew: insole crew-sim %d -o %s --seed 1' % (a.wearers, a.crew), file=sys.stderr)
        r = subprocess.run([a.bin, 'crew-sim', str(a.wearers), '-o', a.crew, '--seed', '1'])
        if r.returncode != 0:
            return 1
    out = a.out or a.crew
    os.makedirs(out, exist_ok=True)
    got_log = os.path.join(out, 'received.lcmlog')
    if os.path.exists(got_log):
        os.remove(got_log)

    try:
        ns = Namespaces().__enter__()
    except RuntimeError as e:
        print('crew_load: cannot make the namespaces: %s' % e, file=sys.stderr)
        return 2
    monitor_stats = None
    udp = {}
    prio = PRIORITY[a.priority]
    # the receive buffer the sockets ask for: the kernel's cap (net.core.rmem_max, which a network
    # namespace can read but not raise), so that a receiver that waits for a processor loses nothing
    # in the kernel for as long as possible (about a second of the crew at 4 MB)
    rcvbuf = read_int('/proc/sys/net/core/rmem_max', 8388608)
    rx_url = URL + '&recv_buf_size=%d' % rcvbuf
    throttle = None
    try:
        logger = subprocess.Popen(ns.exec(ns.truck) + prio.get('logger', []) + ['lcm-logger', '-q', '--lcm-url=' + rx_url,
                                                              '-c', 'INSOLE_(POSE|STEP|HEALTH)/.*', '-f', got_log],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        mon = None
        if not a.no_monitor:
            monitor_stats = os.path.join(out, 'monitor_stats.json')
            if os.path.exists(monitor_stats):
                os.remove(monitor_stats)
            mon = subprocess.Popen(ns.exec(ns.truck) + prio.get('monitor', []) + [
                os.path.join(REPO, 'tools', 'monitor'), '--lcm', rx_url, '--stats-json', monitor_stats,
                '--latency-ref', 'first', '--duration', str(a.duration + 3), '--ready'],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
            line = mon.stderr.readline()
            if 'listening' not in line:
                raise RuntimeError('the monitor did not start: ' + line + mon.stderr.read())
            if a.monitor_cpu:
                throttle = Throttle(mon.pid, a.monitor_cpu)
        time.sleep(1.0)
        t0 = time.time()
        player = subprocess.Popen(ns.exec(ns.hub) + prio.get('player', []) + ['lcm-logplayer', '--lcm-url=' + URL, '--speed=1', crew_log],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            player.wait(timeout=a.duration)
        except subprocess.TimeoutExpired:
            player.send_signal(signal.SIGINT)
            try:
                player.wait(timeout=10)
            except subprocess.TimeoutExpired:  # a player busy in a long send ignores SIGINT
                player.kill()
                player.wait(timeout=10)
        played_s = time.time() - t0
        time.sleep(1.0)
        logger.send_signal(signal.SIGINT)
        try:
            logger.wait(timeout=30)
        except subprocess.TimeoutExpired:
            logger.kill()
            logger.wait(timeout=10)
        if throttle is not None:
            throttle.stop()
        if mon is not None:
            mon_out, mon_err = mon.communicate(timeout=120)
            if mon.returncode != 0:
                print('crew_load: the monitor failed (exit %d): %s' % (mon.returncode, mon_err[-2000:]), file=sys.stderr)
        udp = {}  # the receiving side's kernel UDP counters: drops at a full socket buffer
        for ns_name, side in ((ns.truck, 'truck'), (ns.hub, 'hub')):
            lines = [l.split() for l in sh(*ns.exec(ns_name), 'cat', '/proc/net/snmp').stdout.splitlines()
                     if l.startswith('Udp:')]
            if len(lines) >= 2:
                udp[side] = dict(zip(lines[0][1:], map(int, lines[1][1:])))
    finally:
        ns.__exit__(None, None, None)

    got = events_by_channel(got_log)
    # What was sent: the crew log's events within the time played
    last_rx_us = 0
    import lcm
    t_first = None
    for ev in lcm.EventLog(got_log, 'r'):
        t_first = ev.timestamp if t_first is None else t_first
        last_rx_us = ev.timestamp - t_first
    # (less 1 s: the player, stopped by a signal, may not have sent its last events)
    sent = events_by_channel(crew_log, end_us=(min(played_s, a.duration) - 1.0) * 1e6)
    per_wearer, per_foot = {}, {}
    total_sent = total_lost = 0
    for ch, ts in sent.items():
        rx = set(got.get(ch, []))
        lost = sum(1 for t in ts if t not in rx)
        _, wid, foot = lcmtypes.parse_channel(ch)
        w = per_wearer.setdefault(wid, [0, 0])
        f = per_foot.setdefault((wid, foot), [0, 0])
        for acc in (w, f):
            acc[0] += len(ts)
            acc[1] += lost
        total_sent += len(ts)
        total_lost += lost
    worst = max(((100.0 * l / s if s else 0.0), wid) for wid, (s, l) in per_wearer.items())
    rate = total_sent / played_s if played_s > 0 else 0.0
    fig = {'played_s': round(played_s, 1), 'wearers': len(per_wearer), 'tracks': len(per_foot),
           'messages_sent': total_sent, 'messages_lost': total_lost,
           'loss_pct_total': round(100.0 * total_lost / max(total_sent, 1), 4),
           'loss_pct_worst_wearer': round(worst[0], 4), 'worst_wearer': worst[1],
           'messages_per_s': round(rate, 1), 'target_pct': TARGET_PCT,
           'per_wearer': {str(k): {'sent': v[0], 'lost': v[1]} for k, v in sorted(per_wearer.items())},
           'received_span_s': round(last_rx_us * 1e-6, 1),
           'udp_truck': udp.get('truck', {}), 'udp_hub': udp.get('hub', {}),
           'priority': a.priority, 'recv_buf_size': rcvbuf, 'monitor_cpu': a.monitor_cpu}
    if monitor_stats and os.path.isfile(monitor_stats):
        with open(monitor_stats) as f:
            fig['monitor'] = json.load(f)
    with open(os.path.join(out, 'load_figures.json'), 'w') as f:
        json.dump(fig, f, indent=2)
    print('crew_load: %d wearers, %d tracks, %.1f s played at real time, %d messages sent (%.0f/s), %d lost '
          '(%.4f %%); worst wearer %d: %.4f %% (target <= %.1f %%)'
          % (fig['wearers'], fig['tracks'], played_s, total_sent, rate, total_lost, fig['loss_pct_total'],
             worst[1], worst[0], TARGET_PCT))
    for side in ('truck', 'hub'):
        u = udp.get(side, {})
        print('crew_load: %s side UDP: %s datagrams out, %s in, %s in errors, %s receive-buffer errors, '
              '%s send-buffer errors' % (side, u.get('OutDatagrams'), u.get('InDatagrams'), u.get('InErrors'),
                                         u.get('RcvbufErrors'), u.get('SndbufErrors')))
    for wid, (s, l) in sorted(per_wearer.items()):
        print('  wearer %3d: %7d sent, %5d lost (%.4f %%)' % (wid, s, l, 100.0 * l / s if s else 0.0))
    ok = worst[0] <= TARGET_PCT and total_sent > 0
    if 'monitor' in fig:
        m = fig['monitor']
        print('crew_load: monitor stats: %s' % json.dumps({k: v for k, v in m.items() if k != 'frames_log'}))
        print('crew_load: monitor: publish-to-draw latency p50 %s ms, p95 %s ms (target <= %.0f ms), max %s ms over '
              '%s messages; %s frames (%s a second), draw p95 %s ms; missed %s poses (%s shed), socket drops %s'
              % (m.get('latency_p50_ms'), m.get('latency_p95_ms'), LATENCY_TARGET_MS, m.get('latency_max_ms'),
                 m.get('messages'), m.get('frames'), m.get('frames_per_s'), m.get('draw_p95_ms'),
                 m.get('poses_missed'), m.get('poses_shed'), m.get('socket_drops')))
        ok = ok and m.get('latency_p95_ms') is not None and m['latency_p95_ms'] <= LATENCY_TARGET_MS
    elif not a.no_monitor:
        print('crew_load: the monitor wrote no figures', file=sys.stderr)
        ok = False
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
