"""Locating a drillsim run's files, shared by the plot scripts."""
import json
import os


def find_h5(run_dir, fallback=None):
    """The run's HDF5 file: the one summary.json names (h5_file) if it exists; else the only
    *.h5 in RUN_DIR that is not a DEM snapshot file; else fallback."""
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            name = json.load(f).get("h5_file")
        if name and os.path.exists(os.path.join(run_dir, name)):
            return os.path.join(run_dir, name)
    except (OSError, ValueError):
        pass
    if os.path.isdir(run_dir):
        h5s = sorted(x for x in os.listdir(run_dir) if x.endswith(".h5") and "_snapshots" not in x)
        if len(h5s) == 1:
            return os.path.join(run_dir, h5s[0])
    return fallback


def text(x):
    """An HDF5 string value (bytes or str) as str."""
    return x.decode() if isinstance(x, bytes) else str(x)


def columns(d):
    """A drillsim table (2D dataset with a "columns" attribute) as {column name: 1D array}."""
    import numpy as np
    a = np.atleast_2d(d[()])
    return {text(c): a[:, k] for k, c in enumerate(d.attrs["columns"])}


def _summary(run_dir):
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            return json.load(f)
    except (OSError, ValueError, TypeError):
        return {}


def case_title(h5, run_dir=None):
    """What a figure calls the run: the case's title (root attribute), else its case file's name,
    else the run directory's name."""
    for key in ("title", "case_file"):
        v = text(h5.attrs[key]).strip() if key in h5.attrs else ""
        if v:
            return v if key == "title" else os.path.basename(v)
    s = _summary(run_dir) if run_dir else {}
    if s.get("title") or s.get("case"):
        return s.get("title") or os.path.basename(str(s["case"]))
    return os.path.basename(os.path.normpath(run_dir)) if run_dir else ""


def scene_names(h5):
    """The scenes of a run: root attribute "scenes" (comma-separated), else its top-level groups."""
    if "scenes" in h5.attrs:
        names = [s.strip() for s in text(h5.attrs["scenes"]).split(",") if s.strip()]
        if names:
            return names
    return [k for k in h5 if k != "case" and hasattr(h5[k], "keys")]


def operating_point(h5, run_dir=None):
    """(rpm, WOB [N]) of string_stability's operating point, or (None, None): the scalar datasets
    /string_stability/point/{rpm,wob_N}, else that group's attributes, else summary.json."""
    import numpy as np

    def num(v):
        try:
            x = float(np.asarray(v, dtype=float).reshape(-1)[0])
        except (TypeError, ValueError, IndexError):
            return None
        return x if np.isfinite(x) else None

    g = h5.get("/string_stability/point")
    out = [None, None]
    for k, key in enumerate(("rpm", "wob_N")):
        if g is not None and key in g and not hasattr(g[key], "keys"):
            out[k] = num(g[key][()])
        elif g is not None and key in g.attrs:
            out[k] = num(g.attrs[key])
    if None in out and run_dir:
        pt = (_summary(run_dir).get("string_stability") or {}).get("point") or {}
        out = [out[0] if out[0] is not None else num(pt.get("rpm")),
               out[1] if out[1] is not None else num(pt.get("wob_N"))]
    return tuple(out)


def stamp(fig, case):
    """Put the case in the figure's title: its first line above the figure's own title."""
    if not case:
        return
    sup = getattr(fig, "_suptitle", None)
    own = sup.get_text() if sup is not None else ""
    if own.startswith(case):
        return
    fig.suptitle(case + ("\n" + own if own else ""), fontsize=11 if own else 12)


def save_figure(fig, path, case=None, dpi=150, close=True):
    """Title the figure with the case, lay it out and write it to path (then close it unless
    close is False, for --show)."""
    import warnings
    import matplotlib.pyplot as plt
    stamp(fig, case)
    constrained = fig.get_constrained_layout()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tight_layout cannot always fit colour bars: keep going
        try:
            if not constrained:
                fig.tight_layout()
        except Exception:  # noqa: BLE001 - the figure is still written, only less tidy
            pass
    try:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    finally:
        if close:
            plt.close(fig)
    return path


class FigureDir:
    """Where a plot module writes its figures: the directory, the format, the case for the titles;
    keeps the paths written (in order)."""

    def __init__(self, out_dir, fmt="png", case=None, dpi=150, show=False):
        self.out_dir, self.fmt, self.case, self.dpi, self.show = out_dir, fmt, case, dpi, show
        self.paths = []

    def path(self, name, ext=None):
        os.makedirs(self.out_dir, exist_ok=True)
        return os.path.join(self.out_dir, "%s.%s" % (name, ext or self.fmt))

    def save(self, fig, name):
        p = save_figure(fig, self.path(name), self.case, self.dpi, close=not self.show)
        self.paths.append(p)
        return p

    def save_all(self, figs, note):
        """Save each (name, figure); a failure is noted and the others still saved. Returns True
        when one failed."""
        return draw_each([(name, lambda fig=fig, name=name: self.save(fig, name)) for name, fig in figs], note,
                         "writing %s")


def draw_each(steps, note, what="%s"):
    """Run each (name, callable) in turn; one that raises is noted (what % name) and the others still
    run. Returns True when one failed."""
    failed = False
    for name, step in steps:
        try:
            step()
        except Exception as e:  # noqa: BLE001 - unexpected data must not take the other figures down
            note("%s failed: %s: %s" % (what % name, type(e).__name__, e))
            failed = True
    return failed


def write_and_print(write_figures, h5, run_dir, fmt, show, note, dpi=150, out_dir=None):
    """A plot module's command line: write_figures(h5, FigureDir, run_dir) into out_dir (default
    RUN_DIR/plots), each path printed, the windows opened with --show. Returns the exit code
    (1 when a figure failed)."""
    import sys
    out = FigureDir(out_dir or os.path.join(run_dir, "plots"), fmt, case_title(h5, run_dir), dpi, show)
    failed = write_figures(h5, out, run_dir=run_dir)
    for p in out.paths:
        print(p)
    sys.stdout.flush()
    if show:
        show_figures(note)
    return 1 if failed else 0


def scene_group(h5, name, note):
    """The group /name of an open file, or None (noted) when the file has none."""
    if name not in h5:
        note("%s has no /%s group" % (h5.filename, name))
        return None
    return h5[name]


def show_figures(note):
    """--show: open the figures' windows, or say that there is no display."""
    import matplotlib
    import matplotlib.pyplot as plt
    if matplotlib.get_backend().lower() == "agg":
        note("--show: no interactive display available; figures were only saved")
    else:
        plt.show()


def scene_module_main(argv, description, scene, write_figures, note):
    """The command line of a one-scene plot module: RUN_DIR [--format png|pdf] [--show]; exit 2
    without an HDF5 file or without the scene's group, else write_and_print's code."""
    import argparse
    import h5py
    import matplotlib
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("run_dir")
    ap.add_argument("--format", default="png", choices=["png", "pdf"])
    ap.add_argument("--show", action="store_true")
    a = ap.parse_args(argv)
    if not a.show:
        matplotlib.use("Agg")
    h5 = find_h5(a.run_dir)
    if not h5:
        note("no HDF5 file in " + a.run_dir)
        return 2
    try:
        f = h5py.File(h5, "r")
    except OSError as e:
        note("cannot open %s: %s" % (h5, e))
        return 2
    with f:
        if scene not in f:
            note("%s has no /%s group" % (h5, scene))
            return 2
        return write_and_print(write_figures, f, a.run_dir, a.format, a.show, note)
