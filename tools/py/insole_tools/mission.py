"""Mission replay of tools/monitor (`--replay LOG`): the recorded LCM log read once into the same
Monitor as the live view (each message at its log time, the alerts evaluated every 0.5 s of log
time), then drawn at any time T: a matplotlib Slider and the keys (left/right 5 s, down/up 30 s,
space play/pause at --speed, home/end) scrub through it. With --smoothed (the CSV of `insole
smooth`: the trajectory columns, then sigma_h, sigma_v) the smoothed track is drawn over the live
one in black. --export-geojson / --export-csv write the smoothed track (else every live track), in
local ENU, or in WGS84 when --site gives the site's origin (docs/usage.md#monitor-replay).
"""
import csv
import math
import os
import sys

import numpy as np

from . import csvio
from .export import ExportError, load_site, ned_to_geodetic
from .monitor import LETTER_OF_FOOT, Monitor, fail, schedule_exit, write_layout, write_summary

TICK_S = 0.5        # alert evaluation period of the replay, log time


def add_options(ap):
    g = ap.add_argument_group('mission replay (docs/usage.md#monitor-replay)')
    g.add_argument('--replay', metavar='LOG', help='scrub through this recorded LCM log instead of listening')
    g.add_argument('--speed', type=float, default=1.0, help='playback speed of the replay (space plays; default 1)')
    g.add_argument('--at', type=float, metavar='T', help='replay: start at T s from the log start (headless: draw at T; default the end)')
    g.add_argument('--smoothed', metavar='CSV', help='the smoothed track (insole smooth -o) drawn beside the live one')
    g.add_argument('--smoothed-track', metavar='ID/FOOT',
                   help='the track the smoothed CSV belongs to, e.g. 7/L or 0/U (default: the busiest track)')
    g.add_argument('--site', metavar='JSON', help='site file with "origin": {"lat_deg", "lon_deg"[, "alt_m", "north_deg"]} for the exports')
    g.add_argument('--export-geojson', metavar='FILE', help='write the smoothed (else live) tracks as GeoJSON')
    g.add_argument('--export-csv', metavar='FILE', help='write the smoothed (else live) tracks as CSV')


class Smoothed:
    """A smoothed trajectory CSV: t, x (north), y (east), z (down), optional sigma_h, sigma_v."""

    def __init__(self, path):
        try:
            tab = csvio.read_table(path, required=('t', 'x', 'y', 'z'))
        except csvio.CsvError as e:
            fail(str(e))
        self.path = path
        self.t, self.n, self.e, self.d = tab['t'], tab['x'], tab['y'], tab['z']
        self.sigma_h, self.sigma_v = tab.get('sigma_h'), tab.get('sigma_v')
        bad = np.nonzero(np.diff(self.t) < 0)[0]
        if bad.size:
            fail('%s: line %d: field t: time goes backwards (%.6f after %.6f)' % (
                path, bad[0] + 3, self.t[bad[0] + 1], self.t[bad[0]]))

    def upto(self, t_board):
        return int(np.searchsorted(self.t, t_board, side='right'))


def load_log(path, cfg, tick_s=TICK_S):
    """A Monitor holding the whole log (times: the log's, s since 1970), and (t_first, t_last)."""
    try:
        import lcm
    except ImportError:
        fail('python module "lcm" not available (use build/venv/bin/python; pip install lcm==1.5.3)')
    if not os.path.isfile(path):
        fail('%s: no such LCM log' % path)
    try:
        log = lcm.EventLog(path, 'r')
    except Exception as e:  # noqa: BLE001
        fail('%s: cannot open as an LCM log: %s' % (path, e))
    clock = [0.0]
    mon = Monitor(None, alert_config=cfg, clock=lambda: clock[0], publish_alerts=False, max_points=10 ** 9)
    t_first = next_tick = None
    k = 0
    try:
        for ev in log:
            k += 1
            t = ev.timestamp * 1e-6
            if t_first is None:
                t_first = next_tick = mon.t_origin = t
            while next_tick <= t:
                clock[0] = next_tick
                mon.tick(next_tick)
                next_tick += tick_s
            clock[0] = t
            mon.ingest(ev.channel, ev.data, t)
    except Exception as e:  # noqa: BLE001 - a cut or corrupt log
        fail('%s: event %d: cannot read the LCM log further: %s' % (path, k + 1, e))
    if t_first is None:
        fail('%s: the LCM log holds no event' % path)
    mon.tick(next_tick)
    clock[0] = next_tick
    return mon, (t_first, next_tick)


def parse_track(text, mon):
    try:
        wid, foot = text.split('/')
        key = (int(wid), {'L': 1, 'R': 2, 'U': 0}[foot])
    except (ValueError, KeyError):
        fail('--smoothed-track %r: expected ID/FOOT with FOOT L, R or U, e.g. 7/L' % text)
    if key not in mon.tracks:
        fail('--smoothed-track %s: no such track in the log (tracks: %s)' % (
            text, ' '.join(t.label() for t in mon.tracks.values())))
    return key


def read_site(path):
    """The site's origin as export.ned_to_geodetic takes it, from the site file (export.load_site:
    the same file `insole export --site` reads), or None without one."""
    if not path:
        return None
    try:
        return load_site(path)
    except ExportError as e:
        fail(str(e))


def export_tracks(mon, smoothed):
    """[(track, source, t, n, e, d, sigma_h, sigma_v)] for the exports: the smoothed track where one
    is given, else the live track."""
    out = []
    for key, tr in sorted(mon.tracks.items()):
        sm = smoothed.get(key)
        if sm is not None:
            out.append((tr, 'smoothed', sm.t, sm.n, sm.e, sm.d, sm.sigma_h, sm.sigma_v))
        elif not smoothed and tr.rows:
            r = np.array([row[:4] for row in tr.rows])
            out.append((tr, 'live', r[:, 0], r[:, 1], r[:, 2], r[:, 3], None, None))
    return out


def write_geojson(path, tracks, origin):
    feats = []
    for tr, src, t, n, e, d, sh, sv in tracks:
        if origin is not None:
            coords = [list(ned_to_geodetic(origin, *p)) for p in zip(n, e, d)]
            frame = 'WGS84 lon, lat (deg), altitude (m), from the site origin'
        else:
            coords = [[float(b), float(a), -float(c)] for a, b, c in zip(n, e, d)]
            frame = 'local ENU (m) from the start point; no site origin given'
        props = {'wearer_id': tr.wid, 'wearer_name': tr.name, 'foot': LETTER_OF_FOOT[tr.foot], 'source': src,
                 't_start_s': float(t[0]), 't_end_s': float(t[-1]), 'frame': frame}
        if sh is not None:
            props['sigma_h_max_m'] = float(np.max(sh))
        feats.append({'type': 'Feature', 'geometry': {'type': 'LineString', 'coordinates': coords},
                      'properties': props})
    try:
        import geojson  # the maintained library (PyPI geojson, in tools/bootstrap's list)
    except ImportError:
        fail('--export-geojson needs the python module "geojson" (tools/bootstrap installs it; pip install geojson)')
    obj = geojson.FeatureCollection([geojson.Feature(
        geometry=geojson.LineString(f['geometry']['coordinates'], precision=9), properties=f['properties'])
        for f in feats])
    if not obj.is_valid:
        fail('%s: the GeoJSON written would not be valid: %s' % (path, obj.errors()))
    text = geojson.dumps(obj)
    with open(path, 'w') as f:
        f.write(text)
    return len(feats)


def write_csv(path, tracks, origin):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        head = ['wearer_id', 'wearer_name', 'foot', 'source', 't', 'x', 'y', 'z', 'sigma_h', 'sigma_v']
        if origin is not None:
            head += ['lon_deg', 'lat_deg', 'alt_m']
        w.writerow(head)
        rows = 0
        for tr, src, t, n, e, d, sh, sv in tracks:
            for k in range(len(t)):
                row = [tr.wid, tr.name, LETTER_OF_FOOT[tr.foot], src, '%.6f' % t[k], '%.4f' % n[k], '%.4f' % e[k],
                       '%.4f' % d[k], '%.4f' % sh[k] if sh is not None else '', '%.4f' % sv[k] if sv is not None else '']
                if origin is not None:
                    lon, lat, alt = ned_to_geodetic(origin, n[k], e[k], d[k])
                    row += ['%.9f' % lon, '%.9f' % lat, '%.3f' % alt]
                w.writerow(row)
                rows += 1
    return rows


def main(a, cfg):
    if not (a.speed > 0 and math.isfinite(a.speed)):
        fail('--speed must be a positive number, got %r' % a.speed)
    import matplotlib
    if a.output:
        matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    origin = read_site(a.site)
    mon, (t0, t1) = load_log(a.replay, cfg)
    smoothed = {}
    if a.smoothed:
        key = parse_track(a.smoothed_track, mon) if a.smoothed_track else (
            max(mon.tracks, key=lambda k: len(mon.tracks[k].rows)) if mon.tracks else None)
        if key is None:
            fail('%s: no pose in the log to go with --smoothed' % a.replay)
        smoothed[key] = Smoothed(a.smoothed)
    elif a.smoothed_track:
        fail('--smoothed-track goes with --smoothed CSV')
    if a.at is not None and not (0 <= a.at <= t1 - t0):
        fail('--at %g: outside the log (0 .. %.1f s)' % (a.at, t1 - t0))
    T = t0 + (a.at if a.at is not None else t1 - t0)
    tracks = export_tracks(mon, smoothed)
    if a.export_geojson:
        n = write_geojson(a.export_geojson, tracks, origin)
        print('monitor: %d tracks written to %s' % (n, a.export_geojson), file=sys.stderr)
    if a.export_csv:
        n = write_csv(a.export_csv, tracks, origin)
        print('monitor: %d rows written to %s' % (n, a.export_csv), file=sys.stderr)
    fig = plt.figure(figsize=(13, 7.5))
    if a.output:
        mon.draw(fig, T=T, engineer=a.engineer, smoothed=smoothed, window_s=a.window_s)
        fig.savefig(a.output, dpi=90)
    else:
        scrub = Scrubber(fig, mon, t0, t1, T, a, smoothed)
        schedule_exit(fig, a)
        plt.show()
        T = scrub.t0 + scrub.slider.val
    print_state(mon, T, t0)
    write_summary(mon, a.summary)
    if a.layout_json and a.output:
        write_layout(fig, a.layout_json)
    return 0


def print_state(mon, T, t0):
    """The state drawn at T, one line per track (stderr): what a test compares with the log."""
    print('monitor: replay at t = %.3f s' % (T - t0), file=sys.stderr)
    for key, tr in sorted(mon.tracks.items()):
        i = tr.upto(T)
        if i:
            r = tr.rows[i - 1]
            print('monitor: track %s at %.3f s: %.3f %.3f %.3f' % (tr.label(), r[0], r[1], r[2], r[3]), file=sys.stderr)
    for e in mon.active_at(T):
        print('monitor: alert: %s' % e.text, file=sys.stderr)
    for e in mon.alert_log:
        if not e.repeat:
            print('monitor: at %.1f s %s: %s' % (e.t_s - t0, 'raised' if e.active else 'cleared', e.text), file=sys.stderr)


class Scrubber:
    """The replay window: the view above, a time slider below, keys and a play timer."""

    def __init__(self, fig, mon, t0, t1, T, a, smoothed):
        from matplotlib.widgets import Slider
        self.fig, self.mon, self.t0, self.t1, self.a, self.smoothed = fig, mon, t0, t1, a, smoothed
        self.view, bottom = fig.subfigures(2, 1, height_ratios=[15, 1])
        ax = bottom.add_axes([0.08, 0.2, 0.84, 0.6])
        self.slider = Slider(ax, 't [s]', 0.0, t1 - t0, valinit=T - t0)
        self.slider.on_changed(lambda v: self.redraw())
        self.playing = False
        fig.canvas.mpl_connect('key_press_event', self.key)
        self.timer = fig.canvas.new_timer(interval=100)
        self.timer.add_callback(self.play)
        self.timer.start()
        self.redraw()

    def redraw(self):
        self.mon.draw(self.view, T=self.t0 + self.slider.val, engineer=self.a.engineer, smoothed=self.smoothed,
                      window_s=self.a.window_s)
        self.fig.canvas.draw_idle()

    def seek(self, dt):
        self.slider.set_val(min(max(self.slider.val + dt, 0.0), self.t1 - self.t0))

    def key(self, ev):
        steps = {'left': -5.0, 'right': 5.0, 'down': -30.0, 'up': 30.0}
        if ev.key in steps:
            self.seek(steps[ev.key])
        elif ev.key == ' ':
            self.playing = not self.playing
        elif ev.key == 'home':
            self.slider.set_val(0.0)
        elif ev.key == 'end':
            self.slider.set_val(self.t1 - self.t0)

    def play(self):
        if self.playing:
            if self.slider.val >= self.t1 - self.t0:
                self.playing = False
            else:
                self.seek(0.1 * self.a.speed)
