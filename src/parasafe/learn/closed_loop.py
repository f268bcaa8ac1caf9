"""The classifiers in the closed loop, on scenarios no data set holds (docs/classifiers.md).

A held-out accuracy is measured on samples; what matters on the robot is what Algorithm 1 does at
the detection. This runs whole scenarios with strategy ``auto`` and a given model from the unseen
start poses (``learn.dataset.UNSEEN_CONFIGURATIONS``), with the data set's draws under a seed of
their own and also the ISO/TS 15066 upper arm, which no data set holds. A run records the truth,
the classifiers' answer at detection (``classified_*``) and what Algorithm 1 acted on
(``decided_*``: a squeeze that the quasi-static path detected first names its chain whatever the
classifiers say); ``summarise`` gives both confusions. ``parasafe closed-loop [MODEL]`` runs it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, fields
from functools import partial
from typing import Any

import numpy as np

from ..errors import InputError
from ..experiments.batch import parallel_map
from .dataset import (
    ALL_CONFIGURATIONS,
    CONFIGURATIONS,
    UNSEEN_CONFIGURATIONS,
    GenerationParameters,
    RunSpec,
    motion_for,
    scenario_for,
    specs_at,
    wrong_first_touch,
)

UNSEEN = tuple(range(len(CONFIGURATIONS), len(ALL_CONFIGURATIONS)))  # RunSpec.config of the unseen poses
REGIONS = ("hand_fingers", "lower_arm_wrist", "upper_arm_elbow")  # the last one no data set holds
SEED = 1000  # the data sets use small seeds (0 for the shipped one); these draws are others
AFTER_S = 0.5  # s simulated after the data set's timeout: the reaction and its release


@dataclass(frozen=True)
class ClosedLoopParameters:
    """How many unseen scenarios: per collision body and per clamped chain at each unseen pose."""

    collision_runs: int = 2
    clamping_runs: int = 4
    seed: int = SEED


SIZES = {"small": ClosedLoopParameters(collision_runs=1, clamping_runs=1), "full": ClosedLoopParameters()}


def unseen_specs(params: ClosedLoopParameters = ClosedLoopParameters()) -> list[RunSpec]:
    """The runs: the data set's draws at the unseen poses, over the regions REGIONS."""
    gen = GenerationParameters(
        collision_runs=params.collision_runs, clamping_runs=params.clamping_runs, regions=REGIONS
    )
    return specs_at(UNSEEN, gen, params.seed)


@dataclass(frozen=True)
class ClosedLoopRow:
    """One closed-loop run (``run_case``): the truth, the status, and the run's metrics under their
    metrics.json names (None where the run was discarded); a row of closed_loop.csv."""

    run: int
    pose: str  # a name of ALL_CONFIGURATIONS
    body: str
    kind: str  # the truth: "collision" | "clamping"
    chain: int | None  # a clamping's
    region: str
    mount: str
    speed_m_s: float
    status: str  # "ok", or why the run was discarded
    detected: bool | None = None
    detection_path: str | None = None
    detection_delay_ms: float | None = None
    classified_as: str | None = None
    classified_chain: int | None = None
    p_clamping: float | None = None
    decided_as: str | None = None
    decided_chain: int | None = None
    reaction: str | None = None
    released: bool | None = None
    reaction_to_release_ms: float | None = None
    zero_g_triggered: bool | None = None
    fault: str | None = None
    max_contact_force_N: float | None = None
    max_squeeze_N: float | None = None


# the run's metrics: the fields a discarded run leaves None
METRIC_KEYS = tuple(f.name for f in fields(ClosedLoopRow) if f.default is None)


def run_case(spec: RunSpec, model: str = "default") -> ClosedLoopRow:
    """One closed-loop run with strategy auto and the classifiers ``model`` ("default": the shipped
    ones, or a model directory): the truth next to the answer and the decision."""
    from ..experiments.run import run

    truth: dict[str, Any] = {
        "run": spec.run,
        "pose": ALL_CONFIGURATIONS[spec.config][0],
        "body": spec.body,
        "kind": spec.kind,
        "chain": spec.chain if spec.kind == "clamping" else None,
        "region": spec.region,
        "mount": spec.mount,
        "speed_m_s": round(spec.speed, 4),
    }
    motion = motion_for(spec)
    if motion is None:
        return ClosedLoopRow(**truth, status="discarded: no motion on which the intended body is hit first")
    goal, t_first = motion
    changes = {"controller.reaction.strategy": "auto", "classifier": model}
    sc = scenario_for(spec, goal, t_first, changes, after=AFTER_S)
    m = run(sc).metrics
    wrong = wrong_first_touch(spec, list(m.touched_bodies))
    if wrong is not None:
        return ClosedLoopRow(**truth, status=wrong)
    return ClosedLoopRow(**truth, status="ok", **{k: getattr(m, k) for k in METRIC_KEYS})


def _confusion(rows: list[ClosedLoopRow], answer: str) -> dict:
    """{truth: {answer: count}} over collision/clamping, and the chain accuracy of the clampings
    answered as such (``answer``: "classified" or "decided"). Counted here rather than with
    scikit-learn's confusion_matrix: the answers include "none" and a detection path may have no
    run. The balanced accuracy is scikit-learn's: the recall averaged over the classes that have runs."""
    kinds = ("collision", "clamping")
    pairs = [(r.kind, getattr(r, f"{answer}_as") or "none") for r in rows]
    count = Counter(pairs)
    table = {t: {a: count[t, a] for a in (*kinds, "none")} for t in kinds}
    chains = [getattr(r, f"{answer}_chain") == r.chain for r, (t, a) in zip(rows, pairs) if t == a == "clamping"]
    n = {t: sum(table[t].values()) for t in kinds}
    correct = sum(table[t][t] for t in kinds)
    recalls = [table[t][t] / n[t] for t in kinds if n[t]]
    return {
        "confusion": table,
        "accuracy": round(correct / max(1, sum(n.values())), 4),
        "balanced_accuracy": round(float(np.mean(recalls)), 4) if recalls else None,
        "collision_to_clamping": round(table["collision"]["clamping"] / max(1, n["collision"]), 4),
        "clamping_to_collision": round(table["clamping"]["collision"] / max(1, n["clamping"]), 4),
        "chain_accuracy": round(sum(chains) / len(chains), 4) if chains else None,
        "chain_runs": len(chains),
    }


def summarise(rows: list[ClosedLoopRow]) -> dict:
    """The confusions of the classifiers' answers and of Algorithm 1's decisions, per detection path."""
    ok = [r for r in rows if r.status == "ok" and r.detected]
    return {
        "runs": len(rows),
        "discarded": sum(1 for r in rows if r.status != "ok"),
        "not_detected": sum(1 for r in rows if r.status == "ok" and not r.detected),
        "classified": _confusion(ok, "classified"),
        "decided": _confusion(ok, "decided"),
        "per_path": {
            p: _confusion([r for r in ok if r.detection_path == p], "decided") for p in ("transient", "quasi_static")
        },
        "released": sum(1 for r in ok if r.released),
        "zero_g": sum(1 for r in ok if r.zero_g_triggered),
        "faults": sum(1 for r in ok if r.fault),
        "poses": [name for name, _ in UNSEEN_CONFIGURATIONS],
        "regions": list(REGIONS),
    }


def closed_loop_study(
    model: str = "default",
    size: str = "full",
    workers: int | None = None,
    show: bool = True,
    specs: list[RunSpec] | None = None,
) -> tuple[list[ClosedLoopRow], dict]:
    """Run every unseen scenario of ``size`` ("small": 30 runs, "full": 78) in parallel with the
    classifiers ``model``. Returns (rows, summary)."""
    if size not in SIZES:
        raise InputError(f"size must be one of {', '.join(SIZES)}, got {size!r}")
    specs = unseen_specs(SIZES[size]) if specs is None else specs
    rows = parallel_map(
        partial(run_case, model=model), specs, description="closed-loop runs", workers=workers, show=show
    )
    return rows, summarise(rows)
