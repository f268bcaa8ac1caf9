"""What the compiled planner (``parasafe._core.Planner``, src/core/include/parasafe/planner.hpp)
recorded, in the Python planner's terms: its notes (codes and numbers, events.hpp) as the text
``control.planner.ReactivePlanner`` writes, and its ``Events`` as a ``PlannerEvents``."""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..contact.classify import Classification
from ..contact.elbow_opening import LEVERS
from ..contact.elbow_opening import note_text as plan_note_text
from .planner import PlannerEvents
from .settings import Strategy

__all__ = ["from_core", "note_line", "note_text"]

_ZERO_G = {
    _core.ZeroGReason.EPS_G: "eps_g exceeded",
    _core.ZeroGReason.PERSISTS: "contact persists after the reaction",
    _core.ZeroGReason.NO_OPENING: "no elbow opening inside the limits",
    _core.ZeroGReason.STOPPED_YIELD: "stopped after pressing harder: yield",
    _core.ZeroGReason.NO_TRAJECTORY: "no reaction trajectory: Ruckig found none",
}
_PATHS = {
    _core.DetectionPath.TRANSIENT: "transient",
    _core.DetectionPath.QUASI_STATIC: "quasi_static",
    _core.DetectionPath.AT_REST: "at_rest",
}


def note_text(note: _core.Note) -> str:
    """What a note of the planner (or of a plan it made) says, without its time."""
    code = note.code
    if code == _core.NoteCode.ZERO_G:
        reason = _core.ZeroGReason(int(note.a))
        why = (
            f"strategy {_core.strategy_name(_core.Strategy(note.i))}" if reason == _core.ZeroGReason.STRATEGY else None
        )
        return f"zero-g ({why or _ZERO_G[reason]})"
    if code == _core.NoteCode.RELEASED:
        torque, near, far = note.a, min(LEVERS), max(LEVERS)
        return (
            f"chain {note.i}'s elbow loaded while holding ({torque:.2f} Nm: {torque / far:.1f}-"
            f"{torque / near:.1f} N at {far * 100:.0f}-{near * 100:.0f} cm): released"
        )
    if code == _core.NoteCode.YIELDS_INSTEAD:
        return "yields to the squeeze instead"
    if code == _core.NoteCode.NO_YIELDING_STEP:
        return "no yielding step inside the limits"
    if code == _core.NoteCode.PRESSED_HARDER:
        return f"the reaction pressed harder ({note.a:.1f} N seen, {note.b:.1f} N allowed): stopped"
    if code == _core.NoteCode.CORRECTED:
        was = "a collision" if note.a == 0 else f"chain {int(note.a)}'s clamping"
        return f"chain {note.i}'s elbow loaded while reacting to {was}: chain {note.i}'s clamping"
    if code == _core.NoteCode.BRAKED_BACK:
        seen = "the contact still shows" if note.i else "the contact no longer shows"
        return f"braked back to the pose of the detection ({note.a:.1f} N seen, {seen}): the reaction planned from rest"
    if code == _core.NoteCode.RETRACES:
        return f"retraces its path by {note.a * 1e3:.0f} mm"
    if code == _core.NoteCode.PROBES:
        return (
            f"chain {note.i}'s elbow above the floor ({note.b:.2f} Nm) at rest: the platform turns "
            f"{math.degrees(note.a):.1f} deg about chain {note.i}'s coupling joint (the other drives slide)"
        )
    if code in (_core.NoteCode.PROBE_LOADED, _core.NoteCode.PROBE_FREE):
        loaded = code == _core.NoteCode.PROBE_LOADED
        verdict = "still loaded: a squeeze" if loaded else "the drives' static friction: back to the goal"
        sign = ">=" if loaded else "<"
        return f"the turn read chain {note.i}'s elbow at {note.a:.2f} Nm ({sign} {note.b:.2f}): {verdict}"
    return plan_note_text(note)


def note_line(note: _core.Note) -> str:
    """The note as the planner logs it: "1.234 s: ..."."""
    return f"{note.t:.3f} s: {note_text(note)}"


def _time(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def _chain(c: int) -> int | None:
    return c or None


def from_core(ev: _core.Events, classifier: str | None = None) -> PlannerEvents:
    """The compiled planner's events as the Python planner's (``classifier``: the name of the
    classifier it asked, which the core does not keep)."""
    c = ev.classification
    classification = None
    if ev.classified:
        p_chain = tuple(float(p) for p in c.p_chain) if not np.all(np.isnan(c.p_chain)) else ()
        classification = Classification(bool(c.clamping), _chain(c.chain), float(c.p_clamping), p_chain)
    decided = {_core.Decision.COLLISION: "collision", _core.Decision.CLAMPING: "clamping"}.get(ev.decided_as)
    return PlannerEvents(
        detection_s=_time(ev.detection_s),
        detection_path=_PATHS.get(ev.detection_path),
        reaction_start_s=_time(ev.reaction_start_s),
        reactions=tuple(Strategy(_core.executed_name(e)) for e in ev.history),
        classification=classification,
        classifier=classifier if ev.classified else None,
        zero_g_s=_time(ev.zero_g_s),
        features=np.array(ev.features) if ev.has_features else None,
        target=np.array(ev.target) if ev.has_target else None,
        squeeze_chain=_chain(ev.squeeze_chain),
        decided_as=decided,
        decided_chain=_chain(ev.decided_chain),
        releases=int(ev.releases),
        release_s=_time(ev.release_s),
        pressed_harder_s=_time(ev.pressed_harder_s),
        press_stops=int(ev.press_stops),
        pressed_seen_N=_time(ev.pressed_seen_N),
        pressed_allowed_N=_time(ev.pressed_allowed_N),
        corrected_s=_time(ev.corrected_s),
        rest_probes=int(ev.rest_probes),
        rest_probes_free=int(ev.rest_probes_free),
        notes=[note_line(n) for n in ev.notes],
    )
