"""One episode of `parasafe soak`, cycle by cycle: the soak (seed, minutes, --set keys as the CLI
takes them) runs to episode K, whose every cycle then records the estimate F^ and each chain's
opening torque and residual as the squeeze path reads them (src/core/squeeze.cpp), the detector's
eps_r and online noise, and the true
platform pose and speed. Prints the episode's row, the planner's notes and a line every ``--every``
cycles of the last ``--tail`` seconds (docs/clamping.md, "Where the floor is below the estimate at
rest").

    python scripts/soak_episode.py 385 [--seed 0] [--set controller.reaction.return_share=1]
"""

from __future__ import annotations

import argparse

import numpy as np

from parasafe.experiments.scenario import key_values
from parasafe.studies.soak import Soak, SoakSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("episode", type=int)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", dest="sets", action="append", default=[], help="KEY=VALUE (TOML value)")
    ap.add_argument("--tail", type=float, default=0.6, help="s of the episode's end to print")
    ap.add_argument("--every", type=int, default=20, help="print every this many cycles")
    a = ap.parse_args()
    sets = key_values(a.sets)
    soak = Soak(SoakSettings(seed=a.seed, settings=sets))
    soak.run_to(a.episode)
    rows: list[list[float]] = []

    def record(_k, twin, cmd) -> None:
        assert soak.loop is not None
        det = soak.loop.controller.cycle.detection
        if det is not None:
            sq, noise = det.squeeze, soak.loop.controller.core.detector.noise_sigma
            rows.append(
                [twin.time, *cmd.F_hat, *det.eps_r, *noise, *sq.opening_torque, *sq.residual]
                + [*twin.true_x(), *twin.true_xd()]
            )

    soak.on_step = record
    print(soak.episode(a.episode))
    print("\n".join(soak.last_events.notes))
    r = np.array(rows)
    print(
        "t (s) | F^ (N, N, Nm) | eps_r | online noise (1 sigma) | opening torque per chain (Nm) "
        "| residual per chain (Nm) | x (m, m, rad) | xd"
    )
    for row in r[r[:, 0] >= r[-1, 0] - a.tail][:: a.every]:
        t, F, eps, noise = row[0], row[1:4], row[4:7], row[7:10]
        tau, res, x, xd = row[10:13], row[13:16], row[16:19], row[19:22]
        cols = (np.round(F, 3), np.round(eps, 3), np.round(noise, 3), np.round(tau, 3), np.round(res, 3))
        cols += (np.round(x, 4), np.round(xd, 3))
        print(f"{t:.3f} | " + " | ".join(str(c) for c in cols))


if __name__ == "__main__":
    main()
