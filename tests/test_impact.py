"""Impact bounds (contact.impact) and the ISO/TS 15066 transient model (contact.iso_ts_15066)
against their physics: numerical integration of the 1-D spring-mass impact, energy balance,
the reflected mass from M_x."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import parasafe
from parasafe.contact.impact import (
    braked_peak_force,
    braking_force_limit,
    passive_peak_force,
    quarter_period,
    reflected_mass,
)
from parasafe.contact.iso_ts_15066 import REGIONS, body_region, permitted_transient_speed, reduced_mass


def _integrated_peak(v, k, m, t_brake, F_brake):
    """Peak spring force of m x'' = -k x - F_b [t >= t_b] for x >= 0 (contact), by integration."""

    def rhs(t, s):
        return [s[1], (-k * s[0] - (F_brake if t >= t_brake else 0.0)) / m]

    sol = solve_ivp(
        rhs, (0, 4 * quarter_period(k, m)), [0.0, v], max_step=quarter_period(k, m) / 4000, rtol=1e-10, atol=1e-12
    )
    return k * sol.y[0].max()


@pytest.mark.parametrize("v, k, m", [(0.25, 1e4, 3.9), (0.4, 1e4, 3.9), (1.5, 4e4, 1.32)])
def test_passive_peak_and_quarter_period_are_the_spring_mass_ones(v, k, m):
    assert passive_peak_force(v, k, m) == pytest.approx(_integrated_peak(v, k, m, 1e9, 0.0), rel=1e-6)
    # the quarter period: x(t) = v/w sin(w t) peaks at w t = pi/2
    assert quarter_period(k, m) == pytest.approx(0.5 * math.pi / math.sqrt(k / m))


@pytest.mark.parametrize("t_brake, F_brake", [(0.0, 50.0), (0.005, 150.0), (0.012, 150.0), (0.02, 80.0), (0.05, 150.0)])
def test_braked_peak_matches_the_integrated_impact(t_brake, F_brake):
    v, k, m = 0.4, 1e4, 3.9
    assert braked_peak_force(v, k, m, t_brake, F_brake) == pytest.approx(
        _integrated_peak(v, k, m, t_brake, F_brake), rel=1e-4
    )


def test_braking_never_raises_the_peak_and_late_braking_changes_nothing():
    v, k, m = 0.4, 1e4, 3.9
    passive = passive_peak_force(v, k, m)
    peaks = [braked_peak_force(v, k, m, t, 150.0) for t in np.linspace(0.0, 0.05, 51)]
    assert max(peaks) <= passive * (1 + 1e-12)
    assert np.all(np.diff(peaks) >= -1e-9)  # a later brake is never better
    assert braked_peak_force(v, k, m, quarter_period(k, m), 150.0) == pytest.approx(passive)


def test_reflected_mass_of_the_platform_is_1_over_n_minv_n(robot):
    x = np.array([0.01, -0.02, 0.1])
    q = robot.inverse_kinematics(x)
    M = robot.mass_matrix(q, x)
    J_c = robot.platform_point_jacobian(x, np.zeros(2))  # the platform origin: [I, 0]
    for ang in np.linspace(0, np.pi, 7):
        n = np.array([np.cos(ang), np.sin(ang)])
        Minv_t = np.linalg.inv(M)[:2, :2]
        assert reflected_mass(M, J_c, n) == pytest.approx(1.0 / (n @ Minv_t @ n), rel=1e-12)
    # at home the bench reflects ~3.9 kg in translation (docs/design.md)
    M0 = robot.mass_matrix(robot.home_q, robot.home_x)
    assert reflected_mass(
        M0, robot.platform_point_jacobian(robot.home_x, np.zeros(2)), np.array([1.0, 0.0])
    ) == pytest.approx(3.9, rel=0.02)


def test_braking_force_limit_saturates_exactly_one_motor(robot):
    x = np.zeros(3)
    q = robot.inverse_kinematics(x)
    J_xqa = robot.jacobian_x_qa(q, x)
    J_c = robot.platform_point_jacobian(x, np.zeros(2))
    n = np.array([0.0, -1.0])
    lim = robot.params.torque_limit
    f = braking_force_limit(J_xqa, J_c, n, lim)
    tau = J_xqa.T @ (J_c.T @ n) * f
    assert np.max(np.abs(tau)) == pytest.approx(lim, rel=1e-12)
    tau_now = np.array([10.0, -5.0, 3.0])
    f2 = braking_force_limit(J_xqa, J_c, n, lim, tau_now)
    assert np.max(np.abs(tau_now + J_xqa.T @ (J_c.T @ n) * f2)) == pytest.approx(lim, rel=1e-12)


def test_iso_regions_are_the_standards_table():
    hand = body_region("hand_fingers")
    assert (hand.quasi_static_N, hand.transient_N, hand.spring_N_per_m, hand.effective_mass_kg) == (
        140.0,
        280.0,
        75e3,
        0.6,
    )
    assert "lower_arm_wrist" in REGIONS and len(REGIONS) == 12
    assert body_region("face").limit("collision") == ("quasi_static", 65.0)  # no transient contact on the face
    assert hand.limit("collision") == ("transient", 280.0) and hand.limit("clamping") == ("quasi_static", 140.0)
    with pytest.raises(parasafe.ParasafeError, match="knee|unknown"):
        body_region("knee")


@pytest.mark.parametrize("region", ["hand_fingers", "lower_arm_wrist", "chest"])
def test_permitted_speed_stores_exactly_the_limit_energy(region):
    """A.3.2: at v_max the relative kinetic energy mu v^2 / 2 equals the spring energy F^2 / 2k."""
    r = body_region(region)
    for m_robot in (0.5, 3.9, 40.0):
        v = permitted_transient_speed(r, m_robot)
        mu = reduced_mass(r.effective_mass_kg, m_robot)
        assert 0.5 * mu * v**2 == pytest.approx(r.transient_N**2 / (2 * r.spring_N_per_m), rel=1e-12)
        # and the two-body peak force at that speed is the limit
        assert passive_peak_force(v, r.spring_N_per_m, mu) == pytest.approx(r.transient_N, rel=1e-12)
    assert permitted_transient_speed(body_region("face"), 3.9) is None
    assert reduced_mass(2.0, math.inf) == 2.0
