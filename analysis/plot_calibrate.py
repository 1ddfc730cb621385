"""Plot a dem_calibrate run: each target's achieved value against the evaluation.

usage: via `drillsim plot RUN_DIR` (analysis/plot.py), which calls write_figures.

Writes dem_calibrate_history: one panel per target, achieved ± SE (the seeds' scatter) of every
evaluation in the order of request, coloured by stage (design, optimizer, sensitivity), the
target ± tolerance as a band and the best point ringed; a last panel with the misfit J on a log
scale. The best point is the search's (/dem_calibrate/best/parameters). Targets and tolerances come from RUN_DIR/summary.json (the columns of
/dem_calibrate/history/achieved follow its `targets` list: value, SE per target, then J and
the failed rigs). Units: MPa / GPa for *_Pa targets, degrees for *_deg.
"""

import json
import os

import numpy as np

STAGE_COLOURS = {"design": "tab:blue", "start": "tab:blue", "optimizer": "tab:orange", "sensitivity": "tab:grey"}


def note(msg):
    import sys
    sys.stderr.write("plot_calibrate.py: " + msg + "\n")


def scale_of(name, target):
    """(factor, unit label) for displaying a target."""
    if name.endswith("_deg"):
        return 1.0, "deg"
    if name.endswith("_Pa"):
        return (1e-9, "GPa") if abs(target) >= 1e9 else (1e-6, "MPa")
    return 1.0, "-"


def label_of(t):
    name = t["name"]
    if name == "triaxial_peak_Pa" and "confinement_Pa" in t:
        return "triaxial peak σ1 at σ3 = %g MPa" % (t["confinement_Pa"] * 1e-6)
    return name.rsplit("_", 1)[0] if name.endswith(("_Pa", "_deg")) else name


def to_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def best_row(g):
    """Row of the history holding the run's best point (/dem_calibrate/best/parameters; the search's
    best, which the sensitivity points do not compete for), or None."""
    if "best" not in g or "parameters" not in g["best"] or "parameters" not in g["history"]:
        return None
    b = np.asarray(g["best/parameters"][()], dtype=float)
    X = np.asarray(g["history/parameters"][()], dtype=float)
    hits = [i for i in range(len(X)) if X.ndim == 2 and X.shape[1] == b.size and np.array_equal(X[i], b)]
    return hits[0] if hits else None


def write_figures(h5, out, run_dir=None):
    """Draw the calibration history into out (runfiles.FigureDir); True when it failed."""
    import matplotlib.pyplot as plt  # the caller has chosen the backend
    g = h5.get("dem_calibrate")
    if g is None or "history" not in g or "achieved" not in g["history"]:
        note("%s has no /dem_calibrate/history/achieved: no figure" % h5.filename)
        return False
    summary = os.path.join(run_dir or os.path.dirname(h5.filename), "summary.json")
    try:
        with open(summary) as f:
            targets = json.load(f)["dem_calibrate"]["targets"]
    except (OSError, KeyError, ValueError) as e:
        note("cannot read the targets from %s (%s): no figure" % (summary, e))
        return True
    A = np.asarray(g["history/achieved"][()], dtype=float)
    if A.ndim != 2 or A.shape[1] != 2 * len(targets) + 2:
        note("/dem_calibrate/history/achieved has %s columns, the %d targets need %d" %
             (A.shape[1:] or "no", len(targets), 2 * len(targets) + 2))
        return True
    stages = to_str(g["history/stages"][()]).split(",") if "stages" in g["history"] else ["design"] * len(A)
    J = A[:, 2 * len(targets)]
    best = best_row(g)
    n = len(targets) + 1
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.9 * n + 0.6), sharex=True, squeeze=False)
    x = np.arange(1, len(A) + 1)
    for k, t in enumerate(targets):
        ax = axes[k, 0]
        f, unit = scale_of(t["name"], t["target"])
        v, se = A[:, 2 * k] * f, A[:, 2 * k + 1] * f
        ax.axhspan((t["target"] - t["tolerance"]) * f, (t["target"] + t["tolerance"]) * f, color="tab:green",
                   alpha=0.15, lw=0, label="target ± tolerance")
        ax.axhline(t["target"] * f, color="tab:green", lw=0.8)
        for s in dict.fromkeys(stages):
            m = np.array([st == s for st in stages[:len(A)]])
            ax.errorbar(x[m], v[m], yerr=se[m], fmt="o", ms=4, capsize=2,
                        color=STAGE_COLOURS.get(s, "black"), label=s if k == 0 else None)
        if best is not None:
            ax.plot(x[best], v[best], "o", ms=11, mfc="none", mec="red", label="best" if k == 0 else None)
        ax.set_ylabel("%s [%s]" % (label_of(t), unit), fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=5, loc="best")
    ax = axes[-1, 0]
    ax.semilogy(x, np.where(J > 0, J, np.nan), "k.-", lw=0.8)
    ax.set_ylabel("misfit J", fontsize=8)
    ax.set_xlabel("evaluation (order of request)")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.grid(alpha=0.3, which="both")
    fig.suptitle("dem_calibrate: achieved ± SE per evaluation", fontsize=10)
    fig.tight_layout()
    return out.save_all([("dem_calibrate_history", fig)], note)
