"""The clamping study's failure classes (``parasafe study clamping``), each on a synthetic row that
shows it and on the row that shows none; and a tiny study end to end."""

from __future__ import annotations

import csv
from dataclasses import replace

import pytest

from parasafe.control.settings import Strategy
from parasafe.experiments.metrics import reaction_history
from parasafe.studies import failures as study

CLEAN = replace(  # a clamping of chain 2 answered right, released, nothing left on the hand
    study.FailureRow(**dict.fromkeys(study.ROW_KEYS)),  # None where no failure class looks
    family="random",
    kind="clamping",
    chain=2,
    mount="held 5 N/mm",
    detected=True,
    decided_as="clamping",
    decided_chain=2,
    reaction="elbow_opening",
    fault=None,
    max_force_on_person_N=20.0,
    limit_N=140.0,
    squeeze_at_end_N=0.0,
    force_on_person_at_end_N=0.0,
    released=True,
    release_s=1.2,
    pressed_harder=False,
    halvings=0,
    no_opening=False,
    max_reaction_excursion_mm=30.0,
    max_reaction_excursion_deg=8.0,
    settled_squeeze_N=None,
    rest_s=None,
)

ONE_CLASS = [  # (class, the change of the clean row that shows it and nothing else)
    ("not_detected", {"detected": False, "decided_as": None, "decided_chain": None, "reaction": "none"}),
    ("wrong_decision", {"decided_as": "collision", "decided_chain": None, "reaction": "retraction"}),
    ("wrong_decision", {"decided_chain": 1}),
    ("pressed_harder", {"pressed_harder": True}),
    ("above_limit", {"max_force_on_person_N": 140.5}),
    ("supervisor_trip", {"fault": "torque_limit"}),
    ("not_released", {"released": False, "release_s": 1.2}),  # pressed again after its release
    ("not_released", {"released": True, "force_on_person_at_end_N": 4.8}),  # a link still on the hand
    ("opening_halved", {"halvings": 3}),
    ("no_opening", {"no_opening": True, "reaction": "elbow_opening->zero_g"}),
    ("large_step", {"max_reaction_excursion_mm": 100.0}),
    ("large_step", {"max_reaction_excursion_deg": 33.0}),
]


def test_a_clean_clamping_has_no_failure():
    assert study.failures(CLEAN) == []


@pytest.mark.parametrize("cls, change", ONE_CLASS, ids=[f"{c}-{i}" for i, (c, _) in enumerate(ONE_CLASS)])
def test_each_failure_class_is_found_on_its_own(cls, change):
    assert study.failures(replace(CLEAN, **change)) == [cls]


def test_a_hand_trapped_at_a_low_squeeze_is_trapped_and_not_released():
    """The measured cases: 6-7 N settled and never detected; 1.9 N left after no elbow opening was found."""
    for squeeze in (6.5, 1.9):
        row = replace(CLEAN, released=False, release_s=None, squeeze_at_end_N=squeeze)
        row = replace(row, force_on_person_at_end_N=squeeze + 3.0)
        assert study.failures(row) == ["not_released", "trapped_low_squeeze"]
    held_hard = replace(CLEAN, released=False, release_s=None, squeeze_at_end_N=40.0)
    assert study.failures(replace(held_hard, force_on_person_at_end_N=40.0)) == ["not_released"]


def test_a_large_step_counts_only_for_a_reaction_that_starts_with_the_elbow_opening():
    """A retraction's 50 mm before the opening is not the opening's step."""
    row = replace(CLEAN, reaction="retraction->elbow_opening", decided_as="collision", decided_chain=None)
    assert study.failures(replace(row, max_reaction_excursion_mm=100.0)) == ["wrong_decision"]


def test_a_large_step_after_the_brake_back_is_the_openings():
    """The brake back's few mm before the opening do not hide the opening's step; a retrace is no opening."""
    big = {"max_reaction_excursion_mm": 100.0}
    assert study.failures(replace(CLEAN, **big, reaction="brake_back->elbow_opening")) == ["large_step"]
    assert study.failures(replace(CLEAN, **big, reaction="brake_back->retrace")) == []


def test_a_collision_is_judged_on_its_own_classes():
    row = replace(CLEAN, kind="collision", family="library", decided_as="collision", decided_chain=None)
    assert study.failures(row) == []
    assert study.failures(replace(row, halvings=2, squeeze_at_end_N=3.0, pressed_harder=True)) == ["pressed_harder"]


def test_a_slow_squeeze_must_be_released_within_half_a_second_of_rest():
    slow = replace(CLEAN, family="slow_squeeze", rest_s=2.4, settled_squeeze_N=6.0)
    assert study.failures(replace(slow, release_s=2.4 + 0.49)) == []
    assert study.failures(replace(slow, release_s=2.4 + 0.51)) == ["slow_squeeze_held"]
    assert study.failures(replace(slow, released=False, release_s=None)) == ["slow_squeeze_held"]
    assert study.failures(replace(slow, released=None, release_s=None)) == ["slow_squeeze_held"]
    # a squeeze that settles outside 3-15 N is not one the target is about
    assert study.failures(replace(slow, settled_squeeze_N=1.5, released=False, release_s=None)) == []
    assert study.failures(replace(slow, settled_squeeze_N=20.0, released=False, release_s=None)) == []


def test_a_free_motion_fails_only_by_a_detection():
    free = replace(CLEAN, family="free", kind="free", detected=False, released=None)
    assert study.failures(free) == []
    assert study.failures(replace(free, detected=True)) == ["false_detection"]


def test_the_count_table_counts_each_class_per_mount_and_family():
    rows = [
        replace(CLEAN, failures=""),
        replace(CLEAN, mount="fixed", failures="pressed_harder;supervisor_trip"),
        replace(CLEAN, family="library", failures="pressed_harder"),
        replace(CLEAN, family="slow_squeeze", failures="slow_squeeze_held"),  # not a clamping of the table
    ]
    table = {r["class"]: r for r in study.count_table(rows)}
    assert table["pressed_harder"]["random, fixed"] == "1/1" and table["pressed_harder"]["random, all"] == "1/2"
    assert table["pressed_harder"]["shipped clampings"] == "1/1"
    assert table["supervisor_trip"]["random, held 5 N/mm"] == "0/1"
    assert table["any"]["random, all"] == "1/2" and table["any"]["shipped clampings"] == "1/1"


def test_sizes_are_checked():
    with pytest.raises(study.InputError, match="--poses"):
        study.Sizes(poses=-1)
    with pytest.raises(study.InputError, match="--noise"):
        study.Sizes(noises=())


@pytest.mark.slow
def test_a_tiny_study_writes_its_rows_table_and_figure(tmp_path):
    """One random clamping and one random free motion: every row's failures are its classes."""
    rows = study.clamping_failure_study(
        tmp_path, study.Sizes(poses=1, squeezes=0, free=1, library=False, noises=(1.0,)), workers=1, show=False
    )
    assert [r.family for r in rows] == ["random", "free"]
    for name in ("rows.csv", "summary.md", "summary.json", "failures.png"):
        assert (tmp_path / name).stat().st_size > 0
    with (tmp_path / "rows.csv").open() as fh:
        written = list(csv.DictReader(fh))
    assert [r["failures"] for r in written] == [";".join(study.failures(r)) for r in rows]
    assert "| pressed_harder |" in (tmp_path / "summary.md").read_text()


@pytest.mark.slow
def test_the_study_sets_a_scenario_key_in_every_run(tmp_path):
    """``--set controller.reaction.brake_back=false``: the random clamping (0.34 m/s) is answered
    from the moving state, and the summary's command says so; a malformed --set is one line."""
    from typer.testing import CliRunner

    from parasafe.cli import app

    args = ["study", "clamping", "--poses", "1", "--squeezes", "0", "--free", "0", "--no-library", "--noise", "1"]
    runs = {}
    for label, extra in (("default", []), ("off", ["--set", "controller.reaction.brake_back=false"])):
        res = CliRunner().invoke(app, [*args, *extra, "--out", str(tmp_path / label), "--workers", "1"])
        assert res.exit_code == 0, res.output
        with (tmp_path / label / "rows.csv").open() as fh:
            runs[label] = next(csv.DictReader(fh))
    assert float(runs["off"]["speed_m_s"]) > 0.05  # moving at the detection: the brake back applies
    assert reaction_history(runs["default"]["reaction"])[0] == Strategy.BRAKE_BACK
    assert Strategy.BRAKE_BACK not in reaction_history(runs["off"]["reaction"])
    assert "--set controller.reaction.brake_back=false" in (tmp_path / "off" / "summary.md").read_text()
    bad = CliRunner().invoke(app, [*args, "--set", "brake_back", "--out", str(tmp_path / "bad")])
    assert bad.exit_code != 0 and "KEY=VALUE" in bad.output and "Traceback" not in bad.output
