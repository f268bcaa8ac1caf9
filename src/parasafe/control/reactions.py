"""Reaction strategies of the reactive motion planner (Algorithm 1, lines 4-21), one class each.

A strategy turns the situation at detection into a plan: the target pose of the reaction
trajectory, or zero-g. The planner owns the state machine (when to react, zero-g, the persist
fallback); the strategies own *what* to do. Both run in the core (src/core/reactions.cpp,
src/core/planner.cpp); a scenario names a strategy by ``control.settings.Strategy``.

- ``none``: only detect;
- ``zero_g``: zero-g already at eps_r;
- ``retraction``: x_t + d_react n_f (eq. 15), the task's orientation (line 19);
- ``structure_opening``: the measured translation held, the orientation of eq. (20) for the
  classified chain;
- ``retraction+structure_opening``: both;
- ``elbow_opening``: the clamped chain's elbow opened with the whole platform pose
  (``contact.elbow_opening``), link 1 turning away from the object;
- ``auto``: Algorithm 1 with the classifiers: a collision gets the retraction, a clamping the
  elbow opening (lines 14-17), chosen by measurement: of the strategies it is the one that
  releases every clamping by itself within the paper's 110 ms, without a zero-g fallback, a fault
  or a push on the hand after the release (docs/clamping.md, "Measured").

A strategy that needs a chain and gets none (the classifiers said collision): structure opening
holds the measured pose ("hold"), retraction + structure opening and elbow opening retract. A
squeeze the quasi-static path finds names its chain itself (``ReactionContext.chain``), and the
planner never leaves a squeeze held (control.planner).
"""

from __future__ import annotations

from .. import _core
from ..errors import InputError
from .settings import Strategy

REACTING: tuple[Strategy, ...] = tuple(s for s in Strategy if s != Strategy.HOLD)  # what a scenario may name


def needs_chain(strategy: str) -> bool:
    """The strategy asks the classifiers for the chain (Algorithm 1, lines 9-16); InputError for a
    name that is no strategy."""
    if strategy not in REACTING:
        raise InputError(f"reaction strategy must be one of {', '.join(REACTING)}, got {strategy!r}")
    return bool(_core.needs_chain(_core.strategy_from_name(strategy)))
