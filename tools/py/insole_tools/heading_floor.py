"""Diagnostic: how much of a trajectory's landmark error is heading, how much is step length.

Takes the truth CSV and landmark CSV of `insole sim` and a trajectory CSV of `insole replay`.
Cuts the trajectory at the middle of each detected stance, pairs each step with the true one
over the same interval, and rebuilds the walk twice: with the estimated step lengths and the true
step directions ("perfect heading": the floor that no heading aid can go below) and with the true
lengths and the estimated directions. Prints the landmark errors of the three, the step-length
ratio (distance scale) and the along-/cross-track split of the estimated errors. Diagnostic only:
nothing of it feeds the navigator.

    python tools/py/insole_tools/heading_floor.py TRUTH.csv TRAJ.csv LANDMARKS.csv
"""
import sys

import numpy as np

from score import wrap_pi


def load(path):
    with open(path) as f:
        hdr = f.readline().strip().split(",")
    a = np.loadtxt(path, delimiter=",", skiprows=1, usecols=range(min(len(hdr), 12)))
    return {h: a[:, i] for i, h in enumerate(hdr[:12])}


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    tr, es = load(argv[1]), load(argv[2])
    s = es["stance"] > 0.5
    d = np.diff(s.astype(int))
    on, off = np.where(d == 1)[0] + 1, np.where(d == -1)[0] + 1
    if s[0]:
        on = np.r_[0, on]
    off = off[off > on[0]]
    n = min(len(on), len(off))
    on, off = on[:n], off[:n]
    keep = (off - on) >= 40  # >= 0.1 s at 400 Hz: a real stance
    on, off = on[keep], off[keep]
    tm = 0.5 * (es["t"][on] + es["t"][off - 1])
    ex, ey = np.interp(tm, es["t"], es["x"]), np.interp(tm, es["t"], es["y"])
    tx, ty = np.interp(tm, tr["t"], tr["x"]), np.interp(tm, tr["t"], tr["y"])
    le, lt = np.hypot(np.diff(ex), np.diff(ey)), np.hypot(np.diff(tx), np.diff(ty))
    he, ht = np.arctan2(np.diff(ey), np.diff(ex)), np.arctan2(np.diff(ty), np.diff(tx))
    m = lt > 0.3
    r = le[m] / lt[m]
    print(f"steps {m.sum()}, step length est/true: mean {r.mean():.4f} std {r.std():.4f}; "
          f"distance est {le.sum():.1f} m, true {lt.sum():.1f} m")
    dirr = np.degrees(wrap_pi(he - ht))[m]
    print(f"step direction error: mean {dirr.mean():+.2f} deg, RMS {np.sqrt(np.mean(dirr ** 2)):.2f} deg")

    def rebuild(L, th):
        return (np.r_[tx[0], tx[0] + np.cumsum(L * np.cos(th))], np.r_[ty[0], ty[0] + np.cumsum(L * np.sin(th))])

    L = np.genfromtxt(argv[3], delimiter=",", names=True, dtype=None, encoding=None)
    lt_, lx, ly = (np.atleast_1d(np.asarray(L[k], float)) for k in ("t", "x", "y"))
    for name, (X, Y) in (("estimated", (ex, ey)), ("perfect heading (est. lengths)", rebuild(le, ht)),
                         ("perfect lengths (est. headings)", rebuild(lt, he))):
        e = np.hypot(np.interp(lt_, tm, X) - lx, np.interp(lt_, tm, Y) - ly)
        print(f"{name:32s} landmarks mean {e.mean():.3f} m, max {e.max():.3f} m")
    i = np.searchsorted(tm, lt_).clip(1, len(tm) - 1)
    ux, uy = tx[i] - tx[i - 1], ty[i] - ty[i - 1]
    nn = np.hypot(ux, uy)
    ux, uy = ux / nn, uy / nn
    dx, dy = np.interp(lt_, tm, ex) - lx, np.interp(lt_, tm, ey) - ly
    al, cr = dx * ux + dy * uy, -dx * uy + dy * ux
    print(f"estimated at the landmarks: along-track mean |.| {np.abs(al).mean():.3f} m (signed {al.mean():+.3f}), "
          f"cross-track mean |.| {np.abs(cr).mean():.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
