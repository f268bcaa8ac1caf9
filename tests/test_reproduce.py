"""`parasafe reproduce` end to end on its smallest grid (``SMOKE``): figures, tables, the physics bounds
against the runs' physics, and the report's numbers against the CSV files."""

import csv
import json
import math
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

import parasafe
from parasafe.studies.report import read_rows, rerender, write_report
from parasafe.studies.reproduce import CONFIGS, FIGURE_TABLES, SMOKE, reproduce

pytestmark = pytest.mark.slow

ISO = tomllib.loads((Path(parasafe.__file__).parent / "data" / "iso_ts_15066.toml").read_text())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    summary = reproduce(out, scale=SMOKE, workers=2)
    rows = list(csv.DictReader((out / "all_runs.csv").open()))
    return out, summary, rows, (out / "report.md").read_text()


def num(v: str) -> float | None:
    return None if v in ("", "None") else float(v)


def report_row(text: str, first: str, *more: str) -> list[str]:
    """The cells of the first report table row whose first cells start with ``first`` and are ``more``."""
    for line in text.splitlines():
        if not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0].startswith(first) and list(cells[1 : 1 + len(more)]) == list(more):
            return cells
    raise AssertionError(f"no row {first!r} {more} in the report")


def test_every_figure_and_table_is_written(smoke):
    out, summary, rows, text = smoke
    for name in summary["figures"]:
        img = plt.imread(out / name)  # a PNG that decodes, with curves on it (not one flat colour)
        assert img.shape[0] > 200 and img.shape[1] > 300 and img[..., :3].std() > 0.05, name
        assert f"]({name})" in text, f"the report shows {name}"
    for config in ("", "_parasafe"):
        for fig in ["fig8a_collision", "fig8b_clamping"] + [
            f"fig{n}_{k}" for n in (10, 11) for k in ("platform", "link1", "link2", "clamping")
        ]:
            assert f"{fig}{config}.png" in summary["figures"]
    for table in [t for t in FIGURE_TABLES if t not in ("limits", "closed_loop_fnn")] + ["all_runs"]:
        table_rows = list(csv.DictReader((out / f"{table}.csv").open()))
        assert {r["config"] for r in table_rows} == set(CONFIGS), table
    for name in ("clamping_comparison.csv", "clamping_iso.csv", "estimators/estimators.csv"):
        assert list(csv.DictReader((out / name).open())), name
    assert json.loads((out / "summary.json").read_text())["runs"] == summary["runs"] == len(rows)


def test_the_passive_bound_is_the_spring_mass_peak_of_the_touch(smoke):
    """passive = v sqrt(k mu) with k the obstacle's spring and mu the robot's reflected mass, in series
    with a held region's effective mass (ISO/TS 15066 Table A.3); no collision without a reaction stays
    below it (it keeps pushing after the peak), and braking from the detection never raises it."""
    _, _, rows, _ = smoke
    for r in rows:
        if r["passive_peak_N"] == "" or r["contact_body"] == "":
            continue
        if r["scenario"].startswith(("platform_collision", "link")):  # the paper's fixture: 10 N/mm on ground
            k, m_H = 1e4, math.inf
        elif r["scenario"].startswith("lower_arm"):  # held: the region's spring and effective mass
            region = ISO[r["iso_region"]]
            k, m_H = region["spring_N_per_mm"] * 1e3, region["effective_mass_kg"]
        else:
            continue
        m_R = float(r["reflected_mass_kg"])
        assert m_R == pytest.approx(float(r["iso_reflected_mass_kg"]), abs=2e-3), "the metrics' m_R at the same touch"
        mu = m_R if math.isinf(m_H) else 1.0 / (1.0 / m_R + 1.0 / m_H)
        assert float(r["impact_mass_kg"]) == pytest.approx(mu, abs=2e-3)
        v = float(r["approach_speed_m_s"])
        assert v <= float(r["contact_point_speed_m_s"]) + 1e-3  # a component of the point's speed
        assert float(r["passive_peak_N"]) == pytest.approx(v * math.sqrt(k * mu), abs=0.1)
        if r["braked_peak_N"]:
            assert float(r["braked_peak_N"]) <= float(r["passive_peak_N"]) + 0.1
        if r["strategy"] == "none":
            # 10 % for what the 1-D model leaves out (joint friction, the pad's damping)
            assert float(r["max_contact_force_N"]) >= 0.9 * float(r["passive_peak_N"]), r["label"]


def braked_frontier(v: float, k: float, mu: float, m_R: float, t_b: float, F_b: float) -> float:
    """N, the peak spring force of the robot (m_R) meeting a spring k on a body (reduced mass mu: m_R on a
    fixed mount) at v, the motors braking the robot alone with F_b from t_b on. Up to t_b the free
    oscillation x = (v/w) sin(w t); after it the relative coordinate obeys mu x'' = -k x - F_b mu / m_R,
    whose energy 1/2 mu x'^2 + 1/2 k x^2 + F_b (mu / m_R) x is conserved: at the peak x' = 0."""
    w = math.sqrt(k / mu)
    if w * t_b >= math.pi / 2:  # the brake comes after the passive peak
        return v * math.sqrt(k * mu)
    x_b, v_b, F = v / w * math.sin(w * t_b), v * math.cos(w * t_b), F_b * mu / m_R
    energy = 0.5 * mu * v_b**2 + 0.5 * k * x_b**2 + F * x_b
    return -F + math.sqrt(F**2 + 2 * k * energy)  # k x_max from 1/2 k x^2 + F x = energy


def test_no_reaction_beats_the_braking_frontier(smoke):
    """The braked peak is the best any reaction starting at the measured detection can do: the report's
    bound is that frontier, worked out here from the touch (speed, masses, the motors' brake force, the
    delay), and every measured collision force is at or above it. 5 % for what the 1-D model leaves out
    (joint friction also brakes; the normal turns as the robot moves)."""
    _, _, rows, _ = smoke
    checked = 0
    for r in rows:
        if not r["braked_peak_N"] or r["contact_body"] == "":
            continue
        if r["scenario"].startswith(("platform_collision", "link")):
            k = 1e4
        elif r["scenario"].startswith("lower_arm"):
            k = ISO[r["iso_region"]]["spring_N_per_mm"] * 1e3
        else:
            continue
        v, mu, m_R = (float(r[key]) for key in ("approach_speed_m_s", "impact_mass_kg", "reflected_mass_kg"))
        frontier = braked_frontier(v, k, mu, m_R, float(r["detection_delay_ms"]) * 1e-3, float(r["brake_force_N"]))
        assert float(r["braked_peak_N"]) == pytest.approx(frontier, rel=0.01, abs=0.3), (r["figure"], r["label"])
        assert float(r["max_contact_force_N"]) >= 0.95 * frontier, (r["figure"], r["label"])
        checked += 1
    assert checked >= 20


def test_iso_permitted_speed_is_annex_a32_at_the_reflected_mass(smoke):
    _, _, rows, _ = smoke
    for r in rows:
        if not r["iso_permitted_speed_m_s"]:
            continue
        region = ISO[r["iso_region"]]
        mu = 1.0 / (1.0 / float(r["iso_reflected_mass_kg"]) + 1.0 / region["effective_mass_kg"])
        v_max = region["transient_N"] / math.sqrt(mu * region["spring_N_per_mm"] * 1e3)
        assert float(r["iso_permitted_speed_m_s"]) == pytest.approx(v_max, abs=1e-3)


def test_claims_are_the_runs_numbers(smoke):
    """Each claim's cells are the CSV rows' figures beside the paper's (PAPER)."""
    _, _, rows, text = smoke
    for col, config in ((2, "paper"), (3, "parasafe")):
        sweep = [
            r
            for r in rows
            if r["figure"].startswith(("fig10", "fig11"))
            and r["config"] == config
            and (config != "paper" or r["start_from"] == "desired")
        ]
        coll = [r for r in sweep if "clamping" not in r["figure"]]
        worst = max(coll, key=lambda r: float(r["max_contact_force_N"]))
        cells = report_row(text, "retraction limits the collision force")
        assert cells[col].startswith(f"{float(worst['max_contact_force_N']):.0f} N ")
        assert f"passive {float(worst['passive_peak_N']):.0f} N" in cells[4].split(";")[col - 2]
        judged = [r for r in coll if r["iso_ok"] != ""]
        within = sum(r["iso_ok"] == "True" for r in judged)
        assert f"{config}: {within}/{len(judged)} within" in cells[5]
        release = [float(r["reaction_to_release_ms"]) for r in sweep if r["reaction_to_release_ms"]]
        unreleased = sum(1 for r in sweep if r["detected"] == "True" and r["released"] != "True")
        cells = report_row(text, "every contact terminated")
        assert cells[col] == f"{max(release):.0f} ms ({unreleased} not released)"
        det = [
            float(r["detection_delay_ms"])
            for r in sweep
            if r["figure"] == "fig11_platform" and 0.13 <= float(r["speed_m_s"]) <= 0.37
        ]
        cells = report_row(text, "platform contacts at 0.13-0.37 m/s detected")
        lo, hi = f"{min(det):.0f}", f"{max(det):.0f}"
        assert cells[col] == (f"{lo}-{hi} ms" if lo != hi else f"{lo} ms")
        fig8a = {
            lab: [
                float(r["reaction_to_release_ms"])
                for r in rows
                if r["figure"] == "fig8a" and r["config"] == config and r["label"] == lab
            ]
            for lab in ("zero_g", "retraction")
        }
        cells = report_row(text, "zero-g terminates a platform collision")
        assert cells[col] == " vs ".join(
            f"{min(v):.0f} ms" if f"{min(v):.0f}" == f"{max(v):.0f}" else f"{min(v):.0f}-{max(v):.0f} ms"
            for v in fig8a.values()
        )


def test_sweep_and_high_speed_tables_are_the_runs_numbers(smoke):
    _, _, rows, text = smoke
    for r in rows:
        if r["figure"] == "fig10_platform" and r["config"] == "parasafe":
            cells = report_row(text, "platform", f"{float(r['reaction_stiffness_N_per_mm']):g}")
            det, force, release = (c.strip() for c in cells[4].split("/"))
            assert (det, force) == (f"{float(r['detection_delay_ms']):.0f}", f"{float(r['max_contact_force_N']):.1f}")
            assert release == f"{float(r['reaction_to_release_ms']):.0f}"
            assert cells[5].endswith(f" / {float(r['passive_peak_N']):.1f}")
            assert cells[7].endswith(f"/ {r['iso_status']}") and cells[7].startswith(f"{float(r['iso_limit_N']):g}:")
        if r["figure"] == "high_speed" and r["scenario"].startswith("lower_arm"):
            who = "paper's configuration" if r["config"] == "paper" else "parasafe's defaults"
            cells = report_row(text, r["scenario"], who)
            assert cells[5] == f"{float(r['max_contact_force_N']):.1f}"
            assert cells[7] == f"{float(r['passive_peak_N']):.1f}"
            assert cells[9] == f"{float(r['iso_limit_N']):.0f}"
            assert cells[10] == f"{float(r['iso_permitted_speed_m_s']):.2f}"
            assert cells[12] == (r["fault"] or "none")
            # on the held lower arm too, no reaction from the measured detection on beats the braked bound
            assert float(r["max_contact_force_N"]) >= 0.9 * float(r["braked_peak_N"])


def test_estimator_and_clamping_tables_are_the_studies_numbers(smoke):
    out, summary, _, text = smoke
    est = list(csv.DictReader((out / "estimators" / "estimators.csv").open()))
    assert {(r["estimator"], r["threshold"]) for r in est} >= {
        (e, t) for e in ("momentum", "kalman", "fusion") for t in ("fixed", "adaptive")
    }
    for r in est:
        cells = report_row(text, r["estimator"], r["threshold"])
        assert cells[3] == f"{r['detected']}/{r['collisions']}"
        assert cells[9] == f"{float(r['false_alarms_per_min']):.2f}"
    comp = list(csv.DictReader((out / "clamping_comparison.csv").open()))
    for model in ("fixed", "held"):
        for strategy in {r["strategy"] for r in comp}:
            sel = [r for r in comp if r["model"] == model and r["strategy"] == strategy]
            cells = report_row(text, model, "actual", strategy)
            assert cells[3] == str(len(sel))
            assert cells[4] == str(sum(r["released_by_reaction"] == "True" for r in sel))
            assert float(cells[9]) == max(float(r["max_link_force_N"]) for r in sel)
    iso = list(csv.DictReader((out / "clamping_iso.csv").open()))
    line = next(x for x in text.splitlines() if x.startswith("Clamping targets"))
    held = sum(r["squeeze_held_at_end"] != "True" for r in iso)
    assert f"no squeeze held at the end: {held}/{len(iso)}" in line
    # the clamping targets over the person's arm: one row per mount, counted from its runs
    arm = list(csv.DictReader((out / "clamping_arm_range.csv").open()))
    assert {r["model"] for r in arm} == {"held", "held_5", "held_20", "fixed"}
    for mount, model in (("held, 1 N/mm arm", "held"), ("held, 20 N/mm arm", "held_20"), ("fixed", "fixed")):
        sel = [r for r in arm if r["model"] == model]
        cells = report_row(text, mount, str(len(sel)))
        assert cells[2] == str(sum(r["detected"] == "True" for r in sel))
        assert cells[7] == str(sum(r["pressed_harder"] != "True" for r in sel))
        assert float(cells[9]) == max(float(r["max_force_on_person_N"]) for r in sel)


def test_the_report_is_made_of_the_files_alone(smoke, tmp_path):
    """report.md rendered again from all_runs.csv and summary.json alone is the run's report: it holds no
    figure the files do not."""
    out, _, _, text = smoke
    for name in ("all_runs.csv", "summary.json"):
        (tmp_path / name).write_bytes((out / name).read_bytes())
    assert rerender(tmp_path).read_text() == text


def test_the_paper_figures_drive_the_report(smoke, tmp_path):
    """The paper's column and the readings follow ``summary["paper"]`` (reproduce.PAPER): with the paper's
    force limit set just below, then just above, the twin's worst collision force, the reading flips."""
    out, summary, rows, _ = smoke
    typed, s = read_rows(out / "all_runs.csv"), json.loads((out / "summary.json").read_text())
    sweep = [r for r in rows if r["figure"].startswith(("fig10", "fig11")) and r["config"] == "parasafe"]
    worst = max(float(r["max_contact_force_N"]) for r in sweep if "clamping" not in r["figure"])
    for limit, reading in ((worst - 0.5, "parasafe: above"), (worst + 0.5, "parasafe: within")):
        paper = {**s["paper"], "max_force_retraction_N": round(limit, 2)}
        paper["fig8a_release_ms"] = {"zero_g": 12.5, "retraction": 987.5}
        write_report(tmp_path / "report.md", typed, {**s, "paper": paper})
        text = (tmp_path / "report.md").read_text()
        cells = report_row(text, "retraction limits the collision force")
        assert cells[1] == f"<= {round(limit, 2):g} N" and reading in cells[6]
        assert report_row(text, "zero-g terminates a platform collision")[1] == "12.5 vs 987.5 ms"
        assert report_row(text, "zero_g", "12.5 ms, max 50 N")  # the Fig. 8a table's paper column


def test_closed_loop_classification_is_counted_from_the_runs(smoke):
    _, _, rows, text = smoke
    sel = [r for r in rows if r["figure"] == "closed_loop_fnn" and r["classified_as"]]
    assert sel, "the smoke grid runs Algorithm 1 with the shipped networks"
    right = sum(r["classified_as"] == r["obstacle_kind"] for r in sel)
    line = next(x for x in text.splitlines() if x.startswith("Classified right"))
    assert f"collision vs clamping {right}/{len(sel)}" in line


def test_a_run_row_holds_every_bound_and_reads_back_from_its_csv(tmp_path):
    """all_runs.csv's columns are the fields of report.RunRow (one declaration), the physics bounds
    among them; a row written and read back is the same row."""
    from dataclasses import asdict

    from parasafe.experiments.bounds import BOUND_KEYS
    from parasafe.studies.report import ROW_KEYS, RunRow

    assert set(BOUND_KEYS) <= set(ROW_KEYS)
    values = {k: None for k in ROW_KEYS}
    values.update(figure="fig8a", label="zero_g", config="paper", scenario="s", strategy="zero_g")
    values.update(start_from="desired", reaction_stiffness_N_per_mm=2.0, speed_m_s=0.25, seed=3, detected=True)
    values.update(false_detection=False, reaction="zero_g", released=True, zero_g_triggered=True, passive_peak_N=49.4)
    row = RunRow(**values)
    path = tmp_path / "all_runs.csv"
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=ROW_KEYS)
        w.writeheader()
        w.writerow(asdict(row))
    assert read_rows(path) == [row]


def test_a_high_speed_run_without_a_limit_or_a_speed_reads_n_a_in_the_report():
    """A touched high-speed row missing a figure (no ISO/TS 15066 limit, no contact-point speed) is
    written as n/a, not a TypeError that loses the whole report."""
    from parasafe.studies.report import ROW_KEYS, RunRow, high_speed

    values = {k: None for k in ROW_KEYS}
    values.update(figure="high_speed", label="lower_arm 1.5", config="parasafe", scenario="lower_arm_collision_1.5")
    values.update(strategy="auto", speed_m_s=1.5, seed=0, detected=True, false_detection=False, reaction="retraction")
    values.update(released=True, zero_g_triggered=False, max_contact_force_N=269.3, contact_body="chain1_link1")
    text = "\n".join(high_speed([RunRow(**values)]))
    assert "269 N, n/a the n/a transient limit" in text and "moved at n/a" in text
