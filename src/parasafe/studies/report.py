"""report.md of ``parasafe reproduce``: the paper's claims, the twin with the paper's configuration and
with parasafe's defaults, and the physics bound next to every measured force.

Every figure in the text comes from the rows of the runs (``studies.reproduce``: all_runs.csv), the
clamping study's rows, the estimator study's summary, or the paper's figures (``PAPER``); nothing is
typed in by hand. Cells: "n/a" where a run has no such figure (not detected, not released).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, fields
from functools import partial
from pathlib import Path

import numpy as np

from ..control.estimators import DEFAULT_ESTIMATOR, resolve_kind
from . import clamping
from .estimators import EstimatorSummary
from .estimators import markdown_table as estimator_table
from .tables import Column, rows_table, table

CONTACT_KINDS = ("platform", "link1", "link2", "clamping")


@dataclass(frozen=True)
class RunRow:
    """One run of ``parasafe reproduce``: a row of all_runs.csv, what report.md is made of. The
    metrics keep their metrics.json names and units (docs/results.md); the bounds are
    ``experiments.bounds.BOUND_KEYS``; ``iso_*`` the run's ISO/TS 15066 checks."""

    figure: str  # the section: fig8a, fig8b, fig10_<contact>, fig11_<contact>, limits, closed_loop_fnn, high_speed
    label: str
    config: str  # "paper" | "parasafe" (WHO)
    scenario: str
    strategy: str
    start_from: str
    reaction_stiffness_N_per_mm: float
    speed_m_s: float
    seed: int
    obstacle_kind: str | None  # the truth the classifiers are judged on
    obstacle_chain: int | None
    peak_speed_m_s: float | None
    contact_body: str | None
    contact_point_speed_m_s: float | None
    detected: bool
    false_detection: bool
    detection_delay_ms: float | None
    detection_path: str | None
    reaction: str
    classified_as: str | None
    classified_chain: int | None
    max_contact_force_N: float | None
    max_contact_force_2ms_N: float | None
    max_squeeze_N: float | None
    reaction_to_release_ms: float | None
    released: bool
    zero_g_triggered: bool
    fault: str | None
    bound_body: str | None
    approach_speed_m_s: float | None
    reflected_mass_kg: float | None
    impact_mass_kg: float | None
    quarter_period_ms: float | None
    passive_peak_N: float | None
    brake_force_N: float | None
    braked_peak_N: float | None
    iso_region: str | None
    iso_limit_kind: str | None
    iso_limit_N: float | None
    iso_margin_N: float | None
    iso_ok: bool | None
    iso_status: str | None
    iso_reflected_mass_kg: float | None
    iso_permitted_speed_m_s: float | None
    iso_speed_ok: bool | None

    @classmethod
    def from_csv(cls, raw: dict[str, str]) -> RunRow:
        """A row as csv.DictReader reads it, its values typed again (CSV keeps only text)."""
        return cls(**{k: _cell(raw[k]) for k in ROW_KEYS})


ROW_KEYS = tuple(f.name for f in fields(RunRow))
# the sections of RunRow.figure (a figure's own CSV file each, <section>.csv)
FIGURE_TABLES = ("fig8a", "fig8b", "fig10", "fig11", "limits", "closed_loop_fnn", "high_speed")
WHO = {"paper": "paper's configuration", "parasafe": "parasafe's defaults"}


# ------------------------------------------------------------------------------------------ helpers
def fmt(v, unit: str = "", digits: int = 0) -> str:
    """A number, or the range lo-hi of a list of numbers (None left out), with its unit; n/a if none."""
    if isinstance(v, (list, tuple)):
        v = [x for x in v if x is not None]
        if not v:
            return "n/a"
        lo, hi = f"{min(v):.{digits}f}", f"{max(v):.{digits}f}"
        return f"{lo}-{hi}{unit}" if lo != hi else f"{lo}{unit}"
    return "n/a" if v is None else f"{v:.{digits}f}{unit}"


def _listed(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


def within(v, bound) -> str:
    return "n/a" if v is None or bound is None else ("within" if v <= bound else "above")


def select(rows: list[RunRow], figure: str | tuple | None = None, **eq) -> list[RunRow]:
    """Rows whose figure starts with ``figure`` and whose other keys equal ``eq`` (a tuple: are one of)."""
    return [
        r
        for r in rows
        if (figure is None or r.figure.startswith(figure))
        and all(getattr(r, k) in v if isinstance(v, tuple) else getattr(r, k) == v for k, v in eq.items())
    ]


def paper_algorithm(rows: list[RunRow]) -> list[RunRow]:
    """The paper's configuration as published (its reaction from the desired pose), and every parasafe row."""
    return [r for r in rows if r.config != "paper" or r.start_from == "desired"]


def vals(rows: list[RunRow], key: str) -> list:
    return [getattr(r, key) for r in rows if getattr(r, key) is not None]


def kind_of(r: RunRow) -> str:
    return r.figure.split("_", 1)[1]


def bound_cell(r: RunRow | None) -> str:
    """The physics bound of one run: passive peak / braked peak at its detection delay."""
    if r is None or r.passive_peak_N is None:
        return "n/a"
    braked = "not detected" if r.braked_peak_N is None else f"{r.braked_peak_N:.0f} N"
    return f"passive {r.passive_peak_N:.0f} N, braked {braked} at {fmt(r.detection_delay_ms, ' ms')}"


def released(r: RunRow, unit: str = "") -> str:
    return fmt(r.reaction_to_release_ms, unit) if r.released else "not released"


def executed(r: RunRow) -> str:
    """The reaction executed where it is not the strategy asked for (a fallback), in parentheses."""
    return f" ({r.reaction})" if r.reaction != r.strategy else ""


# cells that several tables share
LABEL: Column = ("run", lambda r: r.label)
DETECTION: Column = ("detection (ms)", lambda r: fmt(r.detection_delay_ms))
FORCE: Column = ("max force (N)", lambda r: fmt(r.max_contact_force_N, "", 1))
PASSIVE: Column = ("passive peak (N)", lambda r: fmt(r.passive_peak_N, "", 1))
BRAKED: Column = ("braked at the delay (N)", lambda r: fmt(r.braked_peak_N, "", 1))
RELEASE: Column = ("reaction to release (ms)", released)
RELEASE_MS: Column = ("reaction to release (ms)", lambda r: fmt(r.reaction_to_release_ms))  # n/a if not released
ISO: Column = ("ISO/TS 15066", lambda r: f"{r.iso_limit_N:g} N: {r.iso_status}" if r.iso_limit_N is not None else "n/a")


def run_cell(r: RunRow | None) -> str:
    """detection / max force / release of one run."""
    if r is None:
        return "n/a"
    return f"{fmt(r.detection_delay_ms)} / {fmt(r.max_contact_force_N, '', 1)} / {released(r)}"


# ------------------------------------------------------------------------------------------ claims
def sweeps(rows: list[RunRow], config: str) -> list[RunRow]:
    """Figs. 10 and 11 of one configuration, the paper's from its own pose."""
    return paper_algorithm(select(rows, ("fig10", "fig11"), config=config))


def trend(rows: list[RunRow], kind: str, config: str) -> str:
    """Release at the softest vs the stiffest reaction stiffness of a Fig. 10 sweep, and the reading."""
    sel = sorted(
        (r.reaction_stiffness_N_per_mm, r.reaction_to_release_ms)
        for r in paper_algorithm(select(rows, f"fig10_{kind}", config=config))
        if r.reaction_to_release_ms is not None
    )
    if len(sel) < 2:
        return f"{kind} n/a vs n/a ms: n/a"
    soft, stiff = sel[0][1], sel[-1][1]
    return f"{kind} {fmt(soft)} vs {fmt(stiff)} ms: " + (
        "faster when softer" if soft < stiff else "not faster when softer"
    )


def iso_within(sel: list[RunRow]) -> str | None:
    """ "k/n within": how many of the runs' contacts stayed within their body region's ISO/TS 15066 force
    limit (None without a touched contact)."""
    judged = [r for r in sel if r.iso_ok is not None]
    return f"{sum(bool(r.iso_ok) for r in judged)}/{len(judged)} within" if judged else None


def iso_cell(by_config: dict[str, list[RunRow]]) -> str:
    """``iso_within`` per configuration of a claim ("-" without a touched contact)."""
    return "; ".join(f"{c}: {w}" for c, sel in by_config.items() if (w := iso_within(sel))) or "-"


def worst_force(sel: list[RunRow]) -> RunRow | None:
    touched = [r for r in sel if r.max_contact_force_N is not None]
    return max(touched, key=lambda r: r.max_contact_force_N or 0.0, default=None)


def worst_cell(r: RunRow | None) -> str:
    return "n/a" if r is None else f"{r.max_contact_force_N:.0f} N ({kind_of(r)}, {r.label})"


def median_release(rows: list[RunRow], **eq) -> float | None:
    """The median reaction start to release of the Figs. 10 and 11 runs matching ``eq``."""
    v = vals(select(rows, ("fig10", "fig11"), **eq), "reaction_to_release_ms")
    return float(np.median(v)) if v else None


def _claim(text: str, paper: str, cells: dict, bound: str, by_config: dict, reading: str) -> list:
    """A row of the claims table: the claim, the paper's figure, the twin's with each configuration,
    the physics bound, the ISO/TS 15066 verdict of the same runs and how to read it."""
    return [text, paper, cells["paper"], cells["parasafe"], bound, iso_cell(by_config), reading]


def _largest_force(text: str, paper: str, limit: float, sel: dict[str, list[RunRow]], note: str = "") -> list:
    """A claim on the largest force of each configuration's runs ``sel``: the run, its physics bound, and
    whether it is within the paper's ``limit``."""
    worst = {c: worst_force(sel[c]) for c in WHO}
    return _claim(
        text,
        paper,
        {c: worst_cell(worst[c]) for c in WHO},
        "; ".join(f"{c}: {bound_cell(worst[c])}" for c in WHO),
        sel,
        "; ".join(f"{c}: {within(w and w.max_contact_force_N, limit)}" for c, w in worst.items())
        + f" the paper's figure{note}",
    )


def _retraction_limits_the_force(rows: list[RunRow], s: dict) -> list:
    sel = {c: [r for r in sweeps(rows, c) if kind_of(r) != "clamping"] for c in WHO}  # the collisions
    v_max = max(vals(sel["paper"] + sel["parasafe"], "speed_m_s"), default=None)
    limit = s["paper"]["max_force_retraction_N"]
    text = f"retraction limits the collision force at <= {fmt(v_max, ' m/s', 2)} (Figs. 10, 11)"
    return _largest_force(text, f"<= {limit:g} N", limit, sel)


def _every_contact_terminated(rows: list[RunRow], s: dict) -> list:
    sel = {c: sweeps(rows, c) for c in WHO}

    def cell(runs: list[RunRow]) -> str:
        unreleased = sum(1 for r in runs if r.detected and not r.released)
        return f"{fmt(max(vals(runs, 'reaction_to_release_ms'), default=None), ' ms')} ({unreleased} not released)"

    return _claim(
        "every contact terminated (Figs. 10, 11)",
        f"< {s['paper']['max_release_ms']:g} ms",
        {c: cell(sel[c]) for c in WHO},
        "-",
        sel,
        "slowest reaction start to release of the sweeps, clampings included",
    )


def _clamping_terminated(rows: list[RunRow], s: dict) -> list:
    sel = {c: select(rows, "fig8b", config=c) for c in WHO}
    both = sel["paper"] + sel["parasafe"]
    where = ", ".join(sorted({f"{r.scenario} at {r.speed_m_s:g} m/s" for r in both})) or "n/a"
    return _claim(
        "clamping terminated (Fig. 8b)",
        f"< {s['paper']['clamping_release_ms']:g} ms",
        {c: ", ".join(f"{r.label}{executed(r)}: {released(r, ' ms')}" for r in sel[c]) or "n/a" for c in WHO},
        f"first peak: passive {fmt(vals(both, 'passive_peak_N'), ' N', 1)}",
        sel,
        f"per strategy, {where}, fixed mount",
    )


def _platform_contacts_detected(rows: list[RunRow], s: dict) -> list:
    P = s["paper"]
    lo, hi = P["detection_speeds_m_s"]
    sel = {
        c: [r for r in paper_algorithm(select(rows, "fig11_platform", config=c)) if lo <= r.speed_m_s <= hi]
        for c in WHO
    }
    q = vals(sel["paper"] + sel["parasafe"], "quarter_period_ms")
    return _claim(
        f"platform contacts at {lo:g}-{hi:g} m/s detected (Fig. 11a)",
        f"within {P['detection_ms']:g} ms",
        {c: fmt(vals(sel[c], "detection_delay_ms"), " ms") for c in WHO},
        f"the passive peak comes {fmt(q, ' ms')} after the touch",
        sel,
        "first touch to detection",
    )


def _classification_accuracy(key: str, what: str, rel: str, rows: list[RunRow], s: dict) -> list:
    """Fig. 7: the shipped networks' own held-out evaluation (not a run of this command)."""
    fig7 = s.get("fig7") or {}
    acc = fig7.get(key)
    return _claim(
        f"classification accuracy, {what}",
        f"{rel}{100 * s['paper'][key]:g} %",
        {"paper": fmt(acc and 100 * acc, " %"), "parasafe": "the same networks"},
        "-",
        {},
        f"the shipped networks' held-out evaluation (configuration {fig7.get('holdout_configuration', 'n/a')}, "
        "model.json of `parasafe train`); the closed loop below is measured here",
    )


def _zero_g_does_not_release_a_clamping(rows: list[RunRow], s: dict) -> list:
    sel = {c: select(rows, "fig8b", config=c, strategy="zero_g") for c in WHO}
    cells = {
        c: ", ".join(("released" if r.released else "not released") + executed(r) for r in sel[c]) or "n/a" for c in WHO
    }
    return _claim(
        "zero-g does not release a clamping (Fig. 8b)",
        "not released",
        cells,
        "-",
        sel,
        "the paper blames the drives' cogging torques; the twin's drives have friction but no cogging",
    )


def _compliant_reactions_release_faster(rows: list[RunRow], s: dict) -> list:
    P = s["paper"]["fig10a_release_ms"]
    ks = vals(select(rows, "fig10"), "reaction_stiffness_N_per_mm")
    return _claim(
        "compliant reactions release faster (Fig. 10)",
        f"platform {P['softest']:g} vs {P['stiffest']:g} ms",
        {c: "; ".join(trend(rows, kind, c) for kind in CONTACT_KINDS) for c in WHO},
        "-",
        {c: paper_algorithm(select(rows, "fig10", config=c)) for c in WHO},
        f"release at {fmt(min(ks, default=None), ' N/mm', 2)} vs {fmt(max(ks, default=None), ' N/mm', 2)}",
    )


def _link2_and_clamping_forces(rows: list[RunRow], s: dict) -> list:
    sel = {c: paper_algorithm(select(rows, ("fig11_link2", "fig11_clamping"), config=c)) for c in WHO}
    limit = s["paper"]["fig11_max_force_N"]
    text = "largest force of link-2 collisions and clampings (Fig. 11c, d)"
    return _largest_force(text, f"{limit:g} N", limit, sel, " (clampings: the link force on the fixed mount)")


def _zero_g_sooner_than_retraction(rows: list[RunRow], s: dict) -> list:
    P = s["paper"]["fig8a_release_ms"]
    sel = {c: select(rows, "fig8a", config=c, label=("zero_g", "retraction")) for c in WHO}

    def release(runs: list[RunRow], label: str) -> str:
        return fmt(vals(select(runs, label=label), "reaction_to_release_ms"), " ms")

    return _claim(
        "zero-g terminates a platform collision sooner than retraction (Fig. 8a)",
        f"{P['zero_g']:g} vs {P['retraction']:g} ms",
        {c: f"{release(sel[c], 'zero_g')} vs {release(sel[c], 'retraction')}" for c in WHO},
        "-",
        sel,
        "reaction start to release, over seeds",
    )


def _measured_pose_is_faster(rows: list[RunRow], s: dict) -> list:
    actual, desired = (median_release(rows, config="paper", start_from=p) for p in ("actual", "desired"))
    return _claim(
        "starting the reaction from the measured pose is faster (Sec. IV-C1, proposed)",
        "-",
        {
            "paper": f"median {fmt(actual, ' ms')} (measured pose) vs {fmt(desired, ' ms')} (desired pose)",
            "parasafe": f"median {fmt(median_release(rows, config='parasafe'), ' ms')} (always the measured pose)",
        },
        "-",
        {},
        "Figs. 10 and 11 runs",
    )


CLAIMS = (  # the rows of the claims table, in order: each a function of (rows, summary)
    _retraction_limits_the_force,
    _every_contact_terminated,
    _clamping_terminated,
    _platform_contacts_detected,
    partial(_classification_accuracy, "clamping_accuracy", "collision vs clamping (Fig. 7a)", ""),
    partial(_classification_accuracy, "chain_accuracy", "which chain (Fig. 7b)", "> "),
    _zero_g_does_not_release_a_clamping,
    _compliant_reactions_release_faster,
    _link2_and_clamping_forces,
    _zero_g_sooner_than_retraction,
    _measured_pose_is_faster,
)


def claims(rows: list[RunRow], s: dict) -> list[str]:
    """The paper's claims (``s["paper"]``: ``studies.reproduce.PAPER``), each beside the twin's figure with
    either configuration, the physics bound and the ISO/TS 15066 verdict of the same runs."""
    head = ["paper's claim", "paper", "twin: " + WHO["paper"], "twin: " + WHO["parasafe"], "physics bound"]
    return table(head + ["ISO/TS 15066 force limit", "reading"], [claim(rows, s) for claim in CLAIMS])


# ------------------------------------------------------------------------------------------ figures
def iso_count(sel: list[RunRow]) -> str:
    """``iso_within`` and the limits it was judged against."""
    counted = iso_within(sel)
    limits = sorted({r.iso_limit_N for r in sel if r.iso_ok is not None and r.iso_limit_N is not None})
    return "n/a" if counted is None else f"{counted} {_listed(limits)} N"


def fig8a_table(rows: list[RunRow], P: dict) -> list[str]:
    """One row per reaction and configuration: the ranges over seeds."""
    paper = {k: f"{v:g} ms, max {P['fig8a_max_force_N']:g} N" for k, v in P["fig8a_release_ms"].items()}
    ranges = (  # (column, key, digits)
        (DETECTION[0], "detection_delay_ms", 0),
        (FORCE[0], "max_contact_force_N", 1),
        (PASSIVE[0], "passive_peak_N", 1),
        (BRAKED[0], "braked_peak_N", 1),
        (RELEASE[0], "reaction_to_release_ms", 0),
    )
    body = []
    for c in WHO:
        runs = select(rows, "fig8a", config=c)
        for lab in dict.fromkeys(r.label for r in runs):
            sel = select(runs, label=lab)
            spread = [fmt(vals(sel, key), "", digits) for _, key, digits in ranges]
            n_released = f"{sum(bool(r.released) for r in sel)}/{len(sel)}"
            body.append([lab, paper.get(lab, "-"), WHO[c], *spread, n_released, iso_count(sel)])
    head = ["reaction", "paper: release, force", "configuration", *(h for h, _, _ in ranges), "released", ISO[0]]
    return table(head, body)


def fig8b_table(rows: list[RunRow], P: dict) -> list[str]:
    paper = f"< {P['clamping_release_ms']:g} ms"
    return rows_table(
        select(rows, "fig8b"),
        [
            ("configuration", lambda r: WHO[r.config]),
            ("strategy", lambda r: r.label),
            ("paper: release", lambda r: "not released" if r.label == "zero_g" else paper),
            ("reaction executed", lambda r: r.reaction),
            DETECTION,
            ("path", lambda r: r.detection_path or "n/a"),
            ("max squeeze (N)", lambda r: fmt(r.max_squeeze_N, "", 1)),
            ("max link force (N)", FORCE[1]),
            ("first-peak bound (N)", PASSIVE[1]),
            RELEASE,
            ("ISO/TS 15066 quasi-static", ISO[1]),
        ],
    )


def paper_cell(P: dict, figure: str, kind: str, v: float, swept: list[float]) -> str:
    """What the paper reports for one curve of Fig. 10 (``v``: reaction stiffness, N/mm) or Fig. 11
    (``v``: speed, m/s), from ``PAPER``; ``swept``: the values of the sweep (its ends are the paper's
    softest and stiffest)."""
    cell = f"<= {P['max_force_retraction_N']:g} N"  # the abstract: every experiment of the paper
    if figure == "fig11" and kind in ("link2", "clamping"):
        cell = f"<= {P['fig11_max_force_N']:g} N"
    elif figure == "fig11" and kind == "link1":
        cell = f"~{P['fig11b_force_N']:g} N"
    if figure == "fig10" and kind == "platform" and v in (min(swept), max(swept)):
        end = P["fig10a_release_ms"]["softest" if v == min(swept) else "stiffest"]
        return f"{cell}, terminated at {end:g} ms"
    if figure == "fig11" and kind == "platform":
        lo, hi = P["detection_speeds_m_s"]
        det = f"detected <= {P['detection_ms']:g} ms, " if lo <= v <= hi else ""
        return f"{cell}, {det}terminated <= {P['fig11a_release_ms']:g} ms"
    return f"{cell}, < {P['max_release_ms']:g} ms"


def iso_verdicts(ref: RunRow | None, *runs: RunRow | None) -> str:
    """The body region's ISO/TS 15066 force limit and each run's verdict (ok / above limit)."""
    if ref is None or ref.iso_limit_N is None:
        return "n/a"
    return f"{ref.iso_limit_N:g}: " + " / ".join((r.iso_status or "n/a") if r else "n/a" for r in runs)


def sweep_table(rows: list[RunRow], P: dict, figure: str, key: str, unit: str) -> list[str]:
    """One row per contact and swept value: the paper's figure, each configuration's detection / force /
    release, the bounds and the ISO/TS 15066 verdicts."""
    with_actual = bool(select(rows, figure, config="paper", start_from="actual"))
    body = []
    for kind in CONTACT_KINDS:
        sel = select(rows, f"{figure}_{kind}")
        swept = sorted(set(vals(sel, key)))
        for v in swept:
            at = [r for r in sel if getattr(r, key) == v]
            pd = next((r for r in at if r.config == "paper" and r.start_from == "desired"), None)
            pa = next((r for r in at if r.config == "paper" and r.start_from == "actual"), None)
            ps = next((r for r in at if r.config == "parasafe"), None)
            ref = ps or pd
            row = [kind, f"{v:g}", paper_cell(P, figure, kind, v, swept), run_cell(pd)]
            if with_actual:
                row.append(run_cell(pa))
            row += [
                run_cell(ps),
                # per configuration: a clamping's squeeze onset (a candidate of the bound) follows the reaction
                f"{fmt(pd and pd.passive_peak_N, '', 1)} / {fmt(ps and ps.passive_peak_N, '', 1)}",
                f"{fmt(pd and pd.braked_peak_N, '', 1)} / {fmt(ps and ps.braked_peak_N, '', 1)}",
                iso_verdicts(ref, pd, ps),
            ]
            body.append(row)
    head = ["contact", unit, "paper", "paper's configuration: detection / max force / release (ms, N, ms)"]
    if with_actual:
        head.append("paper's, from the measured pose")
    head += ["parasafe: detection / max force / release", "passive peak: paper / parasafe (N)"]
    head += ["braked at the delay: paper / parasafe (N)", "ISO/TS 15066 limit (N): paper / parasafe"]
    return table(head, body)


def high_speed(rows: list[RunRow]) -> list[str]:
    """The high-speed runs' table, and a note on each touched one."""
    sel = select(rows, "high_speed")

    def touched(cell):
        return lambda r: cell(r) if r.contact_body is not None else "-"

    def detection(r):
        return fmt(r.detection_delay_ms) if r.contact_body else ("false detection" if r.detected else "none")

    lines = rows_table(
        sel,
        [
            ("scenario", LABEL[1]),
            ("configuration", lambda r: WHO[r.config]),
            ("peak speed (m/s)", lambda r: fmt(r.peak_speed_m_s, "", 2)),
            ("contact point speed (m/s)", lambda r: fmt(r.contact_point_speed_m_s, "", 2)),
            ("detection (ms)", detection),
            ("max force (N)", touched(FORCE[1])),
            ("max force held 2 ms (N)", touched(lambda r: fmt(r.max_contact_force_2ms_N, "", 1))),
            PASSIVE,
            BRAKED,
            ("transient limit (N)", touched(lambda r: fmt(r.iso_limit_N, "", 0))),
            ("permitted speed A.3.2 (m/s)", lambda r: fmt(r.iso_permitted_speed_m_s, "", 2)),
            ("reaction to release (ms)", lambda r: RELEASE[1](r) if r.released or r.contact_body else "-"),
            ("supervisor fault", lambda r: r.fault or "none"),
        ],
    )
    return lines + ["", *(_high_speed_note(r) for r in sel if r.contact_body is not None)]


def _high_speed_note(r: RunRow) -> str:
    """A touched high-speed run's force against its transient limit, its speed against the permitted one,
    and the physics bound."""
    f, lim = r.max_contact_force_N, r.iso_limit_N
    text = (
        f"- {r.label}, {WHO[r.config]}: {fmt(f, ' N')}, {within(f, lim)} the {fmt(lim, ' N')} transient limit; "
        f"the touched point moved at {fmt(r.contact_point_speed_m_s, ' m/s', 2)}, the permitted speed for the "
        f"reflected mass {fmt(r.iso_reflected_mass_kg, ' kg', 2)} is {fmt(r.iso_permitted_speed_m_s, ' m/s', 2)}"
    )
    if r.passive_peak_N is not None:
        text += (
            f"; without a reaction physics gives {r.passive_peak_N:.0f} N "
            f"({within(r.passive_peak_N, lim)} the limit), braking with the motors' whole torque from the "
            f"detection at {fmt(r.detection_delay_ms, ' ms')} {fmt(r.braked_peak_N, ' N')}"
        )
        if f is not None and f > r.passive_peak_N:
            text += (
                "; the measured maximum is above the passive peak (a one-cycle spike of the contact pad's "
                f"own mass), held for 2 ms {r.max_contact_force_2ms_N:.0f} N"
            )
    return text + "."


def iso_summary(rows: list[RunRow]) -> list[str]:
    body = []
    for g in FIGURE_TABLES:
        for c in WHO:
            touched = [r for r in select(rows, g, config=c) if r.iso_status not in (None, "not touched")]
            if not touched:
                continue
            speed = [r for r in touched if r.iso_speed_ok is not None]
            body.append(
                [
                    g,
                    WHO[c],
                    len(touched),
                    f"{sum(1 for r in touched if r.iso_ok)}/{len(touched)}",
                    f"{sum(1 for r in speed if r.iso_speed_ok)}/{len(speed)}",
                    fmt(min(vals(touched, "iso_margin_N"), default=None), "", 1),
                ]
            )
    head = ["runs", "configuration", "contacts", "within the force limit", "within the permitted speed"]
    return table(head + ["smallest force margin (N)"], body)


def limits_table(rows: list[RunRow]) -> list[str]:
    columns = [("limits (jerk = 100 a)", LABEL[1]), DETECTION, FORCE, PASSIVE, BRAKED, RELEASE_MS]
    return rows_table(select(rows, "limits"), columns)


def closed_loop_table(rows: list[RunRow]) -> list[str]:
    sel = select(rows, "closed_loop_fnn")
    columns: list[Column] = [
        ("scenario", LABEL[1]),
        ("truth", lambda r: (r.obstacle_kind or "none") + (f" {r.obstacle_chain}" if r.obstacle_chain else "")),
        ("classified", lambda r: r.classified_as or "n/a"),
        ("chain", lambda r: r.classified_chain or "-"),
        ("reaction", lambda r: r.reaction),
        ("released", lambda r: r.released),
        RELEASE_MS,
        FORCE,
        PASSIVE,
        ISO,
    ]
    lines = rows_table(sel, columns)
    judged = [r for r in sel if r.classified_as is not None]
    kind_ok = sum(r.classified_as == r.obstacle_kind for r in judged)
    clampings = [r for r in judged if r.obstacle_kind == "clamping" and r.classified_as == "clamping"]
    chain_ok = sum(r.classified_chain == r.obstacle_chain for r in clampings)
    collisions = [r for r in judged if r.obstacle_kind == "collision"]
    as_clamping = sum(r.classified_as == "clamping" for r in collisions)
    return lines + [
        "",
        f"Classified right: collision vs clamping {kind_ok}/{len(judged)}, the chain of a clamping classified as "
        f"one {chain_ok}/{len(clampings)}; collisions taken for a clamping {as_clamping}/{len(collisions)}.",
    ]


# ------------------------------------------------------------------------------------------ studies
def estimators_section(s: dict) -> list[str]:
    summary, st = [EstimatorSummary(**r) for r in s["estimators"]], s["estimator_settings"]
    lines = [
        f"`studies.estimators` on the same runs for every row: thresholds fitted on {st['calibration_motions']} random "
        f"free motions (peak speeds {st['speed_range'][0]:g}-{st['speed_range'][1]:g} m/s, default model error and "
        f"noise, margin {st['margin']:g}); F^ noise (RMS) and false alarms on held-out free motions "
        f"({fmt(summary[0].free_minutes if summary else None, '', 2)} simulated minutes per estimator, the robot "
        f"not reacting); the shipped collisions {', '.join(st['collisions'])}, retraction from the measured state. "
        "'braked bound': the largest `experiments.bounds` braked peak at each run's detection delay. The controller "
        "cycle is timed by `parasafe bench`, not here.",
        "",
        estimator_table(summary, cycle=False),
        "",
    ]
    clean = [
        r
        for r in summary
        if r.threshold != "paper"
        and r.false_alarms == 0
        and r.detected == r.collisions
        and r.detection_delay_ms_median is not None
    ]

    def fastest(sel: list[EstimatorSummary]) -> EstimatorSummary | None:
        return min(sel, key=lambda r: (r.detection_delay_ms_median, r.max_force_N_median), default=None)

    best, no_imu = fastest(clean), fastest([r for r in clean if r.estimator != "fusion"])
    with_imu, without = resolve_kind(DEFAULT_ESTIMATOR, True), resolve_kind(DEFAULT_ESTIMATOR, False)
    text = (
        f"**The default** is `{DEFAULT_ESTIMATOR}`: `{with_imu}` on a robot with a platform IMU (the twin has one), "
        f"`{without}` without, each with its adaptive threshold. "
    )
    if best is None:
        text += "In this run no row detected every collision without a false alarm."
    else:
        text += (
            f"Measured here, the fastest detection without a false alarm is `{best.estimator}` with the "
            f"{best.threshold} threshold (median {best.detection_delay_ms_median:.0f} ms, largest force "
            f"{best.max_force_N_max:.1f} N)"
        )
        if no_imu is not None:
            text += (
                f"; without the IMU `{no_imu.estimator}` with the {no_imu.threshold} threshold (median "
                f"{no_imu.detection_delay_ms_median:.0f} ms)"
            )
        agree = best.estimator == with_imu and (no_imu is None or no_imu.estimator == without)
        text += ". " + (
            "The default agrees with this measurement." if agree else "**The default disagrees with this measurement.**"
        )
    return lines + [text]


def clamping_section(s: dict) -> list[str]:
    """The clamping study's tables: the reactions compared, the held hand's ISO/TS 15066 runs and the
    targets, over the person's arm where summary.json has those runs."""
    summary = [clamping.StrategySummary(**r) for r in s["clamping_summary"]]
    iso = _clamping_rows(s, "clamping_iso")
    grid, speeds = s["clamping_grid"], sorted({r.speed_m_s for r in iso})
    targets = "; ".join(
        f"{what}{'' if b is None else f' {b:g} {u}'}: {k}/{len(iso)}" for what, b, u, k in clamping.targets_met(iso)
    )
    lines = [
        "### The clamping reactions compared on the same runs",
        "",
        f"`studies.clamping`: every clamping strategy on the same runs (chains {_listed(grid['chains'])} at "
        f"{_listed(grid['speeds'])} m/s, the ISO/TS 15066 hand on the fixed and the held mount), parasafe's defaults "
        "otherwise, the chain given (oracle). released_by_reaction: the squeeze ended before any zero-g or release "
        "fallback acted.",
        "",
        clamping.markdown_table(summary, clamping.COMPARISON_COLUMNS),
        "",
        *(
            f"Best measured from the {start} pose (`studies.clamping.best_strategy`): "
            f"`{clamping.best_strategy(summary, start)}`."
            for start in sorted({r.start_from for r in summary})
        ),
        "",
        f"### ISO/TS 15066: clampings of the held hand, Algorithm 1 (`auto`), {_listed(speeds)} m/s",
        "",
        clamping.markdown_table(iso, clamping.ISO_COLUMNS),
        "",
        f"Clamping targets: {targets}.",
    ]
    if s.get("clamping_arm_range"):  # studies.clamping builds the table
        arm = _clamping_rows(s, "clamping_arm_range")
        lines += ["", "### Clamping targets over the person's arm", "", *clamping.arm_range_section(arm)]
    return lines


def _clamping_rows(s: dict, key: str) -> list[clamping.ClampingRow]:
    """The clamping study's rows of summary.json's ``key`` (``studies.clamping.run_case``)."""
    return [clamping.ClampingRow.from_json(r, f"summary.json {key}") for r in s[key]]


def figure_gallery(names: list[str]) -> list[str]:
    """The figures, the paper's configuration and parasafe's defaults side by side (``*_parasafe.png``)."""
    pairs = [(n, n.replace(".png", "_parasafe.png")) for n in names if not n.endswith("_parasafe.png")]
    body = [[a.removesuffix(".png"), f"![{a}]({a})", f"![{b}]({b})" if b in names else "-"] for a, b in pairs]
    return table(["figure", WHO["paper"] + " (or the one figure)", WHO["parasafe"]], body)


# ------------------------------------------------------------------------------------------ the report
def _intro(s: dict) -> list[str]:
    """The title, the command and its wall time, and what the configurations and the bound are."""
    command = "parasafe reproduce" + (" --quick" if s["scale"] == "quick" else "")
    if s["scale"] not in ("quick", "full"):
        command = f"reproduce(scale={s['scale'].upper()})"
    return [
        "# parasafe reproduce: the paper's claims on the twin, with the paper's configuration and with "
        "parasafe's defaults",
        "",
        f"Command: `{command}`; {s['runs'] + s['clamping_runs']} runs and the estimator study in "
        f"{s['wall_time_s']:.0f} s on {s['workers']} workers (runs {s['runs_wall_time_s']:.0f} s, estimator study "
        f"{s['estimator_study_wall_time_s']:.0f} s). Every number is a run of the MuJoCo twin with sensor noise and "
        "model error at their defaults; the tables are the CSV files next to this report (all_runs.csv and one per "
        "figure; clamping_comparison.csv, clamping_iso.csv; estimators/).",
        "",
        '- **paper\'s configuration**: `experiments.presets` "paper": the momentum observer (k_o = 20 1/s) with the '
        "fixed thresholds, Algorithm 1 as published (reaction from the desired pose, no squeeze path).",
        "- **parasafe**: the defaults (estimator `auto`, thresholds that follow the commanded motion, motor-limited "
        "reactions from the measured state, the squeeze path, `auto` answering a clamping with the elbow opening), "
        "the chain given (oracle).",
        "- **physics bound** (`experiments.bounds.contact_bounds`): at the first touch, the passive peak v sqrt(k m) "
        "that no reaction after it can lower, and the peak when the motors brake with all their torque from the "
        "measured detection on (the frontier of any detector with that delay); m is the robot's reflected mass at the "
        "touched point, in series with a held region's mass. For a clamping it bounds the first peak only, not the "
        "squeeze the task builds before detection.",
        "- The clamping figures (8b, 10d, 11d) use the fixed mount, the paper's force-sensor fixture.",
    ]


ISO_NOTE = (
    "Force: collisions against the region's transient limit (the quasi-static one where the standard allows no "
    "transient contact), clampings against the quasi-static limit. Speed: the touched point's speed at the first "
    "contact against the highest permitted transient speed of Annex A.3.2 for the robot's reflected mass there."
)


def write_report(path: Path, rows: list[RunRow], s: dict) -> None:
    """report.md from the rows of the runs and the summary (``studies.reproduce``): the introduction, then
    one section (title, lines) per table; the limits and the closed loop only where they were run."""
    P = s["paper"]
    high_speeds = " and ".join(f"{v:g}" for v in sorted(set(vals(select(rows, "high_speed"), "speed_m_s"))))
    sections = [
        ("The paper's claims", claims(rows, s)),
        ("Fig. 8a: platform collision (ranges over seeds)", fig8a_table(rows, P)),
        ("Fig. 8b: clamping, every reaction (fixed mount)", fig8b_table(rows, P)),
        (
            f"Fig. 10: reaction stiffness at {fmt(vals(select(rows, 'fig10'), 'speed_m_s'), ' m/s', 2)}",
            sweep_table(rows, P, "fig10", "reaction_stiffness_N_per_mm", "N/mm"),
        ),
        ("Fig. 11: platform speed", sweep_table(rows, P, "fig11", "speed_m_s", "m/s")),
        (f"High speed: a held lower arm and free motions at {high_speeds} m/s", high_speed(rows)),
        ("Estimators, with and without the adaptive threshold", estimators_section(s)),
        ("Clamping", clamping_section(s)),
        ("ISO/TS 15066: every contact against its body region", [ISO_NOTE, "", *iso_summary(rows)]),
    ]
    if select(rows, "limits"):
        title = "Reaction trajectory limits: release time against force (platform, 0.4 m/s, paper's configuration)"
        sections.append((title, limits_table(rows)))
    if select(rows, "closed_loop_fnn"):
        title = "Algorithm 1 with the trained classifiers, closed loop (parasafe's defaults)"
        sections.append((title, closed_loop_table(rows)))
    sections.append(("Figures", figure_gallery(s["figures"])))
    blocks = ["\n".join(_intro(s)), *("\n".join([f"## {title}", "", *body]) for title, body in sections)]
    path.write_text("\n\n".join(blocks) + "\n")


# ------------------------------------------------------------------------------------------ from the files
def _cell(v: str):
    """A CSV cell back to the value ``csv.DictWriter`` wrote: None, bool, int, float or text."""
    if v == "":
        return None
    if v in ("True", "False"):
        return v == "True"
    for kind in (int, float):
        try:
            return kind(v)
        except ValueError:
            pass
    return v


def read_rows(path: str | Path) -> list[RunRow]:
    """The rows of all_runs.csv (``studies.reproduce``) with their values typed again."""
    with Path(path).open(newline="") as fh:
        return [RunRow.from_csv(r) for r in csv.DictReader(fh)]


def rerender(out: str | Path) -> Path:
    """report.md of a reproduce directory again, from its files alone (all_runs.csv, summary.json): a
    change of this template needs no new runs, and the report holds nothing the files do not."""
    out = Path(out)
    write_report(out / "report.md", read_rows(out / "all_runs.csv"), json.loads((out / "summary.json").read_text()))
    return out / "report.md"


if __name__ == "__main__":  # python -m parasafe.studies.report OUT_DIR
    import sys

    print(rerender(sys.argv[1]))
