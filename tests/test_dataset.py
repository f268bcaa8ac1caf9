"""The classifiers' data set (learn.dataset): what a run and a sample are, reproducibility, the file."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

import parasafe
from helpers import coupling_joints_from_platform, distance_to_line_of_action, link2_directions
from parasafe.contact.features import FEATURE_NAMES
from parasafe.experiments.batch import parallel_map
from parasafe.learn.dataset import (
    BODIES,
    CLAMPING_BODIES,
    COLLISION_BODIES,
    CONFIGURATIONS,
    SIZES,
    GenerationParameters,
    clamping_direction,
    generate,
    load_dataset,
    run_specs,
    start_pose,
    summary,
)


def _pick(specs, bodies):
    """The first spec of configuration 0 for each body in ``bodies``."""
    return [next(s for s in specs if s.config == 0 and s.body == b) for b in bodies]


@pytest.fixture(scope="module")
def two_runs():
    """A link collision and a clamping of the small data set (seed 0): a few seconds."""
    specs = _pick(run_specs(SIZES["small"], seed=0), ["chain2_link2", "chain3_elbow"])
    return specs, generate("small", seed=0, workers=1, show=False, specs=specs)


def test_specs_cover_every_body_at_every_configuration_and_are_seeded():
    p = SIZES["full"]
    specs = run_specs(p, seed=0)
    assert p.configurations >= 3 and len(CONFIGURATIONS) >= 3
    for c in range(p.configurations):
        counts = {b: sum(1 for s in specs if s.config == c and s.body == b) for b in BODIES}
        assert all(counts[b] == p.collision_runs for b in COLLISION_BODIES)
        assert all(counts[b] == p.clamping_runs for b in CLAMPING_BODIES)
    assert len(COLLISION_BODIES) == 7 and len(CLAMPING_BODIES) == 3
    assert run_specs(p, seed=0) == specs
    other = run_specs(p, seed=1)
    assert [s.seed for s in other] != [s.seed for s in specs]
    # drawn within the ranges, the runs vary
    speeds = np.array([s.speed for s in specs])
    assert speeds.min() >= p.speed[0] and speeds.max() <= p.speed[1] and speeds.std() > 0.05
    # both ISO/TS 15066 regions on both mounts, the held arm's stiffness drawn over its range
    assert {(s.region, s.mount) for s in specs} == {(r, m) for r in p.regions for m in p.mounts}
    # a share of the collisions meets the paper's 10 N/mm measuring fixture (the shipped collisions' object)
    fixture = [s for s in specs if s.stiffness is not None]
    assert 0 < len(fixture) < sum(s.kind == "collision" for s in specs)
    assert all(s.kind == "collision" and s.mount == "fixed" and s.stiffness == 10.0 for s in fixture)
    k = np.array([s.anchor_stiffness for s in specs])
    assert k.min() >= p.anchor_stiffness[0] and k.max() <= p.anchor_stiffness[1] and k.max() / k.min() > 3
    # a run's draws do not depend on what else the data set holds
    fewer = run_specs(GenerationParameters(configurations=1, collision_runs=1, clamping_runs=1), seed=0)
    first: dict = {}
    for s in specs:
        first.setdefault((s.config, s.body), s)  # repetition 0
    for s in fewer:
        ref = first[(s.config, s.body)]
        assert (s.seed, s.speed, s.at, s.radius) == (ref.seed, ref.speed, ref.at, ref.radius)


def test_configurations_have_distinct_joint_angles(robot):
    qs = np.array([robot.inverse_kinematics(start_pose(i)) for i in range(len(CONFIGURATIONS))])
    for i in range(len(qs)):
        for j in range(i):
            assert np.max(np.abs(qs[i][0::3] - qs[j][0::3])) > np.deg2rad(5.0)


def test_clamping_direction_closes_the_elbow_and_keeps_link1(robot):
    for c in range(len(CONFIGURATIONS)):
        x0 = start_pose(c)
        q0 = robot.inverse_kinematics(x0)
        for chain in (1, 2, 3):
            d = clamping_direction(robot, x0, chain)
            q1 = robot.inverse_kinematics(x0 + 0.005 * np.array([d[0], d[1], 0.0]))
            dqa, dqp = q1[3 * (chain - 1)] - q0[3 * (chain - 1)], q1[3 * (chain - 1) + 1] - q0[3 * (chain - 1) + 1]
            assert dqp > 1e-3 and abs(dqa) < 0.02 * dqp


def test_samples_are_true_contacts_above_eps_r_with_planner_features(two_runs, robot):
    specs, ds = two_runs
    runs = ds.metadata["runs"]
    assert [r["status"] for r in runs] == ["ok", "ok"], runs
    for spec, r in zip(specs, runs):
        assert r["touched_bodies"][0] in spec.intended
        # samples from the controller's first detection for `window` s: at most one per control cycle
        assert r["detection_s"] is not None and 1 <= r["samples"] <= round(spec.window / 1e-3) + 1
        sel = ds.run == spec.run
        assert sel.sum() == r["samples"]
        assert np.all(ds.body[sel] == BODIES.index(spec.body))
        assert np.all(ds.clamping[sel] == (spec.kind == "clamping"))
        assert np.all(ds.chain[sel] == (spec.chain if spec.kind == "clamping" else 0))
    assert np.all(ds.f_contact > 0.0)
    window = specs[0].window
    assert np.all(ds.t_since_detection >= -1e-9) and np.all(ds.t_since_detection <= window + 1e-9)
    # the first detection cycle (what the planner classifies) is marked, once per run at most
    for spec in specs:
        sel = ds.run == spec.run
        assert ds.first[sel].sum() <= 1
        assert np.all(np.abs(ds.t_since_detection[sel][ds.first[sel] == 1]) < 1e-9)
    # the features are those of the controller's estimate F_hat at its pose (q, x), checked with
    # geometry worked out here: the wrench itself, the distances of the platform's coupling joints
    # from its line of action, the angle from link 2 of the nearest chain to the force
    assert ds.X.shape == (len(ds), len(FEATURE_NAMES))
    np.testing.assert_array_equal(ds.X[:, :3], ds.F_hat)
    for k in np.linspace(0, len(ds) - 1, 40).astype(int):
        F, x, q = ds.F_hat[k], ds.x[k], ds.q[k]
        C = coupling_joints_from_platform(robot, x)
        np.testing.assert_allclose(robot.coupling_joints(q), C, atol=1e-9)  # q and x are one pose
        d = distance_to_line_of_action(F, x, C)
        np.testing.assert_allclose(ds.X[k, 3:6], d, atol=1e-9)
        e, n = link2_directions(robot, q)[np.argmin(d)], F[:2] / np.hypot(F[0], F[1])
        np.testing.assert_allclose(ds.X[k, 6:8], [e @ n, e[0] * n[1] - e[1] * n[0]], atol=1e-9)
    # a clamping's line of action passes (nearly) through the clamped chain's coupling joint
    clamp = ds.clamping == 1
    assert np.median(np.argmin(ds.X[clamp, 3:6], axis=1) + 1) == specs[1].chain


def test_same_seed_same_samples_and_file_metadata(two_runs, tmp_path):
    specs, ds = two_runs
    again = generate("small", seed=0, workers=1, show=False, specs=specs[:1])
    sel = ds.run == specs[0].run
    assert np.array_equal(again.X, ds.X[sel]) and np.array_equal(again.t, ds.t[sel])
    path = ds.save(tmp_path / "ds.npz")
    back = load_dataset(path)
    for col in ("X", "F_hat", "F_true", "q", "x", "first", "clamping", "chain", "config", "body", "run", "t"):
        assert np.array_equal(getattr(back, col), getattr(ds, col)), col
    m = back.metadata
    assert m["parasafe_version"] == parasafe.__version__
    assert m["seed"] == 0 and m["size"] == "small"
    assert [c["name"] for c in m["configurations"]] == [n for n, _ in CONFIGURATIONS[: SIZES["small"].configurations]]
    assert len(m["configurations"][1]["q_deg"]) == 9
    assert m["parameters"]["window"] == SIZES["small"].window and m["format"] == "parasafe contact data set 2"
    assert m["feature_names"] == list(FEATURE_NAMES) and m["bodies"] == list(BODIES)
    assert [r["seed"] for r in m["runs"]] == [s.seed for s in specs]
    s = summary(back)
    assert s["samples"] == len(ds) == s["collision"] + s["clamping"]
    assert s["chain"][str(specs[1].chain)] == s["clamping"]


def test_bad_requests_are_rejected(tmp_path):
    with pytest.raises(parasafe.InputError, match="size"):
        generate("huge")
    with pytest.raises(parasafe.InputError, match="configurations"):
        run_specs(GenerationParameters(configurations=len(CONFIGURATIONS) + 1))
    with pytest.raises(FileNotFoundError, match="parasafe dataset"):
        load_dataset(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(parasafe.InputError, match="not a parasafe data set"):
        load_dataset(tmp_path / "other.npz")


def test_ray_backend_gives_the_same_samples(two_runs):
    pytest.importorskip("ray")  # the optional `ray` extra; everything else runs without it
    specs, ds = two_runs
    on_ray = generate("small", seed=0, workers=2, backend="ray", show=False, specs=specs)
    assert [r["status"] for r in on_ray.metadata["runs"]] == ["ok", "ok"]
    assert np.array_equal(on_ray.X, ds.X) and np.array_equal(on_ray.run, ds.run)
    # any callable, in order: the closed-loop study maps a functools.partial
    assert parallel_map(partial(pow, 2), [3, 1, 2], workers=2, backend="ray", show=False) == [8, 2, 4]
