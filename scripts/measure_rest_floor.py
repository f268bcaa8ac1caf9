"""The at-rest noise of the quasi-static path's opening torque on the shipped free motions, against
the floor at rest (``QuasiStaticSettings.rest_squeeze_N``, docs/clamping.md): per run, from
``release_settle_s`` after the task's end, while the robot is at rest (below ``rest_speed``, where
the planner reads the floor), the largest filtered opening torque of a chain whose line of action
passes within ``rest_distance_m`` of its coupling joint, and of any chain.

    .venv/bin/python scripts/measure_rest_floor.py [--rest 1.5] [--noise 1 2] [--estimator auto momentum]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from parasafe.experiments.build import build
from parasafe.experiments.scenario import library, load_scenario


def rest_torque(name: str, rest_s: float, noise: float, estimator: str) -> tuple[float, float, float]:
    """(largest torque of a chain within rest_distance_m, of any chain, the floor) in Nm."""
    sc = load_scenario(name)
    sc = sc.replace(
        {"duration": round(sc.motion.plan().end_time + rest_s, 3), "controller.estimator.kind": estimator},
        twin={"sensors": {"noise_scale": noise}},
    )
    setup = build(sc, warn=False)
    ctl = setup.controller
    reaction = ctl.settings.reaction
    start = setup.task.end_time + reaction.release_settle_s
    qs = ctl.settings.detection.quasi_static
    worst = [-math.inf, -math.inf]

    def on_step(k, twin, cmd):
        det, st = ctl.cycle.detection, ctl.cycle.model
        if det is None or det.squeeze is None or st is None or twin.time < start:
            return
        if not np.all(np.abs(st.xd) < reaction.rest_speed):
            return
        sq = det.squeeze
        near = np.asarray(sq.rest_near)  # the line of action within rest_distance_m, as the path tests it
        worst[0] = max(worst[0], float(np.max(np.where(near, sq.opening_torque, -math.inf))))
        worst[1] = max(worst[1], float(np.max(sq.opening_torque)))

    setup.run(on_step=on_step)
    return worst[0], worst[1], qs.rest_torque_Nm


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rest", type=float, default=1.5, help="s of rest after the task")
    ap.add_argument("--noise", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--estimator", nargs="+", default=["auto", "momentum"])
    a = ap.parse_args()
    names = [n for n in library() if n.startswith("free_motion")]
    for noise in a.noise:
        for est in a.estimator:
            for n in names:
                near, anyc, floor = rest_torque(n, a.rest, noise, est)
                near_text = f"{near:.3f} Nm" if math.isfinite(near) else "none"  # no line of action came near
                print(
                    f"{n:26s} {est:8s} {noise:g}x noise: at rest {near_text} within rest_distance_m "
                    f"({anyc:.3f} Nm any chain), floor {floor:.3f} Nm"
                )


if __name__ == "__main__":
    main()
