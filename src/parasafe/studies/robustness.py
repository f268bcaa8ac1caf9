"""``parasafe robustness``: the shipped contact scenarios and free motions under seeded faults.

Each fault changes the twin only (sensors, drives, true parameters, the bus); the
controller keeps the nominal robot file and its default settings. Per fault the
sweep reports what matters for safety: false detections in free motion, missed
contacts, the largest contact force, the slowest reaction-to-release, contacts
never released and supervisor trips. ``report.md`` says in words, from the
numbers, where the method breaks.

The contact scenarios run with their own strategies; a clamping with strategy
"auto" uses the scenario's ground truth as classifier ("oracle"), so that the
sweep measures the reaction, not the classifier. The free motions use the oracle
too: without a contact the classifier is only called after a (false) detection,
and then only chooses the reaction.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..experiments.batch import parallel_map, write_csv
from ..experiments.build import robot_models
from ..experiments.scenario import Scenario, load_scenario
from .tables import rows_table

CONTACT_SCENARIOS = (
    "platform_collision_0.25",
    "platform_collision_0.4",
    "link1_collision_chain1_0.4",
    "link2_collision_chain1_0.4",
    "link2_collision_chain2_0.4",
    "clamping_chain1_0.4",
    "clamping_chain1_0.05",
)
FREE_SCENARIOS = ("free_motion_0.42", "free_motion_diagonal_0.42", "free_motion_0.05")
QUICK_CONTACT = ("platform_collision_0.4", "link2_collision_chain1_0.4", "clamping_chain1_0.4")
QUICK_FREE = ("free_motion_0.42",)


@dataclass(frozen=True)
class TwinFault:
    """A fault injected into the twin (sensors, drives, true parameters, bus); the controller is
    not told (not the supervisor's ``control.supervisor.Fault``, a reason code of a trip)."""

    name: str
    description: str
    twin: dict = field(default_factory=dict)  # [twin] keys of the scenario file (dotted below [twin])
    level: str = "required"  # "required": the levels the robot must pass; "stress": beyond them


def _mass_inertia(scale: float) -> dict:
    return {"perturbation.mass_scale": scale, "perturbation.inertia_scale": scale}


# (name, description, [twin] keys): the levels the robot must pass ...
_REQUIRED: tuple[tuple[str, str, dict], ...] = (
    ("nominal", "default sensor noise, 5 % mass/inertia and 20 % friction random model error", {}),
    ("noise_x3", "sensor noise x3 (torque read-back sigma 0.15 Nm, encoders 3x coarser)", {"sensors.noise_scale": 3.0}),
    (
        "noise_x10",
        "sensor noise x10 (torque read-back sigma 0.5 Nm, encoders 10x coarser)",
        {"sensors.noise_scale": 10.0},
    ),
    ("torque+10%", "torque constant +10 %: the drives deliver 1.1 x the commanded torque", {"torque_scale": 1.1}),
    ("torque-10%", "torque constant -10 %: the drives deliver 0.9 x the commanded torque", {"torque_scale": 0.9}),
    ("mass_inertia+20%", "masses and inertias of the robot 20 % above the model", _mass_inertia(1.2)),
    ("mass_inertia-20%", "masses and inertias of the robot 20 % below the model", _mass_inertia(0.8)),
    ("friction+50%", "all joint friction 50 % above the model", {"perturbation.friction_scale": 1.5}),
    ("friction-50%", "all joint friction 50 % below the model", {"perturbation.friction_scale": 0.5}),
    ("delay_1", "measurements arrive one cycle (1 ms) late", {"bus.delay_cycles": 1}),
    ("delay_3", "measurements arrive three cycles (3 ms) late", {"bus.delay_cycles": 3}),
    ("drop_2%", "2 % of the measurements are lost (the controller sees the old sample)", {"bus.drop_rate": 0.02}),
    ("drop_10%", "10 % of the measurements are lost", {"bus.drop_rate": 0.1}),
)
# ... and beyond them, to find where the method breaks (described with a "stress: " prefix)
_STRESS: tuple[tuple[str, str, dict], ...] = (
    ("noise_x30", "sensor noise x30", {"sensors.noise_scale": 30.0}),
    ("noise_x100", "sensor noise x100 (torque read-back sigma 5 Nm)", {"sensors.noise_scale": 100.0}),
    ("torque+30%", "torque constant +30 %", {"torque_scale": 1.3}),
    ("torque-30%", "torque constant -30 %", {"torque_scale": 0.7}),
    ("mass_inertia+50%", "masses and inertias 50 % above the model", _mass_inertia(1.5)),
    ("mass_inertia-50%", "masses and inertias 50 % below the model", _mass_inertia(0.5)),
    ("friction+200%", "all joint friction 3 x the model", {"perturbation.friction_scale": 3.0}),
    ("friction-90%", "all joint friction 0.1 x the model", {"perturbation.friction_scale": 0.1}),
    ("drop_30%", "30 % of the measurements are lost", {"bus.drop_rate": 0.3}),
)
FAULTS = {
    f.name: f
    for f in [TwinFault(*spec) for spec in _REQUIRED]
    + [TwinFault(name, f"stress: {text}", twin, "stress") for name, text, twin in _STRESS]
}


@dataclass(frozen=True)
class RobustnessRun:
    """One run of the sweep: a row of robustness_runs.csv."""

    fault: str
    scenario: str
    kind: str  # "free" | "collision" | "clamping"
    strategy: str
    detected: bool
    false_detection: bool
    contact: bool
    missed: bool
    detection_delay_ms: float | None
    reaction: str
    max_contact_force_N: float
    reaction_to_release_ms: float | None
    released: bool | None  # None: no contact
    zero_g_triggered: bool
    final_force_N: float
    supervisor_fault: str | None
    trip_s: float | None
    tripped_before_contact: bool
    free_F_hat_ratio: float  # the largest |F^_j| / eps_r,j(t) before any contact
    max_torque_ratio: float  # the largest applied |tau_j| / the motors' torque limit (1: at the limit)


@dataclass(frozen=True)
class FaultSummary:
    """One fault over its runs: a row of robustness.csv."""

    fault: str
    level: str
    description: str
    runs: int
    free_runs: int
    false_detections_free: int
    early_detections: int
    contact_runs: int
    no_contact: int
    missed_contacts: int
    max_contact_force_N: float | None
    max_reaction_to_release_ms: float | None
    max_collision_release_ms: float | None
    max_clamping_release_ms: float | None
    unreleased: int
    zero_g_runs: int
    max_collision_detection_ms: float | None
    max_free_F_hat_ratio: float | None
    max_torque_ratio: float | None
    supervisor_trips: int
    trip_codes: str


@dataclass(frozen=True)
class RobustnessResult:
    """The sweep: per fault, per run, the findings in words (``findings``), and how it was run."""

    summary: list[FaultSummary]
    runs: list[RobustnessRun]
    findings: dict[str, dict[str, list[str]]]
    quick: bool
    faults: list[str]
    wall_time_s: float
    fault_settings: dict[str, dict]  # fault -> its [twin] keys

    def as_dict(self) -> dict:
        """robustness.json's table."""
        return asdict(self)


RUN_KEYS = [f.name for f in fields(RobustnessRun)]  # the columns of robustness_runs.csv
SUMMARY_KEYS = [f.name for f in fields(FaultSummary)]  # and of robustness.csv


@dataclass(frozen=True)
class Case:
    fault: str
    scenario: Scenario


# the share of the threshold beyond which a fault leaves little margin: the default thresholds are
# fitted 1.5x above the worst estimate in free motion (control.estimators.DEFAULT_THRESHOLDS)
MARGIN_RATIO = 2.0 / 3.0


def defaults_text() -> str:
    """The controller defaults the sweep runs, in words, from the scenario defaults."""
    from ..experiments.build import estimator_kind, thresholds
    from ..experiments.scenario import scenario_from_dict

    sc = scenario_from_dict({})
    th = thresholds(sc)  # what controller_settings gives the detector
    floor = ", ".join(f"{v:g}" for v in th.floor)
    return (
        f"estimator {estimator_kind(sc)}, reaction thresholds eps_r = [{floor}] N, N, Nm + "
        f"{', '.join(f'{v:g}' for v in th.accel_gain)} x the commanded acceleration, held in a task "
        f"(decaying with {', '.join(f'{1e3 * v:g}' for v in th.motion_hold_s)} ms)"
    )


def fault_names(faults=None) -> list[str]:
    """The faults to run, in the sweep's order; unknown names are an error."""
    if faults is None:
        return list(FAULTS)
    faults = [faults] if isinstance(faults, str) else list(faults)
    unknown = [f for f in faults if f not in FAULTS]
    if unknown or not faults:
        raise InputError(
            f"unknown fault {unknown[0] if unknown else '(none given)'!r}: choose from {', '.join(FAULTS)}"
        )
    return [f for f in FAULTS if f in faults]


def scenario_names(quick: bool = False) -> tuple[tuple[str, ...], tuple[str, ...]]:
    return (QUICK_CONTACT, QUICK_FREE) if quick else (CONTACT_SCENARIOS, FREE_SCENARIOS)


def cases(quick: bool = False, faults=None, settings: tuple[tuple[str, object], ...] = ()) -> list[Case]:
    contact, free = scenario_names(quick)
    base = {name: load_scenario(name) for name in contact + free}
    out = []
    for f in fault_names(faults):
        # the caller's keys first: a fault's twin keys stay the fault's
        keys = {**dict(settings), **{f"twin.{k}": v for k, v in FAULTS[f].twin.items()}, "classifier": "oracle"}
        out += [Case(f, base[name].replace(keys)) for name in contact + free]
    return out


def _kind(sc: Scenario) -> str:
    return "free" if sc.obstacle is None else sc.obstacle.kind


def run_case(case: Case) -> RobustnessRun:
    """One run; its row of robustness_runs.csv (the log is not kept)."""
    from ..experiments.run import run

    res = run(case.scenario)
    m, log, sc = res.metrics, res.log, case.scenario
    contact = m.contact_start_s is not None
    kind = _kind(sc)
    torque_limit = robot_models(sc)[1].torque_limit
    return RobustnessRun(
        fault=case.fault,
        scenario=sc.name,
        kind=kind,
        strategy=str(sc.controller.reaction.strategy),
        detected=m.detected,
        false_detection=bool(m.detected) if kind == "free" else bool(m.false_detection),
        contact=contact,
        missed=kind != "free" and contact and not m.detected,
        detection_delay_ms=m.detection_delay_ms,
        reaction=m.reaction,
        max_contact_force_N=m.max_contact_force_N,
        reaction_to_release_ms=m.reaction_to_release_ms,
        released=m.released if contact else None,
        zero_g_triggered=m.zero_g_triggered,
        final_force_N=round(float(log["f_contact"][-1].max()), 2) if log["f_contact"].size else 0.0,
        supervisor_fault=m.fault,
        trip_s=m.fault_s,
        tripped_before_contact=m.fault is not None
        and m.fault_s is not None
        and (m.contact_start_s is None or m.fault_s <= m.contact_start_s),
        # the estimate's share of the detector's own threshold of each cycle (it follows the commanded
        # motion): 1 is a detection
        free_F_hat_ratio=m.max_threshold_share_before_contact or 0.0,
        max_torque_ratio=round(float(np.abs(log["tau"]).max()) / torque_limit, 3),
    )


def summarize(rows: list[RobustnessRun]) -> list[FaultSummary]:
    """One row per fault (in the sweep's order) from the runs' rows."""
    return [_fault_summary(f, [r for r in rows if r.fault == f]) for f in FAULTS if any(r.fault == f for r in rows)]


def _fault_summary(f: str, rs: list[RobustnessRun]) -> FaultSummary:
    free = [r for r in rs if r.kind == "free"]
    con = [r for r in rs if r.kind != "free"]
    touched = [r for r in con if r.contact]

    def largest(key: str, kind: str | None = None):
        values = (getattr(r, key) for r in touched if kind in (None, r.kind))
        return max((v for v in values if v is not None), default=None)

    force = largest("max_contact_force_N")
    trips = [r for r in rs if r.supervisor_fault]
    return FaultSummary(
        fault=f,
        level=FAULTS[f].level,
        description=FAULTS[f].description,
        runs=len(rs),
        free_runs=len(free),
        false_detections_free=sum(bool(r.detected) for r in free),
        early_detections=sum(bool(r.false_detection) for r in con),
        contact_runs=len(con),
        no_contact=len(con) - len(touched),
        missed_contacts=sum(bool(r.missed) for r in con),
        max_contact_force_N=None if force is None else round(force, 1),
        max_reaction_to_release_ms=largest("reaction_to_release_ms"),
        max_collision_release_ms=largest("reaction_to_release_ms", "collision"),
        max_clamping_release_ms=largest("reaction_to_release_ms", "clamping"),
        unreleased=sum(1 for r in touched if not r.released),
        zero_g_runs=sum(bool(r.zero_g_triggered) for r in rs),
        max_collision_detection_ms=largest("detection_delay_ms", "collision"),
        max_free_F_hat_ratio=max((r.free_F_hat_ratio for r in rs), default=None),
        max_torque_ratio=max((r.max_torque_ratio for r in rs), default=None),
        supervisor_trips=len(trips),
        trip_codes=_trip_codes(trips, len(rs)),
    )


def _trip_codes(trips: list[RobustnessRun], n: int) -> str:
    """'workspace_limit (clamping_chain1_0.4)', or 'stale_measurement in 10/10 runs' when many."""
    out = []
    for code in dict.fromkeys(r.supervisor_fault for r in trips):
        rs = [r for r in trips if r.supervisor_fault == code]
        out.append(f"{code} ({', '.join(r.scenario for r in rs)})" if len(rs) <= 2 else f"{code} in {len(rs)}/{n} runs")
    return "; ".join(out)


def _names(rows, pred) -> str:
    return ", ".join(r.scenario for r in rows if pred(r))


def findings(summary: list[FaultSummary], rows: list[RobustnessRun]) -> dict[str, dict]:
    """Per fault: what breaks (false/missed/unreleased/trips) and what degrades (force, release
    time, free-motion margin) against the nominal run, as sentences."""
    nominal = next((s for s in summary if s.fault == "nominal"), None)
    return {
        s.fault: {"breaks": _breaks(s, [r for r in rows if r.fault == s.fault]), "degrades": _degrades(s, nominal)}
        for s in summary
    }


def _breaks(s: FaultSummary, rs: list[RobustnessRun]) -> list[str]:
    breaks = []
    if s.false_detections_free:
        breaks.append(
            f"{s.false_detections_free} false detection(s) in free motion "
            f"({_names(rs, lambda r: r.kind == 'free' and r.detected)})"
        )
    if s.early_detections:
        breaks.append(
            f"{s.early_detections} detection(s) before the contact "
            f"({_names(rs, lambda r: r.kind != 'free' and r.false_detection)})"
        )
    if s.missed_contacts:
        after_trip = sum(1 for r in rs if r.missed and r.tripped_before_contact)
        why = ""
        if after_trip:
            how_many = "all" if after_trip == s.missed_contacts else after_trip
            why = (
                f"; {how_many} after the supervisor had tripped into its safe state before the contact "
                "(no observer, no reaction: the robot coasts into it)"
            )
        breaks.append(f"{s.missed_contacts} missed contact(s) ({_names(rs, lambda r: r.missed)}){why}")
    if s.unreleased:
        un = [r for r in rs if r.contact and r.kind != "free" and not r.released]
        breaks.append(
            f"{s.unreleased} contact(s) never released ("
            + ", ".join(f"{r.scenario}: {r.final_force_N:.1f} N at the end" for r in un)
            + ")"
        )
    if s.no_contact:
        breaks.append(
            f"{s.no_contact} contact scenario(s) without any contact "
            f"({_names(rs, lambda r: r.kind != 'free' and not r.contact)})"
        )
    if s.supervisor_trips:
        zg = sum(1 for r in rs if r.supervisor_fault and r.zero_g_triggered and not r.tripped_before_contact)
        where = ""
        if zg:
            of_them = "" if zg == s.supervisor_trips else f"{zg} of them "
            where = f" ({of_them}in zero-g after the contact: the robot yields and drifts on)"
        breaks.append(f"supervisor trip(s): {s.trip_codes}{where}")
    return breaks


def _degrades(s: FaultSummary, nominal: FaultSummary | None) -> list[str]:
    degrades = []
    if nominal is not None and s is not nominal:
        fn, f = nominal.max_contact_force_N, s.max_contact_force_N
        if fn and f and f > 1.1 * fn:
            degrades.append(f"max contact force {f:.0f} N vs {fn:.0f} N nominal (+{100 * (f / fn - 1):.0f} %)")
        for key, what in (("max_collision_release_ms", "collision"), ("max_clamping_release_ms", "clamping")):
            rn, rt = getattr(nominal, key), getattr(s, key)
            if rn and rt and rt > 1.2 * rn and rt - rn >= 20:
                degrades.append(f"slowest {what} release {rt:.0f} ms vs {rn:.0f} ms nominal")
        dn, dt = nominal.max_collision_detection_ms, s.max_collision_detection_ms
        if dn and dt and dt > 1.2 * dn and dt - dn >= 5:
            degrades.append(f"slowest collision detection {dt:.0f} ms vs {dn:.0f} ms nominal")
    ratio = s.max_free_F_hat_ratio
    if ratio is not None and ratio >= MARGIN_RATIO and not s.false_detections_free and not s.early_detections:
        degrades.append(f"|F^| before any contact reaches {100 * ratio:.0f} % of the threshold (little margin left)")
    return degrades


def _fmt(v, digits=0):
    return "-" if v is None else f"{v:.{digits}f}"


def _report(
    summary: list[FaultSummary],
    found: dict[str, dict],
    runs: int,
    quick: bool,
    faults: list[str],
    wall_s: float,
    path: Path,
    settings: tuple[tuple[str, object], ...] = (),
) -> None:
    """report.md: the table per fault and the findings (``findings``) in words."""
    cmd = (
        "parasafe robustness"
        + (" --quick" if quick else "")
        + ("" if faults == list(FAULTS) else "".join(f" --fault {f}" for f in faults))
        + "".join(f" --set {k}={json.dumps(v)}" for k, v in settings)
    )
    contact, free = scenario_names(quick)
    lines = [
        "# parasafe robustness: where the method breaks",
        "",
        f"Command: `{cmd}`; {runs} runs, wall time {wall_s:.0f} s. Each fault changes the twin only; the "
        f"controller keeps the nominal robot file and its defaults ({defaults_text()}). "
        f"Contact scenarios: {', '.join(contact)} (their own strategies, clamping classified by the oracle). "
        f"Free motions: {', '.join(free)}. One seed per scenario (its own).",
        "",
        *rows_table(
            summary,
            [
                ("fault", lambda s: s.fault),
                ("level", lambda s: s.level),
                ("false det. (free)", lambda s: f"{s.false_detections_free}/{s.free_runs}"),
                ("missed", lambda s: f"{s.missed_contacts}/{s.contact_runs}"),
                ("max force (N)", lambda s: _fmt(s.max_contact_force_N, 1)),
                (
                    "max release collision / clamping (ms)",
                    lambda s: f"{_fmt(s.max_collision_release_ms)} / {_fmt(s.max_clamping_release_ms)}",
                ),
                ("unreleased", lambda s: s.unreleased),
                ("max \\|F^\\| / threshold before contact", lambda s: _fmt(s.max_free_F_hat_ratio, 2)),
                ("max \\|tau\\| / limit", lambda s: _fmt(s.max_torque_ratio, 2)),
                ("trips", lambda s: s.trip_codes or 0),
            ],
        ),
    ]
    broken = [f for f in found if found[f]["breaks"]]
    degraded = [f for f in found if not found[f]["breaks"] and found[f]["degrades"]]
    holds = [f for f in found if not found[f]["breaks"] and not found[f]["degrades"]]
    lines += ["", "## Where it breaks", ""]
    lines += [
        f"- **{f}** ({FAULTS[f].description}): "
        + "; ".join(found[f]["breaks"])
        + ("; also " + "; ".join(found[f]["degrades"]) if found[f]["degrades"] else "")
        + "."
        for f in broken
    ] or [
        "- Under none of the faults swept: every contact was detected and released, no free motion "
        "was falsely detected and the supervisor never tripped."
    ]
    lines += ["", "## Where it degrades (detects and releases, with less margin)", ""]
    lines += [f"- **{f}**: " + "; ".join(found[f]["degrades"]) + "." for f in degraded] or ["- nowhere"]
    lines += [
        "",
        "## Where it holds (within the thresholds above)",
        "",
        "- " + (", ".join(holds) if holds else "none"),
        "",
        "Criteria: a fault *breaks* the method if it causes a false detection, a detection before the "
        "contact, a missed or unreleased contact, a contact scenario without contact or a supervisor trip; it "
        "*degrades* it if the largest force grows by more than 10 %, the slowest collision or clamping "
        "release by more than 20 % (and 20 ms), the slowest collision detection by more than 20 % (and 5 ms) "
        "against the nominal run, or |F^| before any contact reaches 2/3 of the detector's threshold of that "
        "cycle (the thresholds are fitted 1.5x above the worst free-motion estimate). Level 'required': the levels "
        "the method must pass; 'stress': beyond them, to find the limits. Delays beyond 3 cycles are not swept: "
        "the twin's delayed bus delivers its first sample again for `delay` cycles at start-up, which the "
        "supervisor (max_stale_cycles = 3) rightly trips on as stale data. Tables: robustness.csv (per fault), "
        "robustness_runs.csv (per run), robustness.json; plot: robustness.png.",
    ]
    path.write_text("\n".join(lines) + "\n")


def _group(r: RobustnessRun) -> str:
    if r.kind == "clamping":
        return "clamping"
    return "platform" if r.scenario.startswith("platform") else "link"


def _plot(summary: list[FaultSummary], rows: list[RobustnessRun], path: Path) -> None:
    from matplotlib.figure import Figure

    faults = [s.fault for s in summary]
    groups = [g for g in ("platform", "link", "clamping") if any(_group(r) == g for r in rows if r.kind != "free")]
    x = np.arange(len(faults))
    w = 0.8 / max(len(groups), 1)
    fig = Figure(figsize=(max(7.0, 0.75 * len(faults) + 2), 7), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    bars = (
        ("max_contact_force_N", "max contact force (N)"),
        ("reaction_to_release_ms", "max reaction to release (ms)"),
    )
    for ax, (key, label) in zip(axes, bars):
        for gi, g in enumerate(groups):
            touched = [r for r in rows if r.kind != "free" and r.contact and _group(r) == g]
            vals = [
                max((getattr(r, key) for r in touched if r.fault == f and getattr(r, key) is not None), default=0.0)
                for f in faults
            ]
            ax.bar(x - 0.4 + w * (gi + 0.5), vals, w, label=g)
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    # above each fault's bars its counts, red where the method breaks
    for ax, text, bad in (
        (
            axes[0],
            lambda s: f"FD {s.false_detections_free}\nM {s.missed_contacts}",
            lambda s: s.false_detections_free or s.missed_contacts or s.early_detections,
        ),
        (axes[1], lambda s: f"U {s.unreleased}\nT {s.supervisor_trips}", lambda s: s.unreleased or s.supervisor_trips),
    ):
        top = ax.get_ylim()[1]
        ax.set_ylim(0, top * 1.18)
        for i, s in enumerate(summary):
            ax.text(x[i], top * 1.03, text(s), ha="center", va="bottom", fontsize=7, color="red" if bad(s) else "black")
    levels = [s.level for s in summary]
    if "stress" in levels and "required" in levels:  # the stress tier right of a line
        b = levels.index("stress") - 0.5
        for ax in axes:
            ax.axvline(b, color="0.4", ls="--", lw=0.8)
        axes[1].text(b + 0.1, axes[1].get_ylim()[1] * 0.8, "stress: beyond the required", fontsize=7, color="0.3")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper right", fontsize=8, ncols=len(groups))
    fig.suptitle(
        "Robustness sweep: FD false detections in free motion, M missed contacts, "
        "U unreleased, T supervisor trips (red: the method breaks)",
        fontsize=9,
        x=0.02,
        ha="left",
    )
    axes[1].set_xticks(x, faults, rotation=35, ha="right", fontsize=8)
    fig.savefig(path, dpi=120)


def robustness(
    out: str | Path,
    quick: bool = False,
    workers: int | None = None,
    faults=None,
    show: bool = True,
    settings: tuple[tuple[str, object], ...] = (),
) -> RobustnessResult:
    """Run the sweep; writes robustness.csv, robustness_runs.csv, robustness.json, robustness.png and
    report.md to ``out`` and returns the result (per fault, per run, the findings).

    ``faults``: names from FAULTS (default: all); ``quick``: 3 contact scenarios and 1 free motion;
    ``settings``: (scenario key, value) pairs set in every run (the controller's, to compare)."""
    out = Path(out)
    names = fault_names(faults)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cs = cases(quick, names, settings)
    rows = parallel_map(run_case, cs, "robustness runs", workers, show=show)
    summary = summarize(rows)
    wall = time.perf_counter() - t0
    write_csv(out / "robustness.csv", [asdict(r) for r in summary], SUMMARY_KEYS)
    write_csv(out / "robustness_runs.csv", [asdict(r) for r in rows], RUN_KEYS)
    found = findings(summary, rows)
    result = RobustnessResult(
        summary=summary,
        runs=rows,
        findings=found,
        quick=quick,
        faults=names,
        wall_time_s=round(wall, 1),
        fault_settings={f: FAULTS[f].twin for f in names},
    )
    (out / "robustness.json").write_text(json.dumps(result.as_dict(), indent=2) + "\n")
    _plot(summary, rows, out / "robustness.png")
    _report(summary, found, len(rows), quick, names, wall, out / "report.md", settings)
    return result
