"""Contact classification interface used by the reactive motion planner (Algorithm 1, lines 9-17).

A classifier is any object with ``name`` and ``classify(features) -> Classification``, where
``features`` is the vector (8,) of ``contact.features.contact_features`` (named FEATURE_NAMES:
the estimated wrench, the coupling-joint distances of eq. (16), the link-2 angle). The FNN
classifiers live in contact.fnn; the oracle below reads the scenario's ground truth and is
named as such in every log and metrics file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .. import _core
from ..errors import InputError


@dataclass(frozen=True)
class Classification:
    clamping: bool
    chain: int | None  # 1..3 when clamping, else None
    p_clamping: float = float("nan")  # probability of a clamping
    p_chain: tuple = ()  # probabilities of chains 1..3 (also given for a collision)


class Classifier(Protocol):
    name: str

    def classify(self, features: np.ndarray) -> Classification:
        """Collision or clamping (and which chain) from the vector of ``contact_features``."""
        ...


class OracleClassifier:
    """Ground truth of the scenario (which kind of contact, which chain): a stand-in, not a method."""

    name = "oracle"

    def __init__(self, kind: str, chain: int | None = None):
        if kind not in ("collision", "clamping"):
            raise InputError(f"oracle kind must be 'collision' or 'clamping', got {kind!r}")
        self.kind, self.chain = kind, chain
        self.core = _core.OracleClassifier(kind == "clamping", chain or 0)  # the core's fixed answer

    def classify(self, features: np.ndarray) -> Classification:
        c = self.core.classify()
        return Classification(c.clamping, c.chain or None, c.p_clamping)
