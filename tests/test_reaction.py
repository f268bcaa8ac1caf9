"""Detection and reaction on the twin, with sensor noise and model error at their defaults.

Three kinds of checks:

- the golden figures (tests/golden/reactions.json, scripts/record_reactions_golden.py): every
  shipped scenario and the paper's experiments (paper preset) re-measured and compared within the
  file's stated tolerance, and each figure asserted against the physics bounds the file keeps
  beside it (the braked frontier, the passive peak). A change of behaviour fails here until the
  file is regenerated with `python scripts/record_reactions_golden.py --write`, and then shows in
  its diff; the paper's figures are in the file next to the twin's;
- bounds from physics worked out here: no reaction can keep a collision below the spring-mass
  impact with the motors braking at their limit from one cycle after detection
  (contact.impact.braked_peak_force); a detection before the quarter period lowers the peak below
  the passive one (v sqrt(k m));
- behaviour: free motions are never detected, no strategy leaves a hand squeezed, the structure
  opening turns the platform the way that opens the elbow.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import parasafe
from parasafe.contact.impact import braked_peak_force, braking_force_limit, passive_peak_force, quarter_period
from parasafe.contact.iso_ts_15066 import reduced_mass
from parasafe.control.settings import default_thresholds
from parasafe.experiments.build import build
from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario
from parasafe.sim.runner import point_jacobian

pytestmark = pytest.mark.slow

_spec = importlib.util.spec_from_file_location(
    "golden", Path(__file__).resolve().parents[1] / "scripts" / "record_reactions_golden.py"
)
assert _spec is not None and _spec.loader is not None
golden = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = golden  # its dataclasses look their module up there
_spec.loader.exec_module(golden)

GOLDEN = golden.read()
CASES = {c.id: c for c in golden.cases()}


def test_the_golden_file_holds_every_case():
    """A new shipped scenario (or a removed one) needs the golden file regenerated."""
    assert sorted(GOLDEN["cases"]) == sorted(CASES)
    assert GOLDEN["tolerance"] == golden.TOLERANCE


@pytest.mark.parametrize("case_id", sorted(GOLDEN["cases"]))
def test_the_golden_figures_respect_their_physics_bounds(case_id):
    """The file itself: every recorded figure within the bounds recorded beside it."""
    assert not golden.bound_problems(GOLDEN["cases"][case_id], case_id)


def test_the_bound_check_fails_on_a_figure_beyond_its_bound():
    fig = {
        "detected": True,
        "detection_delay_ms": 5.0,
        "max_contact_force_N": 20.0,
        "max_contact_force_2ms_N": 20.0,
        "free_threshold_share": 0.5,
        "bounds": {"passive_peak_N": 30.0, "braked_peak_N": 25.0, "quarter_period_ms": 31.0},
        "planned_bodies": ["platform"],
        "first_touched": "platform",
    }
    assert golden.bound_problems(fig, "platform_collision/own")  # below the braked frontier
    assert golden.bound_problems({**fig, "max_contact_force_2ms_N": 31.0, "max_contact_force_N": 31.0}, "collision")
    assert not golden.bound_problems({**fig, "max_contact_force_N": 26.0}, "platform_collision/own")
    assert golden.bound_problems({**fig, "max_contact_force_N": 26.0, "first_touched": "chain1_link2"}, "collision")
    free = {**fig, "bounds": dict.fromkeys(fig["bounds"]), "free_threshold_share": 1.02, "first_touched": None}
    assert golden.bound_problems(free, "free_motion_0.25/own")


@pytest.mark.parametrize("case_id", sorted(CASES))
def test_golden_figures(case_id):
    measured = golden.measure(CASES[case_id])
    problems = golden.compare(measured, GOLDEN["cases"][case_id]) + golden.bound_problems(measured, case_id)
    assert not problems, f"{case_id} changed (regenerate tests/golden/reactions.json if intended): {problems}"


def _impact(name, preset=None, **reaction):
    """A collision run and the 1-D impact physics of its first contact: (metrics, bounds)."""
    sc = load_scenario(name)
    if preset:
        from parasafe.experiments.presets import with_preset

        sc = with_preset(sc, preset)
    if reaction:
        sc = sc.replace(reaction=reaction)
    res = run(sc)
    m, log = res.metrics, res.log
    setup = build(sc, warn=False)
    twin, ob = setup.twin, setup.obstacle
    n = log["contact_normal"]  # the force on the obstacle: the robot moves into it along n
    v = float(n @ log["contact_point_velocity"])
    m_r = float(log["contact_reflected_mass"])  # the twin's own (true) reflected mass
    mu = reduced_mass(m_r, ob.contact_mass)  # a held region's mass in series; a fixed one: m_r
    k0 = int(np.searchsorted(log["t"], m.contact_start_s))
    x = log["x"][k0]
    q = twin.robot.inverse_kinematics(x)
    J_c = point_jacobian(twin.robot, x, str(log["contact_body"]), log["contact_point"])
    # the most the motors can push the contact point back (every motor at its torque limit)
    F_b = braking_force_limit(twin.robot.jacobian_x_qa(q, x), J_c, -n, twin.params.torque_limit)
    t_b = m.detection_delay_ms * 1e-3 + twin.control_dt  # the command after detection acts a cycle later
    return m, {
        "v": v,
        "mu": mu,
        "k": ob.stiffness,
        "frontier": braked_peak_force(v, ob.stiffness, mu, t_b, F_b),
        "passive": passive_peak_force(v, ob.stiffness, mu),
        "quarter": quarter_period(ob.stiffness, mu),
    }


COLLISIONS = [n for n in library() if "collision" in n]


@pytest.mark.parametrize("name", COLLISIONS)
def test_no_reaction_beats_braking_at_the_motors_limit(name):
    """The measured peak is at least the 1-D spring-mass peak with the motors braking at their
    torque limit from one cycle after detection; and a detection well before the quarter period
    keeps the peak below the passive v sqrt(k m) (the reaction acted before it). The one-cycle
    force spikes of a held region's contact pad (its own mass at impact) are left out of the
    second check: the force is taken as held for two cycles (the smaller of two neighbours)."""
    m, b = _impact(name)
    assert b["v"] > 0.1  # a real impact
    assert m.max_contact_force_N >= 0.95 * b["frontier"], (m.max_contact_force_N, b)
    assert m.detection_delay_ms * 1e-3 < 0.5 * b["quarter"]
    assert m.max_contact_force_2ms_N < b["passive"], (m.max_contact_force_2ms_N, b)


def test_the_papers_slow_observer_lets_the_first_peak_through():
    """The paper's configuration (momentum observer, 50 ms, 10 N): detection after ~25 ms, near the
    quarter period, so the peak is the passive one (Fig. 8a: ~50 N), and within a few percent of the
    braked frontier at that delay."""
    m, b = _impact("platform_collision_0.25", preset="paper")
    assert m.detection_delay_ms * 1e-3 > 0.5 * b["quarter"]
    assert 0.95 * b["frontier"] <= m.max_contact_force_N <= 1.2 * b["passive"]


@pytest.mark.parametrize("name", [n for n in library() if n.startswith("free_motion")])
def test_no_detection_in_free_motion(name):
    """Free motions up to 1.5 m/s with model error: never detected; the estimate stays below the
    detector's own threshold of every cycle (it follows the commanded motion)."""
    res = run(load_scenario(name))
    m, log = res.metrics, res.log
    assert not m.detected, f"false detection, max |F^| = {m.max_abs_F_hat}"
    ok = np.all(np.isfinite(log["eps_r_t"]), axis=1)
    armed = log["t"] >= default_thresholds("fusion").arm_after_s - 1e-9  # thresholds NaN before
    assert ok[armed].all() and not ok[~armed].any()
    assert np.all(np.abs(log["F_hat"][armed]) < log["eps_r_t"][armed])
    assert m.fault is None and m.contact_start_s is None


def test_platform_collision_without_reaction_is_not_released():
    m = run(load_scenario("platform_collision_0.25").replace({"controller.reaction.strategy": "none"})).metrics
    assert m.detected and m.contact_start_s is not None
    assert not m.released and not m.terminated
    assert m.fault is None


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_structure_opening_rotates_towards_opening_the_clamped_elbow(chain):
    """The platform turns in the direction that opens pi - qp_i of the clamped chain: the measured
    rotation after detection has the sign of -d qp_i / d phi, so its effect on pi - qp_i is an opening.
    Eq. (20)'s motion as such: the planner's watch is off (press_factor 0), which stops this rotation
    where it drives link 1 into the hand (tests/test_reaction_watch.py)."""
    sc = load_scenario(f"clamping_chain{chain}_0.05").replace(
        {
            "controller.reaction.strategy": "structure_opening",
            "classifier": "oracle",
            "controller.reaction.press_factor": 0.0,
        }
    )
    res = run(sc)
    m, log = res.metrics, res.log
    robot = parasafe.load_robot()
    k0 = int(np.searchsorted(log["t"], m.reaction_start_s))
    k1 = min(k0 + 100, len(log["t"]) - 1)  # 100 ms into the reaction
    x0 = log["x_est"][k0]
    q0 = log["q_est"][k0]
    grad = robot.elbow_angle_gradient(q0, x0)[chain - 1]
    dphi = log["x_est"][k1, 2] - x0[2]
    assert abs(dphi) > np.deg2rad(1.0)
    assert np.sign(dphi) == -np.sign(grad)
    assert -grad * dphi > 0  # first-order change of pi - qp_i
    # what the robot did: it turned by most of |gamma| = 5 deg (the paper's) within those 100 ms and
    # held its translation (the hand's push moves it a few mm); that rotation alone opens the elbow
    # by far less than a degree (|d qp_i / d phi| ~ 0.02 here): docs/clamping.md
    assert 0.8 * np.deg2rad(5.0) <= abs(dphi) <= 1.1 * np.deg2rad(5.0), np.rad2deg(dphi)
    assert np.linalg.norm(log["x_est"][k1, :2] - x0[:2]) < 5e-3


# Every strategy on the chain-1 clamping, at both shipped speeds: none leaves the hand squeezed or
# touched (released: every force on it at most 0.5 N to the end; the planner releases what a
# strategy holds: control.planner, "never a trapped hand"), and none pushes it beyond its
# ISO/TS 15066 quasi-static limit (140 N). The structure opening's rotation drives link 1 into the
# hand at both speeds: the planner stops it and yields (control.planner: a reaction never presses
# harder) before the elbow opening releases the hand.


@pytest.mark.parametrize("speed", ["0.05", "0.4"])
@pytest.mark.parametrize(
    "strategy", ["zero_g", "retraction", "structure_opening", "retraction+structure_opening", "elbow_opening"]
)
def test_no_clamping_strategy_leaves_the_hand_squeezed(strategy, speed):
    res = run(
        load_scenario(f"clamping_chain1_{speed}").replace(
            {"controller.reaction.strategy": strategy, "classifier": "oracle"}
        )
    )
    m = res.metrics
    assert m.detected and m.released, m
    assert res.log["squeeze"][-1].max() == 0.0
    assert m.max_contact_force_N <= m.iso_ts_15066.limit_N
    assert m.fault is None
