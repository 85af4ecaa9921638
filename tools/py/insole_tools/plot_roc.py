"""ROC figure (the paper's Fig. 8) from the roc.csv of `insole roc`: Pd against Pfa for QSF,
iQSF and the proposed GLRT, with iQSF's and the proposed detector's Pd on curved and straight
steps beside it (the paper's Fig. 13 point: iQSF collapses on curves)."""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("roc_csv")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--pfa", type=float, default=0.05)
    a = ap.parse_args()
    d = np.genfromtxt(a.roc_csv, delimiter=",", names=True, dtype=None, encoding=None)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for name, col in (("qsf", "tab:gray"), ("iqsf", "tab:orange"), ("proposed", "tab:blue")):
        s = d[d["detector"] == name]
        o = np.argsort(s["pfa"])
        ax[0].plot(s["pfa"][o], s["pd"][o], color=col, label=name)
        if name != "qsf":
            ax[1].plot(s["pfa"][o], s["pd_curved"][o], color=col, label=f"{name} curved")
            ax[1].plot(s["pfa"][o], s["pd_straight"][o], color=col, ls="--", label=f"{name} straight")
    for x in ax:
        x.axvline(a.pfa, color="k", lw=0.8, ls=":")
        x.set_xlabel("Pfa")
        x.set_ylabel("Pd")
        x.set_xlim(0, 0.5)
        x.set_ylim(0, 1.02)
        x.grid(alpha=0.3)
        x.legend(loc="lower right", fontsize=8)
    ax[0].set_title(f"ROC against the truth labels {a.title}")
    ax[1].set_title("Pd on curved vs straight steps")
    fig.tight_layout()
    fig.savefig(a.output, dpi=110)
    print(f"plot_roc: wrote {a.output}")


if __name__ == "__main__":
    main()
