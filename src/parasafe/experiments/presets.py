"""Named configurations a scenario can be run with, as scenario keys (file units).

``paper``: the controller of the IROS 2023 paper on its bench, for `parasafe reproduce`: the
generalized-momentum observer (eq. 9-10, k_o = 20 1/s) with the fixed thresholds [10 N, 10 N,
1 Nm] and eps_g = 4 eps_r (Sec. IV-A, IV-C); Algorithm 1 as published: the reaction trajectory from
the desired state (line 21), zero-g at once above eps_g and as F_m = g_x, no squeeze path, no
release of a squeeze after the reaction, no watch on a reaction pressing harder and no brake back
before it. The paper
gives no reaction limits: 10 m/s^2 and 1000 m/s^3 (translation) are what parasafe used before its
reactions were motor-limited.

The defaults of a scenario are parasafe's own (docs/scenario.md): the estimator the robot's
sensors allow, thresholds that follow the model error, motor-limited reactions from the measured
state, the squeeze path, the elbow opening.
"""

from __future__ import annotations

from ..errors import InputError
from .scenario import Scenario

PRESETS: dict[str, dict[str, dict]] = {
    "paper": {
        "controller": {
            "estimator": {"kind": "momentum"},
            "detection": {"quasi_static": {"enabled": False}},
            "reaction": {
                "start_from": "desired",
                "limits": {"acceleration": [10.0, 10.0, 60.0], "jerk": [1000.0, 1000.0, 6000.0]},
                "eps_g_grace_s": 0.0,
                "zero_g_settle_s": 0.0,
                "max_releases": 0,
                "press_factor": 0.0,
                "brake_back": False,
            },
        },
    },
}


def with_preset(scenario: Scenario, name: str) -> Scenario:
    """``scenario`` with the preset's keys (``PRESETS[name]``) set; its other keys unchanged."""
    if name not in PRESETS:
        raise InputError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
    return scenario.replace(**PRESETS[name])
