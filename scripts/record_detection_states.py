"""Record the situations in which the controller plans a reaction on the shipped scenarios that make
contact (every call of the planner's reaction context: at a detection and at every release of a
loaded elbow): ``tests/golden/detection_states.npz``.

    python scripts/record_detection_states.py            # rewrite the file

Per situation: the scenario, the strategy, the time, the estimate F_hat, the measured state (active
joints, pose, velocity), the task pose, the classifiers' answer, the chain and whether a squeeze
named it, the elbow opening's angle and clearance, the supervisor's margins and, for a release, the
chain it opened. tests/test_core_reaction.py rebuilds the model state from them and checks that the
compiled core computes the features, the classifiers' answer, the reaction plan and the
elbow-opening step of each as the Python reference does (tests/reaction_reference.py). The states
are inputs, not results: re-record them when the controller's behaviour changes on purpose.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the Python reference cycle
from reference.controller import reference_build  # noqa: E402
from reference.planner import ReactivePlanner  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "tests" / "golden" / "detection_states.npz"
ARRAYS = ("F_hat", "qa", "q", "x", "xd", "J_xqa", "task_pose", "p_chain")


def record() -> tuple[list[dict], dict[str, np.ndarray]]:
    records: list[dict] = []
    arrays: dict[str, list[np.ndarray]] = {k: [] for k in ARRAYS}
    scenario = {"name": ""}
    original_context, original_release = ReactivePlanner._context, ReactivePlanner._release

    def release(self, t, F_hat, st, det, chain):
        self._recorded_release = chain
        try:
            return original_release(self, t, F_hat, st, det, chain)
        finally:
            self._recorded_release = None

    def context(self, t, F_hat, st, det, classification):
        ctx = original_context(self, t, F_hat, st, det, classification)
        c = ctx.classification
        records.append(
            {
                "scenario": scenario["name"],
                "strategy": str(self.strategy.name),
                "release_chain": getattr(self, "_recorded_release", None),
                "t": ctx.t,
                "distance": ctx.distance,
                "opening_angle": ctx.opening_angle,
                "classified": c is not None,
                "clamping": bool(c.clamping) if c is not None else False,
                "classified_chain": c.chain if c is not None else None,
                "p_clamping": float(c.p_clamping) if c is not None else float("nan"),
                "chain": ctx.chain,
                "squeeze": ctx.squeeze,
                "elbow_opening_angle": ctx.elbow_opening_angle,
                "clearance": ctx.clearance,
                "margins": asdict(ctx.margins),
            }
        )
        p_chain = np.full(3, np.nan) if c is None or not c.p_chain else np.asarray(c.p_chain, float)
        for k, v in (
            ("F_hat", ctx.F_hat),
            ("qa", st.qa),
            ("q", st.q),
            ("x", st.x),
            ("xd", st.xd),
            ("J_xqa", st.J_xqa),
            ("task_pose", ctx.task_pose),
            ("p_chain", p_chain),
        ):
            arrays[k].append(np.array(v, float))
        return ctx

    ReactivePlanner._context = context  # type: ignore[method-assign]
    ReactivePlanner._release = release  # type: ignore[method-assign]
    try:
        for name in library():
            if name.startswith("free_motion"):
                continue  # no contact, nothing to plan
            scenario["name"] = name
            with reference_build():  # the Python reference cycle, whose planner is hooked above
                run(load_scenario(name))
            print(f"{name}: {sum(r['scenario'] == name for r in records)} situations")
    finally:
        ReactivePlanner._context = original_context  # type: ignore[method-assign]
        ReactivePlanner._release = original_release  # type: ignore[method-assign]
    return records, {k: np.array(v) for k, v in arrays.items()}


def main() -> int:
    records, arrays = record()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, index=json.dumps(records), **arrays)
    print(f"wrote {OUT} ({len(records)} situations)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
