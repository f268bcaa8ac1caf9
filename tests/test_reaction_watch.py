"""The planner watches every reaction it starts (control.planner): a reaction never presses harder
on the person than its start and braking explain, and the closed loop corrects the classifiers when
the squeeze path finds an elbow loaded during a reaction decided otherwise.

The bounds are the pressed-harder check's (experiments.metrics.press_check: 1.5 x the force on the
person at the reaction's start + 5 N, or the braked bound at the detection where that is larger) and
the hand's ISO/TS 15066 quasi-static limit (140 N); "released" is the one definition of
experiments.metrics.release (every force on the person <= 0.5 N for >= 200 ms, nothing pressing again).
"""

import numpy as np
import pytest

from parasafe.contact.classify import OracleClassifier
from parasafe.control.controller import Controller
from parasafe.control.settings import ReactionSettings, Strategy
from parasafe.errors import InputError
from parasafe.experiments.build import build
from parasafe.experiments.metrics import PRESS_ALLOWANCE_N, PRESS_FACTOR, RELEASE_FORCE_N, person_force
from parasafe.experiments.run import run
from parasafe.experiments.scenario import load_scenario

pytestmark = pytest.mark.slow


def test_a_structure_opening_that_drives_a_link_into_the_hand_is_stopped():
    """The structure opening of a chain-3 clamping at 0.05 m/s turns link 1 into the held hand (on
    the unwatched planner: 32.5 N after 8.8 N at the reaction's start). The planner stops it, yields
    and releases the hand: the force after the reaction's start stays within the pressed-harder bound."""
    sc = load_scenario("clamping_chain3_0.05").replace(
        {"controller.reaction.strategy": "structure_opening", "classifier": "oracle"}
    )
    res = run(sc)
    m, log = res.metrics, res.log
    assert m.press_stops >= 1 and m.press_stop_s > m.reaction_start_s, m.notes
    assert m.reactions[:3] == (Strategy.STRUCTURE_OPENING, Strategy.HOLD, Strategy.ZERO_G), m.reaction
    p, t = person_force(log), log["t"]
    k0 = int(np.searchsorted(t, m.reaction_start_s - 1e-9))
    bound = max(PRESS_FACTOR * p[k0] + PRESS_ALLOWANCE_N, m.braked_bound_N or 0.0)
    assert p[k0:].max() <= bound, (p[k0:].max(), bound)
    assert m.pressed_harder is False
    assert m.released and m.force_on_person_at_end_N <= RELEASE_FORCE_N and m.fault is None


def test_a_reaction_that_moves_away_is_never_stopped():
    """What braking explains is not pressing harder: the slow clampings, released by the elbow opening
    without a rise, are never stopped (no stop on any chain, held or fixed)."""
    for chain in (1, 2, 3):
        for mount in ("", "_fixed"):
            m = run(f"clamping_chain{chain}_0.05{mount}").metrics
            assert m.press_stops == 0, (chain, mount, m.notes)
            assert m.pressed_harder is False and m.released, (chain, mount, m)


def _with_collision_stub(name: str, **overrides):
    """``name`` with Algorithm 1's classifiers replaced by a stub that always answers "collision",
    recording per cycle (t, the quasi-static path's loaded chain or None, the reactions so far, and
    whether the robot moves into the contact: the power xd . F^ below -rest_speed x press_allowance_N,
    the correction's rule)."""
    setup = build(name, overrides or None, warn=False)
    ctl = setup.controller
    setup.controller = Controller(ctl.robot, ctl.planner.task, ctl.settings, OracleClassifier("collision"))
    cycles: list[tuple[float, int | None, tuple[str, ...]]] = []

    s = setup.controller.settings.reaction

    def recording(k, twin, cmd):
        det = setup.controller.cycle.detection
        chain = det.chain if det is not None and det.quasi_static else None
        st = setup.controller.cycle.model
        into = st is not None and float(np.dot(st.xd, cmd.F_hat)) < -s.rest_speed * s.press_allowance_N
        cycles.append((k * twin.control_dt, chain, tuple(setup.controller.events.reactions), into))

    return setup.run(on_step=recording), cycles


SWITCH_CYCLES = 3  # the elbow opening starts within this many cycles of the loaded elbow


@pytest.mark.parametrize("brake_back", [True, False])
@pytest.mark.parametrize(
    ("name", "loads"),
    [
        ("clamping_chain1_0.4", False),
        ("clamping_chain2_0.4", False),
        ("clamping_chain3_0.4", False),
        ("clamping_chain1_0.4_arm20", False),
        ("clamping_chain1_0.4_fixed", True),
    ],
)
def test_a_clamping_answered_as_a_collision_is_corrected_in_the_loop(name, loads, brake_back):
    """A 0.4 m/s clamping the classifiers call a collision. Planned from the moving state (no brake
    back) the retraction starts, and once the quasi-static path names the chain's elbow loaded while
    the robot moves into the contact the planner switches to that chain's elbow opening within
    SWITCH_CYCLES cycles (the unwatched planner
    waited for the retraction's end and rest: 130-258 ms). With the brake back the robot first backs
    out on the line of its motion; a squeeze path that loads an elbow while it does switches the
    same way, else the retraction or the retrace follows at rest. Whatever path it takes, the hand
    sees at most its ISO/TS 15066 limit, the supervisor never trips, and nothing is left on the hand.
    ``loads``: without the brake back, the squeeze path must load an elbow during the retraction in
    this run: on the fixed hand the squeeze exceeds what 20 % of inertia error explains during the
    retraction's acceleration (QuasiStaticSettings.inertia_error); on the held hands it does not, and
    the planner's stop and yield come first."""
    res, cycles = _with_collision_stub(name, **{"controller.reaction.brake_back": brake_back})
    cycles = [(t, c if into else None, r) for t, c, r, into in cycles]  # loaded while moving into it
    m = res.metrics
    chain = int(name[len("clamping_chain")])
    rs = m.reaction_start_s
    first = Strategy.BRAKE_BACK if brake_back else Strategy.RETRACTION
    assert m.classified_as == "collision" and m.reactions[0] == first, m
    loaded = [(k, c) for k, (t, c, _) in enumerate(cycles) if t > rs and c is not None]
    assert loaded or not loads or brake_back, "the squeeze path never loaded an elbow during the retraction"
    if loaded:
        k, c = loaded[0]
        assert c == chain
        switched = [j for j in range(k, len(cycles)) if Strategy.ELBOW_OPENING in cycles[j][2]]
        assert switched and switched[0] - k <= SWITCH_CYCLES, (k, switched[:1])
        assert (m.decided_as, m.decided_chain) == ("clamping", chain) and m.corrected_s is not None
    if brake_back and not loaded:  # the contact released by the brake back, or retracted from at rest
        assert m.reactions[1] in (Strategy.RETRACTION, Strategy.RETRACE), m.reaction
    else:
        assert Strategy.ELBOW_OPENING in m.reactions, m.reaction
    assert m.max_contact_force_N <= m.iso_ts_15066.limit_N == 140.0, m.max_contact_force_N
    assert m.fault is None, m.fault
    assert m.released and m.force_on_person_at_end_N <= RELEASE_FORCE_N, m


@pytest.mark.parametrize(
    ("key", "value"),
    [("press_factor", 0.9), ("press_factor", -1.0), ("press_factor", float("nan")), ("press_allowance_N", -1.0)],
)
def test_the_press_watch_settings_refuse_bad_values(key, value):
    with pytest.raises(InputError, match=key):
        ReactionSettings(**{key: value})


def test_lost_frames_during_a_reaction_are_no_contact():
    """10 % of the measurements lost on a platform collision: the reaction is the one without loss
    (the brake back, then the retrace of the path), and no watch or eps_g fires on the way back. A
    lost frame also takes its IMU sample; where the cycle without it came with a torque step (the
    retrace's start and end), the filter's acceleration missed the step and F^ read M_x times it:
    up to 90 N in free space, which stopped the retrace (pressed harder) or sent it to zero-g on 5
    of these 8 seeds."""
    base = load_scenario("platform_collision_0.25")
    clean = run(base).metrics
    assert clean.reaction == "brake_back->retrace", clean.reaction
    for seed in range(8):
        m = run(base.replace({"seed": seed, "twin.bus.drop_rate": 0.1})).metrics
        assert m.detected and m.released, (seed, m.notes)
        assert m.reaction == clean.reaction, (seed, m.reaction, m.notes)
        assert m.press_stops == 0 and m.zero_g_s is None, (seed, m.notes)


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_masses_and_inertias_20_percent_off_change_no_reaction(scale):
    """The twin's masses and inertias 20 % off the model (``parasafe robustness``'s required level):
    each run reacts as with the exact model. Before, the inertia error during the retrace and the
    elbow opening read as a squeeze (an elbow opening in free space after a collision, at 59-61 N on
    the person) or as pressing harder (a slow clamping stopped four times and left clamped). The
    squeeze path now allows the opening torque of 20 % of M_x xdd_d (QuasiStaticSettings.inertia_error),
    the watch holds eps_r's growth over the estimator's lag (ReactionSettings.press_hold_s)."""
    off = {"twin.perturbation.mass_scale": scale, "twin.perturbation.inertia_scale": scale}
    for name, reaction in (
        ("clamping_chain1_0.05", "elbow_opening"),
        ("link2_collision_chain1_0.4", "brake_back->retrace"),
        ("link2_collision_chain2_0.4", "brake_back->retrace"),
    ):
        exact = run(load_scenario(name)).metrics
        m = run(load_scenario(name).replace(off)).metrics
        assert exact.reaction == m.reaction == reaction, (name, scale, m.reaction, m.notes)
        assert m.press_stops == 0 and m.released and m.fault is None, (name, scale, m.notes)
        assert m.force_on_person_at_end_N <= RELEASE_FORCE_N, (name, scale, m)
