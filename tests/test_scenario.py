"""Scenario files: the tables are the settings dataclasses, defaults, strict validation, renamed
keys, the shipped library, metrics.json and log.npz."""

import dataclasses
import json
import logging
import math

import numpy as np
import pytest

import parasafe
from parasafe.config import Field, key_rows, param, read_keys, schema_of, settings_from, table
from parasafe.control.settings import ControllerSettings
from parasafe.experiments.metrics import contact_interval, iso_check
from parasafe.experiments.run import run, write
from parasafe.experiments.scenario import RENAMED, SCHEMA, library, load_scenario, scenario_from_dict
from parasafe.sim.settings import TwinSettings

DESIGN_METRICS = [
    "contact_start_s",
    "detected",
    "detection_s",
    "detection_delay_ms",
    "reaction",
    "classified_as",
    "classified_chain",
    "reaction_start_s",
    "contact_end_s",
    "reaction_to_release_ms",
    "contact_total_ms",
    "max_contact_force_N",
    "terminated",
    "zero_g_triggered",
    "iso_ts_15066",
]


def test_defaults_are_documented_and_complete():
    sc = scenario_from_dict({"motion": {"speed": 0.1}})
    assert sc.obstacle is None  # no [obstacle] = free motion
    assert sc.duration == 1.5 and sc.motion.speed == 0.1 and sc.controller.reaction.strategy == "auto"
    for key, spec, _ in key_rows(SCHEMA):
        assert spec.doc, f"{key} is documented"
        if isinstance(spec, Field):
            assert spec.kind in ("float", "int", "str", "bool", "vector"), key


def _close(a, b, where=""):
    """Two settings objects equal field by field, floats to 1e-12 (a default written in degrees and
    read back may differ from the radian default in the last bit)."""
    if dataclasses.is_dataclass(a):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            _close(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and not isinstance(a, bool):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15), f"{where}: {a} != {b}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def test_every_key_written_at_its_documented_default_is_the_default_scenario():
    """The docs' defaults (file units) are the dataclasses' SI defaults: a file that writes every key
    of the table at its documented default reads to the scenario of an empty file (the estimator's
    tuned thresholds are left out: they are the estimator's, not one number)."""
    raw: dict = {}
    for key, spec, default in key_rows(SCHEMA):
        if isinstance(spec, Field) and spec.default is not None and default.startswith("`"):
            *tables, name = key.split(".")
            d = raw
            for t in tables:
                d = d.setdefault(t, {})
            d[name] = list(spec.default) if isinstance(spec.default, tuple) else spec.default
    raw.pop("obstacle")  # an [obstacle] table makes a contact run; its keys are checked on their own
    written = scenario_from_dict(raw)
    _close(written.controller, scenario_from_dict({}).controller, "controller")
    _close(written.twin, TwinSettings(), "twin")
    _close(written.motion, scenario_from_dict({}).motion, "motion")
    ob = scenario_from_dict({"obstacle": raw_obstacle()}).obstacle
    _close(ob, scenario_from_dict({"obstacle": {}}).obstacle, "obstacle")
    # the controller's own defaults, the estimator resolved for the twin (it has a platform IMU)
    default = ControllerSettings()
    assert written.controller.stiffness == default.stiffness and written.controller.reaction == default.reaction
    assert written.controller.estimator.kind == "fusion" and default.estimator.kind == "auto"


def raw_obstacle() -> dict:
    return {
        key.split(".")[1]: list(spec.default) if isinstance(spec.default, tuple) else spec.default
        for key, spec, _ in key_rows(SCHEMA)
        if key.startswith("obstacle.") and isinstance(spec, Field) and spec.default is not None
    }


def test_files_write_degrees_and_n_per_mm_the_api_reads_radians_and_n_per_m():
    sc = scenario_from_dict(
        {
            "controller": {
                "stiffness": [1.5, 1.5, 60.0],
                "reaction": {"opening_angle": 8.0, "stiffness": 0.5},
                "supervisor": {"workspace_phi": 30.0, "joint_limit_margin": 3.0},
                "estimator": {"fusion": {"mount": {"yaw": 90.0}}},
            },
            "twin": {"imu": {"mount": {"yaw": 90.0}}},
        }
    )
    c = sc.controller
    assert c.stiffness == (1500.0, 1500.0, 60.0) and c.reaction.stiffness == 500.0
    assert c.reaction.opening_angle == pytest.approx(np.deg2rad(8.0))
    assert c.supervisor.workspace_phi == pytest.approx(np.deg2rad(30.0))
    assert c.supervisor.joint_limit_margin == pytest.approx(np.deg2rad(3.0))
    assert c.estimator.fusion.mount.yaw == pytest.approx(np.pi / 2) == sc.twin.imu.mount.yaw


def test_a_new_key_is_one_field():
    """What a settings dataclass declares with config.param is a key: its type, unit (converted to
    SI), bounds and doc come from the field; the reader validates, converts and sets it."""

    @dataclasses.dataclass(frozen=True)
    class Arm:
        reach: float = param(0.3, "how far it reaches", unit="m", positive=True, high=2.0)
        bend: float = param(0.0, "elbow angle", unit="deg", low=-90.0, high=90.0)

    @dataclasses.dataclass(frozen=True)
    class Robot:
        gain: tuple[float, float, float] = param((1.0, 1.0, 1.0), "per axis", unit="1/s", per_axis=True)
        arm: Arm = table(Arm(), "the arm")

    schema = schema_of(Robot)
    assert schema.keys["gain"].kind == "vector" and schema.keys["arm"].keys["bend"].unit == "deg"
    values = read_keys({"gain": 2.0, "arm": {"bend": 45.0}}, schema, "r.toml")
    r = settings_from(Robot, values)
    assert r.gain == (2.0, 2.0, 2.0) and r.arm.bend == pytest.approx(np.pi / 4) and r.arm.reach == 0.3
    with pytest.raises(parasafe.ConfigError) as exc:
        read_keys({"arm": {"reach": 3.0}}, schema, "r.toml")
    assert (exc.value.file, exc.value.key, exc.value.value) == ("r.toml", "arm.reach", 3.0)
    assert "<= 2" in exc.value.problem
    # and the class that declares it without: refused, so that no field silently is not a key
    bare = dataclasses.make_dataclass("Bare", [("x", float, dataclasses.field(default=1.0))], frozen=True)
    with pytest.raises(TypeError, match="Bare.x"):
        schema_of(bare)


def test_old_key_names_are_read_as_the_new_ones_with_one_warning_each(caplog, monkeypatch):
    from parasafe.experiments import scenario

    monkeypatch.setattr(scenario, "_warned", set())  # each old key warns once per process
    old = {
        "controller": {"observer_gain": 30.0, "estimator": "kalman", "eps_r": [9.0, 9.0, 0.9], "quasi_static": False},
        "reaction": {"strategy": "zero_g", "classifier": "oracle", "eps_g_grace": 0.0, "max_jerk": [1e3, 1e3, 6e3]},
        "twin": {"noise_scale": 2.0, "model_error": False, "mass_scale": 1.2, "drop_rate": 0.1},
    }
    new = {
        "classifier": "oracle",
        "controller": {
            "estimator": {"gain": 30.0, "kind": "kalman"},
            "detection": {"thresholds": {"floor": [9.0, 9.0, 0.9]}, "quasi_static": {"enabled": False}},
            "reaction": {"strategy": "zero_g", "eps_g_grace_s": 0.0, "limits": {"jerk": [1e3, 1e3, 6e3]}},
        },
        "twin": {
            "sensors": {"noise_scale": 2.0},
            "perturbation": {"mass": 0.0, "inertia": 0.0, "friction": 0.0, "mass_scale": 1.2},
            "bus": {"drop_rate": 0.1},
        },
    }
    with caplog.at_level(logging.WARNING, logger="parasafe"):
        a = scenario_from_dict(old, source="old.toml")
    assert a == scenario_from_dict(new, source="new.toml", name="old")
    said = [r.getMessage() for r in caplog.records if "old.toml: key" in r.getMessage()]
    assert len(said) == 12 and all("\n" not in m for m in said)
    assert any("'reaction.strategy' is now 'controller.reaction.strategy'" in m for m in said)
    # an old name and its new one in one file: refused, naming the old key
    with pytest.raises(parasafe.ConfigError, match="controller.reaction.strategy"):
        scenario_from_dict({"reaction": {"strategy": "none"}, "controller": {"reaction": {"strategy": "auto"}}})
    # every old name leads to a key that exists
    for old_key, new_key in RENAMED.items():
        d = SCHEMA
        for part in new_key.split("."):
            d = d.keys[part]
        assert isinstance(d, Field), (old_key, new_key)


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, key, problem",
    [
        ("durration = 2.0", "durration", "unknown key"),
        ("[motion]\nspeed = 'fast'", "motion.speed", "number"),
        ("[motion]\nspeed = nan", "motion.speed", "finite"),
        ("[motion]\nspeed = -0.1", "motion.speed", "> 0"),
        ("[obstacle]\nstiffness = -2.0", "obstacle.stiffness", "> 0"),
        ("[obstacle]\nkind = 'hug'", "obstacle.kind", "one of"),
        ("[obstacle]\nchain = 4", "obstacle.chain", "<= 3"),
        ("[obstacle]\nregion = 'tail'", "obstacle.region", "one of"),
        ("[controller.reaction]\nstrategy = 'run_away'", "controller.reaction.strategy", "one of"),
        ("[controller.reaction]\nstrategy = 'hold'", "controller.reaction.strategy", "one of"),
        ("[controller.reaction]\nstart_from = 'moon'", "controller.reaction.start_from", "one of"),
        ("[controller.detection.thresholds]\nfloor = [1.0, 2.0]", "controller.detection.thresholds.floor", "3 entries"),
        ("[motion]\nstart = [0.0, 0.0, 0.0]\ngoal = [0.0, 0.0, 0.0]", "motion.goal", "differ"),
        ("[twin.sensors]\nnoise_scale = -1.0", "twin.sensors.noise_scale", ">= 0"),
    ],
)
def test_malformed_scenarios_name_file_key_and_value(tmp_path, text, key, problem):
    path = _write(tmp_path, text)
    with pytest.raises(parasafe.ConfigError) as exc:
        load_scenario(path)
    msg = str(exc.value)
    assert str(path) in msg and f"'{key}'" in msg and problem in msg
    assert "\n" not in msg


def test_unknown_scenario_name():
    with pytest.raises(parasafe.ConfigError, match="no shipped scenario"):
        load_scenario("no_such_scenario")


def test_library_covers_the_paper_contacts():
    names = set(library())
    assert {"platform_collision_0.25", "platform_collision_0.4", "free_motion_0.42"} <= names
    for chain in (1, 2, 3):
        assert f"clamping_chain{chain}_0.05" in names and f"clamping_chain{chain}_0.4" in names
        for link in (1, 2):
            assert f"link{link}_collision_chain{chain}_0.4" in names
    for n in names:
        load_scenario(n)  # every shipped file is valid


def test_clamping_motions_close_the_elbow_with_link_1_nearly_still(robot):
    for chain in (1, 2, 3):
        sc = load_scenario(f"clamping_chain{chain}_0.05")
        q0, q1 = robot.inverse_kinematics(sc.start), robot.inverse_kinematics(sc.goal)
        i = 3 * (chain - 1)
        assert np.rad2deg(q1[i + 1] - q0[i + 1]) > 8.0  # the elbow closes
        assert abs(np.rad2deg(q1[i] - q0[i])) < 2.0  # link 1 barely moves


def test_run_writes_the_design_files(tmp_path):
    res = run(load_scenario("platform_collision_0.25").replace(duration=0.9))
    out = write(res, tmp_path / "run")
    m = json.loads((out / "metrics.json").read_text())
    for k in DESIGN_METRICS:
        assert k in m
    assert m["iso_ts_15066"]["region"] == "hand_fingers"
    assert m["iso_ts_15066"]["margin_N"] == pytest.approx(
        m["iso_ts_15066"]["limit_N"] - m["max_contact_force_N"], abs=1e-3
    )
    log = np.load(out / "log.npz")
    for k in ("t", "x", "x_d", "F_hat", "f_contact", "F_true", "tau", "mode"):
        assert k in log
    n = len(log["t"])
    assert log["x"].shape == (n, 3) and log["F_true"].shape == (n, 3)
    assert np.all(np.abs(log["tau"]) <= 50.0)
    assert (out / "contact.png").stat().st_size > 10_000
    # the true wrench on the platform coordinates opposes the contact force on the obstacle
    k = int(np.argmax(log["f_contact"][:, 0]))
    assert np.linalg.norm(log["F_true"][k, :2]) == pytest.approx(log["f_contact"][k, 0], rel=0.02)


def test_contact_interval_and_iso_check():
    t = np.arange(10) * 1e-3
    f = np.array([0, 0, 1, 5, 3, 0, 0, 0, 0, 0.0])
    assert contact_interval(t, f) == (0.002, 0.004, True)
    f[-1] = 2.0
    start, end, done = contact_interval(t, f)
    assert start == 0.002 and end is None and not done
    c = iso_check("hand_fingers", "collision", 100.0)
    assert c.limit_N == 280 and c.ok and c.margin_N == 180
    c = iso_check("hand_fingers", "clamping", 150.0)
    assert c.limit_kind == "quasi_static" and c.limit_N == 140 and not c.ok
    assert iso_check("face", "collision", 10.0).limit_kind == "quasi_static"  # no transient contact allowed


def test_a_perturbation_seed_keeps_one_robot_over_scenarios_of_different_seeds():
    """[twin.perturbation] seed: the model error's own draw. Without it each scenario seed draws its
    own robot; with it scenarios of different seeds (noise, lost frames) share one robot, as the
    free-motion logs of one robot that a calibration is fitted on do."""
    from parasafe.errors import ConfigError
    from parasafe.experiments.build import robot_models

    base = load_scenario("free_motion_0.42")
    own = [robot_models(base.replace(seed=s))[0] for s in (1, 2)]
    assert not np.allclose(own[0].m1, own[1].m1)  # the default: one robot per scenario seed
    one = [robot_models(base.replace(seed=s, twin={"perturbation": {"seed": 7}}))[0] for s in (1, 2)]
    for name in ("m1", "m2", "i1", "active_coulomb", "passive_viscous"):
        np.testing.assert_array_equal(getattr(one[0], name), getattr(one[1], name))
    assert not np.allclose(one[0].m1, own[0].m1)  # and it is seed 7's robot, not seed 1's
    with pytest.raises(ConfigError, match=r"twin\.perturbation\.seed"):
        base.replace(twin={"perturbation": {"seed": -1}})
