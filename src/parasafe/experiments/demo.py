"""The headline demo: free motion, a platform collision and a clamping on the twin, every reaction.

The clamping runs parasafe's default (``auto``: Algorithm 1 with the shipped networks, the elbow
opening) next to the paper's strategies forced (parasafe's defaults otherwise, the scenario's chain);
its figure draws each link's force and the squeeze per run."""

from __future__ import annotations

from pathlib import Path

from .batch import parallel_map
from .plots import compare_plot, forces_plot
from .run import run, write
from .scenario import load_scenario

COLLISION = ("platform_collision_0.25", ("none", "zero_g", "retraction"))
CLAMPING = (
    "clamping_chain1_0.05",
    ("auto", "zero_g", "retraction", "structure_opening", "retraction+structure_opening"),
)
FREE = "free_motion_0.42"


def demo_cases() -> list[tuple[str, str]]:
    """(scenario, strategy) of each demo run: the free motion, then every reaction on the collision and the clamping."""
    return [(FREE, "auto")] + [(name, s) for name, strategies in (COLLISION, CLAMPING) for s in strategies]


def _run_case(case, model_dir=None):
    name, strategy = case
    sc = load_scenario(name)
    if name == FREE:
        sc = sc.replace(motion={"speed": 0.4})
    else:
        sc = sc.replace(controller={"reaction": {"strategy": strategy}})
    return run(sc, model_dir=model_dir)


def run_demo(out: Path, model_dir=None, workers: int | None = None) -> list:
    out = Path(out)
    cases = demo_cases()
    results = parallel_map(lambda c: _run_case(c, model_dir), cases, "demo runs", workers)
    for (name, strategy), res in zip(cases, results):
        write(res, out / f"{name}__{strategy.replace('+', '_')}")

    coll = [r for (n, _), r in zip(cases, results) if n == COLLISION[0]]
    compare_plot(
        coll,
        list(COLLISION[1]),
        out / "platform_collision.png",
        "Platform collision, 0.25 m/s, 10 N/mm (cf. paper Fig. 8a)",
    )
    clamp = [r for (n, _), r in zip(cases, results) if n == CLAMPING[0]]
    forces_plot(
        clamp,
        ["parasafe's default (auto)"] + [f"paper's {s}" for s in CLAMPING[1][1:]],
        out / "clamping.png",
        "Held hand clamped at chain 1, 0.05 m/s: each link's force on the hand and the squeeze (cf. paper Fig. 8b)",
    )
    return list(zip(cases, results))
