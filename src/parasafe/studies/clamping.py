"""Clamping studies on the twin: the reactions compared on the same runs, the paper's clamping figures
(Figs. 8b, 10d, 11d) with the fixed mount, and an ISO/TS 15066 table of held-hand clampings.

Every run is a shipped clamping scenario (``clamping_chain{i}_0.05``: a motion that closes chain
i's elbow while its link 1 stays nearly still) at a given speed, with the clamped object replaced
by a body-region model of ``sim.obstacles``:

- ``fixed``: the ISO/TS 15066 region's spring against ground (the paper's force-sensor fixture);
- ``held``: the region's effective mass held by the person's arm (the default object);
- ``soft``: the earlier soft hand (10 N/mm pads on a 10 N/mm arm, 0.3 kg), for comparison.

The chain is given (oracle), so the runs compare reactions, not classifiers. Per run: detection
(path, delay, squeeze at detection), the largest squeeze and link force, the passive-impact
bound v_c sqrt(k m_c) of the first peak (``contact.impact``; with the held region's mass in
series), release by the reaction itself or by the zero-g fallback, and whether a squeeze is
still held at the end.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.batch import parallel_map, write_csv
from ..experiments.bounds import contact_bounds
from ..experiments.build import robot_models
from ..experiments.metrics import CONTACT_EPS_N, check_keys
from ..experiments.run import run
from ..experiments.scenario import Scenario, load_scenario
from ..model.robot import Robot
from .failures import failures, row_of
from .tables import dict_table

# the object models, as scenario [obstacle] keys (file units: N/mm)
MODELS: dict[str, dict[str, object]] = {
    "fixed": {"mount": "fixed"},
    "held": {"mount": "held"},
    "soft": {"mount": "held", "stiffness": 10.0, "anchor_stiffness": 10.0, "mass": 0.3, "damping_ratio": 1.0},
    # the person's arm as a range: the default 1 N/mm arm ("held") is its optimistic end
    "held_5": {"mount": "held", "anchor_stiffness": 5.0},
    "held_20": {"mount": "held", "anchor_stiffness": 20.0},
}
ARM_RANGE = ("held", "held_5", "held_20", "fixed")  # 1, 5, 20 N/mm and the fixed mount
SPEEDS = (0.05, 0.25, 0.4)  # m/s, the paper's slowest and fastest speeds and one between
STRATEGIES = ("zero_g", "retraction", "structure_opening", "retraction+structure_opening", "elbow_opening")
TARGETS = {"detected_squeeze_N": 25.0, "max_squeeze_N": 60.0, "max_link_force_N": 140.0, "release_ms": 110.0}
LOG_KEYS = ("t", "f_contact", "squeeze", "F_hat", "mode")


@dataclass(frozen=True)
class ClampingCase:
    chain: int = 1
    speed: float = 0.05  # m/s
    model: str = "held"  # a key of MODELS
    strategy: str = "auto"
    region: str = "hand_fingers"
    reaction_stiffness: float = 2.0  # N/mm
    start_from: str = "desired"
    seed: int = 0
    label: str = ""
    classifier: str = "oracle"  # the scenario's truth (compares reactions); "default": the shipped networks


def scenario(case: ClampingCase) -> Scenario:
    """The shipped clamping scenario of the case's chain at its speed with the case's object model,
    long enough for the motion, a slow squeeze, the reaction and its releases."""
    sc = load_scenario(f"clamping_chain{case.chain}_0.05")
    task = sc.replace(motion={"speed": case.speed}).motion.plan()
    return sc.replace(
        seed=case.seed,
        duration=round(task.duration + 1.5, 3),
        motion={"speed": case.speed},
        obstacle={"region": case.region, **MODELS[case.model]},
        classifier=case.classifier,
        controller={
            "reaction": {
                "strategy": case.strategy,
                "stiffness": case.reaction_stiffness,
                "start_from": case.start_from,
            }
        },
    )


@dataclass(frozen=True)
class ClampingRow:
    """One clamping run (``run_case``): a row of clamping_*.csv and of summary.json's clamping_iso
    and clamping_arm_range; the metrics keep their metrics.json names and units (docs/results.md)."""

    label: str
    model: str  # a key of MODELS
    mount: str  # "fixed" | "held"
    region: str
    chain: int
    speed_m_s: float
    strategy: str
    start_from: str
    reaction_stiffness_N_per_mm: float
    seed: int
    classifier: str
    detected: bool
    detection_path: str | None
    decided_as: str | None
    decided_chain: int | None
    detection_delay_ms: float | None
    squeeze_at_detection_N: float | None
    max_squeeze_N: float
    max_link_force_N: float  # the larger link's f_C
    max_force_on_person_N: float
    v_c_m_s: float | None  # the passive-impact bound v_c sqrt(k m_c) (experiments.bounds.contact_bounds)
    m_c_kg: float | None
    passive_bound_N: float | None
    reaction: str
    reaction_to_release_ms: float | None
    released: bool | None
    released_by_reaction: bool  # the hand free before any fallback acted
    pressed_harder: bool | None
    max_force_after_release_N: float | None
    force_on_person_at_end_N: float
    zero_g: bool
    releases: int  # of the never-trapped logic
    fault: str | None
    squeeze_held_at_end: bool
    contact_ms: float  # every contact interval summed
    iso_limit_N: float  # the region's quasi-static limit
    iso_ok: bool | None
    failures: str  # the classes of studies.failures, ";"-joined

    @classmethod
    def from_json(cls, d: dict[str, Any], source: str) -> ClampingRow:
        """A row as written to ``source`` (e.g. "summary.json clamping_iso"); InputError on a key that does not fit."""
        check_keys(cls, d, source)
        return cls(**d)


def run_case(case: ClampingCase) -> tuple[ClampingRow, dict]:
    """One case: its table row and its (reduced) log."""
    sc = scenario(case)
    # a supervisor's warning names its run (a batch interleaves many)
    name = f"{sc.name} ({case.model}, {case.speed:g} m/s, {case.strategy}, from {case.start_from})"
    res = run(sc.replace(name=name), warn=False)
    m, data, obstacle = res.metrics, res.log, res.obstacle
    iso = m.iso_ts_15066
    assert obstacle is not None and iso is not None, "a clamping case has its object"
    t, sq = data["t"], data["squeeze"][:, 0]
    k_det = None if m.detection_s is None else int(np.searchsorted(t, m.detection_s))
    # released by the strategy's own reaction: the hand was free before any fallback (zero-g, or
    # a release of the never-trapped logic) acted
    fallbacks = [s for s in (m.zero_g_s, m.never_trapped_release_s) if s is not None]
    rel = m.release_s
    by_reaction = bool(m.released and rel is not None and (not fallbacks or rel <= min(fallbacks)))
    # the first peak physics allows without any reaction (with a held region's mass in series), the
    # larger over both links at the first touch and at the squeeze's onset; the twin's true robot
    bound = contact_bounds(Robot(robot_models(sc)[0]), obstacle, data)
    row = ClampingRow(
        label=case.label,
        model=case.model,
        mount=obstacle.mount,
        region=case.region,
        chain=case.chain,
        speed_m_s=case.speed,
        strategy=case.strategy,
        start_from=case.start_from,
        reaction_stiffness_N_per_mm=case.reaction_stiffness,
        seed=case.seed,
        classifier=case.classifier,
        detected=m.detected,
        detection_path=m.detection_path,
        decided_as=m.decided_as,
        decided_chain=m.decided_chain,
        detection_delay_ms=m.detection_delay_ms,
        squeeze_at_detection_N=None if k_det is None else round(float(sq[min(k_det, len(sq) - 1)]), 1),
        max_squeeze_N=round(float(sq.max()), 1),
        max_link_force_N=round(float(data["f_contact"].max()), 1),
        max_force_on_person_N=m.max_force_on_person_N,
        v_c_m_s=bound.approach_speed_m_s,
        m_c_kg=bound.impact_mass_kg,
        passive_bound_N=bound.passive_peak_N,
        reaction=m.reaction,
        reaction_to_release_ms=m.reaction_to_release_ms,
        released=m.released,
        released_by_reaction=by_reaction,
        pressed_harder=m.pressed_harder,
        max_force_after_release_N=m.max_force_after_release_N,
        force_on_person_at_end_N=m.force_on_person_at_end_N,
        zero_g=m.zero_g_triggered,
        releases=m.never_trapped_releases,
        fault=None if m.fault is None else str(m.fault),
        squeeze_held_at_end=bool(sq[-1] > CONTACT_EPS_N),
        contact_ms=_contact_ms(t, data["f_contact"][:, 0]),
        # the metrics' one ISO/TS 15066 check: a clamping against the region's quasi-static limit
        iso_limit_N=iso.limit_N,
        iso_ok=iso.ok,
        # the failure classes of studies.failures (the one definition of each)
        failures=";".join(failures(row_of(m, data, sc, "clamping", case.label, case.model))),
    )
    log = {k: data[k] for k in LOG_KEYS}
    log["reaction_start_s"] = m.reaction_start_s
    log["contact_start_s"] = m.contact_start_s
    return row, log


def _contact_ms(t: np.ndarray, f: np.ndarray) -> float:
    """ms during which any link touches the object (the sum of every contact interval)."""
    return round(float((f > CONTACT_EPS_N).sum() * (t[1] - t[0]) * 1e3), 1) if len(t) > 1 else 0.0


# ---------------------------------------------------------------- the studies
def comparison_cases(
    models=("fixed", "held"), speeds=SPEEDS, chains=(1, 2, 3), strategies=STRATEGIES, starts=("desired",), seed=0
):
    return [
        ClampingCase(chain=c, speed=v, model=mdl, strategy=s, start_from=start, seed=seed)
        for start in starts
        for mdl in models
        for v in speeds
        for c in chains
        for s in strategies
    ]


def compare_strategies(cases=None, workers: int | None = None, show: bool = True) -> list[ClampingRow]:
    """Every case (default: both mounts x every chain x 0.05/0.25/0.4 m/s x every clamping
    strategy), rows only."""
    cases = comparison_cases() if cases is None else cases
    return [row for row, _ in parallel_map(run_case, cases, "clamping runs", workers, show=show)]


@dataclass(frozen=True)
class StrategySummary:
    """One (model, start_from, strategy) of the comparison over its runs: how many meet each target,
    and the worst figures (``summarise``; summary.json's clamping_summary)."""

    model: str
    start_from: str
    strategy: str
    runs: int
    released_by_reaction: int
    release_within_110ms: int
    median_release_ms: float | None  # ms, of the runs released by the reaction
    max_release_ms: float | None  # ms
    max_squeeze_N: float  # N
    max_link_force_N: float  # N
    zero_g: int
    faults: int
    squeeze_held_at_end: int
    median_contact_ms: float  # ms


def summarise(rows: list[ClampingRow]) -> list[StrategySummary]:
    """Per (model, start_from, strategy): how many runs meet each target, and the worst figures."""
    out = []
    order = {s: i for i, s in enumerate(STRATEGIES)}
    keys = sorted({(r.model, r.start_from, r.strategy) for r in rows}, key=lambda k: (k[0], k[1], order.get(k[2], 99)))
    for model, start, strategy in keys:
        sel = [r for r in rows if (r.model, r.start_from, r.strategy) == (model, start, strategy)]
        rel = [r.reaction_to_release_ms for r in sel if r.released_by_reaction and r.reaction_to_release_ms is not None]
        out.append(
            StrategySummary(
                model=model,
                start_from=start,
                strategy=strategy,
                runs=len(sel),
                released_by_reaction=sum(r.released_by_reaction for r in sel),
                release_within_110ms=sum(_released_within(r, TARGETS["release_ms"]) for r in sel),
                median_release_ms=float(np.median(rel)) if rel else None,
                max_release_ms=max(rel) if rel else None,
                max_squeeze_N=max(r.max_squeeze_N for r in sel),
                max_link_force_N=max(r.max_link_force_N for r in sel),
                zero_g=sum(r.zero_g for r in sel),
                faults=sum(r.fault is not None for r in sel),
                squeeze_held_at_end=sum(r.squeeze_held_at_end for r in sel),
                median_contact_ms=float(np.median([r.contact_ms for r in sel])),
            )
        )
    return out


def _released_within(r: ClampingRow, ms: float) -> bool:
    """Released by the reaction itself within ``ms``."""
    return r.released_by_reaction and r.reaction_to_release_ms is not None and r.reaction_to_release_ms <= ms


def targets_met(rows: list[ClampingRow]) -> list[tuple[str, float | None, str, int]]:
    """(what, bound, unit, how many of ``rows`` meet it) for each clamping target (``TARGETS``), the
    quasi-static limit and no squeeze held at the end."""
    T = TARGETS

    def count(ok) -> int:
        return sum(1 for r in rows if ok(r))

    detected, ms = T["detected_squeeze_N"], T["release_ms"]
    return [
        (
            "detected at a squeeze <=",
            detected,
            "N",
            count(lambda r: r.detected and (r.squeeze_at_detection_N or 0) <= detected),
        ),
        ("max squeeze <=", T["max_squeeze_N"], "N", count(lambda r: r.max_squeeze_N <= T["max_squeeze_N"])),
        ("max link force <=", T["max_link_force_N"], "N", count(lambda r: r.max_link_force_N <= T["max_link_force_N"])),
        ("released by the reaction itself within", T["release_ms"], "ms", count(lambda r: _released_within(r, ms))),
        ("within the quasi-static limit", None, "", count(lambda r: r.iso_ok)),
        ("no squeeze held at the end", None, "", count(lambda r: not r.squeeze_held_at_end)),
    ]


def best_strategy(summary: list[StrategySummary], start_from: str = "desired") -> str:
    """The strategy that, over every mount, releases the most runs by itself within 110 ms, then has
    the fewest faults, squeezes held at the end and zero-g fallbacks, then the lowest link force."""
    sel = [s for s in summary if s.start_from == start_from]

    def score(strategy):
        rows = [s for s in sel if s.strategy == strategy]
        return (
            -sum(s.release_within_110ms for s in rows),
            sum(s.faults for s in rows),
            sum(s.squeeze_held_at_end for s in rows),
            sum(s.zero_g for s in rows),
            max(s.max_link_force_N for s in rows),
        )

    return min(sorted({s.strategy for s in sel}), key=score)


def iso_cases(speeds=SPEEDS, chains=(1, 2, 3), strategy="auto", seed=0):
    """Held-hand clampings with Algorithm 1 as shipped (``auto``)."""
    return [ClampingCase(chain=c, speed=v, model="held", strategy=strategy, seed=seed) for v in speeds for c in chains]


def arm_range_cases(speeds=SPEEDS, chains=(1, 2, 3), seed=0):
    """Algorithm 1 as shipped (``auto``, the shipped networks) on the hand held by a 1, 5 and 20 N/mm
    arm and fixed on ground."""
    return [
        ClampingCase(chain=c, speed=v, model=mdl, strategy="auto", seed=seed, classifier="default")
        for mdl in ARM_RANGE
        for v in speeds
        for c in chains
    ]


# (column, the failure class of studies.failures a run must not show) of the targets over the arm range
ARM_TARGETS = (
    ("detected", "not_detected"),
    ("right chain", "wrong_decision"),
    ("no trip", "supervisor_trip"),
    ("<= 140 N", "above_limit"),
    ("released, <= 0.5 N at the end", "not_released"),
    ("not pressed harder", "pressed_harder"),
)


def arm_range_table(rows: list[ClampingRow]) -> list[dict]:
    """Per mount of ``ARM_RANGE``: how many runs meet each clamping target (``ARM_TARGETS``), all of
    them, and the largest force on the hand."""
    out = []
    for mdl in ARM_RANGE:
        sel = [r for r in rows if r.model == mdl]
        if not sel:
            continue
        k = (MODELS[mdl].get("anchor_stiffness") or 1.0) if mdl != "fixed" else None
        row: dict = {"mount": "fixed" if k is None else f"held, {k:g} N/mm arm", "runs": len(sel)}
        shown = [set(r.failures.split(";")) for r in sel]
        for name, cls in ARM_TARGETS:
            row[name] = sum(cls not in f for f in shown)
        row["all targets"] = sum(not any(cls in f for _, cls in ARM_TARGETS) for f in shown)
        row["max force (N)"] = max(r.max_force_on_person_N or 0.0 for r in sel)
        out.append(row)
    return out


def arm_range_section(rows: list[ClampingRow]) -> list[str]:
    """The report's table of the clamping targets over the person's arm (``arm_range_table``)."""
    speeds = sorted({r.speed_m_s for r in rows})
    chains = sorted({r.chain for r in rows})
    counts = arm_range_table(rows)
    return [
        "Algorithm 1 as shipped (`auto`, the shipped networks) on the ISO/TS 15066 hand held by a 1, 5 and 20 N/mm "
        "arm and fixed on ground; chains "
        + ", ".join(str(c) for c in chains)
        + " at "
        + ", ".join(f"{v:g}" for v in speeds)
        + " m/s (`studies.clamping.arm_range_cases`, clamping_arm_range.csv). Runs meeting each target: detected, "
        "decided as a clamping of the right chain, no supervisor trip, at most 140 N, at most 0.5 N on the hand at "
        "the end, released (every force <= 0.5 N for 200 ms, nothing again), not pressed harder after the "
        "reaction started (1.5 x its value then + 5 N, or the braked bound).",
        "",
        "\n".join(dict_table(counts, list(counts[0]) if rows else [])),
    ]


def paper_cases(quick: bool = False):
    """Figs. 8b, 10d, 11d with the fixed mount (paper Sec. IV-C2, IV-D): 8b every reaction at
    0.05 m/s and 2 N/mm; 10d the reaction stiffness at 0.4 m/s; 11d the speed, both with the
    paper's clamping reaction (structure opening; Sec. IV-D) and with the elbow opening."""
    cases = [ClampingCase(chain=1, speed=0.05, model="fixed", strategy=s, label=f"fig8b {s}") for s in STRATEGIES]
    stiffnesses = (0.1, 2.0) if quick else (0.1, 0.25, 0.5, 1.0, 2.0)
    speeds = (0.13, 0.42) if quick else (0.05, 0.13, 0.25, 0.37, 0.42)
    for s in ("structure_opening", "elbow_opening"):
        cases += [
            ClampingCase(
                chain=1, speed=0.4, model="fixed", strategy=s, reaction_stiffness=k, label=f"fig10d {s} {k} N/mm"
            )
            for k in stiffnesses
        ]
        cases += [
            ClampingCase(chain=1, speed=v, model="fixed", strategy=s, label=f"fig11d {s} {v} m/s") for v in speeds
        ]
    return cases


def markdown_table(rows: list[Any], columns: list[str]) -> str:
    """A markdown table of typed rows (``ClampingRow``, ``StrategySummary``)."""
    return "\n".join(dict_table([asdict(r) for r in rows], columns))


def figure(results: list[tuple[ClampingRow, dict]], path: Path, title: str, normalize: bool) -> None:
    """Link force (the sensor's f_C) after the reaction starts, per run, as the paper's Figs. 8b,
    10d and 11d plot it (normalised to its maximum after the reaction's start for 8b)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.0), constrained_layout=True)
    ax = fig.subplots()
    for row, log in results:
        t0 = log["reaction_start_s"] if log["reaction_start_s"] is not None else log["contact_start_s"]
        if t0 is None:
            continue
        t, f = log["t"], log["f_contact"][:, 0]
        w = (t >= t0 - 0.02) & (t <= t0 + 0.3)
        after = t >= t0
        scale = f[after].max() if normalize and f[after].max() > 0 else 1.0
        ax.plot((t[w] - t0) * 1e3, f[w] / scale, lw=1.4, label=row.label.split(" ", 1)[1])
    ax.axvline(0.0, color="tab:blue", lw=0.8, ls=":")
    ax.set_xlabel("time from the reaction's start (ms)")
    ax.set_ylabel("normalized link force" if normalize else "link force $f_C$ (N)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


# the comparison table: every figure of a strategy summary but the median contact time
COMPARISON_COLUMNS = [f.name for f in fields(StrategySummary) if f.name != "median_contact_ms"]
ISO_COLUMNS = [
    "chain",
    "speed_m_s",
    "detection_path",
    "detection_delay_ms",
    "squeeze_at_detection_N",
    "max_squeeze_N",
    "max_link_force_N",
    "passive_bound_N",
    "reaction",
    "reaction_to_release_ms",
    "contact_ms",
    "iso_limit_N",
    "iso_ok",
    "squeeze_held_at_end",
]
PAPER_COLUMNS = [
    "label",
    "detection_delay_ms",
    "squeeze_at_detection_N",
    "max_squeeze_N",
    "max_link_force_N",
    "passive_bound_N",
    "reaction",
    "reaction_to_release_ms",
    "released_by_reaction",
    "squeeze_held_at_end",
]


def clamping_study(out: str | Path, quick: bool = False, workers: int | None = None, show: bool = True) -> dict:
    """All three: writes ``out``/clamping_{comparison,iso,paper}.csv, clamping.md (the tables for
    report.md) and fig8b/fig10d/fig11d_clamping_fixed.png; returns the summary."""
    out = Path(out)
    speeds = (0.05, 0.4) if quick else SPEEDS
    comp = compare_strategies(comparison_cases(speeds=speeds, starts=("desired", "actual")), workers, show)
    summary = summarise(comp)
    best = best_strategy(summary, "desired")
    iso = [row for row, _ in parallel_map(run_case, iso_cases(speeds=speeds), "ISO/TS 15066 runs", workers, show=show)]
    paper = parallel_map(run_case, paper_cases(quick), "paper figures (fixed mount)", workers, show=show)
    paper_rows = [row for row, _ in paper]
    for name, rows in (("comparison", comp), ("iso", iso), ("paper", paper_rows)):
        write_csv(out / f"clamping_{name}.csv", [asdict(r) for r in rows])
    for fig, normalize, title in (
        ("fig8b", True, "Fig. 8b: clamping at 0.05 m/s, fixed mount, every reaction"),
        ("fig10d", False, "Fig. 10d: clamping at 0.4 m/s, reaction stiffness, fixed mount"),
        ("fig11d", False, "Fig. 11d: clamping, platform speed, fixed mount"),
    ):
        sel = [(row, log) for row, log in paper if row.label.startswith(fig)]
        figure(sel, out / f"{fig}_clamping_fixed.png", title, normalize)
    md = [
        "### Clamping reactions compared (same runs: chains 1-3, "
        + ", ".join(f"{v}" for v in speeds)
        + " m/s, the ISO/TS 15066 hand fixed and held, oracle chain)",
        "",
        markdown_table(summary, COMPARISON_COLUMNS),
        "",
        f"Best measured (every mount, the paper's start from the desired pose; `best_strategy`): `{best}`; "
        f"from the measured pose: `{best_strategy(summary, 'actual')}`.",
        "",
        "### ISO/TS 15066: held-hand clampings, Algorithm 1 (`auto`)",
        "",
        markdown_table(iso, ISO_COLUMNS),
        "",
        "### Paper Figs. 8b, 10d, 11d with the fixed mount",
        "",
        markdown_table(paper_rows, PAPER_COLUMNS),
        "",
    ]
    (out / "clamping.md").write_text("\n".join(md))
    return {"summary": summary, "best": best, "comparison": comp, "iso": iso, "paper": paper_rows}


def main(argv=None) -> None:
    """``python -m parasafe.studies.clamping --out DIR [--quick] [--workers N]``."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m parasafe.studies.clamping", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/clamping", help="output directory")
    ap.add_argument("--quick", action="store_true", help="0.05 and 0.4 m/s only, fewer figure points")
    ap.add_argument("--workers", type=int, default=None, help="parallel runs (default: all cores)")
    a = ap.parse_args(argv)
    s = clamping_study(a.out, quick=a.quick, workers=a.workers)
    print((Path(a.out) / "clamping.md").read_text())
    print(f"best: {s['best']}")


if __name__ == "__main__":
    main()
