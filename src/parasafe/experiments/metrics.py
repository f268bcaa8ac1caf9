"""Metrics of one run, computed once here for metrics.json, the tables, the plots, the report and the tests.

docs/results.md documents every key and the definitions, which live here and nowhere else: contact
(``contact_interval``), the force on the person (``person_force``), released (``release``) and
pressed harder (``press_check``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..contact.iso_ts_15066 import body_region, permitted_transient_speed
from ..control.planner import PlannerEvents
from ..control.settings import Strategy
from ..errors import InputError
from ..sim.runner import CONTACT_EPS_N
from .scenario import ObstacleSpec

__all__ = [
    "CONTACT_EPS_N",
    "PRESS_ALLOWANCE_N",
    "PRESS_FACTOR",
    "RELEASE_FORCE_N",
    "RELEASE_HOLD_S",
    "IsoCheck",
    "ObstacleRecord",
    "PressCheck",
    "Release",
    "RunMetrics",
    "contact_interval",
    "iso_check",
    "person_force",
    "press_check",
    "reaction_history",
    "release",
    "run_metrics",
    "sample_at",
]

RELEASE_FORCE_N = 0.5  # N: every force on the person at or below this ...
RELEASE_HOLD_S = 0.2  # s: ... for at least this long (or to the end of the run) is a release
# a reaction may raise the force on the person to PRESS_FACTOR x its value at the reaction start +
# PRESS_ALLOWANCE_N (a stated allowance for the impedance's own spring and the sensor's noise), or
# to the braked bound at the detection where that is larger
PRESS_FACTOR = 1.5
PRESS_ALLOWANCE_N = 5.0


def sample_at(t: np.ndarray, time_s: float) -> int:
    """The index of the first sample at ``time_s`` (s) or after it (the last sample if none)."""
    return min(int(np.searchsorted(t, time_s - 1e-9)), len(t) - 1)


def contact_interval(t: np.ndarray, f: np.ndarray) -> tuple[float | None, float | None, bool]:
    """(first contact time, last contact time, terminated). A contact still on at the end of the
    run is not terminated and has no end time."""
    on = np.nonzero(f > CONTACT_EPS_N)[0]
    if on.size == 0:
        return None, None, False
    if on[-1] == len(f) - 1:
        return float(t[on[0]]), None, False
    return float(t[on[0]]), float(t[on[-1]]), True


def person_force(log: dict) -> np.ndarray:
    """(n,) N, the largest force the robot exerts on the person per sample: each body on each
    obstacle (``f_body``, when logged), the sensor's f_C and the squeeze."""
    parts = [contact_force(log)]
    if log["squeeze"].size:
        parts.append(log["squeeze"].max(axis=1))
    body = log.get("f_body")
    if body is not None and body.size:
        parts.append(body.reshape(len(body), -1).max(axis=1))
    return np.max(parts, axis=0)


@dataclass(frozen=True)
class Release:
    """When the robot let go of the person (``release``)."""

    released: bool | None  # released and nothing pressed again; None: no contact
    release_s: float | None  # s, the first sample of the release (None: not released or no contact)
    max_force_after_N: float | None  # N, the largest force on the person after release_s
    force_at_end_N: float  # N, the force on the person in the last sample


def release(log: dict) -> Release:
    """The one definition of "released", for metrics, titles and plots: at the first sample at or below
    RELEASE_FORCE_N of the force on the person, after it rose above it, from which it stays there for
    RELEASE_HOLD_S or to the end of the run (a graze that never rises above it: at its touch); and
    ``released`` only if nothing presses above RELEASE_FORCE_N after it."""
    p, t = person_force(log), log["t"]
    end = float(p[-1]) if p.size else 0.0
    touched = np.nonzero(p > CONTACT_EPS_N)[0]
    if touched.size == 0:
        return Release(None, None, None, end)  # no contact: nothing to release
    above = p > RELEASE_FORCE_N
    if not above.any():  # a graze that never exceeds the force: released at its touch
        k0 = int(touched[0])
        return Release(True, float(t[k0]), float(p[k0:].max()), end)
    # candidate starts: every fall to or below the force. A graze below it before the first press
    # is none: nothing on the person had been released yet.
    for k in np.nonzero(above[:-1] & ~above[1:])[0] + 1:
        again = np.nonzero(above[k:])[0]
        if again.size == 0 or t[k + again[0]] - t[k] >= RELEASE_HOLD_S - 1e-9:
            after = float(p[k:].max())
            return Release(bool(after <= RELEASE_FORCE_N), float(t[k]), after, end)
    return Release(False, None, None, end)


@dataclass(frozen=True)
class PressCheck:
    """Did the reaction press harder on the person than physics forces (``press_check``)?"""

    force_at_reaction_start_N: float  # N, the force on the person at the reaction's start
    max_force_after_reaction_N: float  # N, its largest value from the reaction's start on
    max_force_after_reaction_s: float  # s, when
    braked_bound_N: float | None  # N, the braked bound at the detection (None: not known)
    allowed_N: float  # N, the largest force the check allows after the reaction's start
    pressed_harder: bool


def press_check(log: dict, reaction_start_s: float, braked_bound_N: float | None = None) -> PressCheck:
    """The pressed-harder check of a run whose reaction started at ``reaction_start_s`` (s): the force on
    the person after it above PRESS_FACTOR x its value then + PRESS_ALLOWANCE_N, or above ``braked_bound_N``
    where that is larger (``experiments.bounds.contact_bounds``' braked_peak_N at the measured detection:
    the approach the motors cannot stop at once)."""
    p, t = person_force(log), log["t"]
    k0 = sample_at(t, reaction_start_s)
    f0 = float(p[k0])
    k_max = k0 + int(np.argmax(p[k0:]))
    allowed = max(PRESS_FACTOR * f0 + PRESS_ALLOWANCE_N, braked_bound_N or 0.0)
    return PressCheck(f0, float(p[k_max]), float(t[k_max]), braked_bound_N, allowed, bool(p[k_max] > allowed))


def contact_force(log: dict) -> np.ndarray:
    """(n,) f_C: the largest force-sensor reading over the obstacles, per sample."""
    return log["f_contact"].max(axis=1) if log["f_contact"].shape[1] else np.zeros_like(log["t"])


@dataclass(frozen=True)
class IsoCheck:
    """metrics.json ``iso_ts_15066``: the ISO/TS 15066 checks of one contact (``iso_check``)."""

    region: str
    limit_kind: str  # "transient" | "quasi_static"
    limit_N: float  # N
    max_force_N: float  # N
    margin_N: float | None  # N; None: never touched
    ok: bool | None
    status: str  # "ok" | "above limit" | "not touched"
    reflected_mass_kg: float | None = None  # kg
    contact_point_speed_m_s: float | None = None  # m/s
    permitted_speed_m_s: float | None = None  # m/s
    speed_ok: bool | None = None


def iso_check(
    region: str,
    kind: str,
    f_max: float,
    touched: bool = True,
    contact_speed: float | None = None,
    reflected_mass: float | None = None,
) -> IsoCheck:
    """ISO/TS 15066 checks of one contact. The force: collisions against the transient limit (or
    the quasi-static one where the standard allows no transient contact), clampings against the
    quasi-static limit. The speed (Annex A.3.2): the touched point's speed at the first contact
    against the highest permitted transient speed for the robot's reflected mass there. An
    obstacle that was never touched has no verdict (``ok`` None, ``status`` "not touched")."""
    r = body_region(region)
    which, limit = r.limit(kind)
    c = IsoCheck(
        region,
        which,
        limit,
        round(f_max, 3),
        round(limit - f_max, 3) if touched else None,
        bool(f_max <= limit) if touched else None,
        ("ok" if f_max <= limit else "above limit") if touched else "not touched",
    )
    if touched and contact_speed is not None and reflected_mass is not None and np.isfinite(reflected_mass):
        v_max = permitted_transient_speed(r, reflected_mass)
        c = dataclasses.replace(
            c,
            reflected_mass_kg=round(reflected_mass, 4),
            contact_point_speed_m_s=round(contact_speed, 4),
            permitted_speed_m_s=None if v_max is None else round(v_max, 4),
            speed_ok=None if v_max is None else bool(contact_speed <= v_max),
        )
    return c


def ms(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else round((b - a) * 1e3, 3)


def threshold_share(log: dict, before_s: float | None) -> float | None:
    """The largest |F^_j| / eps_r,j of the cycles before ``before_s`` (s; the whole run if None) in which
    the detector ran (1: it fires); None if it ran in none of them or the log has no thresholds."""
    eps = log.get("eps_r_t")
    if eps is None:
        return None
    ok = np.all(np.isfinite(eps), axis=1) & (log["t"] < before_s if before_s is not None else True)
    return round(float((np.abs(log["F_hat"][ok]) / eps[ok]).max()), 3) if ok.any() else None


def reaction_excursion(log: dict, reaction_start_s: float) -> tuple[float, float]:
    """(mm, deg) the farthest the commanded pose x_d went from where the reaction started it: the
    size of the reaction's steps (a retraction's distance, an elbow opening's motion)."""
    k0 = sample_at(log["t"], reaction_start_s)
    d = log["x_d"][k0:] - log["x_d"][k0]
    return float(np.linalg.norm(d[:, :2], axis=1).max() * 1e3), float(np.rad2deg(np.abs(d[:, 2]).max()))


def _speed(log: dict, before_s: float | None) -> float:
    """m/s, the largest true platform speed |xd[:2]| before ``before_s`` (the whole run if None)."""
    xd = log["xd"][:, :2]
    sel = log["t"] < before_s if before_s is not None else np.ones(len(xd), dtype=bool)
    return float(np.linalg.norm(xd[sel], axis=1).max()) if sel.any() else 0.0


@dataclass(frozen=True)
class ObstacleRecord:
    """metrics.json ``obstacle``: the obstacle as built and where the planned motion meets it."""

    kind: str
    position_m: tuple[float, ...]  # m, centre
    radius_m: float  # m
    region: str
    mount: str  # "held" | "fixed"
    stiffness_N_per_m: float | None  # N/m
    mass_kg: float | None  # kg
    hold_stiffness_N_per_m: float | None  # N/m
    chain: int | None
    planned_first_contact_s: float | None  # s, kinematics only; None: never
    planned_bodies: tuple[str, ...]


def check_keys(cls: type, d: dict[str, Any], source: str) -> None:
    """InputError naming ``source`` and the first key of ``d`` that dataclass ``cls`` does not have, or
    the first field without a default that ``d`` lacks: a table read back must be the one written."""
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(d) - set(names))
    if unknown:
        raise InputError(f"{source}: unknown key {unknown[0]!r}")
    missing = [n for n, f in names.items() if n not in d and f.default is dataclasses.MISSING]
    if missing:
        raise InputError(f"{source}: no key {missing[0]!r}")


_OMIT = {"omit_none": True}  # metrics.json has no such key when the value is None


def reaction_history(text: str) -> tuple[Strategy, ...]:
    """metrics.json's ``reaction`` ("brake_back->retrace"; "none") as the strategies it joins, in the
    order they ran (``PlannerEvents.reaction`` writes it); InputError for a name that is none."""
    if text == "none":
        return ()
    try:
        return tuple(Strategy(name) for name in text.split("->"))
    except ValueError:
        raise InputError(f"reaction {text!r}: not strategies joined by '->' ({', '.join(Strategy)})") from None


@dataclass(frozen=True, kw_only=True)
class RunMetrics:
    """Every metric of one run: metrics.json, key for key and in its order (docs/results.md gives
    each key's unit and meaning). ``to_json``/``from_json`` convert; the studies, the CLI and the
    plots read the attributes."""

    contact_start_s: float | None  # s
    detected: bool
    detection_s: float | None  # s
    detection_delay_ms: float | None  # ms
    detection_path: str | None
    false_detection: bool
    reaction: str  # "none" if none
    classifier: str | None
    classified_as: str | None
    classified_chain: int | None
    p_clamping: float | None
    features_at_detection: tuple[float, ...] | None  # contact.features.FEATURE_NAMES, to re-ask a model
    decided_as: str | None
    decided_chain: int | None
    reaction_start_s: float | None  # s
    contact_end_s: float | None  # s
    release_s: float | None  # s
    released: bool | None
    reaction_to_release_ms: float | None  # ms
    max_force_after_release_N: float | None  # N
    force_on_person_at_end_N: float  # N
    reaction_to_contact_end_ms: float | None  # ms
    contact_total_ms: float | None  # ms
    max_squeeze_N: float | None  # N
    max_contact_force_N: float  # N
    # held for two cycles: a one-cycle spike (a held region's contact pad hitting at speed with
    # its own mass) is not in it; the ISO/TS 15066 check uses the largest force, this is beside it
    max_contact_force_2ms_N: float  # N
    max_force_on_person_N: float  # N
    max_force_after_reaction_N: float | None = None  # N
    max_force_after_reaction_s: float | None = None  # s
    force_at_reaction_start_N: float | None = None  # N
    allowed_force_after_reaction_N: float | None = None  # N
    braked_bound_N: float | None  # N
    pressed_harder: bool | None = None
    terminated: bool
    peak_speed_m_s: float  # m/s
    contact_body: str | None
    contact_point_speed_m_s: float | None  # m/s
    never_trapped_releases: int
    never_trapped_release_s: float | None  # s
    press_stops: int
    press_stop_s: float | None  # s
    rest_probes: int
    rest_probes_free: int
    corrected_s: float | None  # s
    zero_g_triggered: bool
    zero_g_s: float | None  # s
    fault: str | None
    fault_s: float | None  # s
    touched_bodies: tuple[str, ...]
    max_abs_F_hat: tuple[float, ...]  # N, N, Nm
    max_tracking_error_mm: float  # mm
    max_loop_closure_error_mm: float  # mm
    max_threshold_share_before_contact: float | None
    max_reaction_excursion_mm: float | None = None  # mm
    max_reaction_excursion_deg: float | None = None  # deg
    notes: tuple[str, ...]
    iso_ts_15066: IsoCheck | None
    # the run's scenario (``experiments.build.Setup.measure``)
    scenario: str | None = None
    strategy: str | None = None
    requested_speed_m_s: float | None = None  # m/s
    speed_m_s: float | None = None  # m/s, the requested speed: the name metrics.json had before
    supervisor_overruns: int = 0
    warnings: tuple[str, ...] = ()  # the build's, then the run's
    speed_cap: dict[str, Any] | None = None  # control.speed_limit.SpeedCap.as_dict
    obstacle: ObstacleRecord | None = field(default=None, metadata=_OMIT)
    # a bridged run (``experiments.bridged``)
    bridge: bool | None = field(default=None, metadata=_OMIT)
    controller: str | None = field(default=None, metadata=_OMIT)

    @property
    def reactions(self) -> tuple[Strategy, ...]:
        """``reaction`` typed: the strategies executed, in order (``reaction_history``)."""
        return reaction_history(self.reaction)

    def to_json(self) -> dict[str, Any]:
        """metrics.json's table (lists for tuples once ``json.dumps`` writes it)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None and f.metadata.get("omit_none"):
                continue
            out[f.name] = dataclasses.asdict(v) if isinstance(v, (IsoCheck, ObstacleRecord)) else v
        return out

    @classmethod
    def from_json(cls, d: dict[str, Any], source: str = "metrics.json") -> RunMetrics:
        """The metrics of a metrics.json table; InputError naming ``source`` and the key that does not fit."""
        check_keys(cls, d, source)
        v = _tuples(d)
        if v.get("iso_ts_15066") is not None:
            v["iso_ts_15066"] = IsoCheck(**v["iso_ts_15066"])
        if v.get("obstacle") is not None:
            v["obstacle"] = ObstacleRecord(**_tuples(v["obstacle"]))
        return cls(**v)


def _tuples(d: dict[str, Any]) -> dict[str, Any]:
    """``d`` with its lists (JSON arrays) as tuples."""
    return {k: tuple(x) if isinstance(x, list) else x for k, x in d.items()}


def run_metrics(
    log: dict,
    events: PlannerEvents,
    obstacle: ObstacleSpec | None,
    fault: str | None = None,
    fault_s: float | None = None,
    braked_bound_N: float | None = None,
) -> RunMetrics:
    """Every metric of one run from its log (``sim.runner.ClosedLoop.run``) and the planner's events;
    ``braked_bound_N``: the braked bound at the detection for the pressed-harder check (``press_check``)."""
    start, end, terminated = contact_interval(log["t"], contact_force(log))
    reaction_s = events.reaction_start_s
    return RunMetrics(
        **_detection(events, start),
        **_contact(log, obstacle, start, end, terminated),
        **_release(log, reaction_s, end, terminated),
        **({} if reaction_s is None else _reaction(log, reaction_s, braked_bound_N)),
        braked_bound_N=braked_bound_N,
        never_trapped_releases=events.releases,
        never_trapped_release_s=events.release_s,
        press_stops=events.press_stops,
        press_stop_s=events.pressed_harder_s,
        rest_probes=events.rest_probes,
        rest_probes_free=events.rest_probes_free,
        corrected_s=events.corrected_s,
        zero_g_triggered=events.zero_g_s is not None,
        zero_g_s=events.zero_g_s,
        notes=tuple(events.notes),
        fault=fault,
        fault_s=fault_s,
        max_abs_F_hat=tuple(round(float(v), 3) for v in np.abs(log["F_hat"]).max(axis=0)),
        max_tracking_error_mm=round(float(np.linalg.norm(log["x_d"][:, :2] - log["x"][:, :2], axis=1).max()) * 1e3, 3),
        max_loop_closure_error_mm=round(float(log["closure"].max()) * 1e3, 6),
        max_threshold_share_before_contact=threshold_share(log, start),
    )


def _detection(events: PlannerEvents, start: float | None) -> dict[str, Any]:
    """When the detector fired against the contact's start, and what the classifiers and the planner made of it."""
    det, cls = events.detection_s, events.classification
    return dict(
        detected=det is not None,
        detection_s=det,
        detection_delay_ms=ms(start, det),
        detection_path=events.detection_path,
        false_detection=det is not None and (start is None or det < start),
        reaction=events.reaction or "none",
        classifier=events.classifier,
        classified_as=None if cls is None else ("clamping" if cls.clamping else "collision"),
        classified_chain=None if cls is None else cls.chain,
        p_clamping=None if cls is None or not np.isfinite(cls.p_clamping) else round(float(cls.p_clamping), 4),
        features_at_detection=None if events.features is None else tuple(float(v) for v in events.features),
        decided_as=events.decided_as,
        decided_chain=events.decided_chain,
        reaction_start_s=events.reaction_start_s,
    )


def _contact(
    log: dict, obstacle: ObstacleSpec | None, start: float | None, end: float | None, terminated: bool
) -> dict[str, Any]:
    """The contact: when, where, how fast and how hard, and its ISO/TS 15066 check."""
    f = contact_force(log)
    max_force = round(float(f.max()), 3) if f.size else 0.0
    v_point = log.get("contact_point_velocity")
    point_speed = float(np.linalg.norm(v_point)) if v_point is not None and np.all(np.isfinite(v_point)) else None
    contact_point_speed = None if start is None or point_speed is None else round(point_speed, 4)
    iso = None
    if obstacle is not None:
        iso = iso_check(
            obstacle.region,
            obstacle.kind,
            max_force,
            touched=start is not None,
            contact_speed=contact_point_speed,
            reflected_mass=float(log["contact_reflected_mass"]) if "contact_reflected_mass" in log else None,
        )
    clamping = obstacle is not None and obstacle.kind == "clamping"
    return dict(
        contact_start_s=start,
        contact_end_s=end,
        terminated=terminated,
        contact_total_ms=ms(start, end),
        max_squeeze_N=round(float(log["squeeze"].max()), 3) if clamping else None,
        max_contact_force_N=max_force,
        max_contact_force_2ms_N=round(float(np.minimum(f[:-1], f[1:]).max()), 3) if f.size > 1 else 0.0,
        max_force_on_person_N=round(float(person_force(log).max()), 3) if f.size else 0.0,
        peak_speed_m_s=round(_speed(log, start), 4),
        contact_body=str(log["contact_body"]) if start is not None and "contact_body" in log else None,
        contact_point_speed_m_s=contact_point_speed,
        touched_bodies=tuple(str(b) for b in log.get("touched_bodies", [])),
        iso_ts_15066=iso,
    )


def _release(log: dict, reaction_s: float | None, end: float | None, terminated: bool) -> dict[str, Any]:
    """When the robot let go of the person (``release``), and how long after the reaction started."""
    rel = release(log)
    return dict(
        release_s=rel.release_s,
        released=rel.released,
        reaction_to_release_ms=ms(reaction_s, rel.release_s),
        max_force_after_release_N=None if rel.max_force_after_N is None else round(rel.max_force_after_N, 3),
        force_on_person_at_end_N=round(rel.force_at_end_N, 3),
        reaction_to_contact_end_ms=ms(reaction_s, end) if terminated else None,
    )


def _reaction(log: dict, reaction_s: float, braked_bound_N: float | None) -> dict[str, Any]:
    """The pressed-harder check of the reaction started at ``reaction_s`` (s), and how far it moved."""
    pc = press_check(log, reaction_s, braked_bound_N)
    mm, deg = reaction_excursion(log, reaction_s)
    return dict(
        force_at_reaction_start_N=round(pc.force_at_reaction_start_N, 3),
        max_force_after_reaction_N=round(pc.max_force_after_reaction_N, 3),
        max_force_after_reaction_s=pc.max_force_after_reaction_s,
        allowed_force_after_reaction_N=round(pc.allowed_N, 3),
        pressed_harder=pc.pressed_harder,
        max_reaction_excursion_mm=round(mm, 2),
        max_reaction_excursion_deg=round(deg, 2),
    )
