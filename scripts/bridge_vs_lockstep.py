"""Run scenarios across the bridge (the controller and the twin as two processes at wall-clock
time) and in lock-step, and print how far the bridged runs are from the lock-step ones: the
detection and release times (target: within 2 ms), the largest force (within 10 %), the missed
deadlines, the twin's watchdog events and the controller's fault (a run with either is the
machine's, not the bridge's: docs/protocol.md).

    python scripts/bridge_vs_lockstep.py [--repeats N] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from parasafe.experiments.bridged import run_bridged
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario

# clamping_chain1_0.4 sits at p_clamping 0.48 against the 0.5 decision, clamping_chain3_0.4 at 0.95
# (docs/protocol.md, "Bridged against lock-step")
CASES = ("platform_collision_0.25", "clamping_chain1_0.4", "clamping_chain3_0.4")


def ms(a: float | None, b: float | None) -> str:
    return "-" if a is None or b is None else f"{(a - b) * 1e3:+.0f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=list(CASES))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print("| scenario | run | detection (ms vs lock-step) | release (ms) | max force (bridge / lock-step, N) "
          "| missed deadlines (longest run) | watchdog | controller fault |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        sc = load_scenario(name)
        ref = build(sc, warn=False).run().metrics
        for k in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                res, b = run_bridged(sc, Path(tmp))
            m = res.metrics
            brakes = ", ".join(f"{e['t']:.3f} s" for e in b["watchdog_events"]) or "none"
            print(
                f"| {name} | {k + 1} | {ms(m.detection_s, ref.detection_s)} | "
                f"{ms(m.release_s, ref.release_s)} | {m.max_contact_force_N:.1f} / "
                f"{ref.max_contact_force_N:.1f} | {b['missed_deadlines']} ({b['max_consecutive_missed']}) | "
                f"{brakes} | {m.fault or 'none'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
