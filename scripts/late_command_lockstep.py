"""One command applied a cycle late, in lock-step: how much a scenario's detection, release and
largest force move when the twin integrates one cycle on the previous torque (what a late command
does across the bridge, docs/protocol.md, "Bridged against lock-step"). The compiled cycle runs
through the real-time loop as ``bridge.lockstep.run_lockstep`` runs it.

    python scripts/late_command_lockstep.py SCENARIO [--rows 20 49 80 100 300 600]
"""

from __future__ import annotations

import argparse

import numpy as np

from parasafe import _core
from parasafe.bridge.control import controller_cycle, loop_config
from parasafe.bridge.settings import LoopSettings
from parasafe.control.io import core_measurement
from parasafe.experiments.build import Outcome, build
from parasafe.experiments.scenario import load_scenario
from parasafe.sim.runner import GroundTruthLog


def run(name: str, late_row: int | None) -> dict:
    """The scenario's metrics with the command of ``late_row`` (None: none) applied one cycle late."""
    setup = build(load_scenario(name), warn=False)
    twin, sc = setup.twin, setup.scenario
    cycle = controller_cycle(setup.controller)
    n = int(round(sc.duration / twin.control_dt))
    robot = _core.InProcessRobot()
    cfg = loop_config(LoopSettings(), twin.control_dt, lockstep=True)
    cfg.priority, cfg.lock_memory = 0, False
    loop = _core.RealtimeLoop(robot, cycle, cfg)
    truth = GroundTruthLog(twin, n)
    lg = truth.log
    for key in ("x_est", "x_d", "F_hat"):
        lg[key] = np.zeros((n, 3))
    lg["mode"] = np.zeros(n, np.int8)
    loop.start()
    previous = np.zeros(3)
    try:
        for k in range(n):
            truth.record(k)
            robot.put(core_measurement(twin.last_measurement))
            slot = robot.take(5.0)
            assert slot is not None, f"no answer to sample {k}"
            c = slot.command
            twin.step(previous if k == late_row else np.asarray(c.tau))  # the twin holds the last torque
            previous = np.asarray(c.tau)
            lg["tau"][k] = twin.tau_applied
            lg["x_est"][k], lg["x_d"][k], lg["F_hat"][k] = c.x, c.x_d, c.F_hat
            lg["mode"][k] = int(c.mode)
    finally:
        robot.close()
        loop.stop()
    setup.controller.report()  # the loop drove the compiled cycle
    return setup.measure(truth.finish(), Outcome.of(setup.controller)).metrics.to_json()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--rows", type=int, nargs="*", default=[20, 49, 80, 100, 300, 600])
    args = ap.parse_args()
    print("| late command at (ms) | detection (s) | release (s) | max force (N) | p_clamping | reaction |")
    print("|---|---|---|---|---|---|")
    for row in [None, *args.rows]:
        m = run(args.scenario, row)
        p = "-" if m["p_clamping"] is None else f"{m['p_clamping']:.4f}"
        det = "-" if m["detection_s"] is None else f"{m['detection_s']:.3f}"
        rel = "-" if m["release_s"] is None else f"{m['release_s']:.3f}"
        at = "none" if row is None else str(row)
        print(f"| {at} | {det} | {rel} | {m['max_contact_force_N']:.3f} | {p} | {m['reaction']} |", flush=True)


if __name__ == "__main__":
    main()
