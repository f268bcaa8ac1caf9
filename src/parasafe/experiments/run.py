"""Run one scenario on the twin: build twin and controller from the scenario, run, measure, write."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contact.classify import OracleClassifier
from ..control.controller import Controller, ControllerSettings
from ..control.planner import ReactionSettings
from ..control.trajectory import MotionLimits, plan_point_to_point
from ..model.params import read_params
from ..model.robot import Robot
from ..sim.model_error import ModelError
from ..sim.obstacles import Obstacle
from ..sim.placement import first_contact, place_clamping, place_collision
from ..sim.runner import MODES, Channel, run_closed_loop
from ..sim.sensors import SensorSettings
from ..sim.twin import Twin
from .metrics import run_metrics
from .scenario import Scenario, load_scenario

log = logging.getLogger("parasafe.run")


@dataclass
class RunResult:
    scenario: Scenario
    log: dict
    metrics: dict
    obstacle: Obstacle | None


def robot_params(scenario: Scenario):
    return read_params(None if scenario.robot == "planar_3rrr_testbench" else scenario.robot)


def make_classifier(scenario: Scenario, model_dir: str | Path | None = None):
    """The classifiers of Algorithm 1 for this scenario: a trained model or the oracle."""
    kind = scenario.reaction["classifier"] if model_dir is None else str(model_dir)
    ob = scenario.obstacle
    if kind == "oracle":
        if ob is None:
            return OracleClassifier("collision")
        return OracleClassifier(ob["kind"], ob["chain"] if ob["kind"] == "clamping" else None)
    try:
        from ..contact.fnn import load_classifier
    except ImportError:  # until the classifier issue lands
        log.warning("no trained classifier available: using the scenario's ground truth (oracle)")
        return make_classifier(scenario.replace(reaction={"classifier": "oracle"}))
    return load_classifier(None if kind == "default" else kind)


def build(scenario: Scenario, model_dir: str | Path | None = None):
    """(twin, controller, obstacle, placement check) for a scenario."""
    base = robot_params(scenario)
    tw = scenario.twin
    err = ModelError(mass=tw["mass_error"], inertia=tw["inertia_error"], friction=tw["friction_error"],
                     geometry=tw["geometry_error"], seed=scenario.seed) if tw["model_error"] else \
        ModelError(mass=0.0, inertia=0.0, friction=0.0, geometry=tw["geometry_error"], seed=scenario.seed)
    true_params, nominal_params = err.apply(base)
    twin_robot = Robot(true_params)
    task = plan_point_to_point(scenario.start, scenario.goal, scenario.motion["speed"])
    obstacle, check = None, None
    ob = scenario.obstacle
    if ob is not None:
        pads = None
        if ob["kind"] == "clamping":
            pos, pads = place_clamping(twin_robot, task, ob["chain"], ob["radius"], ob["at"])
            pads = tuple(map(tuple, pads))
        else:
            pos = place_collision(twin_robot, task, ob["body"], ob["radius"], ob["chain"], ob["link"], ob["s"], ob["at"])
        if ob["position"] is not None:
            pos = np.array(ob["position"], float)
        obstacle = Obstacle(ob["kind"], (float(pos[0]), float(pos[1])), ob["radius"], ob["stiffness"],
                            chain=ob["chain"] if ob["kind"] == "clamping" else None, mass=ob["mass"],
                            damping_ratio=ob["damping_ratio"], friction=ob["friction"], pad_directions=pads,
                            anchor_stiffness=ob["anchor_stiffness"])
        t_first, bodies = first_contact(twin_robot, task, pos, ob["radius"])
        check = {"planned_first_contact_s": t_first, "planned_bodies": bodies}
    sensors = SensorSettings(noise_scale=tw["noise_scale"], seed=scenario.seed)
    twin = Twin(true_params, [obstacle] if obstacle else [], sensors, x0=scenario.start,
                torque_scale=tw["torque_scale"])
    c, r = scenario.controller, scenario.reaction
    k = np.array(c["stiffness"], float) * np.array([1e3, 1e3, 1.0])
    settings = ControllerSettings(
        stiffness=tuple(k), damping_ratio=(c["damping_ratio"],) * 3, observer_gain=(c["observer_gain"],) * 3,
        reaction=ReactionSettings(
            strategy=r["strategy"], stiffness=r["stiffness"] * 1e3, distance=r["distance"],
            opening_angle=np.deg2rad(r["opening_angle"]), start_from=r["start_from"], eps_r=tuple(c["eps_r"]),
            eps_g_factor=c["eps_g_factor"],
            limits=MotionLimits(r["max_velocity"], r["max_acceleration"], r["max_jerk"])))
    classifier = make_classifier(scenario, model_dir) if r["strategy"] in ("auto", "structure_opening",
                                                                           "retraction+structure_opening") else None
    controller = Controller(Robot(nominal_params), task, settings, classifier)
    return twin, controller, obstacle, check


def run(scenario: Scenario | str | Path, model_dir=None, progress=None) -> RunResult:
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    twin, controller, obstacle, check = build(scenario, model_dir)
    channel = Channel(scenario.twin["delay_cycles"], scenario.twin["drop_rate"], scenario.seed)
    data = run_closed_loop(twin, controller, scenario.duration, channel, progress)
    sup = controller.supervisor
    metrics = run_metrics(data, controller.events, scenario.obstacle, sup.reason, sup.trip_s)
    metrics["scenario"] = scenario.name
    metrics["strategy"] = scenario.reaction["strategy"]
    metrics["speed_m_s"] = scenario.motion["speed"]
    metrics["supervisor_overruns"] = sup.overruns
    if obstacle is not None:
        metrics["obstacle"] = {"kind": obstacle.kind, "position_m": list(obstacle.position),
                               "radius_m": obstacle.radius, "stiffness_N_per_mm": obstacle.stiffness,
                               "chain": obstacle.chain, **(check or {})}
    ev = controller.events
    data["detection_s"] = np.array(np.nan if ev.detection_s is None else ev.detection_s)
    data["reaction_start_s"] = np.array(np.nan if ev.reaction_start_s is None else ev.reaction_start_s)
    data["eps_r"] = np.asarray(controller.settings.reaction.eps_r, float)
    data["eps_g"] = controller.settings.reaction.eps_g
    data["modes"] = np.array(MODES)
    return RunResult(scenario, data, metrics, obstacle)


def write(result: RunResult, out: str | Path, plot: bool = True) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2, default=_json_default) + "\n")
    np.savez_compressed(out / "log.npz", **result.log)
    if plot:
        from .plots import contact_plot
        contact_plot(result, out / "contact.png")
    return out


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")
