"""``parasafe reproduce``: the paper's experiments on the twin (Sec. IV; Figs. 5, 7, 8, 10, 11), each with
the paper's configuration and with parasafe's defaults, the physics bound next to every measured force,
and the studies of parasafe's own additions (estimators, clamping reactions, ISO/TS 15066, high speed).

Configurations (``CONFIGS``):

- ``paper``: the paper's controller (``experiments.presets.with_preset(scenario, "paper")``: the
  momentum observer with the fixed thresholds, Algorithm 1 as published);
- ``parasafe``: the scenario's defaults (the estimator the sensors allow, thresholds that follow the
  commanded motion, motor-limited reactions from the measured state, the squeeze path, ``auto``
  answering clampings with the elbow opening).

The clamping figures (8b, 10d, 11d) use the fixed mount, the paper's force-sensor fixture. Every
collision row carries ``experiments.bounds.contact_bounds`` (the passive peak v sqrt(k m) and the
peak braking can reach from the measured detection on). All runs go through one parallel map with
a progress bar; the estimator comparison (``studies.estimators``) follows with its own. The report
is ``studies.report``: every figure in it comes from the rows written here.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, fields, replace
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..experiments.batch import default_workers, parallel_map, write_csv
from ..experiments.bounds import ContactBounds, contact_bounds
from ..experiments.build import RunResult, robot_models
from ..experiments.metrics import IsoCheck, RunMetrics
from ..experiments.plots import compare_plot
from ..experiments.presets import with_preset
from ..experiments.run import run
from ..experiments.scenario import Scenario, load_scenario
from ..learn.evaluate import plot_confusion_from_model
from ..model.robot import Robot
from . import clamping
from .estimators import StudySettings, run_study
from .report import FIGURE_TABLES, ROW_KEYS, WHO, RunRow, write_report

CONFIGS = ("paper", "parasafe")
# the four contact situations of the paper's Figs. 9-11
CONTACTS = {
    "platform": "platform_collision_0.4",
    "link1": "link1_collision_chain1_0.4",
    "link2": "link2_collision_chain1_0.4",
    "clamping": "clamping_chain1_0.4",
}
# beyond the paper's speeds: up to 1.5 m/s, a held ISO/TS 15066 lower arm, and free motions at the same speeds
HIGH_SPEED = ("lower_arm_collision_1.0", "lower_arm_collision_1.5", "free_motion_1.0", "free_motion_1.5")
# The paper's figures (IROS 2023, Sec. IV); the report sets the twin's beside each of them.
PAPER = {
    "max_force_retraction_N": 70.0,  # Figs. 10, 11: retraction keeps the force at or below this
    "max_release_ms": 130.0,  # Figs. 10, 11: every contact terminated within this
    "clamping_release_ms": 110.0,  # Fig. 8b: clamping released within this
    "detection_ms": 40.0,  # Fig. 11a: platform contacts at these speeds detected within this
    "detection_speeds_m_s": (0.13, 0.37),  # Fig. 11a
    "clamping_accuracy": 0.80,  # Fig. 7a: collision vs clamping on the held-out configuration
    "chain_accuracy": 0.90,  # Fig. 7b: which chain, on the held-out configuration (> 90 %)
    "fig8a_release_ms": {"zero_g": 34.0, "retraction": 74.0},  # Fig. 8a: platform collision, 0.25 m/s
    "fig8a_max_force_N": 50.0,  # Fig. 8a: the collision chosen, f_max = 50 N
    "fig10a_release_ms": {"softest": 55.0, "stiffest": 100.0},  # Fig. 10a: 0.1 vs 2 N/mm, contact end
    "fig11_max_force_N": 60.0,  # Fig. 11c, d: link 2 and clamping, "as a result of the reaction"
    "fig11a_release_ms": 90.0,  # Fig. 11a: platform, the retraction terminates the contact within this
    "fig11b_force_N": 30.0,  # Fig. 11b: link 1, the lowest contact forces
}
# Algorithm 1 with the shipped FNNs, closed loop: a clamping and a link-2 collision per chain, a platform collision
CLOSED_LOOP = tuple(n for c in (1, 2, 3) for n in (f"clamping_chain{c}_0.05", f"link2_collision_chain{c}_0.4")) + (
    "platform_collision_0.25",
)


def _estimator_study(**settings) -> StudySettings:
    """The estimator comparison of every scale: three estimators, the controller cycle not timed (bench's job)."""
    return StudySettings(variants=("momentum", "kalman", "fusion"), cycle_time=False, **settings)


@dataclass(frozen=True)
class Scale:
    """How many runs: the grids of every section (``FULL``, ``QUICK``, and ``SMOKE`` for the tests)."""

    name: str
    seeds: tuple = (0, 1, 2, 3, 4)
    stiffnesses: tuple = (0.1, 0.25, 0.5, 1.0, 2.0)  # N/mm, Fig. 10
    speeds: tuple = (0.05, 0.13, 0.25, 0.37, 0.42)  # m/s, Fig. 11
    paper_starts: tuple = ("desired", "actual")  # the paper's configuration from its own and the measured pose
    limit_accels: tuple = (2.5, 5.0, 10.0, 20.0, 40.0)  # m/s^2, reaction limits
    closed_loop: tuple = CLOSED_LOOP  # Algorithm 1 with the shipped FNNs on these shipped scenarios
    clamping_speeds: tuple = clamping.SPEEDS  # the clamping reactions compared
    clamping_chains: tuple = (1, 2, 3)
    clamping_starts: tuple = ("actual", "desired")
    iso_speeds: tuple = clamping.SPEEDS  # the held-hand ISO/TS 15066 table
    iso_chains: tuple = (1, 2, 3)
    arm_speeds: tuple = clamping.SPEEDS  # the clamping targets over the person's arm (1, 5, 20 N/mm, fixed)
    arm_chains: tuple = (1, 2, 3)
    estimators: StudySettings = field(default_factory=_estimator_study)


FULL = Scale("full")
QUICK = Scale(
    "quick",
    seeds=(0, 1),
    stiffnesses=(0.1, 2.0),
    speeds=(0.13, 0.42),
    limit_accels=(5.0, 20.0),
    clamping_speeds=(0.05, 0.4),
    clamping_chains=(1,),
    clamping_starts=("actual",),
    arm_speeds=(0.05, 0.4),
    estimators=_estimator_study(calibration_motions=8, test_minutes=0.25),
)
SMOKE = Scale(  # every section with the fewest runs that still make each claim (tests/test_reproduce.py)
    "smoke",
    seeds=(0,),
    stiffnesses=(0.1, 2.0),
    speeds=(0.13, 0.42),
    paper_starts=("desired",),
    limit_accels=(),
    closed_loop=("link2_collision_chain1_0.4",),
    clamping_speeds=(0.4,),
    clamping_chains=(1,),
    clamping_starts=("actual",),
    iso_speeds=(0.4,),
    iso_chains=(1,),
    arm_speeds=(0.4,),
    arm_chains=(1,),
    estimators=_estimator_study(calibration_motions=3, test_minutes=0.05, collisions=("platform_collision_0.4",)),
)
SCALES = {s.name: s for s in (FULL, QUICK, SMOKE)}


@dataclass(frozen=True)
class Case:
    figure: str
    label: str
    config: str  # a key of CONFIGS
    scenario: Scenario


def configured(sc: Scenario, config: str) -> Scenario:
    """``sc`` with the paper's configuration (``paper``) or as it is (``parasafe``: its defaults)."""
    return with_preset(sc, "paper") if config == "paper" else sc


def _paper_strategy(kind: str) -> str:
    # paper Sec. IV-D: retraction for collisions, structure opening (with the retraction of
    # Algorithm 1) for clamping; the chain is given (oracle) so that the figures compare the
    # reactions, not the classifier (evaluated on its own in Fig. 7 and the closed-loop table)
    return "retraction+structure_opening" if kind == "clamping" else "retraction"


def _with_speed(sc: Scenario, speed: float, clamping_: bool) -> Scenario:
    sc = sc.replace(motion={"speed": speed})
    task = sc.motion.plan()
    at = sc.required_obstacle("a sweep of the contact speed").at
    # long enough for the contact, its (slow, for a clamping) detection and the reaction
    duration = min(task.duration, at * task.duration) + (3.0 if clamping_ else 0.6)
    return sc.replace(duration=round(duration, 3))


def _fig8_cases(scale: Scale) -> list[Case]:
    """Fig. 8a (and Fig. 5 from its runs) over the seeds, Fig. 8b with every clamping reaction."""
    out: list[Case] = []
    plat = load_scenario("platform_collision_0.25")
    for seed in scale.seeds:
        for config in CONFIGS:
            base = configured(plat, config).replace(seed=seed)
            for strat in ("none", "zero_g", "retraction"):
                sc = base.replace({"controller.reaction.strategy": strat, "controller.reaction.stiffness": 2.0})
                out.append(Case("fig8a", strat, config, sc))
            if config == "paper" and "actual" in scale.paper_starts:
                sc = base.replace(
                    {
                        "controller.reaction.strategy": "retraction",
                        "controller.reaction.stiffness": 2.0,
                        "controller.reaction.start_from": "actual",
                    }
                )
                out.append(Case("fig8a", "retraction (start from actual)", config, sc))
    # the paper's clamping figures were measured on its force-sensor fixture: the fixed mount
    clamp = load_scenario("clamping_chain1_0.05").replace(obstacle={"mount": "fixed"})
    strategies = ("zero_g", "retraction", "structure_opening", "retraction+structure_opening")
    for config in CONFIGS:
        for strat in strategies + (("auto",) if config == "parasafe" else ()):
            sc = configured(clamp, config).replace(
                {"controller.reaction.strategy": strat, "controller.reaction.stiffness": 2.0, "classifier": "oracle"}
            )
            out.append(Case("fig8b", strat, config, sc))
    return out


def _sweep_cases(scale: Scale) -> list[Case]:
    """Figs. 10 (reaction stiffness at 0.4 m/s) and 11 (platform speed) for each contact: the paper's
    configuration from each of its starts, parasafe's Algorithm 1 as shipped, the chain given (oracle)."""
    out: list[Case] = []
    for kind, name in CONTACTS.items():
        base = load_scenario(name)
        if kind == "clamping":
            base = base.replace(obstacle={"mount": "fixed"})
        variants = [("paper", start, _paper_strategy(kind)) for start in scale.paper_starts]
        variants.append(("parasafe", None, "auto"))
        for config, start, strat in variants:
            reaction = {"controller.reaction.strategy": strat, "classifier": "oracle"} | (
                {"controller.reaction.start_from": start} if start else {}
            )
            suffix = f" ({start})" if config == "paper" else ""
            for k in scale.stiffnesses:
                sc = configured(base, config).replace({**reaction, "controller.reaction.stiffness": k})
                out.append(Case(f"fig10_{kind}", f"{k} N/mm{suffix}", config, sc))
            for v in scale.speeds:
                sc = _with_speed(configured(base, config), v, kind == "clamping")
                sc = sc.replace({**reaction, "controller.reaction.stiffness": 2.0})
                out.append(Case(f"fig11_{kind}", f"{v} m/s{suffix}", config, sc))
    return out


def _limits_cases(scale: Scale) -> list[Case]:
    """The paper's retraction of a platform collision at 0.4 m/s under each reaction limit: release time vs force."""
    plat = with_preset(load_scenario(CONTACTS["platform"]), "paper")
    out = []
    for acc in scale.limit_accels:
        for start in scale.paper_starts:
            reaction = {
                "controller.reaction.strategy": "retraction",
                "controller.reaction.start_from": start,
                "controller.reaction.limits.acceleration": [acc, acc, 6 * acc],
                "controller.reaction.limits.jerk": [100 * acc, 100 * acc, 600 * acc],
            }
            out.append(Case("limits", f"a_max {acc} m/s^2 ({start})", "paper", plat.replace(reaction)))
    return out


def cases(scale: Scale) -> list[Case]:
    """The runs of the paper's figures (both configurations), the reaction limits, the closed loop with
    the FNNs (parasafe's defaults) and the high-speed contacts (as shipped)."""
    closed_loop = {"controller.reaction.strategy": "auto", "classifier": "default"}
    return [
        *_fig8_cases(scale),
        *_sweep_cases(scale),
        *_limits_cases(scale),
        *(Case("closed_loop_fnn", n, "parasafe", load_scenario(n).replace(closed_loop)) for n in scale.closed_loop),
        *(Case("high_speed", n, c, configured(load_scenario(n), c)) for n in HIGH_SPEED for c in CONFIGS),
    ]


def clamping_jobs(scale: Scale) -> tuple[list, list, list]:
    """(the clamping reactions compared on the same runs, the held-hand ISO/TS 15066 runs, the
    clamping targets over the person's arm): ``studies.clamping`` cases."""
    comparison = clamping.comparison_cases(
        speeds=scale.clamping_speeds, chains=scale.clamping_chains, starts=scale.clamping_starts
    )
    iso = clamping.iso_cases(speeds=scale.iso_speeds, chains=scale.iso_chains)
    arm = clamping.arm_range_cases(speeds=scale.arm_speeds, chains=scale.arm_chains)
    return comparison, iso, arm


LOG_KEYS = ("t", "f_contact", "squeeze", "F_hat", "F_true", "eps_r", "eps_g")


def _run_case(case: Case):
    res = run(case.scenario)
    true_robot = Robot(robot_models(case.scenario)[0])
    bounds = contact_bounds(true_robot, res.obstacle, res.log, res.metrics.detection_s)
    res.log = {k: v for k, v in res.log.items() if k in LOG_KEYS}
    return res, bounds


def _job(item):
    """One run of the parallel map: a Case (RunResult, its bounds) or a clamping case (its row)."""
    if isinstance(item, Case):
        return _run_case(item)
    return clamping.run_case(item)[0]


def _row(case: Case, m: RunMetrics, bounds: ContactBounds) -> RunRow:
    sc = case.scenario
    row = {
        "figure": case.figure,
        "label": case.label,
        "config": case.config,
        "scenario": sc.name,
        "strategy": str(sc.controller.reaction.strategy),
        "start_from": sc.controller.reaction.start_from,
        "reaction_stiffness_N_per_mm": round(sc.controller.reaction.stiffness / 1e3, 6),
        "speed_m_s": sc.motion.speed,
        "seed": sc.seed,
        "obstacle_kind": sc.obstacle.kind if sc.obstacle else None,  # the truth the classifiers are judged on
        "obstacle_chain": sc.obstacle.chain if sc.obstacle and sc.obstacle.kind == "clamping" else None,
        # the ISO/TS 15066 check (None: no obstacle); RunRow keeps the ones it names
        **{f"iso_{f.name}": getattr(m.iso_ts_15066, f.name, None) for f in fields(IsoCheck)},
        **bounds.as_dict(),
    }
    values: dict[str, Any] = {k: row[k] if k in row else getattr(m, k) for k in ROW_KEYS}
    return RunRow(**values)


# ------------------------------------------------------------------------------------------ plots
def _fig5(results, path: Path) -> None:
    """Normalised contact force and |F^| against eps_r < eps_g for zero-g and retraction (paper Fig. 5)."""
    fig = Figure(figsize=(7, 5.5), constrained_layout=True)
    axes = fig.subplots(2, 1, sharex=True)
    for res, label in results:
        log, m = res.log, res.metrics
        t0 = m.contact_start_s
        w = (log["t"] >= t0 - 0.02) & (log["t"] <= t0 + 0.2)
        tt = (log["t"][w] - t0) * 1e3
        f = log["f_contact"][w, 0]
        (line,) = axes[0].plot(tt, f / f.max(), label=label)
        axes[1].plot(tt, np.abs(log["F_hat"][w, 1]), color=line.get_color(), label=f"{label}: $|\\hat F_y|$")
    eps_r, eps_g = results[0][0].log["eps_r"][1], results[0][0].log["eps_g"][1]
    axes[1].axhline(eps_r, color="k", ls=":", label=r"$\epsilon_{r}$")
    axes[1].axhline(eps_g, color="k", ls="-.", label=r"$\epsilon_{g}$")
    axes[0].set_ylabel("normalized contact force")
    axes[1].set_ylabel("estimated force (N)")
    axes[1].set_xlabel("time from contact start (ms)")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    speed = results[0][0].scenario.motion.speed
    axes[0].set_title(f"Zero-g vs retraction, platform collision {speed:g} m/s (cf. paper Fig. 5)", fontsize=10)
    fig.savefig(path, dpi=120)


def _plots(pairs: list, out: Path) -> list[str]:
    """Every figure's PNG, for each configuration (the parasafe ones with the suffix _parasafe);
    returns the file names."""
    names = []

    def plot(sel, name, title, label=lambda c: c.label, **kw):
        if sel:
            compare_plot([r for r, _ in sel], [label(c) for _, c in sel], out / name, title, **kw)
            names.append(name)

    for config in CONFIGS:
        tag, who = ("" if config == "paper" else "_parasafe"), WHO[config]
        mine = [(r, c) for r, c in pairs if c.config == config]
        # the sweeps of the paper's configuration from its own pose only
        sweeps = [
            (r, c) for r, c in mine if config != "paper" or c.scenario.controller.reaction.start_from == "desired"
        ]
        fig8a = [(r, c) for r, c in mine if c.figure == "fig8a" and c.scenario.seed == 0]
        if fig8a:
            speed, k = fig8a[0][1].scenario.motion.speed, fig8a[0][0].obstacle.stiffness / 1e3
            title = f"Platform collision {speed:g} m/s, {k:g} N/mm, {who} (cf. paper Fig. 8a)"
            plot(fig8a, f"fig8a_collision{tag}.png", title)
            if config == "paper":
                fig5 = [(r, c.label) for r, c in fig8a if c.label in ("zero_g", "retraction")]
                _fig5(fig5, out / "fig5_thresholds.png")
                names.append("fig5_thresholds.png")
        fig8b = [(r, c) for r, c in mine if c.figure == "fig8b"]
        title = f"Clamping at chain 1, fixed mount, {who} (cf. paper Fig. 8b)"
        plot(fig8b, f"fig8b_clamping{tag}.png", title, normalize=True, window_s=2.5)
        for kind in CONTACTS:
            for fig, what in (("fig10", "reaction stiffness"), ("fig11", "platform speed")):
                plot(
                    [(r, c) for r, c in sweeps if c.figure == f"{fig}_{kind}"],
                    f"{fig}_{kind}{tag}.png",
                    f"{what.capitalize()}, {kind} contact, {who} (cf. paper Fig. {fig[3:]})",
                    label=lambda c: c.label.replace(" (desired)", ""),
                )
    sel = [(r, c) for r, c in pairs if c.figure == "high_speed" and r.metrics.contact_start_s is not None]
    plot(sel, "high_speed.png", "Held lower arm at 1.0 and 1.5 m/s", label=lambda c: f"{c.label}, {c.config}")
    return names


# ------------------------------------------------------------------------------------------ the run
def reproduce(out: Path, quick: bool = False, workers: int | None = None, scale: Scale | None = None) -> dict:
    """Every run of ``scale`` (default: ``QUICK`` if ``quick`` else ``FULL``), the CSV tables, figures,
    ``summary.json`` and ``report.md`` in ``out``; returns the summary."""
    scale = scale or (QUICK if quick else FULL)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or default_workers()
    t0 = time.perf_counter()
    cs = cases(scale)
    comparison, iso, arm = clamping_jobs(scale)
    # the longest runs first, so that the last worker does not finish alone
    jobs = list(comparison) + list(iso) + list(arm) + cs
    order = sorted(range(len(jobs)), key=lambda i: -_cost(jobs[i]))
    done = parallel_map(_job, [jobs[i] for i in order], "reproduce runs", workers)
    results = iter([r for _, r in sorted(zip(order, done), key=lambda p: p[0])])  # in the order of jobs
    comparison_rows: list[clamping.ClampingRow] = list(islice(results, len(comparison)))
    # the ISO and arm-range rows as the CSV files and summary.json hold them (report.py reads them back typed)
    iso_rows = [asdict(r) for r in islice(results, len(iso))]
    arm_rows = [asdict(r) for r in islice(results, len(arm))]
    runs: list[tuple[RunResult, ContactBounds]] = list(results)  # (the run, its physics bounds)
    pairs = [(res, c) for (res, _), c in zip(runs, cs)]
    rows = [_row(c, res.metrics, bounds) for (res, bounds), c in zip(runs, cs)]
    write_csv(out / "all_runs.csv", [asdict(r) for r in rows], ROW_KEYS)
    for fig in FIGURE_TABLES:
        write_csv(out / f"{fig}.csv", [asdict(r) for r in rows if r.figure.startswith(fig)], ROW_KEYS)
    write_csv(out / "clamping_comparison.csv", [asdict(r) for r in comparison_rows])
    write_csv(out / "clamping_iso.csv", iso_rows)
    if arm_rows:
        write_csv(out / "clamping_arm_range.csv", arm_rows)
    figures = _plots(pairs, out)
    # Fig. 7: the shipped classifiers' confusion matrices on their held-out configuration, from their
    # stored evaluation (model.json of `parasafe train`)
    fig7 = plot_confusion_from_model(None, out / "fig7_confusion.png")
    figures.append("fig7_confusion.png")
    runs_s = time.perf_counter() - t0
    est_settings = replace(scale.estimators, workers=workers)
    est = run_study(est_settings, out=out / "estimators")
    wall = time.perf_counter() - t0
    summary = {
        "scale": scale.name,
        "quick": scale is QUICK,
        "workers": workers,
        "runs": len(rows),
        "clamping_runs": len(comparison_rows) + len(iso_rows) + len(arm_rows),
        "wall_time_s": round(wall, 1),
        "runs_wall_time_s": round(runs_s, 1),
        "estimator_study_wall_time_s": round(wall - runs_s, 1),
        "figures": figures,
        "fig7": fig7,
        "paper": PAPER,
        "estimator_settings": {k: v for k, v in vars(est_settings).items() if k != "workers"},
        "estimators": [asdict(r) for r in est.summary],
        "clamping_grid": {"chains": list(scale.clamping_chains), "speeds": list(scale.clamping_speeds)},
        "clamping_summary": [asdict(r) for r in clamping.summarise(comparison_rows)],
        "clamping_iso": iso_rows,
        "clamping_arm_range": arm_rows,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    write_report(out / "report.md", rows, summary)
    return summary


def _cost(job) -> float:
    """s of simulated time: the order of the parallel map (longest first)."""
    if isinstance(job, Case):
        return job.scenario.duration
    return clamping.scenario(job).duration
