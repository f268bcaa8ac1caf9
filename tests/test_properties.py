"""Property-based tests (Hypothesis) of the public API and of the controller's cycle.

- Valid poses round-trip (IK -> FK gives the pose back) and every quantity of the
  model is finite there.
- Invalid input (wrong shapes, NaN, inf, huge values, poses out of reach, chain /
  link / s out of range, strings, None) raises a ParasafeError (a ValueError) with a
  message; nothing else escapes and nothing returns NaN.
- ``Controller.step`` never raises: garbage measurements (NaN, inf, huge, wrong
  shapes, strings, repeated or odd sequence numbers and time stamps) always give
  a finite command within the torque limit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import parasafe
from helpers import coupling_joints_from_platform
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.io import Command, Measurement
from parasafe.control.planner import ReactionSettings
from parasafe.control.supervisor import SAFE_STATE
from parasafe.control.trajectory import plan_point_to_point
from parasafe.model.geometry import wrap

pytestmark = pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # absurd inputs, rejected

ROBOT = parasafe.load_robot()
LIMIT = ROBOT.params.torque_limit
SETTINGS = dict(deadline=None, max_examples=100, suppress_health_check=[HealthCheck.too_slow])

# ------------------------------------------------------------------ strategies
# a box well inside the workspace (|sin qp| >= 0.5 there, the workspace limits far away)
valid_pose = st.tuples(st.floats(-0.15, 0.15), st.floats(-0.15, 0.15), st.floats(-0.3, 0.3)).map(np.array)
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
nonfinite = st.sampled_from([np.nan, np.inf, -np.inf])
huge = st.floats(1e6, 1.7e308) | st.floats(-1.7e308, -1e6)
not_numeric = st.one_of(
    st.text(max_size=5),
    st.none(),
    st.just({"x": 1.0}),
    st.just(object()),
    st.lists(st.text(min_size=1, max_size=3), min_size=3, max_size=3),
    st.just(["0", "0", "0"]),
    st.just([1.0, None, 2.0]),
    st.just(b"abc"),
    st.just(1 + 2j),
)


def wrong_shape(n: int):
    """Arrays of any shape but (n,), with finite entries."""
    shapes = st.one_of(
        st.integers(0, 12).filter(lambda k: k != n).map(lambda k: (k,)),
        st.just(()),
        st.just((n, 1)),
        st.just((1, n)),
        st.just((2, n)),
    )
    return shapes.flatmap(
        lambda s: st.lists(finite, min_size=int(np.prod(s)), max_size=int(np.prod(s))).map(
            lambda v: np.array(v, float).reshape(s)
        )
    )


def with_bad_entry(base: np.ndarray, bad):
    """``base`` with one entry replaced by a value drawn from ``bad``."""
    return st.tuples(st.integers(0, base.size - 1), bad).map(lambda iv: _replace(base, *iv))


def _replace(base, i, v):
    a = np.array(base, float)
    a[i] = v
    return a


def bad_vector(n: int, base: np.ndarray, optional: bool = False):
    """Certainly invalid vectors of length n: wrong shape, a non-finite entry, not numbers
    (None too, unless the argument is ``optional``: None is its default)."""
    junk = not_numeric.filter(lambda v: v is not None) if optional else not_numeric
    return st.one_of(wrong_shape(n), with_bad_entry(base, nonfinite), junk)


# ---------------------------------------------------------------- assertions
def assert_raises_parasafe(fn, *args, **kwargs):
    """fn(...) must raise a ParasafeError (a ValueError) with a message, nothing else."""
    try:
        out = fn(*args, **kwargs)
    except parasafe.ParasafeError as exc:
        assert isinstance(exc, ValueError)
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        return exc
    except Exception as exc:  # noqa: BLE001 - the property: nothing else escapes
        pytest.fail(f"{fn.__name__} raised {type(exc).__name__}: {exc} (expected a ParasafeError)")
    pytest.fail(f"{fn.__name__} returned {out!r} for invalid input (expected a ParasafeError)")


def finite_or_parasafe(fn, *args, **kwargs):
    """fn(...) returns finite arrays (or a ModelState, whose fields the caller checks) or raises a
    ParasafeError with a message; never NaN, never another exception. Returns the result or None."""
    try:
        out = fn(*args, **kwargs)
    except parasafe.ParasafeError as exc:
        assert str(exc).strip()
        return None
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"{fn.__name__} raised {type(exc).__name__}: {exc}")
    if isinstance(out, parasafe.ModelState):
        return out
    for a in out if isinstance(out, tuple) else (out,):
        assert np.all(np.isfinite(np.asarray(a, float))), f"{fn.__name__} returned non-finite {a!r}"
    return out


# -------------------------------------------------------- valid: round trips
@settings(**SETTINGS)
@given(valid_pose)
def test_valid_poses_round_trip_and_the_model_is_finite(x):
    q = ROBOT.inverse_kinematics(x)
    assert q.shape == (9,) and np.all(np.isfinite(q))
    x_fk = ROBOT.forward_kinematics(q[0::3], q_guess=q)
    np.testing.assert_allclose(x_fk, x, atol=1e-9)
    J = ROBOT.jacobian_q_x(q, x)
    J_a = ROBOT.jacobian_x_qa(q, x)
    M = ROBOT.mass_matrix(q, x)
    assert J.shape == (9, 3) and J_a.shape == (3, 3)
    for a in (J, J_a, M, ROBOT.coriolis_matrix(q, x, [0.1, -0.2, 0.5]), ROBOT.gravity(q, x)):
        assert np.all(np.isfinite(a))
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0
    for chain in (1, 2, 3):
        for link in (1, 2):
            assert np.all(np.isfinite(ROBOT.contact_point(q, x, chain, link, 0.5)))
            assert ROBOT.contact_jacobian(q, x, chain, link, 0.5).shape == (2, 3)
    st_ = ROBOT.update(q[0::3], np.zeros(3), q_guess=q)
    np.testing.assert_allclose(st_.x, x, atol=1e-9)


@settings(**SETTINGS)
@given(valid_pose)
def test_forward_kinematics_without_a_guess_finds_every_pose_of_the_box(x):
    """Seeded from the home pose only, FK finds this very pose: Newton from x = 0 converges on the
    whole box (|x|, |y| <= 0.15 m, |phi| <= 0.3 rad; a 13^3 grid of it converges everywhere), and
    it never returns another assembly mode."""
    q = ROBOT.inverse_kinematics(x)
    np.testing.assert_allclose(ROBOT.forward_kinematics(q[0::3]), x, atol=1e-8)


# ---------------------------------------------------------- invalid: raise
HOME_Q = ROBOT.inverse_kinematics(np.zeros(3))
HOME_X = np.zeros(3)

out_of_reach = st.tuples(st.floats(2.0, 1e6) | st.floats(-1e6, -2.0), finite, st.floats(-1.0, 1.0)).flatmap(
    lambda v: st.permutations([v[0], v[1]]).map(lambda xy: np.array([xy[0], xy[1], v[2]]))
)


@settings(**SETTINGS)
@given(st.one_of(bad_vector(3, HOME_X), out_of_reach))
def test_inverse_kinematics_rejects_invalid_poses(x):
    assert_raises_parasafe(ROBOT.inverse_kinematics, x)


def coupling_distances(x: np.ndarray) -> np.ndarray:
    """(3,) m, distance of each coupling joint C_i = P + R(phi) b_i from its base joint A_i."""
    return np.linalg.norm(coupling_joints_from_platform(ROBOT, x) - ROBOT.params.base_joints, axis=1)


def assert_names(exc: Exception, name: str, value: np.ndarray) -> None:
    """The error message names the argument and its value (as ``name=[...]``)."""
    assert f"{name}={np.asarray(value, float).tolist()}" in str(exc), str(exc)


@settings(**SETTINGS)
@given(st.tuples(finite, finite, huge).map(np.array) | st.tuples(finite, finite, finite).map(np.array) | valid_pose)
def test_inverse_kinematics_of_any_finite_pose_solves_it_or_says_it_is_out_of_reach(x):
    """Reachability is geometry: chain i reaches its coupling joint iff |l1 - l2| <= |C_i - A_i| <=
    l1 + l2. Inside (by 1 um, where |sin qp| > 1e-3) the IK must return joint angles that put every
    coupling joint where the pose says and close the angle loop, in the file's working mode;
    outside, a WorkspaceError naming the pose. The 1 um bands at the borders are type-I
    singular: either a SingularityError or a solution."""
    p = ROBOT.params
    d = coupling_distances(x)
    lo, hi = np.abs(p.l1 - p.l2), p.l1 + p.l2
    if np.any((d < lo - 1e-9) | (d > hi + 1e-9)):
        exc = assert_raises_parasafe(ROBOT.inverse_kinematics, x)
        assert isinstance(exc, parasafe.WorkspaceError)
        assert_names(exc, "x", x)
        return
    if np.all((d > lo + 1e-6) & (d < hi - 1e-6)):
        q = ROBOT.inverse_kinematics(x)
        np.testing.assert_allclose(ROBOT.coupling_joints(q), coupling_joints_from_platform(ROBOT, x), atol=1e-9)
        turns = (p.base_frame_angle + q[0::3] + q[1::3] + q[2::3] - x[2]) / (2 * np.pi)
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
        assert np.all(np.sign(q[1::3]) == p.elbow)
        return
    finite_or_parasafe(ROBOT.inverse_kinematics, x)


@settings(**SETTINGS)
@given(bad_vector(3, HOME_Q[0::3]), st.one_of(st.none(), bad_vector(9, HOME_Q, optional=True)))
def test_forward_kinematics_rejects_invalid_joints(qa, q_guess):
    assert_raises_parasafe(ROBOT.forward_kinematics, qa, q_guess)


def platform_cannot_bridge_the_elbows(qa: np.ndarray) -> bool:
    """No pose closes the loops: some two elbows B_i, B_j are farther apart than the links and the
    platform can span (|B_i - B_j| > l2_i + l2_j + |b_i - b_j|, the triangle inequality)."""
    p = ROBOT.params
    th = p.base_frame_angle + qa
    B = p.base_joints + p.l1[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
    b = p.platform_joints_local
    return any(
        np.linalg.norm(B[i] - B[j]) > p.l2[i] + p.l2[j] + np.linalg.norm(b[i] - b[j]) + 1e-9
        for i in range(3)
        for j in range(i + 1, 3)
    )


any_joint_angles = st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3).map(np.array)
# ("pose", x) of the valid box, where the joints have a pose, or ("any", qa)
joint_angles = st.one_of(valid_pose.map(lambda x: ("pose", x)), any_joint_angles.map(lambda qa: ("any", qa)))


@settings(**SETTINGS)
@given(joint_angles)
def test_forward_kinematics_of_any_joint_angles_finds_their_pose_or_says_there_is_none(case):
    """Joint angles of a pose in the box give that pose back; joint angles that no pose closes
    (platform_cannot_bridge_the_elbows) raise a ParasafeError naming them; for the others FK
    either returns a pose the robot stands in with these joints or raises naming them."""
    kind, v = case
    if kind == "pose":
        qa = ROBOT.inverse_kinematics(v)[0::3]
        np.testing.assert_allclose(ROBOT.forward_kinematics(qa), v, atol=1e-8)
        return
    qa = v
    if platform_cannot_bridge_the_elbows(qa):
        assert_names(assert_raises_parasafe(ROBOT.forward_kinematics, qa), "qa", qa)
        return
    try:
        out = ROBOT.forward_kinematics(qa)
    except parasafe.ParasafeError as exc:
        assert_names(exc, "qa", qa)
        return
    d = ROBOT.inverse_kinematics(out)[0::3] - qa  # a pose it returns is one the robot stands in
    np.testing.assert_allclose(wrap(d), 0.0, atol=1e-7)


# every public (q, x) function, with its extra arguments
QX_FUNCTIONS = {
    "jacobian_q_x": lambda q, x: ROBOT.jacobian_q_x(q, x),
    "jacobian_x_qa": lambda q, x: ROBOT.jacobian_x_qa(q, x),
    "mass_matrix": lambda q, x: ROBOT.mass_matrix(q, x),
    "coriolis_matrix": lambda q, x: ROBOT.coriolis_matrix(q, x, np.zeros(3)),
    "gravity": lambda q, x: ROBOT.gravity(q, x),
    "contact_point": lambda q, x: ROBOT.contact_point(q, x, 1, 2, 0.5),
    "contact_jacobian": lambda q, x: ROBOT.contact_jacobian(q, x, 2, 1, 0.3),
}


@settings(**SETTINGS)
@given(st.sampled_from(sorted(QX_FUNCTIONS)), st.data())
def test_q_x_functions_reject_invalid_q_or_x(name, data):
    which = data.draw(st.sampled_from(["q", "x", "mismatch"]))
    q, x = HOME_Q, HOME_X
    if which == "q":
        q = data.draw(st.one_of(bad_vector(9, HOME_Q), with_bad_entry(HOME_Q, huge)))
    elif which == "x":
        x = data.draw(st.one_of(bad_vector(3, HOME_X), with_bad_entry(HOME_X, huge)))
    else:  # both valid on their own, but q is not the pose x
        x = data.draw(valid_pose.filter(lambda v: np.abs(v).max() > 1e-3))
    assert_raises_parasafe(QX_FUNCTIONS[name], q, x)


@settings(**SETTINGS)
@given(valid_pose, st.one_of(bad_vector(3, np.zeros(3)), with_bad_entry(np.zeros(3), huge)))
def test_coriolis_matrix_rejects_invalid_or_huge_velocities(x, xd):
    """Finite but huge velocities (beyond any robot) are rejected, or the result is finite."""
    q = ROBOT.inverse_kinematics(x)
    bad_shape_or_nan = not (np.shape(xd) == (3,) and np.asarray(xd).dtype.kind == "f" and np.all(np.isfinite(xd)))
    if bad_shape_or_nan:
        assert_raises_parasafe(ROBOT.coriolis_matrix, q, x, xd)
    else:
        finite_or_parasafe(ROBOT.coriolis_matrix, q, x, xd)


bad_chain = st.one_of(
    st.integers(-5, 0),
    st.integers(4, 10),
    st.floats(1.1, 2.9).filter(lambda v: v != 2.0),
    st.just(True),
    st.none(),
    st.text(max_size=2),
    st.just(np.nan),
    st.just([1]),
)
bad_link = st.one_of(
    st.integers(-5, 0),
    st.integers(3, 10),
    st.just(1.5),
    st.just(False),
    st.none(),
    st.text(max_size=2),
    st.just(np.inf),
)
bad_s = st.one_of(
    st.floats(1.0001, 1e6),
    st.floats(-1e6, -1e-4),
    nonfinite,
    st.none(),
    st.text(max_size=3),
    st.just("0.5"),
    st.just([0.5]),
)


@settings(**SETTINGS)
@given(valid_pose, st.sampled_from(["contact_point", "contact_jacobian"]), st.data())
def test_contact_functions_reject_chain_link_s_out_of_range(x, name, data):
    q = ROBOT.inverse_kinematics(x)
    chain, link, s = 1, 2, 0.5
    which = data.draw(st.sampled_from(["chain", "link", "s"]))
    if which == "chain":
        chain = data.draw(bad_chain)
    elif which == "link":
        link = data.draw(bad_link)
    else:
        s = data.draw(bad_s)
    assert_raises_parasafe(getattr(ROBOT, name), q, x, chain, link, s)


@settings(**SETTINGS)
@given(st.data())
def test_update_rejects_invalid_input(data):
    qa, qd_a, q_guess = HOME_Q[0::3], np.zeros(3), HOME_Q
    which = data.draw(st.sampled_from(["qa", "qd_a", "q_guess", "x_guess"]))
    kwargs = {"q_guess": q_guess}
    if which == "qa":
        qa = data.draw(bad_vector(3, qa))
    elif which == "qd_a":
        qd_a = data.draw(bad_vector(3, qd_a))
    elif which == "q_guess":
        kwargs = {"q_guess": data.draw(bad_vector(9, q_guess, optional=True))}
    else:
        kwargs = {"x_guess": data.draw(bad_vector(3, HOME_X, optional=True))}
    assert_raises_parasafe(ROBOT.update, qa, qd_a, **kwargs)


moderate_velocity = st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3).map(np.array)


@settings(**SETTINGS)
@given(joint_angles, moderate_velocity | with_bad_entry(np.zeros(3), huge))
def test_update_of_any_joint_state_is_the_models_or_says_why_not(case, qd_a):
    """As for the FK: joints of a pose in the box with velocities up to 1e3 rad/s must give that
    pose and finite model quantities; joints no pose closes raise naming qa; absurd velocities
    (>= 1e6 rad/s) give finite quantities or an InputError naming qd_a, never NaN."""
    kind, v = case
    qa = ROBOT.inverse_kinematics(v)[0::3] if kind == "pose" else v
    fields = ("x", "xd", "J_qx", "J_xqa", "M", "C", "g", "F_fr")
    if kind == "pose" and np.abs(qd_a).max() <= 1e3:
        st_ = ROBOT.update(qa, qd_a)
        np.testing.assert_allclose(st_.x, v, atol=1e-8)
        for name in fields:
            assert np.all(np.isfinite(getattr(st_, name))), name
        return
    if platform_cannot_bridge_the_elbows(qa):
        assert_names(assert_raises_parasafe(ROBOT.update, qa, qd_a), "qa", qa)
        return
    try:
        st_ = ROBOT.update(qa, qd_a)
    except parasafe.InputError as exc:
        assert np.abs(qd_a).max() >= 1e6 and "qd_a" in str(exc), str(exc)
        return
    except parasafe.ParasafeError as exc:
        assert_names(exc, "qa", qa)
        return
    for name in fields:
        assert np.all(np.isfinite(getattr(st_, name))), name


# --------------------------------------------------- the controller's cycle
def _controller() -> Controller:
    task = plan_point_to_point([0.0, 0.0, 0.0], [0.05, 0.05, 0.0], 0.2, t0=0.0)
    return Controller(ROBOT, task, ControllerSettings(reaction=ReactionSettings(strategy="retraction")))


garbage_array = st.one_of(
    wrong_shape(3), with_bad_entry(np.zeros(3), nonfinite), with_bad_entry(np.zeros(3), huge), not_numeric
)
garbage_time = st.one_of(
    nonfinite, huge, st.floats(-1.0, 0.0), st.none(), st.text(max_size=3), st.just(np.array([0.1, 0.2]))
)
garbage_seq = st.one_of(
    st.just("repeat"),
    st.integers(-10, 10),
    st.none(),
    st.text(max_size=2),
    st.just(np.array([1, 2])),
    st.just(2.5),
    st.just(np.nan),
)


@st.composite
def measurement_stream(draw):
    """A few good samples at the start pose, then a mix of good samples and garbage."""
    n = draw(st.integers(1, 12))
    specs = []
    for _ in range(n):
        kind = draw(st.sampled_from(["good", "good", "qa", "qp", "tau", "t", "seq", "jump"]))
        value = None
        if kind in ("qa", "qp", "tau"):
            value = draw(garbage_array)
        elif kind == "t":
            value = draw(garbage_time)
        elif kind == "seq":
            value = draw(garbage_seq)
        elif kind == "jump":
            value = draw(st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3).map(np.array))
        specs.append((kind, value))
    return specs


@settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(measurement_stream())
def test_controller_step_never_raises_and_commands_are_safe(specs):
    ctl = _controller()
    qa0, qp0 = HOME_Q[0::3].copy(), HOME_Q[1::3].copy()
    seq = 0
    stream = [("good", None)] * 3 + specs
    for k, (kind, value) in enumerate(stream):
        seq += 1
        m = Measurement(t=k * 1e-3, seq=seq, qa=qa0.copy(), qp=qp0.copy(), tau=np.zeros(3))
        if kind in ("qa", "qp", "tau"):
            setattr(m, kind, value)
        elif kind == "t":
            m.t = value
        elif kind == "seq":
            m.seq = seq - 1 if isinstance(value, str) and value == "repeat" else value
        elif kind == "jump":
            m.qa = value
        cmd = ctl.step(m)
        assert isinstance(cmd, Command)
        tau = np.asarray(cmd.tau)
        assert tau.shape == (3,) and tau.dtype.kind == "f", cmd
        assert np.all(np.isfinite(tau)), cmd
        assert np.all(np.abs(tau) <= LIMIT), cmd
        assert isinstance(cmd.mode, str)
        if ctl.supervisor.tripped:
            assert cmd.fault in SAFE_STATE


@settings(deadline=None, max_examples=40)
@given(st.lists(st.sampled_from(["good", "repeat"]), min_size=1, max_size=20))
def test_repeated_samples_are_bridged_then_trip_never_raise(pattern):
    """Lost frames (repeated sequence numbers) repeat the last command; more than
    max_stale_cycles in a row trip the supervisor; a command is always finite."""
    ctl = _controller()
    q = HOME_Q
    seq, run = 0, 0
    limit = ctl.supervisor.s.max_stale_cycles
    for k, p in enumerate(["good"] + pattern):
        if p == "good" and not ctl.supervisor.tripped:
            seq += 1
            run = 0
        else:
            run += 1
        cmd = ctl.step(Measurement(t=k * 1e-3, seq=seq, qa=q[0::3].copy(), qp=q[1::3].copy(), tau=np.zeros(3)))
        assert np.all(np.isfinite(cmd.tau)) and np.all(np.abs(cmd.tau) <= LIMIT)
        if run > limit:
            assert ctl.supervisor.reason == "stale_measurement"


def test_strings_are_rejected_even_if_numeric():
    """Strings are not numbers: ["0", "0", "0"] and s = "0.5" are rejected, not converted."""
    assert_raises_parasafe(ROBOT.inverse_kinematics, ["0", "0", "0"])
    assert_raises_parasafe(ROBOT.contact_point, HOME_Q, HOME_X, 1, 1, "0.5")
