"""Drawing of the commander's view (tools/monitor): the alert banner, every wearer's track on the
plan with a label at the current position, the status table, and with --engineer the heading and
stance/detector panels of one track over a time window, decimated (a 10-minute replay is 250 000
detector points: drawn whole as lines they were a black block). The state comes from a
monitor.Monitor; nothing here decides an alert."""
import math
import time
from collections import deque

from . import alerts as al
from .monitor import BANNER_CALM, BANNER_RED, LETTER_OF_FOOT, PALETTE, PLOT_POINTS

STATE_COLOURS = {'man down': BANNER_RED, 'standing': (0.85, 0.45, 0.0), 'link lost': (0.85, 0.45, 0.0)}
SMOOTHED_COLOUR = 'k'
TABLE_PT = 6.5  # the live table's monospace font size


def decimate(seq, n):
    """Every k-th element so that at most about n remain, always with the last one."""
    if len(seq) <= n:
        return list(seq)
    k = int(math.ceil(len(seq) / float(n)))
    out = list(seq[::k])
    if out[-1] is not seq[-1]:
        out.append(seq[-1])
    return out


def wearer_colours(mon):
    return {wid: PALETTE[i % len(PALETTE)] for i, wid in enumerate(sorted(mon.wearers()))}


def _banner(fig, mon, T, layout):
    ax = fig.add_axes([0, 0.925, 1, 0.075])
    ax.set_axis_off()
    act = [e for e in mon.active_at(T) if e.kind != al.STANDING] + \
          [e for e in mon.active_at(T) if e.kind == al.STANDING]
    serious = [e for e in act if e.kind != al.STANDING]
    colour = BANNER_RED if serious else ((0.95, 0.75, 0.35) if act else BANNER_CALM)
    from matplotlib.patches import Rectangle
    ax.add_patch(Rectangle((0, 0), 1, 1, transform=ax.transAxes, facecolor=colour, edgecolor='none',
                           antialiased=False))
    if act:
        text = '  |  '.join(e.text for e in act[:3]) + ('  (+%d more)' % (len(act) - 3) if len(act) > 3 else '')
        ax.text(0.01, 0.5, 'ALERT  ' + text if serious else text, transform=ax.transAxes, va='center',
                fontsize=11, fontweight='bold', color='white' if serious else 'black')
    else:
        ax.text(0.01, 0.5, 'no alerts', transform=ax.transAxes, va='center', fontsize=11)
    layout['banner_axes'] = ax
    layout['banner_colour'] = colour
    layout['alerts'] = [e.text for e in act]


def _plan(ax, mon, T, smoothed, colours, layout):
    markers = []
    for (wid, foot), tr in sorted(mon.tracks.items()):
        i = tr.upto(T)
        c = colours[wid]
        sm = smoothed.get((wid, foot))
        if sm is not None:
            t_board = tr.rows[i - 1][0] if i else -math.inf
            j = sm.upto(t_board)
            if j:
                ax.plot(decimate(sm.e[:j], PLOT_POINTS), decimate(sm.n[:j], PLOT_POINTS), '-',
                        color=SMOOTHED_COLOUR, lw=1.2, label='smoothed' if not markers else None)
        if not i:
            continue
        rows = decimate(tr.rows[:i], PLOT_POINTS)
        ax.plot([r[2] for r in rows], [r[1] for r in rows], '-' if foot != 2 else '--', color=c, lw=1.0)
        last = tr.rows[i - 1]
        ax.plot([last[2]], [last[1]], 'o', ms=10, color=c, mec=c, zorder=5)
        mid = rows[len(rows) // 2]
        markers.append({'label': tr.label(), 'wid': wid, 'foot': LETTER_OF_FOOT[foot], 'en': (last[2], last[1]),
                        'mid': (mid[2], mid[1]), 'colour': c})
        if any(k[0] == wid and k[1] > foot and mon.tracks[k].upto(T) for k in mon.tracks):
            continue  # one label per wearer, at its last foot
        fl = (' F%+d' % last[10]) if last[11] > 0 else ''
        ax.annotate(tr.label().split('/')[0] + fl, (last[2], last[1]), xytext=(7, 7), textcoords='offset points', fontsize=8,
                    zorder=6, bbox=dict(boxstyle='round,pad=0.15', fc='white', ec=c, alpha=0.85))
    ax.set_xlabel('east [m]')
    ax.set_ylabel('north [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, lw=0.3)
    if any(smoothed.values()):
        ax.legend(loc='lower right', fontsize='small')
    layout['plan_axes'] = ax
    layout['markers'] = markers


def _table(ax, mon, T, colours, fontsize):
    ax.set_axis_off()
    cols = [('name', 13), ('state', 17), ('floor', 10), ('hdg σ', 7), ('fix', 6), ('IMUs', 10),
            ('link', 12), ('batt', 5)]
    head = ''.join(n.ljust(w) for n, w in cols)
    ax.text(0, 1, head, transform=ax.transAxes, family='monospace', fontsize=fontsize, va='top', fontweight='bold')
    rows = mon.status_rows(T)
    step = min(0.045, 0.95 / max(1, len(rows) + 1))
    for k, r in enumerate(rows):
        state = r['state'] + ('' if r['state'] in ('unknown', 'moving') else ' %.0f s' % r['since_s'])
        cells = [r['name'] + '/' + r['feet'], state, r['floor'], r['sigma'], r['fix'], r['imu'], r['link'], r['battery']]
        line = ''.join(str(v)[:w - 1].ljust(w) for v, (_, w) in zip(cells, cols))
        colour = STATE_COLOURS.get(r['state'], 'black')
        ax.text(0, 1 - step * (k + 1), line, transform=ax.transAxes, family='monospace', fontsize=fontsize,
                va='top', color=colour)
        ax.plot([-0.02], [1 - step * (k + 1) - step / 3], 's', ms=6, color=colours[r['wid']],
                transform=ax.transAxes, clip_on=False)


def _engineer(fig, mon, T, window_s, rect_yaw, rect_flags):
    tr = mon.main_track()
    ax_yaw = fig.add_axes(rect_yaw)
    ax_flags = fig.add_axes(rect_flags, sharex=ax_yaw)
    if tr is None:
        return
    i = tr.upto(T)
    rows = tr.rows[:i]
    if not rows:
        return
    t_end = rows[-1][0]
    t0 = t_end - window_s
    lo = next((k for k in range(len(rows) - 1, -1, -1) if rows[k][0] < t0), -1) + 1
    win = decimate(rows[lo:], 3000)
    t = [r[0] for r in win]
    ax_yaw.plot(t, [math.degrees(r[4]) for r in win], '.', ms=1.5)
    ax_yaw.set_ylim(-185, 185)
    ax_yaw.set_ylabel('heading [deg]')
    ax_yaw.set_title('%s, last %.0f s' % (tr.label(), window_s), fontsize='small')
    sig = [(r[0], r[9]) for r in win if r[9] is not None]
    if sig:
        ax_sig = ax_yaw.twinx()
        ax_sig.plot([s[0] for s in sig], [s[1] for s in sig], 'r', lw=0.8)
        ax_sig.set_ylabel('heading σ [deg]', color='r')
        ax_sig.set_ylim(bottom=0)
    ax_flags.step(t, [r[5] for r in win], where='post', label='stance', lw=0.8)
    ax_flags.step(t, [1.1 * r[6] for r in win], where='post', label='qsf', lw=0.8)
    ax_flags.set_ylim(-0.1, 1.6)
    ax_flags.set_ylabel('flags')
    ax_flags.set_xlabel('t [s]')
    handles, labels = ax_flags.get_legend_handles_labels()
    det = [d for d in mon.detector if t0 <= d[0] <= t_end] if tr.wid == 0 else []
    if det:
        det = decimate(det, 3000)
        ax_det = ax_flags.twinx()
        td = [d[0] for d in det]
        h1, = ax_det.semilogy(td, [max(d[1], 1e-12) for d in det], color='0.4', lw=0.5, label='SHOE')
        h2, = ax_det.semilogy(td, [max(d[2], 1e-12) for d in det], 'r', lw=0.7, label='threshold')
        handles += [h1, h2]
        labels += ['SHOE', 'threshold']
    ax_flags.legend(handles, labels, loc='upper left', fontsize='x-small', ncol=4, framealpha=0.8)
    ax_flags.set_xlim(max(t0, rows[0][0]), t_end)


def draw(mon, fig, T, engineer, smoothed, window_s):
    fig.clear()
    layout = {}
    colours = wearer_colours(mon)
    _banner(fig, mon, T, layout)
    n_w = len(mon.wearers())
    fs = 8 if n_w <= 12 else (6.5 if n_w <= 25 else 5)
    if engineer:
        ax_plan = fig.add_axes([0.05, 0.07, 0.40, 0.82])
        _table(fig.add_axes([0.5, 0.58, 0.49, 0.33]), mon, T, colours, min(fs, 7))
        _engineer(fig, mon, T, window_s, [0.53, 0.33, 0.40, 0.2], [0.53, 0.07, 0.40, 0.2])
    else:
        ax_plan = fig.add_axes([0.05, 0.07, 0.42, 0.83])
        _table(fig.add_axes([0.505, 0.07, 0.49, 0.83]), mon, T, colours, fs)
    _plan(ax_plan, mon, T, smoothed, colours, layout)
    span = ''
    if T is not None:
        span = ', t = %.1f s' % (T - mon.t_origin)
    ax_plan.set_title('%d wearers, %d tracks%s' % (n_w, len(mon.tracks), span), fontsize='medium')
    fig.canvas.figure._insole_layout = layout  # the root figure (fig may be the replay's subfigure)
    return layout


def layout(fig):
    """Pixel positions (image rows from the top) of the banner and of each track's current-position
    marker in the last drawn frame, with their colours: what the screenshot test looks for."""
    from matplotlib.colors import to_rgb
    fig.canvas.draw()
    lay = getattr(fig, '_insole_layout', {})
    W, H = fig.bbox.width, fig.bbox.height  # display pixels (Tk may scale the figure's dpi)
    out = {'size': [W, H], 'markers': [], 'alerts': lay.get('alerts', [])}
    if 'banner_axes' in lay:
        x0, y0, x1, y1 = lay['banner_axes'].get_window_extent().extents
        out['banner'] = [x0, H - y1, x1, H - y0]
        out['banner_colour'] = [int(round(255 * c)) for c in to_rgb(lay['banner_colour'])]
    ax = lay.get('plan_axes')
    for m in lay.get('markers', []):
        x, y = ax.transData.transform(m['en'])
        xm, ym = ax.transData.transform(m['mid'])
        out['markers'].append({'label': m['label'], 'xy': [float(x), float(H - y)], 'mid': [float(xm), float(H - ym)],
                               'colour': [int(round(255 * c)) for c in to_rgb(m['colour'])]})
    if ax is not None:
        x0, y0, x1, y1 = ax.get_window_extent().extents
        out['plan'] = [x0, H - y1, x1, H - y0]
    return out


class FastView:
    """The live commander's view drawn incrementally, so that it keeps up with a crew (80 streams
    at 50 Hz: the full redraw of draw() takes about a second a frame, nearly all of it laying out
    and rendering the glyphs of the table; docs/results.md#monitor).
    - The plan's axes, ticks and grid, the table and the banner are a cached background, laid out
      again only when the plan's limits must grow; a table row or the banner is re-rendered only
      when its text changes (the link column is coarse for that: "ok 50 Hz" while the link is fresh).
    - Every frame: the background is restored, and the tracks (one LineCollection), the current
      positions (one scatter) and the name labels are drawn over it.
    The live monitor's receiver thread (Monitor.start_receiver) goes on taking messages while a
    frame is drawn: snapshot() copies what a frame shows under the monitor's lock, render() draws
    it without the lock; a frame that takes long only makes the frames fewer."""

    LIVE_POINTS = 250  # per track (the LineCollection of 80 tracks x 400 points was 20 ms a frame)
    MAX_ROWS = 48
    ROWS_PER_FRAME = 12  # table rows re-rendered a frame at most (48 rows: each at most 0.4 s stale at 10 frames/s)

    def __init__(self, fig, mon):
        from matplotlib.collections import LineCollection
        from matplotlib.patches import Rectangle
        self.fig, self.mon = fig, mon
        fig.clear()
        self.ax_banner = fig.add_axes([0, 0.925, 1, 0.075])
        self.ax_banner.set_axis_off()
        self.banner = Rectangle((0, 0), 1, 1, transform=self.ax_banner.transAxes, facecolor=BANNER_CALM,
                                edgecolor='none', antialiased=False, animated=True)
        self.ax_banner.add_patch(self.banner)
        self.banner_text = self.ax_banner.text(0.01, 0.5, 'no alerts', transform=self.ax_banner.transAxes,
                                               va='center', fontsize=11, fontweight='bold', animated=True)
        self.ax = fig.add_axes([0.05, 0.07, 0.42, 0.83])
        self.ax.set_xlabel('east [m]')
        self.ax.set_ylabel('north [m]')
        self.ax.grid(True, lw=0.3)
        self.ax.set_aspect('equal', adjustable='box')
        self.lines = LineCollection([], linewidths=1.0, animated=True)
        self.ax.add_collection(self.lines)
        self.dots = self.ax.scatter([], [], s=70, zorder=5, animated=True)
        self.labels = []
        self.ax_t = fig.add_axes([0.505, 0.07, 0.49, 0.83])
        self.ax_t.set_axis_off()
        self.ax_t.set_xlim(0, 1)
        self.ax_t.set_ylim(0, 1)
        step = 0.95 / self.MAX_ROWS
        self.header = '%-13s%-17s%-10s%-7s%-6s%-10s%-13s%s' % (
            'name', 'state', 'floor', 'hdg σ', 'fix', 'IMUs', 'link', 'batt')
        self.rows = []
        for k in range(self.MAX_ROWS):
            y = 1 - step * (k + 1)
            bg = Rectangle((0, y - step), 1, step, facecolor='white', edgecolor='none', animated=True)
            self.ax_t.add_patch(bg)
            self.rows.append((bg, y))
        self.row_text = [None] * self.MAX_ROWS
        self.row_cursor = 0
        self.full_redraws = 0  # frames that laid out the whole figure again (the plan's limits grew)
        self.banner_state = None
        self.limits = None
        self.background = None
        self.sprites = {}
        self.frame_at = deque(maxlen=21)
        self.glyphs, self.glyph_dpi = {}, None

    def _row(self, r):
        state = r['state'] + ('' if r['state'] in ('unknown', 'moving') else ' %.0f s' % r['since_s'])
        link = r['link']
        if r.get('age_s') is not None:
            # the slower foot's pose rate to 10 Hz: a text that changes only when the link does
            link = ('ok %d Hz' % (10 * round(r['pose_hz'] / 10.0))) if r['age_s'] < 1.0 else 'late %.0f s' % r['age_s']
        return '%-13s%-17s%-10s%-7s%-6s%-10s%-13s%s' % (
            (r['name'] + '/' + r['feet'])[:12], state[:16], r['floor'][:9], r['sigma'][:6], r['fix'][:5],
            r['imu'][:9], link[:12], r['battery']), STATE_COLOURS.get(r['state'], 'black')

    def update(self):
        """Copy the state, draw the frame; returns the latency samples pending when the state was
        copied (the frame that shows them is drawn when this returns)."""
        with self.mon.lock:
            state = self.snapshot()
        return self.render(state)

    def snapshot(self):
        """What the frame shows, copied from the monitor (call it holding mon.lock)."""
        import numpy as np
        mon = self.mon
        colours = wearer_colours(mon)
        segs, cols, pts, labs = [], [], [], {}
        for (wid, foot), tr in sorted(mon.tracks.items()):
            if not tr.rows:
                continue
            last = tr.last or tr.rows[-1]
            k = max(1, -(-tr.n_en // self.LIVE_POINTS))
            seg = tr.en[:tr.n_en:k]
            if (tr.n_en - 1) % k:
                seg = np.vstack([seg, tr.en[tr.n_en - 1:tr.n_en]])
            if last is not tr.rows[-1]:  # the newest pose, not kept in the track: the line ends there
                seg = np.vstack([seg, [(last[2], last[1])]])
            segs.append(seg.copy())
            cols.append(colours[wid])
            pts.append((last[2], last[1]))
            labs[wid] = (last[2], last[1], tr.label().split('/')[0] + ((' F%+d' % last[10]) if last[11] > 0 else ''),
                         colours[wid])
        rows = mon.status_rows()
        act = mon.active_at(None)
        pending = mon.latency.take() if mon.latency is not None else None
        n_w, n_t = len(mon.wearers()), len(mon.tracks)
        return {'segs': segs, 'cols': cols, 'pts': pts, 'labs': labs, 'rows': rows, 'act': act,
                'pending': pending, 'n_w': n_w, 'n_t': n_t, 'missed': mon.poses_missed, 'shed': mon.poses_shed,
                'poses': mon.counts.get('INSOLE_POSE', 0)}

    def render(self, st):
        """Draw a snapshot(); returns its latency samples."""
        import numpy as np
        segs, cols, pts, labs, rows, act = st['segs'], st['cols'], st['pts'], st['labs'], st['rows'], st['act']
        pending, n_w, n_t = st['pending'], st['n_w'], st['n_t']
        canvas = self.fig.canvas
        serious = [e for e in act if e.kind != al.STANDING]
        banner = (BANNER_RED if serious else ((0.95, 0.75, 0.35) if act else BANNER_CALM),
                  ('ALERT  ' if serious else '') + ('  |  '.join(e.text for e in (serious + [
                      e for e in act if e.kind == al.STANDING])[:3]) + ('  (+%d more)' % (len(act) - 3) if len(act) > 3 else '')
                      if act else 'no alerts'), 'white' if serious else 'black')
        title = '%d wearers, %d tracks (live)' % (n_w, n_t)
        # (the title is drawn every frame from the glyphs: a wearer joining redraws nothing else)
        full = self.background is None or self._limits(segs)
        if full:
            self.full_redraws += 1
            canvas.draw()  # everything not animated: axes, ticks, grid, table header
            self.row_text = [None] * self.MAX_ROWS
            self.banner_state = None
            self.background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self.background)
        changed = False
        if banner != self.banner_state:  # the banner and a table row: re-rendered into the background
            self.banner.set_facecolor(banner[0])
            self.banner_text.set_text(banner[1])
            self.banner_text.set_color(banner[2])
            self.ax_banner.draw_artist(self.banner)
            self.ax_banner.draw_artist(self.banner_text)
            self.banner_state = banner
            changed = True
        # the table's rows whose text changed, re-rendered at most ROWS_PER_FRAME a frame (a row's
        # glyphs cost milliseconds: 40 wearers' "stopped 12 s" change every second): a row whose
        # state (its colour) changed first, the others in turn; all of them after a full redraw
        want = [self._row(rows[k]) if k < len(rows) else ('', 'black') for k in range(self.MAX_ROWS)]
        stale = [k for k in range(self.MAX_ROWS) if want[k] != self.row_text[k]]
        if not full:
            stale.sort(key=lambda k: (self.row_text[k] is not None and want[k][1] == self.row_text[k][1],
                                      (k - self.row_cursor) % self.MAX_ROWS))
            stale = stale[:self.ROWS_PER_FRAME]
        renderer = canvas.get_renderer()
        gc = renderer.new_gc()
        if full:
            self._text_at(renderer, gc, self.ax_t.transData.transform((0, 1)), self.header, 'black')
        for k in stale:
            bg, y = self.rows[k]
            self.ax_t.draw_artist(bg)
            self._text_at(renderer, gc, self.ax_t.transData.transform((0, y)), want[k][0], want[k][1])
            self.row_text[k] = want[k]
            self.row_cursor = (k + 1) % self.MAX_ROWS
            changed = True
        if changed:
            self.background = canvas.copy_from_bbox(self.fig.bbox)
        self.lines.set_segments(segs)
        self.lines.set_colors(cols)
        self.dots.set_offsets(np.array(pts) if pts else np.zeros((0, 2)))
        self.dots.set_facecolors(cols)
        self.dots.set_edgecolors(cols)
        self.ax.draw_artist(self.lines)
        self.ax.draw_artist(self.dots)
        off = 7 * self.fig.dpi / 72.0
        box = self.ax.get_window_extent()
        for x, y, text, c in labs.values():
            img = self._sprite(text, c)
            px, py = self.ax.transData.transform((x, y))
            px, py = px + off, py + off
            if box.x0 <= px and px + img.shape[1] <= box.x1 and box.y0 <= py and py + img.shape[0] <= box.y1:
                renderer.draw_image(gc, px, py, img)
        # the receiving figures, bottom right: the frame rate and the poses the monitor did not get
        self.frame_at.append(time.monotonic())
        fps = ((len(self.frame_at) - 1) / (self.frame_at[-1] - self.frame_at[0])
               if len(self.frame_at) > 1 and self.frame_at[-1] > self.frame_at[0] else 0.0)
        box = self.ax.get_window_extent()
        self._text_at(renderer, gc, (box.x0, box.y1 + 2.2 * self.cell[1]), title, 'black')
        seen = st['poses'] + st['missed']
        self._text_at(renderer, gc, self.fig.transFigure.transform((0.505, 0.035)), '%.1f frames/s   poses missed %d (%.2f %%)%s' % (
            fps, st['missed'], 100.0 * st['missed'] / seen if seen else 0.0,
            ', %d of them shed (behind)' % st['shed'] if st['shed'] else ''), '0.3')
        gc.restore()
        if hasattr(canvas, 'blit') and canvas.supports_blit:
            canvas.blit(self.fig.bbox)
        self.fig._insole_layout = {'banner_axes': self.ax_banner, 'banner_colour': banner[0], 'alerts': [e.text for e in act],
                                   'plan_axes': self.ax,
                                   'markers': [{'label': '', 'en': p, 'mid': tuple(sg[len(sg) // 2]), 'colour': c}
                                               for p, c, sg in zip(pts, cols, segs)]}
        return pending

    def _glyph(self, ch):
        """One character of the table's monospace font as an alpha mask in a fixed cell (rendered
        once; the table and the figures line are composed from these: matplotlib lays out and
        renders every glyph of a text at each draw, milliseconds a row)."""
        import numpy as np
        dpi = self.fig.dpi
        if dpi != self.glyph_dpi:
            self.glyphs, self.glyph_dpi = {}, dpi
            self.cell = (max(1, int(round(TABLE_PT * 0.602 * dpi / 72.0))), int(math.ceil(TABLE_PT * 1.35 * dpi / 72.0)))
        g = self.glyphs.get(ch)
        if g is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            w, h = self.cell
            f = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
            f.patch.set_alpha(0)
            f.text(0.0, 0.27, ch, fontsize=TABLE_PT, family='monospace', color='black', va='baseline')
            cv = FigureCanvasAgg(f)
            cv.draw()
            g = self.glyphs[ch] = np.asarray(cv.buffer_rgba())[:h, :w, 3].copy()
        return g

    def _text_at(self, renderer, gc, xy_top_left, text, colour):
        """Draw monospace text from the glyph cache, its top left at display point xy."""
        import numpy as np
        from matplotlib.colors import to_rgb
        if not text:
            return
        mask = np.hstack([self._glyph(c) for c in text])
        img = np.empty(mask.shape + (4,), dtype=np.uint8)
        img[..., :3] = [int(round(255 * c)) for c in to_rgb(colour)]
        img[..., 3] = mask
        renderer.draw_image(gc, xy_top_left[0], xy_top_left[1] - mask.shape[0], img[::-1])

    def _sprite(self, text, colour):
        """The name label as an RGBA image, rendered once per text and colour (matplotlib lays
        out and renders a text's glyphs anew at every draw: 40 labels were half of a frame)."""
        key = (text, colour)
        img = self.sprites.get(key)
        if img is None:
            import numpy as np
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            f = Figure(figsize=(3, 0.4), dpi=self.fig.dpi)
            f.patch.set_alpha(0)
            f.text(0.0, 0.1, text, fontsize=7, color=colour)
            cv = FigureCanvasAgg(f)
            cv.draw()
            a = np.asarray(cv.buffer_rgba())
            cols = np.nonzero(a[:, :, 3].max(axis=0))[0]
            rows = np.nonzero(a[:, :, 3].max(axis=1))[0]
            img = a[rows[0]:rows[-1] + 1, :cols[-1] + 2][::-1].copy() if cols.size else a[:1, :1].copy()
            self.sprites[key] = img
        return img

    def _limits(self, segs):
        """Grow the plan's limits when a track leaves them (True: they changed)."""
        if not segs:
            return False
        import numpy as np
        allp = np.concatenate(segs)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        if self.limits is not None:
            (x0, x1), (y0, y1) = self.limits
            if x0 <= lo[0] and hi[0] <= x1 and y0 <= lo[1] and hi[1] <= y1:
                return False
        # a margin of 30 % of the span each side: a crew spreading out from its start point lays
        # the figure out again (a full redraw, the live view's costliest frame) each time it grows
        # by 60 %, a few times over a mission
        span = max(hi[0] - lo[0], hi[1] - lo[1], 20.0)
        c = (lo + hi) / 2
        half = 0.8 * span
        self.limits = ((c[0] - half, c[0] + half), (c[1] - half, c[1] + half))
        self.ax.set_xlim(*self.limits[0])
        self.ax.set_ylim(*self.limits[1])
        return True
