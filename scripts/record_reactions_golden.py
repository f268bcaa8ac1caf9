"""Golden figures: what the shipped scenarios measure on the twin, each beside the physics bound it
must respect, kept in a file so that any change of behaviour shows in a diff.

    python scripts/record_reactions_golden.py --write    # rewrite tests/golden/reactions.json
    python scripts/record_reactions_golden.py            # print the file as a table

Every case of ``cases()`` is run and measured; beside its largest contact force the file keeps the
bounds of ``experiments.bounds.contact_bounds`` at its first contact: the passive spring-mass peak
v sqrt(k mu) and the braked frontier (the motors braking at their limit from the measured
detection on), docs/design.md, "Contact physics". tests/test_reaction.py runs the cases again,
compares within ``TOLERANCE`` and asserts the bounds (``bound_problems``). Review the diff of the
file like code: a figure that got worse must be explained in the commit that changes it.

The cases are the shipped contact scenarios with parasafe's defaults (each with its own strategy;
clampings with Algorithm 1 and the scenario's ground truth as classifier, so that the figures are
the reactions', not the networks'), the shipped free motions, and the paper's experiments with the
paper's configuration (``experiments.presets``), each next to the paper's figure where the paper
has one (``PAPER_FIGURES``).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from parasafe.experiments.batch import parallel_map
from parasafe.experiments.bounds import contact_bounds
from parasafe.experiments.build import robot_models
from parasafe.experiments.presets import with_preset
from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario
from parasafe.model.robot import Robot

GOLDEN_FILE = Path(__file__).resolve().parents[1] / "tests" / "golden" / "reactions.json"

# How far a re-run may differ from the file. The twin is deterministic for a seed on one machine;
# these cover another machine's floating point (BLAS, CPU) and nothing more: one control cycle
# (1 ms) of timing, 2 % (at least 0.5 N) of a force.
TOLERANCE = {"ms": 1.0, "force_rel": 0.02, "force_abs": 0.5}
TIME_KEYS = ("detection_delay_ms", "reaction_to_release_ms")
FORCE_KEYS = ("max_contact_force_N", "max_squeeze_N")
EXACT_KEYS = ("detected", "released", "reaction", "fault", "squeeze_held_at_end")

# The paper's figures for its experiments (IROS 2023, Sec. IV-C/D), reported next to the twin's.
PAPER_FIGURES = {
    "paper/platform_collision_0.25/none": {"max_contact_force_N": 50.0, "note": "Fig. 8a, no reaction"},
    "paper/platform_collision_0.25/zero_g": {"reaction_to_release_ms": 34.0, "note": "Fig. 8a"},
    "paper/platform_collision_0.25/retraction": {"reaction_to_release_ms": 74.0, "note": "Fig. 8a"},
    "paper/platform_collision_0.4/retraction": {
        "max_contact_force_N": 70.0,
        "reaction_to_release_ms": 130.0,
        "note": "Figs. 10a, 11a: at most",
    },
    "paper/clamping_chain1_0.05/zero_g": {"released": False, "note": "Fig. 8b: zero-g never released it"},
    "paper/clamping_chain1_0.05/retraction": {"reaction_to_release_ms": 110.0, "note": "Fig. 8b: at most"},
    "paper/clamping_chain1_0.05/structure_opening": {"reaction_to_release_ms": 110.0, "note": "Fig. 8b: at most"},
    "paper/clamping_chain1_0.05/retraction+structure_opening": {
        "reaction_to_release_ms": 110.0,
        "note": "Fig. 8b: at most",
    },
}


@dataclass(frozen=True)
class Case:
    """One golden run: a shipped scenario, with its own strategy or another, with parasafe's defaults
    or a preset, with file-unit changes (``changes``: dotted key -> value)."""

    scenario: str
    strategy: str | None = None
    preset: str | None = None
    changes: tuple = field(default_factory=tuple)  # ((dotted key, value), ...)

    @property
    def id(self) -> str:
        head = f"{self.preset}/" if self.preset else ""
        return f"{head}{self.scenario}/{self.strategy or 'own'}"

    def build(self):
        sc = load_scenario(self.scenario)
        if self.preset:
            sc = with_preset(sc, self.preset)
        if self.changes:
            sc = sc.replace(dict(self.changes))
        if self.strategy:
            sc = sc.replace({"controller.reaction.strategy": self.strategy})
        return sc


def cases() -> list[Case]:
    names = list(library())
    out: list[Case] = []
    for name in names:
        if name.startswith("free_motion"):
            out.append(Case(name))
        elif name.startswith("clamping"):
            out.append(Case(name, "auto", changes=(("classifier", "oracle"),)))
        else:
            out.append(Case(name))
    fixed = (("obstacle.mount", "fixed"), ("classifier", "oracle"))
    for strategy in ("none", "zero_g", "retraction"):  # Fig. 8a
        out.append(Case("platform_collision_0.25", strategy, "paper"))
    out.append(Case("platform_collision_0.4", "retraction", "paper"))  # Figs. 10a, 11a
    for strategy in ("zero_g", "retraction", "structure_opening", "retraction+structure_opening"):  # Fig. 8b
        out.append(Case("clamping_chain1_0.05", strategy, "paper", fixed))
    return out


def measure(case: Case) -> dict:
    """The golden figures of one case (rounded as the file keeps them) and its physics bounds."""
    sc = case.build()
    res = run(sc)
    m, log = res.metrics, res.log
    b = contact_bounds(Robot(robot_models(sc)[0]), res.obstacle, log, m.detection_s)
    share = m.max_threshold_share_before_contact or 0.0
    out = {
        "detected": bool(m.detected),
        "detection_delay_ms": m.detection_delay_ms,
        "reaction": m.reaction,
        "released": bool(m.released) if m.contact_start_s is not None else None,
        "reaction_to_release_ms": m.reaction_to_release_ms,
        "max_contact_force_N": m.max_contact_force_N,
        "max_squeeze_N": m.max_squeeze_N,
        "squeeze_held_at_end": bool(log["squeeze"][-1].max() > 0.0) if log["squeeze"].size else False,
        "fault": None if m.fault is None else str(m.fault),
        # the largest |F^| before any contact as a share of the detector's own threshold (1: detected)
        "free_threshold_share": share,
        "max_contact_force_2ms_N": m.max_contact_force_2ms_N,
        # what `parasafe check` plans (kinematics) and the body the run touched first
        "planned_bodies": None if m.obstacle is None else list(m.obstacle.planned_bodies),
        "first_touched": (m.touched_bodies or [None])[0],
        # the bounds at the first contact (None: no contact): what physics allows the peak to be
        "bounds": {
            "passive_peak_N": b.passive_peak_N,
            "braked_peak_N": b.braked_peak_N,
            "quarter_period_ms": b.quarter_period_ms,
        },
    }
    return out


# The 1-D spring-mass model against the twin: the twin's contact has a pad's own mass, the
# impedance's spring and a contact solver, worth a few percent of the peak (docs/design.md).
FRONTIER_SLACK = 0.95


def bound_problems(figures: dict, case_id: str) -> list[str]:
    """Where a case's figures break their physics bounds, as readable lines (empty: they hold).

    - every contact peaks at least at the braked frontier: no detector and reaction beat the motors
      braking at their torque limit from the detection on (within ``FRONTIER_SLACK``);
    - a collision detected before half the quarter period keeps its peak (held two cycles, without
      a pad's one-cycle spike) below the passive peak v sqrt(k mu): the reaction acted before it;
    - a free motion stays below the detector's threshold of every cycle, and is never detected;
    - the body the run touches first is one `parasafe check` planned (kinematics of the task)."""
    problems = []
    if figures["first_touched"] is not None and figures["first_touched"] not in figures["planned_bodies"]:
        problems.append(f"the run touched {figures['first_touched']} first, check planned {figures['planned_bodies']}")
    b = figures["bounds"]
    force, force_2ms = figures["max_contact_force_N"], figures["max_contact_force_2ms_N"]
    if b["passive_peak_N"] is None:  # no contact: a free motion
        if figures["detected"] or figures["free_threshold_share"] >= 1.0:
            problems.append(f"free motion detected (|F^| / threshold up to {figures['free_threshold_share']})")
        return problems
    if b["braked_peak_N"] is not None and force < FRONTIER_SLACK * b["braked_peak_N"]:
        problems.append(f"peak {force} N below the braked frontier {b['braked_peak_N']} N")
    early = figures["detection_delay_ms"] is not None and figures["detection_delay_ms"] < 0.5 * b["quarter_period_ms"]
    if "collision" in case_id and early and force_2ms >= b["passive_peak_N"]:
        problems.append(f"detected early but the peak {force_2ms} N reached the passive {b['passive_peak_N']} N")
    return problems


def measure_all(workers: int | None = None, show: bool = True) -> dict[str, dict]:
    cs = cases()
    results = parallel_map(measure, cs, "golden runs", workers, show=show)
    return {c.id: r for c, r in zip(cs, results)}


def compare(measured: dict, golden: dict) -> list[str]:
    """What differs beyond TOLERANCE, as readable lines (empty: the same)."""
    problems = []
    for key, want in golden.items():
        if key not in measured:
            continue
        got = measured[key]
        if key in TIME_KEYS and want is not None and got is not None:
            if abs(got - want) > TOLERANCE["ms"]:
                problems.append(f"{key}: {got} ms, golden {want} ms (tolerance {TOLERANCE['ms']} ms)")
        elif key in FORCE_KEYS and want is not None and got is not None:
            tol = max(TOLERANCE["force_abs"], TOLERANCE["force_rel"] * abs(want))
            if abs(got - want) > tol:
                problems.append(f"{key}: {got} N, golden {want} N (tolerance {tol:.2f} N)")
        elif key == "bounds":
            continue  # asserted by bound_problems, recomputed from the run
        elif key == "free_threshold_share":
            if abs(got - want) > 0.05:
                problems.append(f"{key}: {got}, golden {want} (tolerance 0.05)")
        elif got != want:
            problems.append(f"{key}: {got!r}, golden {want!r}")
    return problems


def write(path: Path = GOLDEN_FILE, workers: int | None = None) -> dict:
    figures = measure_all(workers)
    doc = {
        "about": "Measured figures of the shipped scenarios on the twin, each case with the physics bounds of "
        "its first contact ('bounds': the passive peak v sqrt(k mu) and the braked frontier, "
        "experiments.bounds). Regenerate with `python scripts/record_reactions_golden.py --write` and review "
        "the diff; tests/test_reaction.py compares a re-run within 'tolerance' and asserts the bounds. "
        "'paper' holds the paper's figure where it has one.",
        "tolerance": TOLERANCE,
        "cases": {k: {**v, **({"paper": PAPER_FIGURES[k]} if k in PAPER_FIGURES else {})} for k, v in figures.items()},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return doc


def read(path: Path = GOLDEN_FILE) -> dict:
    return json.loads(path.read_text())


def table(doc: dict) -> str:
    """The golden figures as a markdown table, the paper's next to them."""

    def cell(v, unit=""):
        if v is None:
            return "-"
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, float):
            return f"{v:.0f}{unit}" if math.isfinite(v) else "-"
        return str(v)

    rows = [
        "| case | reaction | detection (ms) | max force (N) | braked frontier (N) | passive peak (N) | released "
        "| reaction to release (ms) | paper |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k, v in doc["cases"].items():
        p = v.get("paper")
        paper = "" if p is None else "; ".join(f"{pk} {pv}" for pk, pv in p.items() if pk != "note") + f" ({p['note']})"
        rows.append(
            f"| {k} | {v['reaction']} | {cell(v['detection_delay_ms'])} | {cell(v['max_contact_force_N'])} | "
            f"{cell(v['bounds']['braked_peak_N'])} | {cell(v['bounds']['passive_peak_N'])} | "
            f"{cell(v['released'])} | {cell(v['reaction_to_release_ms'])} | {paper} |"
        )
    return "\n".join(rows)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"rewrite {GOLDEN_FILE}")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    doc = write(workers=args.workers) if args.write else read()
    print(table(doc))


if __name__ == "__main__":  # pragma: no cover
    main()
