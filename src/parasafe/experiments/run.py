"""Run one scenario on the twin: build (``experiments.build``), run the closed loop, measure, write."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import json_default
from ..sim.obstacles import Obstacle
from ..sim.runner import MODES
from .bounds import contact_bounds
from .build import build, make_classifier
from .logs import scenario_logging
from .metrics import run_metrics
from .scenario import Scenario, load_scenario

log = logging.getLogger("parasafe.run")

__all__ = ["RunResult", "build", "make_classifier", "run", "write"]  # build pieces live in experiments.build


@dataclass
class RunResult:
    scenario: Scenario
    log: dict
    metrics: dict
    obstacle: Obstacle | None


def run(
    scenario: Scenario | str | Path,
    model_dir: str | Path | None = None,
    progress: Callable[[int, int], object] | None = None,
    warn: bool = True,
) -> RunResult:
    """Build the scenario (checked before running), run it for its duration (s), and measure it.
    ``model_dir``: the classifier networks (default: the shipped ones); ``progress(k, n)``: called
    every 100 cycles with the cycles done and the total; ``warn``: log the checks' warnings (they
    are in ``metrics["warnings"]`` either way)."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    with scenario_logging(scenario.name):
        setup = build(scenario, model_dir, warn)
        data = setup.loop().run(scenario.duration, progress)
    controller = setup.controller
    sup = controller.supervisor
    # the pressed-harder check allows what braking from the measured detection cannot stop
    braked = contact_bounds(setup.twin.robot, setup.obstacle, data, controller.events.detection_s)["braked_peak_N"]
    metrics = run_metrics(data, controller.events, scenario.obstacle, sup.reason, sup.trip_s, braked)
    metrics["scenario"] = scenario.name
    metrics["strategy"] = scenario.reaction.strategy
    metrics["requested_speed_m_s"] = scenario.motion.speed
    metrics["speed_m_s"] = scenario.motion.speed  # the requested speed: the name metrics.json had before
    metrics["supervisor_overruns"] = sup.overruns
    metrics["warnings"] = list(setup.warnings)
    metrics["speed_cap"] = None if setup.speed_cap is None else setup.speed_cap.as_dict()
    if setup.obstacle is not None:
        ob = setup.obstacle
        metrics["obstacle"] = {
            "kind": ob.kind,
            "position_m": list(ob.position),
            "radius_m": ob.radius,
            "region": ob.region,
            "mount": ob.mount,
            "stiffness_N_per_m": ob.stiffness,
            "mass_kg": ob.mass,
            "hold_stiffness_N_per_m": ob.hold_stiffness,
            "chain": ob.chain,
            **(setup.check or {}),
        }
    ev = controller.events
    data["detection_s"] = np.array(np.nan if ev.detection_s is None else ev.detection_s)
    data["reaction_start_s"] = np.array(np.nan if ev.reaction_start_s is None else ev.reaction_start_s)
    assert controller.detector is not None, "the first cycle makes the detector"
    th = controller.detector.thresholds
    data["eps_r"] = np.asarray(th.floor, float)
    data["eps_g"] = th.eps_g(data["eps_r"])
    data["modes"] = np.array(MODES)
    return RunResult(scenario, data, metrics, setup.obstacle)


def write(result: RunResult, out: str | Path, plot: bool = True) -> Path:
    """metrics.json, log.npz and (``plot``) contact.png of one run in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2, default=json_default) + "\n")
    np.savez_compressed(out / "log.npz", **result.log)
    if plot:
        from .plots import contact_plot

        contact_plot(result, out / "contact.png")
    return out
