"""One command applied a cycle late, in lock-step: how much a scenario's detection, release and
largest force move when the twin integrates one cycle on the previous torque (what a late command
does across the bridge, docs/protocol.md, "Bridged against lock-step"): ``bridge.lockstep.run_lockstep``
with the twin's step holding the previous torque over the one row.

    python scripts/late_command_lockstep.py SCENARIO [--rows 20 49 80 100 300 600]
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from parasafe.bridge.control import controller_cycle
from parasafe.bridge.lockstep import run_lockstep
from parasafe.experiments.build import Outcome, build
from parasafe.experiments.scenario import load_scenario


def run(name: str, late_row: int | None) -> dict:
    """The scenario's metrics with the command of ``late_row`` (None: none) applied one cycle late."""
    setup = build(load_scenario(name), warn=False)
    twin, step = setup.twin, setup.twin.step
    rows, previous = itertools.count(), np.zeros(3)

    def late_step(tau):  # the twin holds the last torque over row late_row
        nonlocal previous
        applied = previous if next(rows) == late_row else np.asarray(tau)
        previous = np.array(tau)
        return step(applied)

    twin.step = late_step  # type: ignore[method-assign]
    log, _, _ = run_lockstep(twin, controller_cycle(setup.controller), setup.scenario.duration)
    setup.controller.report()  # the loop drove the compiled cycle
    return setup.measure(log, Outcome.of(setup.controller)).metrics.to_json()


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
