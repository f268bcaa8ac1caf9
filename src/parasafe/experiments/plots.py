"""Figures: the force over time of one run (paper Fig. 8 style) and comparisons of several runs.

Every window covers the first touch, the detection and the release of each run shown (a clamping
is detected 0.24-1.5 s after its first touch); detection and release are marked on the curve
they belong to, in its colour, with the release taken from ``metrics.release`` (the one
definition of "released"). Forces (N) and moments (Nm) never share an axis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .metrics import contact_force, holding_force

BEFORE_S = 0.1  # s shown before the first touch (contact.png)
AFTER_S = 0.4  # s shown at least after it
COMPARE_BEFORE_S = 0.02  # s before the first touch (comparison plots)
COMPARE_AFTER_S = 0.3  # s at least after it
MARGIN_S = 0.1  # s shown after the last detection or release
DETECT_MARKER, RELEASE_MARKER = "o", "s"


def window(m: dict, t_end: float, before: float = BEFORE_S, after: float = AFTER_S) -> tuple[float, float]:
    """(t0, t1) s around one run: from ``before`` s before the first touch to at least ``after``
    s after it, and past its detection and release by MARGIN_S; the whole run without contact."""
    t0 = m.get("contact_start_s")
    if t0 is None:
        return 0.0, t_end
    last = max([t0 + after] + [m[k] + MARGIN_S for k in ("detection_s", "release_s") if m.get(k) is not None])
    return t0 - before, min(last, t_end)


def _marker_legend(ax, extra=()):
    handles, labels = ax.get_legend_handles_labels()
    for marker, label in ((DETECT_MARKER, "detection"), (RELEASE_MARKER, "release")):
        handles.append(Line2D([], [], marker=marker, color="0.3", ls="", ms=6))
        labels.append(label)
    return handles + list(extra), labels


def _mark(ax, t: np.ndarray, y: np.ndarray, m: dict, t0: float, color) -> None:
    """Detection and release markers on the curve (t, y) in its colour."""
    for key, marker in (("detection_s", DETECT_MARKER), ("release_s", RELEASE_MARKER)):
        if m.get(key) is None or (key == "release_s" and not m.get("released")):
            continue
        i = min(int(np.searchsorted(t, m[key])), len(t) - 1)
        ax.plot((t[i] - t0) * 1e3, y[i], marker, color=color, ms=7, mec="k", mew=0.6, zorder=5)


def title_of(m: dict) -> str:
    """The run's title: reaction, and whether (and how fast) the contact was released."""
    title = f"{m.get('scenario', '')}: reaction {m['reaction']}"
    if m["contact_start_s"] is None:
        return title + ", no contact"
    if m["released"]:
        return title + (
            f", released {m['reaction_to_release_ms']:.0f} ms after reaction start"
            if m["reaction_to_release_ms"] is not None
            else ", released"
        )
    return title + ", NOT released"


def contact_plot(result, path: Path) -> None:
    """contact.png of one run (``contact_figure``)."""
    fig = contact_figure(result)
    fig.savefig(path, dpi=120)


def contact_figure(result):
    """Contact force and the estimate over time (top), the estimated and true force components in N
    (middle) and the moment in Nm (bottom), with the thresholds; detection and release marked."""
    log, m = result.log, result.metrics
    t = log["t"]
    kind = None if result.scenario.obstacle is None else result.scenario.obstacle.kind
    f = contact_force(log)
    t0 = m["contact_start_s"] if m["contact_start_s"] is not None else 0.0
    a, b = window(m, float(t[-1]))
    w = (t >= a) & (t <= b)
    tt = (t[w] - t0) * 1e3
    fig = Figure(figsize=(7.5, 8.0), constrained_layout=True)
    axes = fig.subplots(3, 1, sharex=True)
    ax = axes[0]
    ax.plot(tt, f[w], color="k", lw=1.6, label="true contact force $f_C$ (force sensor)")
    held, signal = holding_force(log, kind)
    if signal == "squeeze":
        ax.plot(tt, held[w], color="tab:brown", lw=1.0, label="squeeze (both links)")
    ax.plot(
        tt,
        np.linalg.norm(log["F_true"][w, :2], axis=1),
        color="tab:orange",
        lw=1.0,
        ls="--",
        label=r"true force on platform, $\|F_{ext,t}\|$",
    )
    ax.plot(
        tt,
        np.linalg.norm(log["F_hat"][w, :2], axis=1),
        color="tab:blue",
        lw=1.2,
        label=r"estimate $\|\hat F_{ext,t}\|$",
    )
    # detection on the estimate, release on the force the release is judged on
    _mark(ax, t, np.linalg.norm(log["F_hat"][:, :2], axis=1), {**m, "release_s": None}, t0, "tab:blue")
    _mark(ax, t, held, {**m, "detection_s": None}, t0, "tab:brown" if signal == "squeeze" else "k")
    if m.get("reaction_start_s") is not None:
        ax.axvline((m["reaction_start_s"] - t0) * 1e3, color="0.4", lw=0.8, ls=":")
    ax.set_ylabel("force (N)")
    reaction_line = Line2D([], [], color="0.4", lw=0.8, ls=":")
    handles, labels = _marker_legend(ax, [reaction_line])
    ax.legend(handles, labels + ["reaction start"], loc="upper left", fontsize=7)
    ax.set_title(title_of(m), fontsize=10)
    eps_r, eps_g = log["eps_r"], log["eps_g"]
    for ax, axes_j, unit in ((axes[1], (0, 1), "N"), (axes[2], (2,), "Nm")):
        for j, color in zip(axes_j, ("tab:red", "tab:purple") if unit == "N" else ("tab:gray",)):
            name = ("$F_x$", "$F_y$", "$M_z$")[j]
            ax.plot(tt, log["F_hat"][w, j], color=color, lw=1.2, label=f"estimate {name}")
            ax.plot(tt, log["F_true"][w, j], color=color, lw=0.8, ls="--", label=f"true {name}")
        j = axes_j[0]
        for e, ls, lab in ((eps_r[j], ":", r"$\pm\epsilon_r$"), (eps_g[j], "-.", r"$\pm\epsilon_g$")):
            ax.axhline(e, color="k", lw=0.6, ls=ls, label=lab)
            ax.axhline(-e, color="k", lw=0.6, ls=ls)
        ax.set_ylabel(f"wrench on platform ({unit})")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        ax.grid(alpha=0.3)
    axes[2].set_xlabel("time from contact start (ms)" if m["contact_start_s"] is not None else "time (ms)")
    return fig


def compare_plot(
    results: list,
    labels: list[str],
    path: Path,
    title: str,
    normalize: bool = False,
    window_s: float = COMPARE_AFTER_S,
) -> None:
    """The comparison plot (``compare_figure``) written to ``path``."""
    fig = compare_figure(results, labels, title, normalize, window_s)
    fig.savefig(path, dpi=120)


def compare_figure(
    results: list, labels: list[str], title: str, normalize: bool = False, window_s: float = COMPARE_AFTER_S
):
    """Contact force of several runs over time from their contact start, detection and release marked
    in each curve's colour. ``normalize``: absolute force (left) next to the force over each
    run's peak (right). The window covers every run's detection and release."""
    runs = [(r, lab) for r, lab in zip(results, labels) if r.metrics["contact_start_s"] is not None]
    after = window_s
    for r, _ in runs:
        a, b = window(r.metrics, float(r.log["t"][-1]), COMPARE_BEFORE_S, window_s)
        after = max(after, b - r.metrics["contact_start_s"])
    ncols = 2 if normalize else 1
    fig = Figure(figsize=(7.0 * ncols, 4.2), constrained_layout=True)
    axes = fig.subplots(1, ncols, squeeze=False)
    for col in range(ncols):
        ax = axes[0, col]
        for res, label in runs:
            log, m = res.log, res.metrics
            t, f = log["t"], contact_force(log)
            t0 = m["contact_start_s"]
            w = (t >= t0 - COMPARE_BEFORE_S) & (t <= t0 + after)
            scale = f.max() if col == 1 and f.max() > 0 else 1.0
            (line,) = ax.plot((t[w] - t0) * 1e3, f[w] / scale, lw=1.4, label=label)
            kind = None if res.scenario.obstacle is None else res.scenario.obstacle.kind
            held, _ = holding_force(log, kind)
            _mark(ax, t, f / scale, {**m, "release_s": None}, t0, line.get_color())
            _mark(ax, t, held / scale, {**m, "detection_s": None}, t0, line.get_color())
        ax.set_xlabel("time from contact start (ms)")
        ax.set_ylabel("contact force / its peak" if col == 1 else "contact force $f_C$ (N)")
        handles, labs = _marker_legend(ax)
        ax.legend(handles, labs, fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return fig
