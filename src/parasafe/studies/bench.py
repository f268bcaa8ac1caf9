"""``parasafe bench``: how fast the pieces that must run at 1 kHz are, on one core of this machine.

Medians and 99th percentiles of many timed calls (never a single timing); the
machines here are shared, so compare ratios measured in one run.
"""

from __future__ import annotations

import datetime
import os
import platform
import time
from collections.abc import Callable
from functools import cache, partial
from pathlib import Path

import mujoco
import numpy as np

from ..errors import InputError, ParasafeError
from ..experiments.build import build, controller_settings
from ..experiments.replay import recorded_measurements, replay_times
from ..experiments.run import run
from ..experiments.scenario import load_scenario


def _stats(samples_s: list[float]) -> dict:
    a = np.asarray(samples_s) * 1e6
    pct = {k: round(float(np.percentile(a, q)), 2) for k, q in (("median", 50), ("p99", 99), ("p99.9", 99.9))}
    return {**pct, "max": round(float(a.max()), 2), "n": int(a.size)}


def _timed(fn: Callable[[], object], n: int) -> list[float]:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def _timing(fn: Callable, times: list[float]) -> Callable:
    """``fn``, appending the duration (s) of each call to ``times``."""

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        times.append(time.perf_counter() - t0)
        return out

    return timed


def bench_model_update(n: int = 5000) -> dict:
    """Robot.update (validated FK + Jacobians + M_x + C_x + g_x + F_fr,x) along a recorded motion."""
    res = run("free_motion_0.42")
    robot = build(res.scenario, warn=False).controller.robot
    xs = res.log["x_est"]
    poses = xs[:: max(1, len(xs) // 200)]
    qas = [robot.inverse_kinematics(x)[0::3] for x in poses]
    rng = np.random.default_rng(0)
    times: list[float] = []
    update = _timing(robot.update, times)
    for k in range(n):
        i = k % len(qas)
        guess = poses[i] + rng.normal(0, 1e-5, 3)
        update(qas[i], rng.normal(0, 0.2, 3), x_guess=guess)
    return _stats(times[50:])


def bench_core_model_update(n: int = 5000) -> dict:
    """The compiled model update (parasafe._core.Robot.model_update) on its own, called from Python:
    ``model_update_us`` minus this is the Python wrapper's validation and array copies."""
    from ..model.robot import load_robot

    robot = load_robot()
    x = np.array([0.02, -0.01, 0.05])
    qa = robot.inverse_kinematics(x)[0::3]
    qd = np.array([0.1, -0.2, 0.05])
    return _stats(_timed(lambda: robot.core.model_update(qa, qd, x), n)[50:])


def bench_call_overhead(n: int = 20000) -> dict:
    """One call from Python into the core that does nothing worth timing (wrap_angle of a float):
    what every Python-side call into the core costs."""
    from .. import _core

    return _stats(_timed(lambda: _core.wrap_angle(0.1), n)[100:])


def bench_elbow_opening(n_poses: int = 60) -> dict:
    """The elbow-opening step (parasafe._core.opening_step, the shipped reaction settings and the
    supervisor's margins) at random poses and every chain: the whole step, and the longest single
    attempt of it (OpeningStepper.step, the slice a cycle can afford)."""
    from .. import _core
    from ..control.settings import ReactionSettings, SupervisorSettings
    from ..model.robot import load_robot

    robot, rs = load_robot(), ReactionSettings()
    margins = SupervisorSettings().margins().core()
    rng = np.random.default_rng(1)
    whole: list[float] = []
    slices: list[float] = []
    while len(whole) < 3 * n_poses:
        x = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.4, 0.4)])
        try:
            q = robot.inverse_kinematics(x)
        except ParasafeError:
            continue
        for chain in (1, 2, 3):
            args = (robot.core, q, x, chain, rs.elbow_opening_angle, rs.clearance, margins)
            whole += _timed(partial(_core.opening_step, *args), 1)
            stepper = _core.OpeningStepper()
            stepper.start(*args)
            while not stepper.done:
                slices += _timed(stepper.step, 1)
    return {"whole": _stats(whole), "slice": _stats(slices)}


CLAMPING_REPLAY = "clamping_chain1_0.05"  # detected, classified, released by an elbow opening


def bench_controller(scenario: str = "platform_collision_0.25", cycles: int | None = None) -> dict:
    """Controller.step replayed on the measurements of a recorded run (task, detection, reaction):
    ``step``, its wall time seen from Python (the compiled cycle and the conversion of the
    measurement and the command); ``core``, the compiled cycle's own compute time; ``overruns``, its
    cycles longer than the 1 ms budget. ``cycles``: at least this many timed cycles (the recording
    replayed again by fresh controllers)."""
    sc = load_scenario(scenario)
    meas = recorded_measurements(sc)
    times: list[float] = []
    core: list[float] = []
    while not times or (cycles is not None and len(times) < cycles):
        t, c = replay_times(sc, meas)
        times, core = times + t, core + c
    if cycles is not None:
        times, core = times[:cycles], core[:cycles]
    budget = controller_settings(sc).supervisor.cycle_budget_s
    return {"step": _stats(times), "core": _stats(core), "overruns": int(np.sum(np.asarray(core) > budget))}


def bench_twin(seconds: float = 1.0, repeats: int = 5) -> float:
    """Real-time factor of the twin (2 physics substeps per 1 ms cycle) under a joint-space PD:
    the median of ``repeats`` runs of ``seconds`` simulated time each."""
    sc = load_scenario("free_motion_0.25")
    twin = build(sc).twin
    q0 = twin.true_q()[0::3].copy()
    n = int(seconds / twin.control_dt)
    factors = []
    for _ in range(repeats):
        m = twin.reset(sc.start)
        t0 = time.perf_counter()
        for k in range(n):
            target = q0 + 0.05 * np.sin(2 * np.pi * 0.5 * k * twin.control_dt)
            m = twin.step(200.0 * (target - m.qa) - 5.0 * twin.true_qd_a())
        factors.append(seconds / (time.perf_counter() - t0))
    return round(float(np.median(factors)), 2)


def bench_lockstep(seconds: float = 1.0, repeats: int = 5, scenario: str = "platform_collision_0.25") -> dict:
    """A lock-step run with the compiled controller (``ClosedLoop.step``: the controller's cycle
    through ``Controller.step``, then the twin's, as ``parasafe run`` does), the contact included:
    ``factor``, the real-time factor (median of ``repeats`` runs of ``seconds`` simulated time),
    ``twin_step_us``, the twin's share of a cycle (MuJoCo's step and the sensor models), and
    ``mujoco_step_us``, MuJoCo's step alone (``mj_step`` over the cycle's physics substeps)."""
    factors: list[float] = []
    twin_times: list[float] = []
    mujoco_times: list[float] = []
    if repeats < 1:
        raise InputError(f"bench_lockstep: repeats must be >= 1, got {repeats}")
    n = 0
    for _ in range(repeats):
        loop = build(load_scenario(scenario), warn=False).loop()
        twin = loop.twin
        n = int(seconds / twin.control_dt)
        t0 = time.perf_counter()
        for _ in range(n):
            loop.step()
        factors.append(seconds / (time.perf_counter() - t0))
    for _ in range(repeats):  # the twin's share of the same run: its step timed in place
        loop = build(load_scenario(scenario), warn=False).loop()
        loop.twin.step = _timing(loop.twin.step, twin_times)  # type: ignore[method-assign]
        for _ in range(n):
            loop.step()
    # MuJoCo alone, from the states of such a run (each restored, stepped once, timed)
    loop = build(load_scenario(scenario), warn=False).loop()
    twin = loop.twin
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(twin.model, spec))
    for _ in range(n):
        loop.step()
        mujoco.mj_getState(twin.model, twin.data, state, spec)
        t0 = time.perf_counter()
        mujoco.mj_step(twin.model, twin.data, nstep=twin.n_sub)
        mujoco_times.append(time.perf_counter() - t0)
        mujoco.mj_setState(twin.model, twin.data, state, spec)
    return {
        "factor": round(float(np.median(factors)), 2),
        "twin_step_us": _stats(twin_times),
        "mujoco_step_us": _stats(mujoco_times),
    }


def bench_classifier(n: int = 5000) -> dict:
    """Both FNNs of the shipped model on one input, as at detection (Algorithm 1, lines 14-16):
    ``classify`` (both networks in one pass, both outputs' probabilities) on contact_features
    of random wrenches at random poses."""
    from ..contact.features import contact_features
    from ..contact.fnn import load_classifier
    from ..model.robot import load_robot

    clf = load_classifier()
    robot = load_robot()
    rng = np.random.default_rng(0)
    feats: list[np.ndarray] = []
    while len(feats) < 200:
        x = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3)])
        try:
            q = robot.inverse_kinematics(x)
        except ParasafeError:
            continue
        feats.append(contact_features(robot, rng.normal(0, 20, 3) * [1.0, 1.0, 0.1], q, x))
    times: list[float] = []
    classify = _timing(clf.classify, times)
    for k in range(n):
        classify(feats[k % len(feats)])
    return _stats(times[50:])


def bench_reproduce_quick() -> float:
    """Wall time (s) of ``parasafe reproduce --quick`` with all cores."""
    import tempfile

    from .reproduce import reproduce

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        reproduce(Path(tmp), quick=True)
        return round(time.perf_counter() - t0, 1)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load_average() -> float:
    """The 1-minute load average: how many other jobs share the cores."""
    return round(os.getloadavg()[0], 2)


def machine() -> dict:
    """Where and when the figures were measured: a run's JSON is only comparable to another's with
    this beside it (the load average says how many other jobs shared the cores)."""
    from .. import _core

    return {
        "date_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "load_average_1min": load_average(),
        "cpu": _cpu_model(),
        "logical_cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "core_compiler": _core.compiler,
    }


def bench_reference(n: int = 20000) -> dict:
    """A yardstick measured in the same run: numpy.linalg.solve of a 3x3 system. The shared
    machines here change speed by up to 2x from minute to minute; ratios to this stay put."""
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(3, 3)) + 3 * np.eye(3), rng.normal(size=3)
    return _stats(_timed(partial(np.linalg.solve, A, b), n)[100:])


# Design targets on one core of the project's 2-core machines (README, "Benchmarks"); ``bench``
# reports each as met or missed, and ``--strict`` makes a miss the exit status.
TARGETS: dict[str, tuple[str, str, float]] = {  # name -> (statistic, "<=" or ">=", value)
    "model_update_us": ("median", "<=", 100.0),
    "controller_cycle_us": ("median", "<=", 200.0),
    "overruns": ("value", "<=", 0.0),
    "core_cycle_clamping_us": ("max", "<=", 1000.0),  # every cycle within the 1 ms budget
    "classifier_us": ("median", "<=", 20.0),
    "twin_realtime_factor": ("value", ">=", 20.0),
    "lockstep_realtime_factor": ("value", ">=", 40.0),  # the twin in lock-step with the compiled cycle
    "reproduce_quick_s": ("value", "<=", 300.0),
}


# ... and in yardsticks of the same run (on a shared machine the ratio is what carries over)
YARDSTICK_TARGETS: dict[str, tuple[str, str, float]] = {
    "core_cycle_us": ("median", "<=", 3.0),
}


def target_text(name: str) -> str:
    stat, op, value = {**TARGETS, **YARDSTICK_TARGETS}[name]
    unit = " yardsticks" if name in YARDSTICK_TARGETS else ""
    return f"{'' if stat == 'value' else stat + ' '}{op} {value:g}{unit}"


def target_met(name: str, measured: dict | float | None, yardstick: float | None = None) -> bool | None:
    """Whether a measured figure meets its target (None: no target, or nothing measured); a target in
    yardsticks needs the ``yardstick`` (us) of the same run."""
    if measured is None or (name not in TARGETS and (name not in YARDSTICK_TARGETS or yardstick is None)):
        return None
    stat, op, value = {**TARGETS, **YARDSTICK_TARGETS}[name]
    if name in YARDSTICK_TARGETS:
        value *= yardstick  # type: ignore[operator]
    v = measured[stat] if isinstance(measured, dict) else measured
    return bool(v <= value) if op == "<=" else bool(v >= value)


def run_bench(progress=None, with_reproduce: bool = True, cycles: int | None = None) -> dict:
    """Every figure of ``parasafe bench``; ``cycles``: the controller cycles to time (default: one
    replay of the recorded run, ~1500)."""
    cycle = cache(partial(bench_controller, cycles=cycles))  # one replay gives the three cycle figures
    lockstep = cache(bench_lockstep)
    steps: list[tuple[str, Callable[[], dict | float]]] = [
        ("reference_numpy_solve3_us", bench_reference),
        ("core_call_overhead_us", bench_call_overhead),
        ("model_update_us", bench_model_update),
        ("core_model_update_us", bench_core_model_update),
        ("controller_cycle_us", lambda: cycle()["step"]),
        ("core_cycle_us", lambda: cycle()["core"]),
        ("overruns", lambda: cycle()["overruns"]),
        # a clamping: the cycle that classifies, plans the elbow opening and its Ruckig trajectory
        ("core_cycle_clamping_us", lambda: bench_controller(CLAMPING_REPLAY)["core"]),
        ("classifier_us", bench_classifier),
        ("elbow_opening_us", bench_elbow_opening),
        ("twin_realtime_factor", bench_twin),
        ("lockstep_realtime_factor", lambda: lockstep()["factor"]),
        ("lockstep_twin_step_us", lambda: lockstep()["twin_step_us"]),
        ("lockstep_mujoco_step_us", lambda: lockstep()["mujoco_step_us"]),
    ]
    if with_reproduce:
        steps.append(("reproduce_quick_s", bench_reproduce_quick))
    out = {}
    for name, fn in steps:
        if progress:
            progress(name)
        out[name] = fn()
    return out
