"""Figures: the force over time of one run (paper Fig. 8 style) and comparisons of several runs.

Every window covers each shown run's first touch, detection, release and whole contact (a slow
clamping may be detected long after its first touch and press on for seconds). Detection and
release are marked on their curve, in its colour; the release is ``metrics.release``'s, on the
force on the person. Forces (N) and moments (Nm) never share an axis; long titles wrap.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .metrics import RELEASE_FORCE_N, RunMetrics, person_force, sample_at

BEFORE_S = 0.1  # s shown before the first touch (contact.png)
AFTER_S = 0.4  # s shown at least after it
COMPARE_BEFORE_S = 0.02  # s before the first touch (comparison plots)
COMPARE_AFTER_S = 0.3  # s at least after it
MARGIN_S = 0.1  # s shown after the last detection, release or contact
DETECT_MARKER, RELEASE_MARKER = "o", "s"
REACTION_LINE: dict[str, Any] = {"color": "0.4", "lw": 0.8, "ls": ":"}  # the reaction start
TITLE_CHARS = 80  # a title line of a 7-inch figure at 10 pt


def window(
    m: RunMetrics, t_end: float, before: float = BEFORE_S, after: float = AFTER_S, to_end: bool = True
) -> tuple[float, float]:
    """(t0, t1) s around one run: from ``before`` s before the first touch to at least ``after``
    s after it, past its detection, release and the contact's end by MARGIN_S, and (``to_end``)
    to the end of the run while the contact is still on or pressed again; the whole run without
    contact. A comparison of several runs leaves ``to_end`` off: a contact that never ends has no
    end to show, and the other runs' windows decide."""
    t0 = m.contact_start_s
    if t0 is None:
        return 0.0, t_end
    if to_end and (m.terminated is False or m.released is False):
        return t0 - before, t_end  # still pressing at the end, or pressed again: all of it
    ends = [s + MARGIN_S for s in (m.detection_s, m.release_s, m.contact_end_s) if s is not None]
    return t0 - before, min(max([t0 + after] + ends), t_end)


def wrap(title: str, width: int = TITLE_CHARS) -> str:
    return "\n".join(textwrap.wrap(title, width)) or title


def _marker_legend(ax, reaction: bool = False) -> tuple[list, list[str]]:
    """The axes' legend entries, the detection and release markers and (``reaction``) the reaction start's line."""
    handles, labels = ax.get_legend_handles_labels()
    for marker, label in ((DETECT_MARKER, "detection"), (RELEASE_MARKER, "release")):
        handles.append(Line2D([], [], marker=marker, color="0.3", ls="", ms=6))
        labels.append(label)
    if reaction:
        handles.append(Line2D([], [], **REACTION_LINE))
        labels.append("reaction start")
    return handles, labels


def _reaction_start(ax, m: RunMetrics, t0: float) -> None:
    """A vertical line at the reaction's start, on the axis of ms from t0 (s)."""
    if m.reaction_start_s is not None:
        ax.axvline((m.reaction_start_s - t0) * 1e3, **REACTION_LINE)


def _squeeze(ax, tt: np.ndarray, log: dict, w: np.ndarray, label: str) -> None:
    """The squeeze (a clamped object's smaller link force) in the window ``w``, if there was one."""
    if log["squeeze"].size and log["squeeze"].max() > 0.0:
        ax.plot(tt, log["squeeze"].max(axis=1)[w], color="tab:brown", lw=1.0, ls="--", label=label)


def _mark(ax, t: np.ndarray, y: np.ndarray, t0: float, color, detection_s=None, release_s=None) -> None:
    """Detection and release markers on the curve (t, y) in its colour."""
    for at, marker in ((detection_s, DETECT_MARKER), (release_s, RELEASE_MARKER)):
        if at is None:
            continue
        i = sample_at(t, at)
        ax.plot((t[i] - t0) * 1e3, y[i], marker, color=color, ms=7, mec="k", mew=0.6, zorder=5)


def outcome(m: RunMetrics) -> str:
    """How the contact ended, in a few words (``metrics.release`` and ``press_check``)."""
    if m.contact_start_s is None:
        return "no contact"
    if m.released:
        text = (
            f"released {m.reaction_to_release_ms:.0f} ms after reaction start"
            if m.reaction_to_release_ms is not None
            else "released"
        )
    elif m.release_s is not None:
        text = f"NOT released: pressed again with {m.max_force_after_release_N:.1f} N after its release"
    else:
        text = f"NOT released: {m.force_on_person_at_end_N:.1f} N on the person at the end"
    if m.pressed_harder:
        text += (
            f"; the reaction pressed harder ({m.max_force_after_reaction_N:.1f} N after "
            f"{m.force_at_reaction_start_N:.1f} N at its start, allowed {m.allowed_force_after_reaction_N:.1f} N)"
        )
    return text


def title_of(m: RunMetrics) -> str:
    """The run's title: reaction, and whether (and how fast) the contact was released."""
    return f"{m.scenario or ''}: reaction {m.reaction}, {outcome(m)}"


def body_style(name: str) -> dict:
    """Line colour by body (platform, link 1, link 2) and style by chain, apart from the estimate's blue."""
    if name == "platform":
        return {"color": "tab:olive", "ls": "-"}
    chain, link = int(name[5]), int(name[-1])
    return {"color": ("tab:green", "tab:purple")[link - 1], "ls": ("-", "-.", ":")[chain - 1]}


def body_forces(log: dict) -> dict[str, np.ndarray]:
    """Each robot body's force on the person (N per sample, the largest over the obstacles), for the
    bodies that touched it."""
    f = log.get("f_body")
    if f is None or not f.size:
        return {}
    per_body = f.max(axis=1)
    return {str(b): per_body[:, j] for j, b in enumerate(log["bodies"]) if per_body[:, j].max() > 0.0}


def contact_plot(result, path: Path) -> None:
    """contact.png of one run (``contact_figure``)."""
    contact_figure(result).savefig(path, dpi=120)


def contact_figure(result):
    """The forces on the person over time (top: each body's, the squeeze, the true force on the
    platform and the estimate), the estimated and true force components in N (middle) and the
    moment in Nm (bottom), with the thresholds; detection, reaction start and release marked."""
    log, m = result.log, result.metrics
    t = log["t"]
    p = person_force(log)
    t0 = m.contact_start_s if m.contact_start_s is not None else 0.0
    a, b = window(m, float(t[-1]))
    w = (t >= a) & (t <= b)
    tt = (t[w] - t0) * 1e3
    fig = Figure(figsize=(7.5, 8.0), constrained_layout=True)
    axes = fig.subplots(3, 1, sharex=True)
    ax = axes[0]
    ax.plot(tt, p[w], color="k", lw=1.6, label="force on the person (the largest)")
    bodies = body_forces(log)
    if len(bodies) > 1:
        for name, f in bodies.items():
            ax.plot(tt, f[w], lw=0.9, label=name.replace("_", " "), **body_style(name))
    _squeeze(ax, tt, log, w, "squeeze (both links)")
    true_norm, estimate_norm = (np.linalg.norm(log[k][:, :2], axis=1) for k in ("F_true", "F_hat"))
    ax.plot(tt, true_norm[w], color="tab:orange", lw=1.0, ls="--", label=r"true force on platform, $\|F_{ext,t}\|$")
    ax.plot(tt, estimate_norm[w], color="tab:blue", lw=1.2, label=r"estimate $\|\hat F_{ext,t}\|$")
    # detection on the estimate, release on the force on the person
    _mark(ax, t, estimate_norm, t0, "tab:blue", detection_s=m.detection_s)
    _mark(ax, t, p, t0, "k", release_s=m.release_s)
    _reaction_start(ax, m, t0)
    ax.set_ylabel("force (N)")
    ax.legend(*_marker_legend(ax, reaction=True), loc="upper left", fontsize=7)
    ax.set_title(wrap(title_of(m)), fontsize=10)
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
    axes[2].set_xlabel("time from contact start (ms)" if m.contact_start_s is not None else "time (ms)")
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
    compare_figure(results, labels, title, normalize, window_s).savefig(path, dpi=120)


def _compared(results: list, labels: list[str], window_s: float) -> tuple[list, float]:
    """(the (run, label) pairs with a contact, s after the contact start that covers every one's
    detection, release and contact; for a contact still on at the end, its last crossing of the
    release force (where what stays on the person begins) and MARGIN_S after it)."""
    runs = [(r, lab) for r, lab in zip(results, labels) if r.metrics.contact_start_s is not None]
    after = window_s
    for r, _ in runs:
        m, t = r.metrics, r.log["t"]
        a, b = window(m, float(t[-1]), COMPARE_BEFORE_S, window_s, to_end=False)
        after = max(after, b - m.contact_start_s)
        if m.terminated is False or m.released is False:
            above = person_force(r.log) > RELEASE_FORCE_N
            cross = np.nonzero(above[1:] != above[:-1])[0]
            if cross.size:
                after = max(after, min(float(t[cross[-1] + 1]) + 2 * MARGIN_S, float(t[-1])) - m.contact_start_s)
    return runs, after


def compare_figure(
    results: list, labels: list[str], title: str, normalize: bool = False, window_s: float = COMPARE_AFTER_S
):
    """The force on the person of several runs over time from their contact start, detection and
    release marked in each curve's colour. ``normalize``: absolute force (left) next to the force
    over each run's peak (right). The window covers every run's detection, release and contact."""
    runs, after = _compared(results, labels, window_s)
    ncols = 2 if normalize else 1
    fig = Figure(figsize=(7.0 * ncols, 4.2), constrained_layout=True)
    axes = fig.subplots(1, ncols, squeeze=False)
    for col in range(ncols):
        ax = axes[0, col]
        for res, label in runs:
            log, m = res.log, res.metrics
            t, f = log["t"], person_force(log)
            t0 = m.contact_start_s
            w = (t >= t0 - COMPARE_BEFORE_S) & (t <= t0 + after)
            scale = f.max() if col == 1 and f.max() > 0 else 1.0
            (line,) = ax.plot((t[w] - t0) * 1e3, f[w] / scale, lw=1.4, label=label)
            _mark(ax, t, f / scale, t0, line.get_color(), m.detection_s, m.release_s)
        ax.set_xlabel("time from contact start (ms)")
        ax.set_ylabel("force on the person / its peak" if col == 1 else "force on the person (N)")
        handles, labs = _marker_legend(ax)
        ax.legend(handles, labs, fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(wrap(title, int(TITLE_CHARS * ncols)), fontsize=10)
    return fig


def forces_plot(results: list, labels: list[str], path: Path, title: str) -> None:
    """The per-run force panels (``forces_figure``) written to ``path``."""
    forces_figure(results, labels, title).savefig(path, dpi=120)


def forces_figure(results: list, labels: list[str], title: str, window_s: float = COMPARE_AFTER_S):
    """One panel per run, on one time axis from each run's contact start: every body's force on the
    person and the squeeze, the reaction start, detection and release; the panel's title says how
    the contact ended (``outcome``)."""
    runs, after = _compared(results, labels, window_s)
    fig = Figure(figsize=(8.0, 1.9 * len(runs) + 0.8), constrained_layout=True)
    axes = fig.subplots(len(runs), 1, sharex=True, squeeze=False)
    for ax, (res, label) in zip(axes[:, 0], runs):
        log, m = res.log, res.metrics
        t, t0 = log["t"], m.contact_start_s
        w = (t >= t0 - COMPARE_BEFORE_S) & (t <= t0 + after)
        tt = (t[w] - t0) * 1e3
        for name, f in body_forces(log).items():
            ax.plot(tt, f[w], lw=1.2, label=name.replace("_", " "), **body_style(name))
        _squeeze(ax, tt, log, w, "squeeze")
        _mark(ax, t, person_force(log), t0, "k", m.detection_s, m.release_s)
        _reaction_start(ax, m, t0)
        ax.set_title(wrap(f"{label}: {m.reaction}, {outcome(m)}", 100), fontsize=8, loc="left")
        ax.set_ylabel("N")
        ax.grid(alpha=0.3)
    handles, labs = _marker_legend(axes[0, 0], reaction=True)
    for ax in axes[1:, 0]:  # every body and the squeeze in one legend
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labs:
                handles.insert(0, h)
                labs.insert(0, lab)
    fig.legend(handles, labs, fontsize=7, ncol=len(labs), loc="outside lower center")
    axes[-1, 0].set_xlabel("time from contact start (ms)")
    fig.suptitle(wrap(title, 100), fontsize=10)
    return fig
