"""Endurance: a short soak (random motions, random contacts, one continuously running twin) and
the obstacle relocation it relies on."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import parasafe
from parasafe.cli import app
from parasafe.control.settings import ReactionSettings
from parasafe.model.params import read_params
from parasafe.sim.obstacles import PAPER_FIXTURE, Obstacle
from parasafe.sim.twin import Twin
from parasafe.studies import soak as soak_module
from parasafe.studies.soak import SoakSettings, soak, soak_scenario

pytestmark = pytest.mark.slow

# RSS bound after the warm-up episode (JIT compilation, MuJoCo and NumPy caches happen in it).
# An episode's logs are ~1 MB (1-3 s x 1000 cycles x ~45 floats) and are freed after it; the
# allocator may keep a few such blocks. 20 MB over ~25k cycles would be a leak of ~800 bytes per
# cycle, which a 10-minute soak (600k cycles) would turn into ~0.5 GB; flat memory stays far below.
RSS_GROWTH_MAX_MB = 20.0


def _coulomb_band(settings: SoakSettings) -> np.ndarray:
    """N, N, Nm: the largest |J_qx^T tau_c| over the soak's goal box, tau_c every joint's Coulomb
    friction at the full band (active and passive): what friction alone can hold at rest."""
    robot = parasafe.load_robot()
    p = robot.params
    c = np.ravel(np.column_stack([p.active_coulomb, p.passive_coulomb, np.zeros(3)]))  # q order per chain
    xy, phi = settings.xy_limit, np.deg2rad(settings.phi_limit_deg)
    band = np.zeros(3)
    for x in np.array(np.meshgrid(*[np.linspace(-xy, xy, 5)] * 2, np.linspace(-phi, phi, 5))).reshape(3, -1).T:
        q = robot.inverse_kinematics(x)
        band = np.maximum(band, np.abs(robot.jacobian_q_x(q, x)).T @ c)
    return band


def test_move_obstacle_relocates_it_at_rest_and_parks_it():
    # the soak's obstacles: the paper-calibrated fixture (10 N/mm against ground)
    twin = Twin(read_params(), [Obstacle("collision", p, **PAPER_FIXTURE) for p in ((2.0, 0.0), (-2.0, 0.0))])
    body = twin.model.body("obstacle1").id
    twin.move_obstacle(1, (0.0, 0.17))
    np.testing.assert_allclose(twin.data.xpos[body][:2], [0.0, 0.17])
    assert twin.obstacles[1].position == (0.0, 0.17)
    np.testing.assert_allclose(twin.obstacle_displacement(1), 0.0)
    assert twin.data.ncon == 0  # the platform's rim is at 0.15 m
    twin.move_obstacle(1, (0.0, 0.16))  # 1 cm into the platform's rim
    for _ in range(30):
        twin.step(np.zeros(3))
    assert twin.contact().force[1] > 10.0 and twin.contact().force[0] == 0.0
    assert np.linalg.norm(twin.obstacle_displacement(1)) > 1e-3
    twin.move_obstacle(1, (2.0, 2.0))  # parked: out of reach, spring relaxed
    assert twin.data.ncon == 0
    np.testing.assert_allclose(twin.obstacle_displacement(1), 0.0)
    np.testing.assert_allclose(twin.data.qvel[twin.model.jnt_dofadr[twin.model.joint("obstacle1_pad0_x").id]], 0.0)
    for bad_j in (2, -1, 0.5, True):
        with pytest.raises(ValueError, match="obstacle index"):
            twin.move_obstacle(bad_j, (0.0, 0.0))
    with pytest.raises(ValueError, match="obstacle position"):
        twin.move_obstacle(0, (np.nan, 0.0))


def test_short_soak_no_trip_no_drift_every_contact_detected_and_released(tmp_path):
    """25 simulated seconds of random tasks with random contacts on one twin."""
    s, episodes = soak(minutes=25 / 60, seed=3, out=tmp_path, show=False)
    assert s.cycles >= 25_000 and s.episodes >= 8
    assert s.supervisor_trips == 0, s.trips  # every motion is inside the limits
    assert s.max_rest_F_hat_ratio < 1.0, s.max_rest_F_hat  # held at rest: never detected
    # and what it shows at rest is within the drives' Coulomb band seen on the platform (no model
    # predicts where in the band a joint at rest sits: README, "Two bounds on the estimate")
    assert np.all(np.asarray(s.max_rest_F_hat) <= _coulomb_band(SoakSettings())), s.max_rest_F_hat
    # no drift: the estimate at rest does not grow over the run
    allowed = soak_module.DRIFT_GROWTH * s.rest_F_hat_ratio_first_half + soak_module.DRIFT_ALLOWANCE
    assert s.rest_F_hat_ratio_second_half <= allowed
    assert s.max_free_threshold_ratio < 1.0  # in motion below the detector's own threshold
    assert s.contacts_detectable >= 3 and s.contact_free_episodes >= 2, s
    assert s.placed_not_touched == 0
    assert s.contacts_detected == s.contacts_detectable, [e for e in episodes if e["detectable"]]
    assert s.contacts_released == s.contacts_detectable, [e for e in episodes if e["detectable"]]
    assert s.false_detections == 0
    # a step's CPU time never exceeds its wall time: the cycle's own overruns are a part of the wall-clock ones
    assert 0 <= s.cpu_overruns <= s.overruns and 0 < s.largest_cycle_cpu_us <= s.largest_cycle_us
    # only a contact an ideal observer would not see clearly above eps_r may go undetected
    assert all(e["detected"] or not e["detectable"] for e in episodes if e["touched"])
    assert s.rss_growth_after_warmup_MB < RSS_GROWTH_MAX_MB, s
    assert s.ok
    saved = json.loads((tmp_path / "soak.json").read_text())
    assert saved["summary"] == json.loads(json.dumps(s.as_dict())) and len(saved["episodes"]) == s.episodes


def test_soak_settings_are_validated():
    for bad in (
        dict(minutes=0.0),
        dict(minutes=float("nan")),
        dict(minutes=1e-6),  # less than one 1 ms control cycle
        dict(seed=-1),
        dict(speed_range=(0.0, 0.4)),
        dict(contact_probability=1.5),
        dict(n_obstacles=0),
        dict(xy_limit=0.02, min_path=0.03),  # no goal that far inside the goals' square
    ):
        with pytest.raises(parasafe.ParasafeError):
            SoakSettings(**bad)


def test_soak_scenario_takes_scenario_keys():
    """`parasafe soak --set KEY=VALUE`: the key reaches the controllers of every episode; an unknown
    key is one error naming it."""
    sc = soak_scenario(SoakSettings(settings=(("controller.reaction.return_share", 1.0),)))
    assert sc.controller.reaction.return_share == 1.0
    assert soak_scenario(SoakSettings()).controller.reaction.return_share == ReactionSettings().return_share
    with pytest.raises(parasafe.ParasafeError, match="return_shar"):
        soak_scenario(SoakSettings(settings=(("controller.reaction.return_shar", 1.0),)))


def test_soak_set_is_refused_with_the_bridge():
    res = CliRunner().invoke(app, ["soak", "--bridge", "--set", "controller.reaction.return_share=1"])
    assert res.exit_code == 2 and "--set: not with --bridge" in res.output, res.output
