"""What a run reports: the one definition of "released", the ISO/TS 15066 checks, the plots' windows
and markers, log lines that name their scenario, and docs that follow the code."""

from __future__ import annotations

import json
import logging
import math
import re
import tomllib
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest

from parasafe.control.planner import PlannerEvents
from parasafe.experiments.metrics import CONTACT_EPS_N, iso_check, release, run_metrics
from parasafe.experiments.plots import compare_figure, contact_figure, title_of, window
from parasafe.experiments.run import run, write
from parasafe.experiments.scenario import keys_markdown, load_scenario, scenario_from_dict

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _log(f, squeeze=None, dt=1e-3):
    """A minimal run log with the contact force ``f`` (and squeeze) per sample."""
    f = np.asarray(f, float)
    n = f.size
    return {
        "t": np.arange(n) * dt,
        "f_contact": f[:, None],
        "squeeze": (np.zeros(n) if squeeze is None else np.asarray(squeeze, float))[:, None],
        "F_hat": np.zeros((n, 3)),
        "x": np.zeros((n, 3)),
        "x_d": np.zeros((n, 3)),
        "xd": np.zeros((n, 3)),
        "closure": np.zeros(n),
    }


# ------------------------------------------------------------------ released: one definition
def test_a_clamped_object_never_squeezed_is_released_when_its_force_ends():
    """Only one link touched the hand (no squeeze), then let go: released, judged on f_C."""
    rel = release(_log([0, 5, 8, 3, 0, 0]), "clamping")
    assert rel.released and rel.release_s == pytest.approx(0.003) and rel.signal == "f_contact"


def test_a_squeeze_that_ends_releases_the_hand_though_one_link_still_touches_it():
    f = [0, 5, 20, 20, 6, 6, 6]
    squeeze = [0, 0, 15, 12, 0, 0, 0]
    rel = release(_log(f, squeeze), "clamping")
    assert rel.released and rel.release_s == pytest.approx(0.003) and rel.signal == "squeeze"
    held = release(_log(f, [0, 0, 15, 12, 1, 1, 1]), "clamping")  # squeezed to the end
    assert not held.released and held.release_s is None


def test_a_collision_is_released_when_the_contact_force_ends_for_good():
    assert release(_log([0, 3, 0, 4, 0, 0]), "collision").release_s == pytest.approx(0.003)
    assert not release(_log([0, 3, 0, 4, 4, 4]), "collision").released  # still pressing at the end
    assert not release(_log([0, 0, 0]), "collision").released  # no contact: nothing released
    assert not release(_log([0, CONTACT_EPS_N, 0]), "collision").released  # at the threshold: not a contact


def test_metrics_and_title_use_the_same_release():
    ev = PlannerEvents()
    ev.reaction_start_s = 0.001
    for f, squeeze, released in (([0, 5, 8, 3, 0, 0], None, True), ([0, 5, 20, 20, 6], [0, 0, 15, 12, 3], False)):
        log = _log(f, squeeze)
        log.update(contact_body=np.array("chain1_link1"), contact_point_velocity=np.full(2, np.nan))
        ob = scenario_from_dict({"obstacle": {"kind": "clamping"}}).obstacle
        m = run_metrics(log, ev, ob)
        assert m["released"] is released is release(log, "clamping").released
        assert ("NOT released" in title_of({**m, "scenario": "x"})) is (not released)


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
    assert c["permitted_speed_m_s"] == pytest.approx(v_max, rel=1e-3) and c["speed_ok"] is True
    assert (
        iso_check("hand_fingers", "collision", 50.0, contact_speed=1.1 * v_max, reflected_mass=m_R)["speed_ok"] is False
    )
    # where the standard permits no transient contact there is no permitted speed
    assert iso_check("face", "collision", 10.0, contact_speed=0.1, reflected_mass=m_R)["permitted_speed_m_s"] is None
    untouched = iso_check("hand_fingers", "collision", 0.0, touched=False)
    assert untouched["status"] == "not touched" and untouched["ok"] is None and untouched["margin_N"] is None


# ------------------------------------------------------------------ plots
def test_windows_cover_detection_and_release():
    """A clamping detected 1.2 s after its first touch and released 0.2 s later: both are shown."""
    m = {"contact_start_s": 1.0, "detection_s": 2.2, "release_s": 2.4}
    a, b = window(m, t_end=5.0)
    assert a <= 1.0 - 0.1 and b >= 2.4 and b >= 2.2
    assert window({"contact_start_s": 1.0, "detection_s": 1.02, "release_s": 1.06}, 5.0)[1] == pytest.approx(1.4)
    assert window({"contact_start_s": None}, 5.0) == (0.0, 5.0)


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
    assert m["detection_delay_ms"] > 400  # a slow clamping: detected long after the first touch
    fig = contact_figure(res)
    top, forces, moment = fig.axes[:3]
    lo, hi = top.get_xlim()
    for key in ("detection_s", "release_s"):
        assert lo <= (m[key] - m["contact_start_s"]) * 1e3 <= hi, key
    assert all("M_z" not in line.get_label() for line in forces.get_lines())
    assert all("F_x" not in ln.get_label() and "F_y" not in ln.get_label() for ln in moment.get_lines())
    assert "(N)" in forces.get_ylabel() and "(Nm)" in moment.get_ylabel()
    assert ("NOT released" in top.get_title()) is (not m["released"])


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
                if r.metrics[key] is not None:
                    assert lo <= (r.metrics[key] - r.metrics["contact_start_s"]) * 1e3 <= hi


# ------------------------------------------------------------------ log lines name their scenario
def test_supervisor_trips_name_their_scenario(caplog):
    """In a batch many runs log at once: a supervisor trip says which scenario it is."""
    sc = load_scenario("free_motion_0.25").replace(
        {"name": "lossy_bus", "duration": 0.5, "twin.bus.drop_rate": 0.5, "controller.reaction.strategy": "retraction"}
    )
    with caplog.at_level(logging.WARNING, logger="parasafe"):
        m = run(sc).metrics
    assert m["fault"] == "stale_measurement"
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
    log = np.load(out / "log.npz")
    assert not [k for k in log.files if f"`{k}`" not in text]
