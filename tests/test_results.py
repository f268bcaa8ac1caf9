"""What a run reports: the one definition of "released", the ISO/TS 15066 checks, the plots' windows
and markers, log lines that name their scenario, and docs that follow the code."""

from __future__ import annotations

import json
import logging
import math
import re
import tomllib
from dataclasses import fields, replace
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest

from parasafe.control.planner import PlannerEvents
from parasafe.errors import InputError
from parasafe.experiments.metrics import (
    CONTACT_EPS_N,
    PRESS_ALLOWANCE_N,
    PRESS_FACTOR,
    Release,
    RunMetrics,
    iso_check,
    press_check,
    release,
    run_metrics,
)
from parasafe.experiments.plots import compare_figure, contact_figure, title_of, window
from parasafe.experiments.run import run, write
from parasafe.experiments.scenario import keys_markdown, load_scenario, scenario_from_dict
from parasafe.sim.twin import BODIES

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _log(f, squeeze=None, dt=1e-3, body=None):
    """A minimal run log with the contact force ``f`` (and squeeze, and per-body forces: name ->
    force per sample) per sample."""
    f = np.asarray(f, float)
    n = f.size
    f_body = np.zeros((n, 1, len(BODIES)))
    for name, fb in (body or {}).items():
        f_body[:, 0, BODIES.index(name)] = fb
    return {
        "t": np.arange(n) * dt,
        "f_contact": f[:, None],
        "squeeze": (np.zeros(n) if squeeze is None else np.asarray(squeeze, float))[:, None],
        "f_body": f_body,
        "bodies": np.array(BODIES),
        "F_hat": np.zeros((n, 3)),
        "x": np.zeros((n, 3)),
        "x_d": np.zeros((n, 3)),
        "xd": np.zeros((n, 3)),
        "closure": np.zeros(n),
    }


def _with_contact(log):
    """``log`` with the first contact's record a run writes (body, point velocity)."""
    return {**log, "contact_body": np.array("chain1_link1"), "contact_point_velocity": np.full(2, np.nan)}


# ------------------------------------------------------------------ released: one definition
def test_a_clamped_object_never_squeezed_is_released_when_its_force_ends():
    """Only one link touched the hand (no squeeze), then let go: released at the first sample at or
    below 0.5 N (not the last one above it), nothing after it."""
    rel = release(_log([0, 5, 8, 3, 0, 0]))
    assert rel.released and rel.release_s == pytest.approx(0.004) and rel.max_force_after_N == 0.0


def test_a_link_pushed_harder_after_the_squeeze_ends_counts_as_not_released():
    """The squeeze ends, but one link keeps pressing, harder than before: the hand is not free (the
    squeeze-only rule called this released at 3 ms)."""
    f = [0, 5, 20, 20, 25, 30, 30]
    rel = release(_log(f, [0, 0, 15, 12, 0, 0, 0]))
    assert rel.released is False and rel.release_s is None and rel.force_at_end_N == 30.0
    # each link's force counts also when the sensor's f_C missed it (logged per body)
    log = _log([0, 5, 8, 0, 0, 0], body={"chain1_link2": [0, 0, 0, 12, 12, 12]})
    assert release(log).released is False and release(log).force_at_end_N == 12.0


def test_a_link_that_presses_again_after_a_release_is_not_released():
    """Free for 250 ms (a release: at least 200 ms at or below 0.5 N), then a link presses again with 9 N:
    released at the first quiet sample, but not for good; the metrics say how hard it pressed again."""
    f = np.r_[0.0, 6.0, 6.0, np.zeros(250), np.full(20, 9.0), np.zeros(30)]
    rel = release(_log(f))
    assert rel.release_s == pytest.approx(0.003) and rel.released is False
    assert rel.max_force_after_N == 9.0 and rel.force_at_end_N == 0.0
    ev = PlannerEvents()
    ev.reaction_start_s = 0.001
    m = run_metrics(_with_contact(_log(f)), ev, None)
    assert m.max_force_after_release_N == 9.0 and m.force_on_person_at_end_N == 0.0
    assert m.released is False and "pressed again with 9.0 N" in title_of(replace(m, scenario="x"))


def test_a_gap_shorter_than_200_ms_is_not_a_release():
    """0.5 N or less for 150 ms and then a press again: the release is the later quiet stretch, to the end."""
    f = np.r_[0.0, 6.0, np.full(150, 0.4), np.full(10, 7.0), np.full(50, 0.5)]
    rel = release(_log(f))
    assert rel.released and rel.release_s == pytest.approx(0.162) and rel.max_force_after_N == 0.5
    assert release(_log([0, 3, 0.6, 4, 0.5, 0.2])).release_s == pytest.approx(0.004)  # quiet to the end
    assert not release(_log([0, 3, 0, 4, 4, 4])).released  # still pressing at the end


def test_a_graze_below_the_release_force_is_not_a_release_of_the_contact_after_it():
    """A link grazes the hand at 0.3 N for 250 ms (never above 0.5 N: no force on the person to
    release), then presses with 6 N and lets go: released where the 6 N ends, not at the graze
    with the 6 N counted as pressing again (a study's slow clamping was judged so)."""
    f = np.r_[0.0, np.full(250, 0.3), 6.0, 6.0, np.zeros(250)]
    rel = release(_log(f))
    assert rel.released is True and rel.release_s == pytest.approx(0.253) and rel.max_force_after_N == 0.0
    # a graze alone is released at its touch, as before
    assert release(_log(np.r_[0.0, np.full(250, 0.3), np.zeros(10)])) == Release(True, 0.001, 0.3, 0.0)
    # a real release before the graze still counts the later press
    f = np.r_[0.0, 6.0, np.zeros(250), np.full(20, 9.0), np.zeros(30)]
    assert release(_log(f)).released is False


def test_a_run_without_contact_has_nothing_to_release():
    for f in ([0, 0, 0], [0, CONTACT_EPS_N, 0]):  # at the contact threshold: not a contact
        assert release(_log(f)) == Release(None, None, None, 0.0)
    ev = PlannerEvents()
    m = run_metrics(_with_contact(_log([0, 0, 0])), ev, None)
    assert m.released is None and m.max_force_after_release_N is None and m.pressed_harder is None
    assert title_of(replace(m, scenario="x")).endswith("no contact")


def test_metrics_and_title_use_the_same_release():
    ev = PlannerEvents()
    ev.reaction_start_s = 0.001
    for f, squeeze, released in (([0, 5, 8, 3, 0, 0], None, True), ([0, 5, 20, 20, 6], [0, 0, 15, 12, 3], False)):
        log = _with_contact(_log(f, squeeze))
        ob = scenario_from_dict({"obstacle": {"kind": "clamping"}}).obstacle
        m = run_metrics(log, ev, ob)
        assert m.released is released is release(log).released
        assert ("NOT released" in title_of(replace(m, scenario="x"))) is (not released)


# ------------------------------------------------------------------ a reaction never presses harder
def test_the_pressed_harder_check_allows_1_5_times_the_start_plus_5_n_or_the_braked_bound():
    """8 N on the hand at the reaction start: up to 1.5 x 8 + 5 = 17 N after it is allowed, 18 N is not
    (the measured held-hand case: 8 N before the reaction, 18-21 N after it); a braked bound of 25 N
    (an approach the motors could not stop at once) allows the 18 N; a force before the reaction
    start does not count."""
    assert PRESS_FACTOR * 8.0 + PRESS_ALLOWANCE_N == 17.0
    f = np.r_[np.linspace(0, 30, 50), np.full(50, 8.0), np.linspace(8, 18, 50), np.full(20, 1.0)]
    log = _log(f)
    t_react = log["t"][50]
    c = press_check(log, t_react)
    assert c.force_at_reaction_start_N == 8.0 and c.max_force_after_reaction_N == 18.0 and c.allowed_N == 17.0
    assert c.pressed_harder and c.max_force_after_reaction_s == pytest.approx(log["t"][149])
    assert not press_check(log, t_react, braked_bound_N=25.0).pressed_harder
    assert press_check(log, t_react, braked_bound_N=25.0).allowed_N == 25.0
    capped = f.copy()
    capped[50:] = np.minimum(capped[50:], 16.9)
    assert not press_check(_log(capped), t_react).pressed_harder
    ev = PlannerEvents()
    ev.reaction_start_s = float(t_react)
    m = run_metrics(_with_contact(log), ev, None, braked_bound_N=None)
    assert m.pressed_harder is True and m.allowed_force_after_reaction_N == 17.0
    assert m.force_at_reaction_start_N == 8.0 and m.max_force_after_reaction_N == 18.0


# ------------------------------------------------------------------ ISO/TS 15066
def _iso_table():
    import parasafe

    path = Path(parasafe.__file__).parent / "data" / "iso_ts_15066.toml"
    return tomllib.loads(path.read_text())


def test_iso_speed_check_is_annex_a32_for_the_reflected_mass():
    """Annex A.3.2: the energy mu v^2 / 2 of the relative motion (reduced mass of the robot's reflected
    mass and the region's effective mass) stored in the region's spring at the transient limit
    F^2 / (2 k): v_max = F / sqrt(mu k)."""
    hand = _iso_table()["hand_fingers"]
    k, m_H, F = hand["spring_N_per_mm"] * 1e3, hand["effective_mass_kg"], hand["transient_N"]
    m_R = 3.5
    mu = m_H * m_R / (m_H + m_R)
    v_max = F / math.sqrt(mu * k)
    c = iso_check("hand_fingers", "collision", 50.0, contact_speed=0.9 * v_max, reflected_mass=m_R)
    assert c.permitted_speed_m_s == pytest.approx(v_max, rel=1e-3) and c.speed_ok is True
    assert iso_check("hand_fingers", "collision", 50.0, contact_speed=1.1 * v_max, reflected_mass=m_R).speed_ok is False
    # where the standard permits no transient contact there is no permitted speed
    assert iso_check("face", "collision", 10.0, contact_speed=0.1, reflected_mass=m_R).permitted_speed_m_s is None
    untouched = iso_check("hand_fingers", "collision", 0.0, touched=False)
    assert untouched.status == "not touched" and untouched.ok is None and untouched.margin_N is None


# ------------------------------------------------------------------ plots
def test_windows_cover_detection_and_release():
    """A clamping detected 1.2 s after its first touch and released 0.2 s later: both are shown."""
    none = run_metrics(_with_contact(_log([0, 0, 0])), PlannerEvents(), None)  # no contact
    ended = replace(none, terminated=True, released=True)
    m = replace(ended, contact_start_s=1.0, detection_s=2.2, release_s=2.4)
    a, b = window(m, t_end=5.0)
    assert a <= 1.0 - 0.1 and b >= 2.4 and b >= 2.2
    assert window(replace(ended, contact_start_s=1.0, detection_s=1.02, release_s=1.06), 5.0)[1] == pytest.approx(1.4)
    assert window(none, 5.0) == (0.0, 5.0)


@pytest.fixture(scope="module")
def clamping_runs():
    """clamping_chain1_0.05 with two strategies, as in the demo's comparison plot."""
    sc = load_scenario("clamping_chain1_0.05")
    return [
        run(sc.replace({"controller.reaction.strategy": s, "classifier": "oracle"})) for s in ("zero_g", "retraction")
    ]


@pytest.mark.slow
def test_contact_plot_shows_detection_and_release_and_keeps_n_and_nm_apart(clamping_runs):
    res = clamping_runs[1]
    m = res.metrics
    assert m.detection_delay_ms > 400  # a slow clamping: detected long after the first touch
    fig = contact_figure(res)
    top, forces, moment = fig.axes[:3]
    lo, hi = top.get_xlim()
    for key in ("detection_s", "release_s"):
        assert lo <= (getattr(m, key) - m.contact_start_s) * 1e3 <= hi, key
    assert all("M_z" not in line.get_label() for line in forces.get_lines())
    assert all("F_x" not in ln.get_label() and "F_y" not in ln.get_label() for ln in moment.get_lines())
    assert "(N)" in forces.get_ylabel() and "(Nm)" in moment.get_ylabel()
    assert ("NOT released" in top.get_title()) is (not m.released)


@pytest.mark.slow
def test_compare_plot_markers_take_their_curves_colour_and_absolute_force_stands_next_to_normalised(clamping_runs):
    fig = compare_figure(clamping_runs, ["zero_g", "retraction"], "t", normalize=True)
    absolute, normalised = fig.axes[:2]
    assert "(N)" in absolute.get_ylabel() and "peak" in normalised.get_ylabel()
    for ax in (absolute, normalised):
        curves = [
            ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and ln.get_label() in ("zero_g", "retraction")
        ]
        markers = [ln for ln in ax.get_lines() if ln.get_marker() in ("o", "s") and ln.get_linestyle() == "None"]
        colours = {mcolors.to_hex(c.get_color()) for c in curves}
        assert len(curves) == 2 and len(markers) >= 2
        assert {mcolors.to_hex(mk.get_color()) for mk in markers if mk.get_label().startswith("_")} <= colours
        assert {"detection", "release"} <= {t.get_text() for t in ax.get_legend().get_texts()}
        lo, hi = ax.get_xlim()
        for r in clamping_runs:
            for key in ("detection_s", "release_s"):
                if getattr(r.metrics, key) is not None:
                    assert lo <= (getattr(r.metrics, key) - r.metrics.contact_start_s) * 1e3 <= hi


# ------------------------------------------------------------------ log lines name their scenario
def test_supervisor_trips_name_their_scenario(caplog):
    """In a batch many runs log at once: a supervisor trip says which scenario it is."""
    sc = load_scenario("free_motion_0.25").replace(
        {"name": "lossy_bus", "duration": 0.5, "twin.bus.drop_rate": 0.5, "controller.reaction.strategy": "retraction"}
    )
    with caplog.at_level(logging.WARNING, logger="parasafe"):
        m = run(sc).metrics
    assert m.fault == "stale_measurement"
    trips = [r.getMessage() for r in caplog.records if "supervisor trip" in r.getMessage()]
    assert trips and all(t.startswith("lossy_bus: ") for t in trips)
    outside = logging.getLogger("parasafe.supervisor").makeRecord("parasafe.supervisor", 30, "f", 1, "x", (), None)
    assert outside.getMessage() == "x"  # outside a run: untouched


# ------------------------------------------------------------------ docs follow the code
def test_scenario_docs_table_is_the_schemas():
    text = (DOCS / "scenario.md").read_text()
    block = text.split("<!-- scenario-keys:begin -->\n", 1)[1].split("<!-- scenario-keys:end -->", 1)[0]
    assert block == keys_markdown(), "docs/scenario.md is stale: run python scripts/scenario_doc.py"


def test_elbow_closing_recipe_in_the_docs_gives_the_shipped_motion(capsys):
    text = (DOCS / "scenario.md").read_text()
    recipe = [b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "jacobian_q_x" in b][0]
    exec(recipe, {})
    goal = json.loads(capsys.readouterr().out.split("=", 1)[1])
    assert goal == pytest.approx(load_scenario("clamping_chain2_0.05").raw["motion"]["goal"], abs=1e-4)


@pytest.mark.slow
def test_results_docs_name_every_metric_and_log_array(tmp_path):
    res = run(load_scenario("platform_collision_0.25").replace(duration=1.0))
    out = write(res, tmp_path / "r", plot=False)
    text = (DOCS / "results.md").read_text()
    m = json.loads((out / "metrics.json").read_text())
    keys = set(m) | {f"{k}" for k in m["iso_ts_15066"]} | set(m["obstacle"])
    missing = [k for k in sorted(keys) if f"`{k}`" not in text]
    assert not missing, f"docs/results.md does not document {missing}"
    # every field of the typed metrics is documented too (a bridged run's keys, absent here, as well)
    missing = [f.name for f in fields(RunMetrics) if f"`{f.name}`" not in text]
    assert not missing, f"docs/results.md does not document {missing}"
    # metrics.json reads back to the run's metrics, and a file that does not fit names its key
    assert RunMetrics.from_json(m) == res.metrics
    with pytest.raises(InputError, match="^r/metrics.json: no key 'detected'$"):
        RunMetrics.from_json({k: v for k, v in m.items() if k != "detected"}, "r/metrics.json")
    with pytest.raises(InputError, match="unknown key 'detcted'"):
        RunMetrics.from_json({**m, "detcted": True})
    log = np.load(out / "log.npz")
    assert not [k for k in log.files if f"`{k}`" not in text]


def test_the_reaction_history_reads_back_as_the_strategies_that_ran():
    """metrics.json writes the history as one string; ``RunMetrics.reactions`` and ``reaction_history``
    give the Strategy tuple back, and a name that is no strategy is an error naming it."""
    from parasafe.control.settings import Strategy
    from parasafe.errors import InputError
    from parasafe.experiments.metrics import reaction_history

    ev = PlannerEvents()
    ev.reactions = (Strategy.BRAKE_BACK, Strategy.ELBOW_OPENING, Strategy.ZERO_G)
    assert reaction_history(ev.reaction) == ev.reactions
    assert reaction_history("none") == ()
    with pytest.raises(InputError, match="'brake_back->open'"):
        reaction_history("brake_back->open")
    m = run_metrics(_with_contact(_log([0, 5, 0, 0])), ev, None)
    assert m.reaction == "brake_back->elbow_opening->zero_g" and m.reactions == ev.reactions
