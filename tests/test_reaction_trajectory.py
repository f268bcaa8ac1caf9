"""The cycle plans reaction trajectories in the core with Ruckig's C++ library
(``_core.reaction_trajectory``); the package planned them with Ruckig's Python module before. The
Python planning is kept here as the independent reference: both must give the same phases (the same
library solving the same problem) on random start states, inside and beyond the limits, on the
line to the target and off it."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig

from parasafe import _core
from parasafe.control.settings import REACTION_LIMITS_DEFAULT, MotionLimits
from parasafe.control.trajectory import BRAKE_PHASES, PROFILE_PHASES, core_limits, plan_reaction

# relative: the line's direction and its projections are sums of three products, whose order of
# evaluation may differ between NumPy and Eigen by an ulp (1.1e-16), which the profile carries
REL = 1e-12


def reference(p0, v0, a0, target, limits: MotionLimits):
    """(n_dof, duration, profiles) as the package planned them with Ruckig's Python module."""
    delta = target - p0
    length = float(np.linalg.norm(delta))

    def along(v):
        n = float(np.linalg.norm(v))
        return n == 0.0 or abs(float(v @ delta)) / (n * length) >= 1.0 - 1e-12

    if length > 0.0 and along(v0) and along(a0):
        u = delta / length
        with np.errstate(divide="ignore"):
            scale = np.where(np.abs(u) > 0, 1.0 / np.abs(u), np.inf)
        lim = [float(np.min(np.asarray(x) * scale)) for x in (limits.velocity, limits.acceleration, limits.jerk)]
        inp = ruckig.InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [float(v0 @ u)], [float(a0 @ u)]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [length], [0.0], [0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = ([x] for x in lim)
        n = 1
    else:
        inp = ruckig.InputParameter(3)
        inp.current_position, inp.current_velocity, inp.current_acceleration = p0.tolist(), v0.tolist(), a0.tolist()
        inp.target_position = target.tolist()
        inp.target_velocity = inp.target_acceleration = [0.0, 0.0, 0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
            list(limits.velocity),
            list(limits.acceleration),
            list(limits.jerk),
        )
        inp.synchronization = ruckig.Synchronization.Time
        n = 3
    traj = ruckig.Trajectory(n)
    assert ruckig.Ruckig(n).calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return n, traj.duration, list(traj.profiles[0])


def assert_same(seg, n, duration, profiles):
    assert seg.n_dof == n
    assert seg.duration == pytest.approx(duration, rel=REL, abs=1e-15)
    for d, pr in enumerate(profiles):
        scale = max(1.0, *(abs(x) for x in pr.p), *(abs(x) for x in pr.v), *(abs(x) for x in pr.a))
        tol = dict(rel=REL, abs=REL * scale)
        assert seg.t[d] == pytest.approx(np.array(pr.t), **tol)
        expect = np.column_stack([pr.p[:PROFILE_PHASES], pr.v[:PROFILE_PHASES], pr.a[:PROFILE_PHASES], pr.j])
        assert seg.pvaj[d][:, :3] == pytest.approx(expect[:, :3], **tol)
        # a jerk is exactly +-j_max or 0 in both
        assert seg.pvaj[d][:, 3] == pytest.approx(expect[:, 3], rel=REL)
        assert seg.brake_duration[d] == pytest.approx(pr.brake.duration, **tol)
        if pr.brake.duration > 0.0:
            assert seg.brake_t[d] == pytest.approx(np.array(pr.brake.t), **tol)
            brake = np.column_stack([pr.brake.p, pr.brake.v, pr.brake.a, pr.brake.j])
            used = np.array(pr.brake.t) > 0.0  # a phase of zero duration is never sampled
            assert seg.brake_pvaj[d][used] == pytest.approx(brake[used], **tol)
            assert seg.brake_pvaj.shape[1] == BRAKE_PHASES
        assert seg.final[d] == pytest.approx(np.array([pr.pf, pr.vf, pr.af]), **tol)


@pytest.mark.parametrize("seed", range(4))
def test_the_core_plans_what_ruckig_python_plans(seed):
    rng = np.random.default_rng(seed)
    lim = REACTION_LIMITS_DEFAULT
    vmax, amax = np.asarray(lim.velocity), np.asarray(lim.acceleration)
    kinds = {1: 0, 3: 0}
    for k in range(200):
        p0 = rng.uniform([-0.1, -0.1, -0.5], [0.1, 0.1, 0.5])
        target = p0 + rng.uniform([-0.05, -0.05, -0.3], [0.05, 0.05, 0.3])
        if k % 4 == 0:  # at rest: the line
            v0 = a0 = np.zeros(3)
        elif k % 4 == 1:  # moving along the line, up to twice the limit (the brake pre-phase)
            u = (target - p0) / np.linalg.norm(target - p0)
            v0, a0 = rng.uniform(-2, 2) * np.min(vmax / np.abs(u)) * u, rng.uniform(-1, 1) * u
        else:  # anywhere, beyond the limits too
            v0 = rng.uniform(-1.5, 1.5, 3) * vmax
            a0 = rng.uniform(-1.5, 1.5, 3) * amax
        seg = plan_reaction(p0, v0, a0, target, lim, t0=float(k)).segments
        n, duration, profiles = reference(p0, v0, a0, target, lim)
        assert_same(seg, n, duration, profiles)
        kinds[n] += 1
    assert kinds[1] >= 100 and kinds[3] >= 50  # both ways were exercised


def test_the_core_refuses_what_ruckig_cannot_plan_without_raising():
    """In the cycle a bad input is a result, not an exception: None, and no NaN trajectory."""
    v, a = np.ones(3), np.ones(3)
    p0, v0, target = np.zeros(3), np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.05, 0.1])
    assert _core.reaction_trajectory(p0, v0, np.zeros(3), target, _core.MotionLimits(v, a, np.zeros(3)), 0.0) is None
    nan_target = np.array([np.nan, 0.0, 0.0])
    lim = core_limits(REACTION_LIMITS_DEFAULT)
    assert _core.reaction_trajectory(p0, v0, np.zeros(3), nan_target, lim, 0.0) is None
