#!/usr/bin/env python3
"""The commander's view of an insole LCM bus: every wearer on the plan at once, a status table per
wearer and the alerts (man down, standing, link lost, IMUs excluded, heading sigma, separation),
which are also published as insole.alert_t on INSOLE_ALERT. `--engineer` adds the heading and
stance/detector panels of one track (a time window, decimated). `--replay LOG` scrubs through a
recorded LCM log with a time slider (docs/usage.md#monitor).

Channels are subscribed by regex: INSOLE_POSE, INSOLE_STEP, INSOLE_HEALTH, INSOLE_DETECTOR, bare
(wearer 0) or with the /<id>/<L|R|U> suffix of docs/protocol.md#identity. Each message is decoded
with the current type, falling back to the v1 type of an older sender (wearer unknown: the channel
suffix's, else 0). A message that does not decode is counted as malformed, one on any other
channel as foreign; neither is fatal.

Live window by default; `-o out.png --duration S` runs headless for S seconds (the alerts are
evaluated and published as live), writes the PNG and prints a text summary.
"""
import argparse
import bisect
import json
import math
import os
import struct
import sys
import threading
import time
from collections import deque

from . import alerts as al
from . import lcmtypes
from .cli import output_option

POSE, DETECTOR, HEALTH, STEP, ALERT = 'INSOLE_POSE', 'INSOLE_DETECTOR', 'INSOLE_HEALTH', 'INSOLE_STEP', 'INSOLE_ALERT'
BASES = (POSE, DETECTOR, HEALTH, STEP)  # protocol/channels.hpp
YAW_VAR = 2  # attitude z in pose_t.cov_diag (firmware/nav/include/insole/nav/state_layout.hpp)
MODES = {0: 'aligning', 1: 'navigating'}
LETTER_OF_FOOT = {1: 'L', 2: 'R', 0: 'U'}
BANNER_RED = (0.8, 0.0, 0.0)       # the alert banner (no wearer colour is this)
BANNER_CALM = (0.85, 0.92, 0.85)
# wearer colours: tab10 without its red (the banner's) and grey (the axes')
PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#bcbd22', '#17becf',
           '#393b79', '#637939', '#8c6d31', '#7b4173', '#3182bd', '#e6550d', '#31a354', '#756bb1']
RATE_WINDOW_S = 5.0
QUEUE_CAPACITY = 100000  # messages held by LCM for the subscription (its default: 30)
# The live view's receiver thread drains LCM continuously, so its queue need only cover the
# moments the thread waits for the interpreter (a frame being rendered): 0.5 s of an 80-stream
# crew. What does not fit is dropped by LCM, never queued as a backlog, and shows as poses missed.
LIVE_QUEUE_CAPACITY = 2000
LIVE_TRACK_HZ = 5.0   # live view: poses kept per track and second for the drawn track (the latest always)
MIN_IDLE_S = 0.005  # live view: the least time between two frames, left to the receiver thread
CATCH_UP_MAX_S = 1.0  # live view: a frame waits at most this long for the receiver to catch up
SHED_AFTER_S = 0.5  # live view: messages waiting without a break this long are a backlog: shed its poses
LIVE_HEARD_S = 2 * RATE_WINDOW_S  # live view: receive times kept per track for the link rate
PLOT_POINTS = 2000  # per track on the plan


def fail(msg, code=2):
    print('monitor: error: ' + msg, file=sys.stderr)
    sys.exit(code)


def parse_channel(channel):
    """lcmtypes.parse_channel for our bases: 'INSOLE_POSE/7/L' -> ('INSOLE_POSE', 7, 1),
    'INSOLE_POSE' -> ('INSOLE_POSE', 0, 0); None when the base is not ours or the suffix breaks the
    convention (docs/protocol.md#identity)."""
    try:
        parsed = lcmtypes.parse_channel(channel)
    except ValueError:
        return None
    return parsed if parsed[0] in BASES else None


class FastPose:
    """A pose_t as decode_pose() reads it: the generated decoder's fields, without its cost."""
    __slots__ = ('t_us', 'position', 'velocity', 'quaternion', 'euler', 'cov_diag', 'stance', 'qsf', 'step_count',
                 'distance_m', 'wearer_id', 'wearer_name', 'foot', 'floor', 'floor_confidence')


# pose_t in one unpack (sim/lcmtypes/pose_t.lcm, LCM's big-endian encoding): the fingerprint, t_us,
# 28 doubles (position, velocity, quaternion, euler, cov_diag), stance, qsf, step_count, distance_m,
# wearer_id, the name's length with its NUL; then the name, then foot, floor, floor_confidence.
# The generated decoder unpacks field by field (~25 us a message; 4 000 a second at 80 streams).
_POSE_HEAD = struct.Struct('>8sq28dbbidiI')
_POSE_TAIL = struct.Struct('>bhf')


def decode_pose(data, fingerprint):
    """A FastPose from pose_t bytes; ValueError when the fingerprint or the length is not pose_t's."""
    if len(data) < _POSE_HEAD.size:
        raise ValueError('shorter than a pose_t')
    v = _POSE_HEAD.unpack_from(data)
    if v[0] != fingerprint:
        raise ValueError('not a pose_t fingerprint')
    n, off = v[35], _POSE_HEAD.size
    if n < 1 or len(data) < off + n + _POSE_TAIL.size:
        raise ValueError('truncated pose_t')
    m = FastPose()
    m.t_us, m.position, m.velocity, m.quaternion, m.euler, m.cov_diag = v[1], v[2:5], v[5:8], v[8:12], v[12:15], v[15:30]
    m.stance, m.qsf, m.step_count, m.distance_m, m.wearer_id = bool(v[30]), bool(v[31]), v[32], v[33], v[34]
    m.wearer_name = data[off:off + n - 1].decode('utf-8', 'replace')
    m.foot, m.floor, m.floor_confidence = _POSE_TAIL.unpack_from(data, off + n)
    return m


class Decoder:
    """lcmtypes.decode (the current type, then its v1 layout), with pose_t in one unpack."""

    TYPE_OF = {POSE: 'pose_t', STEP: 'step_t', HEALTH: 'health_t', DETECTOR: 'detector_t'}

    def __init__(self):
        try:
            self.t = lcmtypes.load()
        except lcmtypes.LcmTypesError as e:
            fail(str(e))
        self.alert_t = self.t.alert_t
        self.pose_fingerprint = self.t.pose_t._get_packed_fingerprint()

    def decode(self, base, data):
        """(message, is_current_type); ValueError when neither layout decodes it."""
        if base == POSE:
            try:
                return decode_pose(data, self.pose_fingerprint), True
            except ValueError:
                pass  # the generated decoders say what it is (a v1 pose) or that it is not one
        try:
            m, version = lcmtypes.decode(self.TYPE_OF[base], data, self.t)
        except Exception as e:  # noqa: BLE001 - fingerprint mismatch or truncation
            raise ValueError(str(e)) from None
        return m, version == 2


class Track:
    """One wearer's foot: its poses (with the receive time), health and link."""

    def __init__(self, wid, foot, name):
        self.wid, self.foot, self.name = wid, foot, name
        self.recv = []     # receive time of each pose
        self.rows = []     # (t_s, n, e, d, yaw, stance, qsf, distance_m, step_count, sigma_deg|None, floor, conf)
        self.heard = []    # receive time of every message of this track
        self.health = []   # (recv, health message)
        self.current_types = True
        self.last = None   # the newest pose row (the live view keeps rows at a bounded rate)
        self.t_kept = None  # board time of the newest row kept
        self.pose_t = deque()  # board times of the poses of the last RATE_WINDOW_S (live view)
        self.t_prev, self.period, self.missed = None, None, 0  # pose stream gaps: poses missed
        self.dts, self.n_dt, self.last_gap = deque(maxlen=64), 0, 0
        self.en = None     # numpy (east, north) of every pose, grown by doubling: the live view's track
        self.n_en = 0

    def add_en(self, e, n):
        import numpy as np
        if self.en is None or self.n_en == len(self.en):
            grown = np.empty((1024 if self.en is None else 2 * len(self.en), 2))
            if self.en is not None:
                grown[:self.n_en] = self.en
            self.en = grown
        self.en[self.n_en] = (e, n)
        self.n_en += 1

    def label(self):
        return (self.name or ('W%02d' % self.wid if self.wid else 'wearer')) + '/' + LETTER_OF_FOOT[self.foot]

    def upto(self, T):
        return len(self.rows) if T is None else bisect.bisect_right(self.recv, T)

    def health_at(self, T):
        if not self.health:
            return None
        i = len(self.health) if T is None else bisect.bisect_right([h[0] for h in self.health], T)
        return self.health[i - 1] if i else None


class Monitor:
    """Collects the bus traffic of one LCM instance (udpm, memq, ...), or of a log fed through
    ingest() with the log's times (`lc` None)."""

    def __init__(self, lc, max_points=200000, alert_config=None, clock=time.monotonic, publish_alerts=True,
                 latency=None, track_hz=None, queue_capacity=QUEUE_CAPACITY):
        """track_hz: keep a track's poses at most this often (board time; the newest pose, the alerts
        and the counters see every one), None: every pose (a replay, which scrubs by pose)."""
        self.dec = Decoder()
        self.track_hz = track_hz
        self.lock = threading.RLock()  # the receiver thread's ingest against a frame's tick and copy
        self.receiver = None
        self.caught_up = threading.Event()
        self.shedding = False
        self.poses_shed = 0     # poses the receiver let go, behind (live view)
        self.poses_missed = 0
        self.lc, self.clock, self.max_points = lc, clock, max_points
        self.tracks = {}     # (wid, foot) -> Track
        self.detector = []   # (t_s, shoe_stat, shoe_threshold) of the anonymous wearer
        self.counts = {POSE: 0, DETECTOR: 0, HEALTH: 0, STEP: 0, ALERT: 0}
        self.malformed, self.foreign = {}, {}
        self.engine = al.AlertEngine(alert_config)
        self.alert_log = []  # every AlertEvent raised, repeated or cleared, in order
        self.motion_log = {}  # wid -> ([recv], [(state, seconds)]) sampled at each tick
        self.publish_alerts = publish_alerts and lc is not None
        self.latency = latency  # a Latency, or None
        self.t_origin = 0.0     # receiver time shown as t = 0 (a replay: the log's start)
        self.sub = lc.subscribe('.*', self._on_message) if lc is not None else None
        if self.sub is not None:
            # LCM queues at most 30 messages per subscription by default and drops the rest: a crew
            # of 80 streams at 50 Hz is 4 000 messages a second, a frame of 0.1 s is 400 of them
            self.sub.set_queue_capacity(queue_capacity)

    # --- input ---------------------------------------------------------------------------------------
    def _on_message(self, channel, data):
        if self.shedding and channel.startswith(POSE):
            self.poses_shed += 1  # behind: a pose this old is not worth its ingest (shows as missed)
            return
        with self.lock:
            self.ingest(channel, data, self.clock())

    def start_receiver(self):
        """Drain the bus on a thread of its own: every message is decoded into the bounded state
        (the newest pose, the alert engine, the track at track_hz) as it comes, whatever the frames
        cost; a frame copies that state under self.lock and draws without it."""
        if self.receiver is not None:
            return
        stop = threading.Event()

        def run():
            while not stop.is_set():
                if self.lc.handle_timeout(10) > 0:  # (10 ms: an idle bus holds a frame no longer)
                    busy = time.monotonic()
                    while self.lc.handle_timeout(0) > 0 and not stop.is_set():
                        # messages waiting without a break for SHED_AFTER_S: a backlog; shed its
                        # poses (steps and health still taken) until the queue is empty again
                        if not self.shedding and time.monotonic() - busy > SHED_AFTER_S:
                            self.shedding = True
                    self.shedding = False
                self.caught_up.set()  # nothing waiting in LCM's queue or the socket: the state is current
        t = threading.Thread(target=run, name='monitor-receiver', daemon=True)
        self.receiver = (t, stop)
        t.start()

    def wait_caught_up(self, timeout):
        """Before a frame: let the receiver take what is waiting first (up to timeout s), so that
        a processor too short for both makes the frames fewer, not the queue longer."""
        if self.receiver is not None:
            self.caught_up.clear()
            self.caught_up.wait(timeout)

    def stop_receiver(self):
        if self.receiver is not None:
            t, stop = self.receiver
            stop.set()
            t.join(timeout=2.0)
            self.receiver = None

    def poll(self):
        """Handle every message LCM holds for us now (its own thread drains the socket into the
        subscription's queue meanwhile; see QUEUE_CAPACITY)."""
        while self.lc.handle_timeout(0) > 0:
            pass

    def ingest(self, channel, data, recv_s):
        parsed = parse_channel(channel)
        if parsed is None:
            if channel == ALERT:
                self.counts[ALERT] += 1  # ours or another watcher's
            else:
                self.foreign[channel] = self.foreign.get(channel, 0) + 1
            return
        base, cwid, cfoot = parsed
        try:
            m, current = self.dec.decode(base, data)
            if base == DETECTOR:
                self._keep(self.detector, (m.t_us * 1e-6, m.shoe_stat, m.shoe_threshold))
                self.counts[base] += 1
                return
            wid = m.wearer_id if current and m.wearer_id else (cwid or 0)
            foot = m.foot if current and m.foot in LETTER_OF_FOOT and m.foot else (cfoot or 0)
            name = m.wearer_name if current else ''
            tr = self.tracks.get((wid, foot))
            if tr is None:
                tr = self.tracks[(wid, foot)] = Track(wid, foot, name)
            if name:
                tr.name = name
            if base == POSE:
                self._pose(tr, m, current, recv_s)
            elif base == HEALTH:
                tr.health.append((recv_s, m))
                self.engine.health(recv_s, wid, tr.name, foot, m.imu_fault)
            else:
                self.engine.step(recv_s, wid, tr.name, foot, m.t_us * 1e-6)
            tr.current_types &= current
            tr.heard.append(recv_s)
            if self.track_hz and len(tr.heard) > 64 and tr.heard[0] < recv_s - LIVE_HEARD_S:
                del tr.heard[:bisect.bisect_left(tr.heard, recv_s - LIVE_HEARD_S)]
        except Exception:  # noqa: BLE001 - any decode failure is a counted malformed message
            self.malformed[channel] = self.malformed.get(channel, 0) + 1
            return
        self.counts[base] += 1
        if self.latency is not None:
            self.latency.received(channel, m.t_us)

    def _pose(self, tr, m, current, recv_s):
        t = m.t_us * 1e-6
        v = (t, m.position[0], m.position[1], m.position[2], m.euler[2])
        if not all(math.isfinite(x) for x in v) or not all(math.isfinite(x) for x in m.velocity):
            raise ValueError('non-finite pose')
        yv = m.cov_diag[YAW_VAR]
        sig = math.sqrt(yv) if math.isfinite(yv) and yv >= 0 else None
        floor, conf = (m.floor, m.floor_confidence) if current else (0, 0.0)
        row = v + (bool(m.stance), bool(m.qsf), m.distance_m, m.step_count,
                   math.degrees(sig) if sig is not None else None, floor, conf if math.isfinite(conf) else 0.0)
        self._gap(tr, t)
        tr.last = row
        if self.track_hz:
            tr.pose_t.append(t)
            while tr.pose_t[0] < t - RATE_WINDOW_S or tr.pose_t[0] > t:  # (a board restart: t fell)
                tr.pose_t.popleft()
        if self.track_hz is None or tr.t_kept is None or not (0.0 <= t - tr.t_kept < 1.0 / self.track_hz - 1e-6):
            tr.t_kept = t
            tr.recv.append(recv_s)
            tr.rows.append(row)
            tr.add_en(row[2], row[1])
        if len(tr.rows) > self.max_points:
            k = len(tr.rows) // 10
            del tr.rows[:k], tr.recv[:k]
            tr.en[:tr.n_en - k] = tr.en[k:tr.n_en]
            tr.n_en -= k
        if len(tr.heard) > self.max_points:
            del tr.heard[: len(tr.heard) // 10]
        self.engine.pose(recv_s, tr.wid, tr.name, tr.foot, t, m.position[0], m.position[1], m.position[2],
                         m.velocity[0], m.velocity[1], m.velocity[2], bool(m.stance), m.step_count, sig)

    def _gap(self, tr, t):
        """Count the poses a track's stream skipped (lost on the way or dropped before the monitor
        took them), from the board's t_us: a gap of k periods is k - 1 missed. The period is the
        median of the stream's recent intervals; a short interval right after a gap (a sender that
        stamps its sending time and was late, then caught up) takes the count back."""
        if tr.t_prev is not None:
            dt = t - tr.t_prev
            if dt > 0:
                tr.dts.append(dt)
                tr.n_dt += 1
                if tr.n_dt in (8, 16, 32) or tr.n_dt % 64 == 0:
                    tr.period = sorted(tr.dts)[len(tr.dts) // 2]
                p = tr.period
                if p:
                    if dt >= 1.5 * p:
                        k = int(round(dt / p)) - 1
                        tr.missed += k
                        self.poses_missed += k
                        tr.last_gap = k
                    elif dt < 0.5 * p and tr.last_gap > 0:
                        tr.missed -= 1
                        self.poses_missed -= 1
                        tr.last_gap -= 1
                    else:
                        tr.last_gap = 0
        tr.t_prev = t

    def _keep(self, rows, row):
        rows.append(row)
        if len(rows) > self.max_points:
            del rows[: len(rows) // 10]

    def pump(self, seconds, tick_s=None):
        """Handle messages for `seconds`; with tick_s, evaluate the alerts every tick_s."""
        end = time.monotonic() + seconds
        next_tick = time.monotonic() + (tick_s or seconds)
        while True:
            now = time.monotonic()
            if tick_s and now >= next_tick:
                self.tick(self.clock())
                next_tick = now + tick_s
            left = end - now
            if left <= 0:
                return
            self.lc.handle_timeout(max(1, min(100, int(min(left, next_tick - now if tick_s else left) * 1000))))

    def tick(self, now):
        """Evaluate the alerts at receiver time `now`, publish the events, sample the motion."""
        events = self.engine.evaluate(now)
        self.alert_log.extend(events)
        for wid in self.engine.wearers:
            ts, states = self.motion_log.setdefault(wid, ([], []))
            ts.append(now)
            states.append(self.engine.motion(wid, now))
        if self.publish_alerts:
            for ev in events:
                self.lc.publish(ALERT, self.encode_alert(ev))
        return events

    def encode_alert(self, ev):
        a = self.dec.alert_t()
        a.t_us = int(time.time() * 1e6)  # the watcher's clock (alert_t)
        a.wearer_id, a.wearer_name, a.foot, a.kind = ev.wearer_id, ev.wearer_name, ev.foot, ev.kind
        a.active, a.other_wearer_id, a.value, a.threshold, a.text = int(ev.active), ev.other_wearer_id, \
            float(ev.value), float(ev.threshold), ev.text
        return a.encode()

    # --- state at a time -----------------------------------------------------------------------------
    def active_at(self, T):
        """The alerts active at receiver time T (None: now), from the alert log."""
        if T is None:
            return self.engine.active_alerts()
        act = {}
        for ev in self.alert_log:
            if ev.t_s > T:
                break
            key = (ev.kind, ev.wearer_id, ev.foot, ev.other_wearer_id)
            if ev.active:
                act[key] = ev
            else:
                act.pop(key, None)
        return sorted(act.values(), key=lambda e: (e.kind, e.wearer_id, e.foot))

    def motion_at(self, wid, T):
        if T is None:
            return self.engine.motion(wid, self.clock())
        ts, states = self.motion_log.get(wid, ([], []))
        i = bisect.bisect_right(ts, T)
        return states[i - 1] if i else ('unknown', 0.0)

    def wearers(self):
        """{wid: [tracks]} in wearer-id order."""
        out = {}
        for key in sorted(self.tracks):
            out.setdefault(key[0], []).append(self.tracks[key])
        return out

    def status_rows(self, T=None):
        """One row per wearer: what the commander's table shows, as strings."""
        now = self.clock() if T is None else T
        rows = []
        for wid, trs in self.wearers().items():
            name = next((t.name for t in trs if t.name), '') or ('W%02d' % wid if wid else 'wearer')
            state, secs = self.motion_at(wid, T)
            floor = sig = fix = None
            imu, batt, rate, age, pose_hz = [], [], 0.0, None, []
            for tr in trs:
                i = tr.upto(T)
                if i:
                    r = tr.last if T is None else tr.rows[i - 1]
                    if r[11] > 0 and (floor is None or r[11] > floor[1]):
                        floor = (r[10], r[11])
                    if r[9] is not None:
                        sig = r[9] if sig is None else max(sig, r[9])
                j = len(tr.heard) if T is None else bisect.bisect_right(tr.heard, T)
                if j:
                    a = now - tr.heard[j - 1]
                    age = a if age is None else max(age, a)
                    rate += (j - bisect.bisect_left(tr.heard, now - RATE_WINDOW_S, 0, j)) / RATE_WINDOW_S
                if i and T is None and self.track_hz:
                    span = tr.pose_t[-1] - tr.pose_t[0] if tr.pose_t else 0.0
                    pose_hz.append((len(tr.pose_t) - 1) / span if span > 0 else 0.0)
                elif i:
                    # poses per second of the board's own clock: the rate it sends at less what was
                    # lost, steady when the receiver handles a backlog in a burst
                    t_end = tr.rows[i - 1][0]
                    k = bisect.bisect_left(tr.rows, t_end - RATE_WINDOW_S, 0, i, key=lambda r: r[0])
                    pose_hz.append((i - k - 1) / RATE_WINDOW_S if t_end - tr.rows[0][0] >= RATE_WINDOW_S else
                                   (i - 1) / max(t_end - tr.rows[0][0], 1e-9) if i > 1 else 0.0)
                h = tr.health_at(T)
                if h is not None:
                    hm = h[1]
                    fault = hm.imu_fault & 0xFF
                    alive = bin(hm.imu_alive & 0xFF).count('1')
                    imu.append('%s %d%s' % (LETTER_OF_FOOT[tr.foot], alive,
                                            ' x' + ''.join(str(b) for b in range(8) if fault >> b & 1) if fault else ''))
                    if hm.heading_updates >= 0 and hm.last_heading_update_us >= 0:
                        f = (hm.t_us - hm.last_heading_update_us) * 1e-6 + (now - h[0])
                        fix = f if fix is None else min(fix, f)
                    if getattr(hm, 'battery_pct', -1) >= 0:
                        batt.append(hm.battery_pct)
            rows.append({
                'wid': wid, 'name': name, 'state': state, 'since_s': secs,
                'floor': '%+d (%.0f%%)' % (floor[0], 100 * floor[1]) if floor else '-',
                'sigma': '%.1f°' % sig if sig is not None else '-',
                'fix': '%.0f s' % fix if fix is not None else '-',
                'imu': ' '.join(imu) or '-',
                'link': '%.0f Hz %.1f s' % (rate, age) if age is not None else '-',
                'rate_hz': rate, 'age_s': age, 'pose_hz': min(pose_hz) if pose_hz else 0.0,
                'battery': '%d%%' % min(batt) if batt else '-',
                'feet': ''.join(LETTER_OF_FOOT[t.foot] for t in trs),
            })
        return rows

    # --- text ----------------------------------------------------------------------------------------
    def main_track(self):
        return max(self.tracks.values(), key=lambda t: len(t.rows)) if self.tracks else None

    def summary(self):
        tr = self.main_track()
        p = tr.rows if tr else []
        s = {
            'pose_messages': self.counts[POSE],
            'detector_messages': self.counts[DETECTOR],
            'malformed_messages': sum(self.malformed.values()),
            'foreign_messages': sum(self.foreign.values()),
            'wearers': len(self.wearers()),
            'tracks': len(self.tracks),
            'time_span_s': (p[-1][0] - p[0][0]) if p else 0.0,
            'distance_m': p[-1][7] if p else 0.0,
            'path_length_m': sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(p, p[1:])),
            'last_position_ned_m': ('%.3f %.3f %.3f' % p[-1][1:4]) if p else '-',
            'last_heading_deg': round(math.degrees(p[-1][4]), 2) if p else 0.0,
            'step_count': p[-1][8] if p else 0,
            'stance_fraction': (sum(r[5] for r in p) / len(p)) if p else 0.0,
            'qsf_updates': sum(1 for a, b in zip(p, p[1:]) if b[6] and not a[6]),
        }
        s.update(self.health_summary(tr))
        raised = [e for e in self.alert_log if e.active and not e.repeat]
        s['alerts_raised'] = len(raised)
        s['alerts_active'] = len(self.engine.active)
        s['alert_messages_heard'] = self.counts[ALERT]
        for k in range(1, 7):
            n = sum(1 for e in raised if e.kind == k)
            if n:
                s['alerts_' + al.KIND_NAMES[k].replace(' ', '_').lower()] = n
        if self.malformed:
            s['malformed_by_channel'] = ' '.join('%s=%d' % kv for kv in sorted(self.malformed.items()))
        if self.foreign:
            s['foreign_by_channel'] = ' '.join('%s=%d' % kv for kv in sorted(self.foreign.items()))
        if len(self.tracks) > 1:
            for t in sorted(self.tracks.values(), key=lambda t: (t.wid, t.foot)):
                r = t.rows[-1] if t.rows else None
                s['track %s' % t.label()] = '%d poses, last %s' % (
                    len(t.rows), '%.3f %.3f %.3f' % r[1:4] if r else '-')
        return s

    def health_summary(self, tr=None):
        """What the newest INSOLE_HEALTH of a track says about the heading aids and the array.
        Counters the source does not carry (-1: the CAN bus, the board's serial record) read 'n/a'."""
        tr = tr or self.main_track()
        s = {'health_messages': self.counts[HEALTH], 'step_messages': self.counts[STEP]}
        sig = [r[9] for r in tr.rows if r[9] is not None][-1:] if tr else []
        if sig:
            s['heading_sigma_deg'] = round(sig[0], 2)
        h = tr.health[-1][1] if tr and tr.health else None
        if h is None:
            return s

        def n(v):
            return 'n/a' if v < 0 else v
        s['mode'] = MODES.get(h.mode, str(h.mode))
        alive, fault = h.imu_alive & 0xFF, h.imu_fault & 0xFF
        s['imus_answering'] = bin(alive).count('1')
        s['imus_excluded'] = ' '.join(str(i) for i in range(8) if fault >> i & 1) or 'none'
        s['zupt_updates'] = n(h.zupt_updates)
        s['zaru_updates'] = n(h.zaru_updates)
        s['heading_fixes'] = n(h.heading_updates)
        s['heading_fixes_rejected'] = n(h.heading_rejected_gate)
        if h.heading_updates < 0:
            s['last_heading_fix_age_s'] = 'n/a'
        elif h.last_heading_update_us < 0:
            s['last_heading_fix_age_s'] = 'none yet'
        else:
            s['last_heading_fix_age_s'] = round((h.t_us - h.last_heading_update_us) * 1e-6, 1)
        if getattr(h, 'battery_pct', -1) >= 0:
            s['battery_pct'] = h.battery_pct
        return s

    def status_line(self):
        """One line for the engineer's view: the heading's health first, it is what drifts."""
        s = self.summary()
        parts = ['%.1f m, %d steps' % (s['distance_m'], s['step_count'])]
        if 'heading_sigma_deg' in s:
            parts.append('heading σ %.1f°' % s['heading_sigma_deg'])
        if 'heading_fixes' in s:
            age = s['last_heading_fix_age_s']
            parts.append('heading fixes %s (last %s)' % (
                s['heading_fixes'], age if isinstance(age, str) else '%.0f s ago' % age))
            parts.append('IMUs %d answering, excluded: %s' % (s['imus_answering'], s['imus_excluded']))
        parts.append('%d malformed, %d foreign' % (s['malformed_messages'], s['foreign_messages']))
        return ' | '.join(parts)

    # --- drawing -------------------------------------------------------------------------------------
    def draw(self, fig, T=None, engineer=False, smoothed=None, window_s=60.0):
        """The commander's view at receiver time T (None: now). smoothed: {(wid, foot): Smoothed}."""
        from . import monitor_draw
        return monitor_draw.draw(self, fig, T, engineer, smoothed or {}, window_s)


class Latency:
    """Publish-to-draw latency: each message's expected wall time from its t_us (ref 'epoch': t_us
    is the publisher's wall clock in microseconds since 1970; ref 'first': relative to the first
    message of its channel, as for a log played back at real time), compared with the wall clock
    when the frame that first shows it has been drawn. The samples are kept as a histogram of
    1 ms bins (a 10-minute crew is 2.4 million of them), so the percentiles are to 1 ms."""

    BIN_S = 0.001
    BINS = 120000  # 120 s; later ones count in the last bin

    def __init__(self, ref='first', wall=time.time):
        self.ref, self.wall = ref, wall
        self.offset = {}     # channel -> wall - t (ref 'first')
        self.pending = []
        self.hist = None
        self.n = 0
        self.max_s = -math.inf
        self.frames = 0
        self.draw_s = []
        self.frame_at = []   # wall time of each frame drawn
        self.frame_log = []  # per frame: its messages' count and largest latency (ms)

    def received(self, channel, t_us):
        t = t_us * 1e-6
        if self.ref == 'epoch':
            self.pending.append(t)
            return
        off = self.offset.get(channel)
        if off is None:
            off = self.offset[channel] = self.wall() - t
        self.pending.append(t + off)

    def take(self):
        """The messages the frame being drawn will show."""
        p, self.pending = self.pending, []
        return p

    def drawn(self, shown, draw_s):
        """The frame that shows `shown` (from take()) is drawn now."""
        import numpy as np
        now = self.wall()
        self.frames += 1
        self.draw_s.append(draw_s)
        self.frame_at.append(now)
        if not shown:
            self.frame_log.append((0, 0.0))
            return
        lat = now - np.asarray(shown, dtype=float)
        self.frame_log.append((len(shown), round(1e3 * float(lat.max()), 1)))
        self.max_s = max(self.max_s, float(lat.max()))
        idx = np.clip((lat / self.BIN_S).astype(np.int64), 0, self.BINS - 1)
        h = np.bincount(idx, minlength=self.BINS)
        self.hist = h if self.hist is None else self.hist + h
        self.n += len(shown)

    @staticmethod
    def percentile(v, q):
        if not v:
            return float('nan')
        s = sorted(v)
        k = (len(s) - 1) * q / 100.0
        lo = int(math.floor(k))
        hi = min(lo + 1, len(s) - 1)
        return s[lo] + (s[hi] - s[lo]) * (k - lo)

    def latency_percentile(self, q):
        """The q-th percentile of the latency in s, to the bin (the bin's upper edge)."""
        import numpy as np
        if not self.n:
            return float('nan')
        c = np.cumsum(self.hist)
        return (int(np.searchsorted(c, q / 100.0 * self.n)) + 1) * self.BIN_S

    def report(self):
        p = self.percentile
        gaps = [b - a for a, b in zip(self.frame_at, self.frame_at[1:])]
        span = self.frame_at[-1] - self.frame_at[0] if len(self.frame_at) > 1 else 0.0
        lp = self.latency_percentile
        return {'reference': self.ref, 'messages': self.n, 'frames': self.frames,
                'latency_p50_ms': round(1e3 * lp(50), 1) if self.n else None,
                'latency_p95_ms': round(1e3 * lp(95), 1) if self.n else None,
                'latency_max_ms': round(1e3 * self.max_s, 1) if self.n else None,
                'draw_p50_ms': round(1e3 * p(self.draw_s, 50), 1) if self.draw_s else None,
                'draw_p95_ms': round(1e3 * p(self.draw_s, 95), 1) if self.draw_s else None,
                'frames_per_s': round((len(self.frame_at) - 1) / span, 2) if span > 0 else None,
                'frame_gap_p95_ms': round(1e3 * p(gaps, 95), 1) if gaps else None,
                'frame_gap_max_ms': round(1e3 * max(gaps), 1) if gaps else None,
                'frames_log': [[round(t - self.frame_at[0], 2), round(1e3 * d, 1), n, m] for t, d, (n, m) in
                               zip(self.frame_at, self.draw_s, self.frame_log)]}


def socket_drops():
    """Datagrams the kernel dropped at this process's UDP sockets (a full receive buffer): the
    drops column of /proc/self/net/udp (and udp6) for the inodes of our socket descriptors;
    None where that cannot be read."""
    try:
        ours = set()
        for fd in os.listdir('/proc/self/fd'):
            try:
                link = os.readlink('/proc/self/fd/' + fd)
            except OSError:
                continue
            if link.startswith('socket:['):
                ours.add(link[8:-1])
        total = 0
        for name in ('udp', 'udp6'):
            try:
                with open('/proc/self/net/' + name) as f:
                    lines = f.read().splitlines()[1:]
            except OSError:
                continue
            for line in lines:
                c = line.split()
                if len(c) >= 13 and c[9] in ours:
                    total += int(c[12])
        return total
    except (OSError, ValueError):
        return None


def add_alert_options(ap):
    g = ap.add_argument_group('alerts (docs/usage.md#monitor-alerts)')
    d = al.AlertConfig()
    g.add_argument('--still-s', type=float, default=d.still_s,
                   help='man down (no motion) / standing (no walking) after this many s (default %(default)s)')
    g.add_argument('--walk-dist', type=float, default=d.walk_dist_m,
                   help='horizontal displacement in m that counts as walking (default %(default)s)')
    g.add_argument('--micro-speed', type=float, default=d.micro_speed,
                   help='foot speed in m/s that counts as a small motion (default %(default)s)')
    g.add_argument('--link-timeout', type=float, default=d.link_timeout_s,
                   help='link lost after this many s without a message (default %(default)s)')
    g.add_argument('--heading-sigma-max', type=float, default=d.heading_sigma_deg,
                   help='heading sigma alert threshold in degrees (default %(default)s)')
    g.add_argument('--pair', action='append', default=[], metavar='A,B',
                   help='two wearers (names or ids) whose separation is watched; repeatable; none: any pair')
    g.add_argument('--max-separation', type=float, default=0.0, metavar='M',
                   help='separation alert threshold in m (default 0: off)')
    g.add_argument('--repeat-s', type=float, default=d.repeat_s, help='an active alert is re-sent this often')
    g.add_argument('--no-publish-alerts', action='store_true', help='show the alerts but do not publish INSOLE_ALERT')


def alert_config(a):
    pairs = []
    for p in a.pair:
        parts = [x.strip() for x in p.split(',')]
        if len(parts) != 2 or not all(parts):
            fail('--pair %r: expected two wearer names or ids separated by a comma, e.g. --pair Alvarez,7' % p)
        pairs.append(tuple(parts))
    if pairs and not a.max_separation:
        fail('--pair needs --max-separation M (the distance in m that raises the alert)')
    cfg = al.AlertConfig(still_s=a.still_s, walk_dist_m=a.walk_dist, micro_speed=a.micro_speed,
                         link_timeout_s=a.link_timeout, heading_sigma_deg=a.heading_sigma_max,
                         max_separation_m=a.max_separation, pairs=pairs, repeat_s=a.repeat_s)
    bad = cfg.check()
    if bad:
        fail('bad alert option: ' + '; '.join(bad))
    return cfg


def write_summary(mon, path):
    text = ''.join('%s: %s\n' % kv for kv in mon.summary().items())
    sys.stdout.write(text)
    if path:
        with open(path, 'w') as f:
            f.write(text)


def main(argv=None):
    ap = argparse.ArgumentParser(prog='monitor', description=__doc__.split('\n\n')[0])
    ap.add_argument('--lcm', help='LCM provider URL (default: $LCM_DEFAULT_URL or LCM\'s own default)')
    output_option(ap, 'run headless and write this PNG (without it: a live window)', required=False,
                  old=('--snapshot',))
    ap.add_argument('--duration', type=float, default=10.0, help='seconds to listen with -o (default 10)')
    ap.add_argument('--summary', metavar='FILE', help='also write the text summary here')
    ap.add_argument('--ready', action='store_true', help='print "monitor: listening" on stderr once subscribed')
    ap.add_argument('--engineer', action='store_true',
                    help='add the heading and stance/detector panels of the busiest track (last --window-s)')
    ap.add_argument('--window-s', type=float, default=60.0, help='time window of the engineer panels (default 60)')
    ap.add_argument('--frame-s', type=float, default=0.1, help='redraw / alert period in s (default 0.1)')
    ap.add_argument('--stats-json', metavar='FILE',
                    help='headless: redraw every --frame-s, record publish-to-draw latency, write it here '
                         'and print its 95th percentile')
    ap.add_argument('--latency-ref', choices=('first', 'epoch'), default='first',
                    help='latency reference: t_us relative to the first message of its channel (a log '
                         'played at real time; default) or t_us as wall-clock microseconds since 1970')
    ap.add_argument('--layout-json', metavar='FILE', help=argparse.SUPPRESS)  # pixel layout, for the tests
    ap.add_argument('--exit-after', type=float, help=argparse.SUPPRESS)  # window: layout at S s, closes at S + 30
    add_alert_options(ap)
    from . import mission
    mission.add_options(ap)
    a = ap.parse_args(argv)
    if not (a.duration > 0):
        fail('--duration must be positive')
    if not (a.frame_s > 0 and a.window_s > 0):
        fail('--frame-s and --window-s must be positive')
    cfg = alert_config(a)
    if a.replay:
        return mission.main(a, cfg)
    if a.smoothed or a.export_geojson or a.export_csv or a.at is not None:
        fail('--smoothed, --at, --export-geojson and --export-csv go with --replay LOG')
    try:
        import lcm
    except ImportError:
        fail('python module "lcm" not available (use build/venv/bin/python; pip install lcm==1.5.3)')
    try:
        lc = lcm.LCM(a.lcm) if a.lcm else lcm.LCM()
    except Exception as e:  # noqa: BLE001
        fail('cannot open the LCM bus %s: %s' % (a.lcm or '(default)', e), 3)
    # Plotting is imported before subscribing: a slow first import (font cache) must not leave
    # the socket undrained while the publisher is already sending.
    import matplotlib
    if a.output or a.stats_json:
        matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    lat = Latency(a.latency_ref) if a.stats_json else None
    live = not a.engineer and (a.stats_json or not a.output)  # the live commander's view: its own receiver
    mon = Monitor(lc, alert_config=cfg, publish_alerts=not a.no_publish_alerts, latency=lat,
                  track_hz=LIVE_TRACK_HZ if live else None,
                  queue_capacity=LIVE_QUEUE_CAPACITY if live else QUEUE_CAPACITY)
    fig = plt.figure(figsize=(13, 7.5))
    view = None
    if live:
        from . import monitor_draw
        view = monitor_draw.FastView(fig, mon)
        if a.stats_json:
            view.update()  # the first frame lays out the whole figure (fonts, axes): before the bus runs
        mon.start_receiver()
    if a.ready:
        print('monitor: listening', file=sys.stderr, flush=True)
    if a.output or a.stats_json:
        if lat is None:
            mon.pump(a.duration, tick_s=a.frame_s)
        else:
            frames(mon, view, lat, a.duration, a.frame_s)
            lat.full_redraws = view.full_redraws
        mon.stop_receiver()
        with mon.lock:
            mon.tick(mon.clock())
        if a.output:
            mon.draw(fig, engineer=a.engineer, window_s=a.window_s)
            fig.savefig(a.output, dpi=90)
    else:
        timer = fig.canvas.new_timer(interval=int(a.frame_s * 1000))

        def tick():
            if not live:
                mon.poll()
            else:
                mon.wait_caught_up(min(a.frame_s, CATCH_UP_MAX_S))  # (the window's events wait meanwhile)
            with mon.lock:
                mon.tick(mon.clock())
                if view is None:
                    mon.draw(fig, engineer=True, window_s=a.window_s)
                else:
                    state = view.snapshot()
            if view is None:
                fig.canvas.draw_idle()
            else:
                view.render(state)
        timer.add_callback(tick)
        timer.start()
        schedule_exit(fig, a)
        plt.show()
        mon.stop_receiver()
    write_summary(mon, a.summary)
    s = mon.summary()
    print('monitor: %d wearers, %d pose, %d detector, %d health, %d malformed, %d foreign messages, '
          '%d alerts raised' % (s['wearers'], s['pose_messages'], s['detector_messages'], s['health_messages'],
                                s['malformed_messages'], s['foreign_messages'], s['alerts_raised']), file=sys.stderr)
    if lat is not None:
        rep = lat.report()
        rep['full_redraws'] = getattr(lat, 'full_redraws', None)
        rep.update({'wearers': s['wearers'], 'tracks': s['tracks'], 'pose_messages': s['pose_messages'],
                    'poses_missed': mon.poses_missed, 'poses_shed': mon.poses_shed, 'socket_drops': socket_drops(),
                    'duration_s': a.duration, 'frame_s': a.frame_s, 'cpu_s': round(time.process_time(), 1),
                    'load_average_1min': round(os.getloadavg()[0], 1)})
        with open(a.stats_json, 'w') as f:
            json.dump(rep, f, indent=1)
        print('monitor: publish-to-draw latency p95 %s ms over %d messages, %d frames (draw p95 %s ms)' % (
            rep['latency_p95_ms'], rep['messages'], rep['frames'], rep['draw_p95_ms']))
    if a.layout_json and (a.output or a.stats_json):
        write_layout(fig, a.layout_json)
    return 0


def frames(mon, view, lat, duration, frame_s):
    """The headless live view for `duration` s: a frame every frame_s from the receiver's state
    (the receiver thread takes the messages meanwhile). A frame that overruns its period is not
    made up: the next one starts when it ends (and at least MIN_IDLE_S later), and only once the
    receiver has taken every message waiting (Monitor.wait_caught_up): the frames become fewer
    when the processor is short, and the latency stays bounded."""
    end = time.monotonic() + duration
    next_frame = time.monotonic()
    while True:
        now = time.monotonic()
        if now >= end:
            return
        if now < next_frame:
            time.sleep(min(next_frame, end) - now)
            continue
        mon.wait_caught_up(min(CATCH_UP_MAX_S, end - now))
        with mon.lock:
            mon.tick(mon.clock())
            state = view.snapshot()
        t0 = time.perf_counter()
        shown = view.render(state)
        lat.drawn(shown, time.perf_counter() - t0)
        next_frame = max(next_frame + frame_s, time.monotonic() + MIN_IDLE_S)


def write_layout(fig, path):
    from . import monitor_draw
    with open(path, 'w') as f:
        json.dump(monitor_draw.layout(fig), f)


def schedule_exit(fig, a):
    """--exit-after S (the window tests): at S s write --layout-json and say so on stderr (the test
    then takes its screenshot and may press keys; 'q' closes the window), close the window at S + 30."""
    if not a.exit_after:
        return
    import matplotlib.pyplot as plt

    def shot():
        if a.layout_json:
            write_layout(fig, a.layout_json)
        print('monitor: window drawn', file=sys.stderr, flush=True)
    timers = []
    for delay, fn in ((a.exit_after, shot), (a.exit_after + 30.0, lambda: plt.close(fig))):
        t = fig.canvas.new_timer(interval=int(delay * 1000))
        t.single_shot = True
        t.add_callback(fn)
        t.start()
        timers.append(t)
    fig._insole_exit_timers = timers


if __name__ == '__main__':
    sys.exit(main())
