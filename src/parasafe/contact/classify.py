"""Contact classification interface used by the reactive motion planner (Algorithm 1, lines 9-17).

A classifier is any object with ``name`` and
``classify(F_ext, d) -> Classification``; F_ext (3,) is the estimated wrench,
d (3,) the coupling-joint distances of eq. (16). The FNN classifiers live in
contact.fnn; the oracle below reads the scenario's ground truth and is named
as such in every log and metrics file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..model.robot import Robot
from .line_of_action import coupling_distances


@dataclass(frozen=True)
class Classification:
    clamping: bool
    chain: int | None            # 1..3 when clamping, else None
    p_clamping: float = float("nan")
    p_chain: tuple = ()


class Classifier(Protocol):
    name: str

    def classify(self, F_ext: np.ndarray, d: np.ndarray) -> Classification: ...


class OracleClassifier:
    """Ground truth of the scenario (which kind of contact, which chain): a stand-in, not a method."""

    name = "oracle"

    def __init__(self, kind: str, chain: int | None = None):
        if kind not in ("collision", "clamping"):
            raise ValueError(f"oracle kind must be 'collision' or 'clamping', got {kind!r}")
        self.kind, self.chain = kind, chain

    def classify(self, F_ext, d) -> Classification:
        clamping = self.kind == "clamping"
        return Classification(clamping, self.chain if clamping else None, 1.0 if clamping else 0.0)


def contact_features(robot: Robot, F_ext: np.ndarray, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The classifiers' input (6,): [F_ext (3), d (3)], Algorithm 1 lines 9-13.

    The coupling joints come from the serial forward kinematics of each chain (line 11).
    Used by the planner and by the data set generator alike.
    """
    d = coupling_distances(F_ext, x, robot.coupling_joints(q))
    return np.concatenate([np.asarray(F_ext, float), d])
