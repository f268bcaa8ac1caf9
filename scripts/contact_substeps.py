"""The twin's contact force at every physics substep (0.5 ms) of a window of a scenario's run, with
the contacts' penetration: where the 1 kHz log's force drops to 0 for a sample or spikes, whether
the pad left the robot for a substep (no contact) and came back deeper (docs/design.md, the twin's
contacts). The run is the lock-step one of `parasafe run SCENARIO`; the window is in s after the
detection.

    python scripts/contact_substeps.py lower_arm_collision_1.0 [--from -0.001] [--to 0.01]
"""

from __future__ import annotations

import argparse

import mujoco

from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario


def substeps(name: str, start: float, end: float) -> tuple[float, list[tuple[float, float, list[float]]]]:
    """(the detection time s, [(t s, the obstacle's contact force N, each contact's penetration m)])
    for the substeps from ``start`` to ``end`` s after the detection."""
    sc = load_scenario(name)
    detection = build(sc, warn=False).run().metrics.detection_s
    if detection is None:
        raise SystemExit(f"{name}: nothing detected, no window")
    loop = build(sc, warn=False).loop()
    twin = loop.twin
    rows: list[tuple[float, float, list[float]]] = []

    def step(tau_cmd):  # Twin.step, one substep at a time
        twin.apply_torque(tau_cmd)
        for _ in range(twin.n_sub):
            mujoco.mj_step(twin.model, twin.data)
            t = float(twin.data.time)
            if detection + start - 1e-9 <= t <= detection + end + 1e-9:
                dist = [float(twin.data.contact[i].dist) for i in range(twin.data.ncon)]
                rows.append((t, float(twin.contact().force[0]), dist))
        twin.last_measurement = twin._measure()
        return twin.last_measurement

    twin.step = step  # type: ignore[method-assign]
    while float(twin.data.time) < detection + end:
        loop.step()
    return detection, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--from", dest="start", type=float, default=-0.001, help="s after the detection")
    ap.add_argument("--to", dest="end", type=float, default=0.01, help="s after the detection")
    a = ap.parse_args()
    detection, rows = substeps(a.scenario, a.start, a.end)
    print(f"detection at {detection:.3f} s")
    print("| t - detection (ms) | contact force (N) | contacts | penetration (um) |")
    print("|---|---|---|---|")
    for t, f, dist in rows:
        pen = ", ".join(f"{-d * 1e6:.1f}" for d in dist) or "-"
        print(f"| {(t - detection) * 1e3:.1f} | {f:.1f} | {len(dist)} | {pen} |")


if __name__ == "__main__":
    main()
