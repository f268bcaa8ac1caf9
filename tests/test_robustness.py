"""Robustness sweep: no false detection and no missed contact at the default noise level; the
sweep's files and columns; the fault settings reach the twin."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from parasafe.cli import app
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario
from parasafe.model.params import read_params
from parasafe.sim.settings import ParameterPerturbation
from parasafe.studies import robustness as rob

pytestmark = pytest.mark.slow


def test_nominal_fault_no_false_detection_and_no_missed_contact(tmp_path):
    """Every shipped contact scenario of the sweep is detected after its contact starts, reacted
    to and released; no free motion is detected; the supervisor never trips (the nominal fault:
    default sensor noise and model error). One test, so the runs happen once under xdist."""
    res = rob.robustness(tmp_path, faults=["nominal"], workers=1, show=False)
    runs = res.runs
    free = [r for r in runs if r.kind == "free"]
    contact = [r for r in runs if r.kind != "free"]
    assert sorted(r.scenario for r in free) == sorted(rob.FREE_SCENARIOS)
    assert sorted(r.scenario for r in contact) == sorted(rob.CONTACT_SCENARIOS)
    for r in free:
        assert not r.detected, f"false detection in {r.scenario}: {r}"
        assert r.free_F_hat_ratio < rob.MARGIN_RATIO, r  # within the thresholds' fitted margin
    for r in contact:
        assert r.contact, f"{r.scenario}: the robot never touched the obstacle"
        assert r.detected and not r.false_detection and not r.missed, r
        assert r.released, f"{r.scenario} not released: {r}"
    assert all(r.supervisor_fault is None for r in runs), [r.supervisor_fault for r in runs]
    s = res.summary[0]
    assert s.fault == "nominal" and s.false_detections_free == 0 and s.missed_contacts == 0
    assert s.unreleased == 0 and s.supervisor_trips == 0
    assert res.findings["nominal"]["breaks"] == []


def test_a_three_cycle_measurement_delay_trips_nothing(tmp_path):
    """A required level: measurements 3 ms late. The moves away after a stop (the brake back's
    return, the retrace) leave the impedance terms the room the late measurements ask for
    (ReactionSettings.return_share); at their full share three 0.4 m/s runs tripped on the torque
    limit after the release."""
    res = rob.robustness(tmp_path, faults=["delay_3"], workers=1, show=False)
    assert all(r.supervisor_fault is None for r in res.runs), [(r.scenario, r.supervisor_fault) for r in res.runs]
    # the feedforward's share of the limit is torque_margin (0.6); what the late impedance terms add
    # on top stays below the rest of the limit, with room
    assert max(r.max_torque_ratio for r in res.runs) < 0.9, [(r.scenario, r.max_torque_ratio) for r in res.runs]
    for r in res.runs:
        if r.kind == "free":
            assert not r.detected, r
        else:
            assert r.detected and r.released and not r.missed, r
    assert res.summary[0].supervisor_trips == 0
    # the same sweep with the moves away at the reaction's whole share (`--set` of the CLI) trips
    full = rob.robustness(
        tmp_path / "full",
        faults=["delay_3"],
        workers=1,
        show=False,
        settings=(("controller.reaction.return_share", 1.0),),
    )
    assert full.summary[0].supervisor_trips > 0 and "torque_limit" in full.summary[0].trip_codes
    assert "--set controller.reaction.return_share=1.0" in (tmp_path / "full" / "report.md").read_text()


def test_quick_sweep_writes_table_plot_and_report(tmp_path):
    """`parasafe robustness --quick` restricted to two faults: the files and their columns.
    drop_10% is one of them: lost frames must not disturb the estimate (regression: the
    controller differentiated over 1 ms across a lost frame, F^ reached 1.7 eps_r)."""
    out = tmp_path / "rob"
    res = CliRunner().invoke(
        app, ["robustness", "--out", str(out), "--quick", "--workers", "1", "--fault", "nominal", "--fault", "drop_10%"]
    )
    assert res.exit_code == 0, res.output
    assert "nominal" in res.output and "drop_10%" in res.output
    for name in ("robustness.csv", "robustness_runs.csv", "robustness.json", "robustness.png", "report.md"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    with (out / "robustness.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["fault"] for r in rows] == ["nominal", "drop_10%"]
    for col in (
        "false_detections_free",
        "missed_contacts",
        "max_contact_force_N",
        "max_reaction_to_release_ms",
        "unreleased",
        "supervisor_trips",
        "trip_codes",
        "max_free_F_hat_ratio",
        "max_torque_ratio",
    ):
        assert col in rows[0], col
    with (out / "robustness_runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    n_scen = len(rob.QUICK_CONTACT) + len(rob.QUICK_FREE)
    assert len(runs) == 2 * n_scen and set(runs[0]) == set(rob.RUN_KEYS)
    data = json.loads((out / "robustness.json").read_text())
    assert {"summary", "runs", "findings", "fault_settings"} <= set(data)
    assert data["fault_settings"]["drop_10%"] == {"bus.drop_rate": 0.1}  # [twin] keys
    report = (out / "report.md").read_text()
    assert "Where it breaks" in report and "| nominal |" in report and "| drop_10% |" in report
    drop = next(s for s in data["summary"] if s["fault"] == "drop_10%")
    assert drop["false_detections_free"] == 0 and drop["max_free_F_hat_ratio"] < rob.MARGIN_RATIO


def test_unknown_fault_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="unknown fault 'noise_x7'"):
        rob.robustness(tmp_path, faults=["nominal", "noise_x7"], show=False)
    res = CliRunner().invoke(app, ["robustness", "--out", str(tmp_path), "--fault", "nope"])
    assert res.exit_code == 2
    # --set: a malformed item and an unknown key are one line each, before any run
    for item, says in (("x", "must be KEY=VALUE"), ("controller.reaction.return_shar=1", "return_shar")):
        res = CliRunner().invoke(app, ["robustness", "--out", str(tmp_path), "--fault", "nominal", "--set", item])
        assert res.exit_code == 2 and says in res.output and "Traceback" not in res.output, res.output


def test_findings_say_where_it_breaks():
    """The report's sentences come from the numbers."""
    base = dict(
        final_force_N=0.0,
        trip_s=None,
        tripped_before_contact=False,
        kind="free",
        detected=False,
        false_detection=False,
        contact=False,
        missed=False,
        detection_delay_ms=None,
        reaction="none",
        max_contact_force_N=0.0,
        reaction_to_release_ms=None,
        released=None,
        zero_g_triggered=False,
        supervisor_fault=None,
        free_F_hat_ratio=0.1,
        max_torque_ratio=0.2,
        strategy="auto",
    )
    rows = [
        rob.RobustnessRun(**dict(base, fault="nominal", scenario="free_motion_0.42")),
        rob.RobustnessRun(
            **dict(base, fault="noise_x10", scenario="free_motion_0.42", detected=True, free_F_hat_ratio=1.2)
        ),
        rob.RobustnessRun(
            **dict(base, fault="noise_x10", scenario="free_motion_0.05", detected=True, free_F_hat_ratio=1.1)
        ),
    ]
    found = rob.findings(rob.summarize(rows), rows)
    assert found["nominal"]["breaks"] == []
    assert found["noise_x10"]["breaks"] == ["2 false detection(s) in free motion (free_motion_0.42, free_motion_0.05)"]


def test_systematic_scales_reach_the_twin_only():
    """mass/inertia/friction_scale multiply the twin's true parameters; the controller keeps the file."""
    p = read_params()
    true, nominal = ParameterPerturbation.none().apply(p)
    assert nominal is p
    t2, _ = ParameterPerturbation(
        mass=0.0, inertia=0.0, friction=0.0, mass_scale=1.2, inertia_scale=0.8, friction_scale=1.5
    ).apply(p)
    np.testing.assert_allclose(t2.m1, 1.2 * p.m1)
    np.testing.assert_allclose(t2.m_platform, 1.2 * p.m_platform)
    np.testing.assert_allclose(t2.i2, 0.8 * p.i2)
    np.testing.assert_allclose(t2.i_platform, 0.8 * p.i_platform)
    np.testing.assert_allclose(t2.active_coulomb, 1.5 * p.active_coulomb)
    np.testing.assert_allclose(t2.passive_viscous, 1.5 * p.passive_viscous)
    # on top of the random perturbation, which the scales do not change
    r1, _ = ParameterPerturbation(seed=3).apply(p)
    r2, _ = ParameterPerturbation(seed=3, mass_scale=1.2).apply(p)
    np.testing.assert_allclose(r2.m2, 1.2 * r1.m2)
    np.testing.assert_allclose(r2.i1, r1.i1)
    for bad in (0.0, -1.2, float("nan"), float("inf"), "1.2", True):
        with pytest.raises(ValueError, match="mass_scale"):
            ParameterPerturbation(mass_scale=bad)
    # scenario keys -> build
    sc = load_scenario("free_motion_0.42").replace(
        {
            "twin.perturbation.mass": 0.0,
            "twin.perturbation.inertia": 0.0,
            "twin.perturbation.friction": 0.0,
            "twin.perturbation.mass_scale": 1.2,
            "twin.perturbation.inertia_scale": 1.2,
            "twin.perturbation.friction_scale": 0.5,
            "controller.reaction.strategy": "retraction",
        }
    )
    setup = build(sc)
    twin, ctl = setup.twin, setup.controller
    np.testing.assert_allclose(twin.params.m2, 1.2 * p.m2)
    np.testing.assert_allclose(twin.params.i1, 1.2 * p.i1)
    np.testing.assert_allclose(twin.params.active_viscous, 0.5 * p.active_viscous)
    np.testing.assert_allclose(ctl.robot.params.m2, p.m2)
    np.testing.assert_allclose(ctl.robot.params.active_viscous, p.active_viscous)
    assert sc.twin.perturbation.mass_scale == 1.2
    assert load_scenario("free_motion_0.42").twin.perturbation.friction_scale == 1.0  # documented default
