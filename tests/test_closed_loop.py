"""The classifiers in the closed loop on unseen scenarios (learn.closed_loop)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

import parasafe
from parasafe.cli import app
from parasafe.learn.closed_loop import REGIONS, SIZES, UNSEEN, ClosedLoopRow, run_case, summarise, unseen_specs
from parasafe.learn.dataset import CONFIGURATIONS, run_specs, start_pose
from parasafe.learn.dataset import SIZES as DATASET_SIZES


def test_unseen_poses_and_draws_are_in_no_data_set(robot):
    """Other start poses (every active joint differs by more than 4 deg from every data-set
    configuration), other seeds, and a body region the data sets do not contain."""
    q_train = [robot.inverse_kinematics(start_pose(c))[0::3] for c in range(len(CONFIGURATIONS))]
    for c in UNSEEN:
        qa = robot.inverse_kinematics(start_pose(c))[0::3]
        assert min(np.max(np.abs(qa - q)) for q in q_train) > np.deg2rad(4.0)
    specs = unseen_specs(SIZES["full"])
    assert {s.config for s in specs} == set(UNSEEN)
    assert {s.region for s in specs} == set(REGIONS) and "upper_arm_elbow" not in DATASET_SIZES["full"].regions
    train_seeds = {s.seed for s in run_specs(DATASET_SIZES["full"], seed=0)}
    assert not train_seeds & {s.seed for s in specs}


TRUTH = {"run": 0, "pose": "", "body": "", "region": "", "mount": "", "speed_m_s": 0.0}  # not counted


def _row(kind, answer, decided=None, chain=None, answered_chain=None, path="transient"):
    return ClosedLoopRow(
        **TRUTH,
        status="ok",
        detected=True,
        kind=kind,
        chain=chain,
        classified_as=answer,
        classified_chain=answered_chain,
        decided_as=decided or answer,
        decided_chain=answered_chain,
        detection_path=path,
        released=True,
        zero_g_triggered=False,
        fault=None,
    )


def test_summary_counts_the_confusion_and_the_collision_to_clamping_error_on_its_own():
    rows = [
        _row("collision", "collision"),
        _row("collision", "collision"),
        _row("collision", "clamping", answered_chain=2),
        _row("clamping", "clamping", chain=1, answered_chain=1),
        _row("clamping", "clamping", chain=3, answered_chain=2),
        _row("clamping", "collision", decided="clamping", chain=2, path="quasi_static"),
        ClosedLoopRow(**TRUTH, kind="collision", chain=None, status="discarded: no motion"),
    ]
    rows[5] = replace(rows[5], decided_chain=2)
    s = summarise(rows)
    assert s["runs"] == 7 and s["discarded"] == 1
    c = s["classified"]
    assert c["confusion"]["collision"] == {"collision": 2, "clamping": 1, "none": 0}
    assert c["confusion"]["clamping"] == {"collision": 1, "clamping": 2, "none": 0}
    assert c["collision_to_clamping"] == pytest.approx(1 / 3, abs=1e-4)
    assert c["chain_accuracy"] == 0.5 and c["chain_runs"] == 2
    d = s["decided"]  # the squeeze path's own chain decided the third clamping
    assert d["confusion"]["clamping"]["clamping"] == 3 and d["chain_accuracy"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["per_path"]["quasi_static"]["confusion"]["clamping"]["clamping"] == 1
    # balanced: recall averaged over the classes with runs (the squeeze path found no collision here)
    assert c["balanced_accuracy"] == pytest.approx((2 / 3 + 2 / 3) / 2, abs=1e-4)
    assert s["per_path"]["quasi_static"]["balanced_accuracy"] == 1.0
    assert s["per_path"]["transient"]["balanced_accuracy"] == pytest.approx((2 / 3 + 1) / 2, abs=1e-4)


@pytest.mark.slow
def test_a_closed_loop_run_acts_on_what_it_decided():
    """An unseen clamping and an unseen collision with the shipped networks: the decision is the
    reaction that ran after the brake back (a clamping is answered with the elbow opening of the
    decided chain, a collision with the retraction; where the brake back freed the contact, the
    retrace of the task's path), and the contact ends released."""
    specs = unseen_specs(SIZES["small"])
    picked = [next(s for s in specs if s.body == "chain2_elbow"), next(s for s in specs if s.body == "platform")]
    for spec in picked:
        r = run_case(spec)
        assert r.status == "ok" and r.detected, r
        assert (r.kind, r.chain) == (spec.kind, spec.chain if spec.kind == "clamping" else None)
        decided = "elbow_opening" if r.decided_as == "clamping" else "retraction"
        assert r.reaction in (f"brake_back->{decided}", "brake_back->retrace"), r
        assert (r.decided_chain is None) == (r.decided_as == "collision")
        assert r.released and r.fault is None, r


def test_closed_loop_command_rejects_what_is_not_a_model(tmp_path):
    r = CliRunner().invoke(app, ["closed-loop", str(tmp_path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "not a model directory" in r.output
    with pytest.raises(parasafe.InputError, match="size"):
        from parasafe.learn.closed_loop import closed_loop_study

        closed_loop_study(size="huge")
