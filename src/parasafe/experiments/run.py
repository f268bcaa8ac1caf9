"""Run one scenario on the twin (``experiments.build`` builds it, ``Setup.run`` runs it); write its files."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..config import json_default
from .build import RunResult, build
from .scenario import Scenario

__all__ = ["run", "write"]  # the pieces of a run (build, RunResult) live in experiments.build


def run(
    scenario: Scenario | str | Path,
    model_dir: str | Path | None = None,
    progress: Callable[[int, int], object] | None = None,
    warn: bool = True,
) -> RunResult:
    """``build(scenario, model_dir=model_dir).run(progress=progress)``: build the scenario (checked
    before running), run it for its duration (s), and measure it. ``model_dir``: the classifier
    networks (default: the scenario's); ``progress(k, n)``: called every 100 cycles with the cycles
    done and the total; ``warn``: log the checks' warnings (they are in ``metrics.warnings``
    either way)."""
    return build(scenario, model_dir=model_dir, warn=warn).run(progress=progress)


def write(result: RunResult, out: str | Path, plot: bool = True) -> Path:
    """metrics.json, log.npz and (``plot``) contact.png of one run in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(result.metrics.to_json(), indent=2, default=json_default) + "\n")
    np.savez_compressed(out / "log.npz", **result.log)
    if plot:
        from .plots import contact_plot

        contact_plot(result, out / "contact.png")
    return out
