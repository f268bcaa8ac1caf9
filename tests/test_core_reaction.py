"""What the compiled core computes at a detection (src/core: line_of_action, features, classifier,
reactions, elbow_opening) against the Python reference (tests/reaction_reference.py: the package's
Python implementations before the core replaced them) and scikit-learn, at random poses and
wrenches and at the situations the controller met on the shipped scenarios
(tests/golden/detection_states.npz, written by scripts/record_detection_states.py).

Tolerances, and why: the core performs the reference's operations in the same order; NumPy's BLAS
sums some dot products in another order, so results agree to a few ulps of the inputs' magnitudes
(TOL). The elbow-opening step chains up to ~20 linear solves and inverse kinematics, each such
difference carried along and amplified by the solves' conditioning (STEP_TOL; measured 1.6e-14 m
and rad on 900 random steps). The classifiers' probabilities: 1e-12, as the Python stack against
scikit-learn (the scaler folded into the first layer changes the rounding, not the map)."""

from __future__ import annotations

import json
import math
import zlib
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest

import parasafe
import reaction_reference as ref
from helpers import random_poses, run_cpp_test, sklearn_pipeline
from parasafe import _core
from parasafe.contact.classify import Classification, OracleClassifier
from parasafe.contact.elbow_opening import Margins, note_text, opening_step, within
from parasafe.contact.features import FEATURE_NAMES, contact_features
from parasafe.contact.fnn import CORE_WEIGHTS, FNNClassifier, core_weights, default_model_dir, load_classifier
from parasafe.control.planner import ReactionSettings
from parasafe.control.supervisor import SupervisorSettings
from parasafe.control.trajectory import REACTION_LIMITS_DEFAULT, MotionLimits
from reference.reactions import STRATEGIES, ReactionContext, _acceleration_capacity, elbow_opening_plan
from reference.reactions import motor_limited as py_motor_limited

TOL = 1e-12
STEP_TOL = 1e-10
P_TOL = 1e-12
ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden" / "detection_states.npz"


def _random_wrench(rng: np.random.Generator) -> np.ndarray:
    return rng.normal(0.0, 20.0, 3) * [1.0, 1.0, 0.1]


@pytest.fixture(scope="module")
def situations(robot):
    """The recorded situations: (record, Python ModelState rebuilt from the measured state)."""
    g = np.load(GOLDEN)
    out = []
    for k, rec in enumerate(json.loads(str(g["index"]))):
        qd_a = np.linalg.solve(g["J_xqa"][k], g["xd"][k])
        st = robot.update_unchecked(g["qa"][k], qd_a, g["x"][k])
        np.testing.assert_allclose(st.x, g["x"][k], atol=1e-12)  # the recorded pose, rebuilt
        arrays = {name: g[name][k] for name in ("F_hat", "task_pose", "p_chain")}
        out.append((rec, arrays, st))
    return out


# ----------------------------------------------------------------------------- line of action


def test_line_of_action_equals_the_reference_to_the_bit(robot, poses):
    """Eq. (13)-(16), (20): the same operations, so the same bits, also below F_MIN (no direction)
    and for a zero elbow rate (sgn 0: no opening)."""
    rng = np.random.default_rng(1)
    for k, (x, q) in enumerate(poses[:60]):
        F = _random_wrench(rng) * (1e-10 if k % 10 == 0 else 1.0)
        C = robot.coupling_joints(q)
        np.testing.assert_array_equal(_core.minimal_lever(F[:2], F[2]), ref.minimal_lever(F[:2], F[2]))
        np.testing.assert_array_equal(_core.direction(F[:2]), ref.direction(F[:2]))
        np.testing.assert_array_equal(_core.coupling_distances(F, x, C), ref.coupling_distances(F, x, C))
        np.testing.assert_array_equal(_core.retraction_target(x, F, 0.05), ref.retraction_target(x, F, 0.05))
        for rate in (rng.normal(), 0.0):
            assert _core.opening_target(x[2], rate, -0.087) == ref.opening_target(x[2], rate, -0.087)
        J = robot.jacobian_q_x(q, x)
        for chain in (1, 2, 3):
            np.testing.assert_array_equal(
                _core.clamping_angle_gradient(J, chain), ref.clamping_angle_gradient(J, chain)
            )
            assert _core.elbow_angle_rate(J, chain) == ref.elbow_angle_rate(J, chain)
    assert np.all(_core.direction(np.array([3e-10, -4e-10])) == 0.0)  # |f| = 5e-10 N < F_MIN


# ----------------------------------------------------------------------------- features


def test_features_equal_the_reference_at_random_poses_and_wrenches(robot, poses):
    rng = np.random.default_rng(2)
    for x, q in poses[:150]:
        F, xd = _random_wrench(rng), rng.normal(0.0, 0.3, 3)
        J = robot.jacobian_q_x(q, x)
        expected = ref.contact_features(robot, F, q, x, xd)
        np.testing.assert_allclose(_core.contact_features(robot.core, q, x, J, F, xd), expected, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(contact_features(robot, F, q, x, xd), expected, rtol=TOL, atol=TOL)
        at_rest = contact_features(robot, F, q, x)
        assert at_rest[-1] == 0.0 and not math.copysign(1.0, at_rest[-1]) < 0  # None: at rest, +0.0
        np.testing.assert_allclose(at_rest, ref.contact_features(robot, F, q, x), rtol=TOL, atol=TOL)
    q, x = poses[0][1], poses[0][0]
    zero = contact_features(robot, np.zeros(3), q, x)  # no force: no direction, every d = 0
    np.testing.assert_array_equal(zero, ref.contact_features(robot, np.zeros(3), q, x))


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_chain_at_its_type1_singularity_gives_zeros(robot, poses, chain):
    """A chain whose force rows of J_qx are parallel (det < 1e-9: its type-I singularity) has no
    hypothesis: its torques and residual are NaN / inf in the chain frame and 0 in the features
    (also in the nearest-chain block when it is the nearest), the other chains unchanged."""
    rng = np.random.default_rng(chain)
    i = chain - 1
    for x, q in poses[:10]:
        J = robot.jacobian_q_x(q, x).copy()
        J[3 * i + 1, :2] = 0.5 * J[3 * i, :2]  # qp_i's force row parallel to qa_i's
        F = _random_wrench(rng)
        frame = _core.chain_frame_features(robot.core, q, J, F)
        expected = ref.chain_frame_features(robot, F, q, x, J)
        np.testing.assert_allclose(frame, expected, rtol=TOL, atol=TOL, equal_nan=True)
        assert np.isnan(frame[i, 2:4]).all() and np.isinf(frame[i, 4])
        z = _core.contact_features(robot.core, q, x, J, F, np.zeros(3))
        np.testing.assert_allclose(z, ref.contact_features(robot, F, q, x, np.zeros(3), J=J), rtol=TOL, atol=TOL)
        assert np.all(np.isfinite(z))
        block = z[_core.CHAIN_FRAMES_AT + 5 * i :][:5]
        np.testing.assert_array_equal(block[2:], 0.0)
        np.testing.assert_allclose(block[:2], frame[i, :2], rtol=TOL, atol=TOL)  # the force's split is defined


def test_features_equal_the_reference_at_the_recorded_detections(robot, situations):
    for _, a, st in situations:
        expected = ref.contact_features(robot, a["F_hat"], st.q, st.x, st.xd)
        np.testing.assert_allclose(_core.contact_features_of_state(st.core, a["F_hat"]), expected, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(contact_features(robot, a["F_hat"], st.q, st.x, st.xd), expected, rtol=TOL, atol=TOL)


# ----------------------------------------------------------------------------- classifiers


@pytest.fixture(scope="module")
def shipped():
    """(the package's classifier, the reference stack, scikit-learn's pipelines and their columns)"""
    clf = load_classifier()
    meta = json.loads((default_model_dir() / "model.json").read_text())
    with np.load(default_model_dir() / "weights.npz") as arrays:
        pipes = {k: sklearn_pipeline(arrays, meta["networks"][k], k) for k in ("clamping", "chain")}
    cols = {k: [FEATURE_NAMES.index(f) for f in meta["networks"][k]["features"]] for k in pipes}
    return clf, ref.ReferenceStack(default_model_dir(), FEATURE_NAMES), pipes, cols


def _inputs(robot, situations) -> np.ndarray:
    """Features of random wrenches at random poses, of the recorded detections, and random vectors
    over 30x the scaler's spread (saturated units)."""
    rng = np.random.default_rng(3)
    X = [
        ref.contact_features(robot, _random_wrench(rng), q, x, rng.normal(0, 0.3, 3))
        for x, q in random_poses(robot, 150, seed=4)
    ]
    X += [ref.contact_features(robot, a["F_hat"], st.q, st.x, st.xd) for _, a, st in situations]
    X = np.array(X)
    spread = X.std(axis=0) + 1e-3
    return np.vstack([X, X.mean(axis=0) + 30.0 * spread * rng.normal(size=(100, X.shape[1]))])


def test_the_core_classifier_equals_scikit_learn_and_the_python_stack(robot, situations, shipped):
    clf, stack, pipes, cols = shipped
    X = _inputs(robot, situations)
    ref_p = {k: pipes[k].predict_proba(X[:, cols[k]]) for k in pipes}
    ref_y = {k: pipes[k].predict(X[:, cols[k]]) for k in pipes}
    clamp_col = list(pipes["clamping"]["mlp"].classes_).index(1)
    P0, P1 = clf.core.probabilities(X)
    np.testing.assert_allclose(P0, ref_p["clamping"], rtol=0, atol=P_TOL)
    np.testing.assert_allclose(P1, ref_p["chain"], rtol=0, atol=P_TOL)
    s_clamp, s_chain = stack.predict_proba(X)
    np.testing.assert_allclose(P0[:, clamp_col], s_clamp, rtol=0, atol=P_TOL)
    np.testing.assert_allclose(P1, s_chain, rtol=0, atol=P_TOL)
    chains = np.array(clf.classes["chain"])
    for z, pc, pch, yc, ych in zip(X, ref_p["clamping"], ref_p["chain"], ref_y["clamping"], ref_y["chain"]):
        c = clf.core.classify(z)
        assert c.clamping == bool(yc) and abs(c.p_clamping - pc[clamp_col]) < P_TOL
        assert c.chain == (ych if c.clamping else 0)
        np.testing.assert_allclose(c.p_chain[chains - 1], pch, rtol=0, atol=P_TOL)
        assert c.chain == 0 or c.chain == chains[int(np.argmax(c.p_chain[chains - 1]))]
    assert 0.0 < P0[:, clamp_col].min() and P0[:, clamp_col].max() < 1.0  # e^a neither overflowed nor vanished


def test_the_recorded_answers_are_reproduced(situations, shipped):
    """At the recorded detections the classifiers answer what the controller logged (a release
    carries the answer of the detection before it, not one of its own)."""
    clf = shipped[0]
    for rec, a, st in situations:
        if not rec["classified"] or rec["release_chain"] is not None:
            continue
        c = clf.classify(_core.contact_features_of_state(st.core, a["F_hat"]))
        assert (c.clamping, c.chain) == (rec["clamping"], rec["classified_chain"]), rec
        assert c.p_clamping == pytest.approx(rec["p_clamping"], abs=1e-9)
        np.testing.assert_allclose(c.p_chain, a["p_chain"], atol=1e-9)


def test_the_oracle_gives_its_fixed_answer():
    for clamping, chain in ((True, 2), (True, 0), (False, 0), (False, 3)):
        c = _core.OracleClassifier(clamping, chain).classify()
        py = OracleClassifier("clamping" if clamping else "collision", chain or None).classify(np.zeros(29))
        assert (c.clamping, c.chain, c.p_clamping) == (clamping, chain if clamping else 0, 1.0 if clamping else 0.0)
        assert (py.clamping, py.chain or 0, py.p_clamping) == (c.clamping, c.chain, c.p_clamping)


def test_the_shipped_weights_file_is_the_export_of_the_shipped_model():
    """Regenerated by `parasafe train --export-only src/parasafe/data/classifier`."""
    shipped_bytes = (default_model_dir() / CORE_WEIGHTS).read_bytes()
    assert shipped_bytes == core_weights(default_model_dir())
    assert shipped_bytes[:8] == _core.FNN_MAGIC
    assert int.from_bytes(shipped_bytes[8:12], "little") == _core.FNN_VERSION
    data = np.random.default_rng(0).integers(0, 256, 1000, dtype=np.uint8).tobytes()
    assert _core.crc32(data) == zlib.crc32(data) and _core.crc32(shipped_bytes[:-4]) == zlib.crc32(shipped_bytes[:-4])


def _with_crc(content: bytes) -> bytes:
    return content + zlib.crc32(content).to_bytes(4, "little")


def _status(data: bytes) -> _core.FnnStatus:
    clf = _core.FnnClassifier()
    r = clf.parse(data)
    assert clf.loaded == r.ok() and (r.ok() or r.detail)
    return r.status


def test_damaged_weights_files_are_refused_with_their_status(tmp_path):
    good = core_weights(default_model_dir())
    S = _core.FnnStatus
    assert _status(good) == S.OK
    assert _status(b"PK\x03\x04" + good[4:]) == S.BAD_MAGIC
    assert _status(_with_crc(good[:8] + (2).to_bytes(4, "little") + good[12:-4])) == S.BAD_VERSION
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0x10
    assert _status(bytes(flipped)) == S.BAD_CHECKSUM
    assert _status(good[:-1000]) == S.BAD_CHECKSUM  # cut: damaged or truncated
    assert _status(_with_crc(good[:-1004])) == S.TRUNCATED
    assert _status(_with_crc(good[:-4] + b"\0\0")) == S.TRAILING_BYTES
    # the classifier keeps what it had when a load fails
    clf = _core.FnnClassifier()
    assert clf.parse(good).ok() and not clf.parse(good[:100]).ok() and clf.loaded
    # one line naming the file, from the package
    model = tmp_path / "m"
    model.mkdir()
    (model / "model.json").write_text((default_model_dir() / "model.json").read_text())
    (model / CORE_WEIGHTS).write_bytes(bytes(flipped))
    with pytest.raises(parasafe.InputError) as e:
        FNNClassifier(model)
    assert (
        str(e.value).startswith(str(model / CORE_WEIGHTS)) and "checksum" in str(e.value) and "\n" not in str(e.value)
    )


def _edited(tmp_path: Path, edit) -> bytes:
    """The core's file of the shipped model after ``edit(meta, arrays)``."""
    meta = json.loads((default_model_dir() / "model.json").read_text())
    with np.load(default_model_dir() / "weights.npz") as a:
        arrays = dict(a)
    edit(meta, arrays)
    d = tmp_path / f"m{len(list(tmp_path.iterdir()))}"
    d.mkdir()
    (d / "model.json").write_text(json.dumps(meta))
    np.savez(d / "weights.npz", **arrays)
    return core_weights(d)


def test_malformed_networks_are_refused_with_their_status(tmp_path):
    S = _core.FnnStatus
    n_chain = json.loads((default_model_dir() / "model.json").read_text())["networks"]["chain"]["n_layers"]

    def features(i, name):
        return lambda m, a: m["networks"]["clamping"]["features"].__setitem__(i, name)

    cases = {
        S.UNKNOWN_FEATURE: features(0, "f_z"),
        S.DUPLICATE_FEATURE: features(1, "f_x"),
        S.BAD_CLASSES: lambda m, a: m["networks"]["chain"].__setitem__("classes", [1, 2, 4]),
        S.BAD_OUTPUT: lambda m, a: m["networks"]["chain"].__setitem__("output", "logistic"),
        S.NON_FINITE: lambda m, a: a["chain_W1"].__setitem__((0, 0), np.nan),
        S.BAD_SCALE: lambda m, a: a["clamping_scale"].__setitem__(2, 0.0),
        S.BAD_SHAPE: lambda m, a: a.__setitem__("chain_W1", a["chain_W1"][1:]),
        S.TOO_LARGE: lambda m, a: a.__setitem__(f"chain_W{n_chain - 1}", 1e3 * a[f"chain_W{n_chain - 1}"]),
    }
    for status, edit in cases.items():
        assert _status(_edited(tmp_path, edit)) == status, status
    with pytest.raises(parasafe.InputError, match="activation 'relu'"):
        _edited(tmp_path, lambda m, a: m["networks"]["clamping"].__setitem__("activation", "relu"))


# ----------------------------------------------------------------------------- reactions


def _contexts(rec, a, st, robot, clf):
    """The Python and the core's ReactionContext of a recorded situation (the classifiers asked
    where the controller did not: every strategy gets an answer)."""
    if rec["classified"]:
        c = Classification(rec["clamping"], rec["classified_chain"], rec["p_clamping"], tuple(a["p_chain"]))
    else:
        c = clf.classify(contact_features(robot, a["F_hat"], st.q, st.x, st.xd))
    py = ReactionContext(
        t=rec["t"],
        F_hat=a["F_hat"],
        st=st,
        robot=robot,
        task_pose=a["task_pose"],
        distance=rec["distance"],
        opening_angle=rec["opening_angle"],
        classification=c,
        chain=rec["chain"],
        squeeze=rec["squeeze"],
        elbow_opening_angle=rec["elbow_opening_angle"],
        clearance=rec["clearance"],
        margins=Margins(**rec["margins"]),
    )
    core = _core.ReactionContext()
    for name in ("t", "F_hat", "task_pose", "distance", "opening_angle", "squeeze", "elbow_opening_angle", "clearance"):
        setattr(core, name, getattr(py, name))
    core.has_classification = True
    core.classification = _core.Classification(c.clamping, c.chain or 0, c.p_clamping, np.asarray(c.p_chain))
    core.chain = py.chain or 0
    core.margins = py.margins.core()
    return py, core


def _assert_same_plan(core_plan, py_plan, tol: float):
    assert _core.executed_name(core_plan.name) == str(py_plan.name)
    assert core_plan.zero_g == (py_plan.target is None)
    if py_plan.target is not None:
        np.testing.assert_allclose(core_plan.target, py_plan.target, rtol=0, atol=tol)
    assert [f"{n.t:.3f} s: {note_text(n)}" for n in core_plan.notes] == py_plan.notes


def test_every_strategy_plans_as_the_python_one_at_the_recorded_detections(robot, situations, shipped):
    """Each strategy at each recorded situation, with its chain, without one (a collision answer)
    and as a squeeze; and every recorded release (the elbow opening of the chain found loaded)."""
    clf = shipped[0]
    planned = set()
    for k, (rec, a, st) in enumerate(situations):
        py, core = _contexts(rec, a, st, robot, clf)
        variants = [(py, core)]
        for chain, squeeze in ((None, False), (1 + k % 3, True)):
            p2 = replace(py, chain=chain, squeeze=squeeze)
            c2 = _contexts(rec, a, st, robot, clf)[1]
            c2.chain, c2.squeeze = chain or 0, squeeze
            variants.append((p2, c2))
        for p_ctx, c_ctx in variants:
            for name, strategy in STRATEGIES.items():
                if not strategy.reacts:
                    continue
                core_plan = _core.plan_reaction(_core.strategy_from_name(name), robot.core, st.core, c_ctx)
                py_plan = strategy().plan(p_ctx)
                tol = STEP_TOL if "elbow_opening" in str(py_plan.name) else TOL
                _assert_same_plan(core_plan, py_plan, tol)
                planned.add(str(py_plan.name))
        if rec["release_chain"] is not None:
            core_plan = _core.elbow_opening_plan(robot.core, st.core, core, rec["release_chain"])
            _assert_same_plan(core_plan, elbow_opening_plan(py, rec["release_chain"]), STEP_TOL)
    assert planned == {
        "zero_g",
        "retraction",
        "structure_opening",
        "retraction+structure_opening",
        "elbow_opening",
        "hold",
    }
    assert not _core.reacts(_core.Strategy.NONE) and _core.needs_chain(_core.Strategy.AUTO)


def test_motor_limited_equals_the_python_one(robot, poses):
    rng = np.random.default_rng(5)
    L = REACTION_LIMITS_DEFAULT
    core_limits = _core.MotionLimits(*(np.asarray(v, float) for v in (L.velocity, L.acceleration, L.jerk)))
    limit = robot.params.torque_limit
    for k, (x, q) in enumerate(poses[:60]):
        qd_a = rng.normal(0.0, 2.0 if k % 2 else 0.2, 3)  # fast ones leave the motors little
        st = robot.update_unchecked(q[0::3].copy(), qd_a, x)
        for u in (rng.normal(size=3), np.array([1.0, 0.0, 0.0])):
            cap = 0.6 * limit
            assert _core.acceleration_capacity(st.core, u, cap) == pytest.approx(
                _acceleration_capacity(st, u, cap), rel=TOL, abs=TOL
            )
        for direction in (rng.normal(0.0, 0.05, 3), np.zeros(3), None):
            py = py_motor_limited(L, st, limit, 0.6, direction)
            core = _core.motor_limited(
                core_limits, st.core, limit, 0.6, np.zeros(3) if direction is None else direction
            )
            for f in ("velocity", "acceleration", "jerk"):
                np.testing.assert_allclose(getattr(core, f), getattr(py, f), rtol=TOL, atol=0)


def test_the_configs_carry_the_settings_fields_by_name():
    """ReactionConfig and Margins are filled from the Python settings field by field, by name: every
    field exists on both sides and keeps its value."""
    s = ReactionSettings()
    cfg = _core.ReactionConfig()
    for f in fields(ReactionSettings):
        value = getattr(s, f.name)
        if isinstance(value, MotionLimits):
            value = _core.MotionLimits(
                *(np.asarray(v, float) for v in (value.velocity, value.acceleration, value.jerk))
            )
        setattr(cfg, f.name, value)
        got = getattr(cfg, f.name)
        if f.name == "limits":
            np.testing.assert_array_equal(got.acceleration, s.limits.acceleration)
        else:
            assert got == value, f.name
    public = {n for n in dir(cfg) if not n.startswith("_")}
    assert public == {f.name for f in fields(ReactionSettings)}
    m = SupervisorSettings().margins()
    core = m.core()
    assert {n for n in dir(core) if not n.startswith("_")} == {f.name for f in fields(Margins)}
    assert all(getattr(core, f.name) == getattr(m, f.name) for f in fields(Margins))
    assert ref.with_room(m) == m.with_room()


# ----------------------------------------------------------------------------- the elbow-opening step

# the most one step can cost (elbow_opening.hpp): attempts x (1 + MAX_INCREMENTS) linear steps, each
# at most C(5,1) + C(5,2) + C(5,3) = 25 subset solves; attempts x (1 + MAX_INCREMENTS + PATH_SAMPLES) + 1
# inverse kinematics (322 and 351)
ATTEMPTS = _core.MAX_HALVINGS + 1
MAX_LINEAR_STEPS = ATTEMPTS * (1 + _core.MAX_INCREMENTS)
MAX_IK = ATTEMPTS * (1 + _core.MAX_INCREMENTS + _core.PATH_SAMPLES) + 1


def _assert_same_step(robot, q, x, chain, angle, clearance, margins):
    increments: list[int] = []
    target, opened, away, notes = ref.opening_step(robot, q, x, chain, angle, clearance, margins, increments)
    step = _core.opening_step(robot.core, q, x, chain, angle, clearance, margins.core())
    assert [note_text(n) for n in step.notes] == notes
    assert step.found == (target is not None) and step.halvings == sum("halved" in n for n in notes)
    if target is not None:
        np.testing.assert_allclose(step.target, target, rtol=0, atol=STEP_TOL)
        assert abs(step.opening - opened) < STEP_TOL and abs(step.link1_away - away) < STEP_TOL
    w = step.work
    assert w.attempts == step.halvings + step.found
    assert w.linear_steps <= MAX_LINEAR_STEPS and w.inverse_kinematics <= MAX_IK and w.subsets <= 25 * w.linear_steps
    if all("no step" not in n and "inverse kinematics" not in n for n in notes):
        # every attempt built its whole step: one linear step for the first order, one per increment
        assert w.linear_steps == sum(1 + n for n in increments)
    py = opening_step(robot, q, x, chain, angle, clearance, margins)  # the package's, through the core
    assert py.notes == notes and (py.target is None) == (target is None)
    return step


def test_the_elbow_opening_equals_the_reference_at_the_recorded_detections(robot, situations):
    n = 0
    for k, (rec, _, st) in enumerate(situations):
        named = rec["release_chain"] or rec["chain"]
        if named:
            chains = [named]  # the chain the controller opened
        elif rec["classified"]:
            chains = [1, 2, 3]  # a clamping answered as a collision: every chain's opening
        else:
            chains = [1 + k % 3]  # a collision: one chain's opening from that pose
        for chain in chains:
            _assert_same_step(
                robot, st.q, st.x, chain, rec["elbow_opening_angle"], rec["clearance"], Margins(**rec["margins"])
            )
            n += 1
    assert n >= 20


def test_the_elbow_opening_equals_the_reference_at_random_poses(robot, poses):
    """Random poses, every chain, a small and a large opening; halved steps near the workspace's
    edge (phi 38 deg). The angles are no multiples of the 2 deg increment: where the opening
    constraint binds, the step's first-order opening equals the angle to rounding, and for a
    multiple of INCREMENT the number of increments, ceil(opening / INCREMENT), is decided by that
    rounding (either implementation may take one more)."""
    m = SupervisorSettings().margins()
    done = halved = 0
    for k, (x, q) in enumerate(poses[100:112]):
        for chain in (1, 2, 3):
            step = _assert_same_step(robot, q, x, chain, np.deg2rad(3.0 if k % 2 else 11.0), 0.008, m)
            done += step.found
            halved += step.halvings > 0
    x = np.array([0.0, 0.0, np.deg2rad(38.0)])
    for chain in (1, 2, 3):
        step = _assert_same_step(robot, robot.inverse_kinematics(x), x, chain, np.deg2rad(19.0), 0.008, m)
        halved += step.halvings > 0
    assert done >= 25 and halved >= 3


def test_the_pieces_of_the_step_equal_the_reference(robot, poses):
    """The constraints, the active-set QP (also with two parallel rows, as link 1's two faces are,
    and infeasible ones) and the limit check, piece by piece."""
    rng = np.random.default_rng(6)
    w = np.array([1.0, 1.0, 0.107**2])
    m = SupervisorSettings().margins().with_room()
    borderline = 0
    for x, q in poses[:20]:
        for chain in (1, 2, 3):
            rows, rhs = ref.constraints(robot, q, x, chain, 0.05, 0.003)
            why, c_rows, c_rhs = _core.opening_constraints(robot.core, q, x, chain, 0.05, 0.003)
            assert why == _core.Violation.NONE
            np.testing.assert_allclose(c_rows, rows, rtol=TOL, atol=TOL)
            np.testing.assert_array_equal(c_rhs, rhs)
            a, b = rows[1], rows[2]  # link 1's faces at both levers: one direction
            assert np.linalg.norm(np.cross(a, b)) < 1e-12 * np.linalg.norm(a) * np.linalg.norm(b)
            np.testing.assert_allclose(
                _core.min_norm_with_inequalities(rows, rhs, w),
                ref.min_norm_with_inequalities(rows, rhs, w),
                rtol=1e-11,
                atol=1e-14,
            )
        for _ in range(10):
            R, b = rng.normal(size=(5, 3)), rng.normal(size=5)
            R[3] = 2.0 * R[2]
            expected = ref.min_norm_with_inequalities(R, b, w)
            got = _core.min_norm_with_inequalities(R, b, w)
            if (got is None) != (expected is None):
                # a candidate whose feasibility the rounding decides: one of its rows is met only to
                # within the 1e-12 (1 + |rhs|) tolerance (an ill-conditioned active set)
                dx = expected if expected is not None else got
                slack = R @ dx - b + 1e-12 * (1.0 + np.abs(b))
                assert slack.min() < 1e-10, (R, b)
                borderline += 1
            elif expected is not None:
                np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-14)
        for far in (x, x * [3.0, 3.0, 1.0], x + [0.0, 0.0, 0.5]):
            assert within(robot, far, m) == ref.within(robot, far, m)
    assert borderline <= 4  # of 200
    infeasible = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert _core.min_norm_with_inequalities(infeasible, np.array([1.0, 1.0]), w) is None


def test_the_step_in_slices_is_the_whole_step(robot, poses):
    """OpeningStepper makes one attempt per call, each within one attempt's bound (1 + MAX_INCREMENTS
    linear steps, 1 + MAX_INCREMENTS + PATH_SAMPLES + 1 inverse kinematics), at most MAX_HALVINGS + 1
    calls, and ends with opening_step's result."""
    m = SupervisorSettings().margins().core()
    cases = [(x, q, np.deg2rad(3.0)) for x, q in poses[:5]]
    x = np.array([0.0, 0.0, np.deg2rad(38.0)])
    cases.append((x, robot.inverse_kinematics(x), np.deg2rad(19.0)))  # halved to the end
    for x, q, angle in cases:
        for chain in (1, 2, 3):
            whole = _core.opening_step(robot.core, q, x, chain, angle, 0.008, m)
            stepper = _core.OpeningStepper()
            stepper.start(robot.core, q, x, chain, angle, 0.008, m)
            calls, before = 0, stepper.result().work
            while not stepper.done:
                stepper.step()
                calls += 1
                w = stepper.result().work
                assert w.linear_steps - before.linear_steps <= 1 + _core.MAX_INCREMENTS
                assert w.inverse_kinematics - before.inverse_kinematics <= 2 + _core.MAX_INCREMENTS + _core.PATH_SAMPLES
                before = w
            got = stepper.result()
            assert calls == whole.work.attempts <= ATTEMPTS and got.found == whole.found
            np.testing.assert_array_equal(got.target, whole.target)
            assert [note_text(n) for n in got.notes] == [note_text(n) for n in whole.notes]
            assert stepper.step()  # done: nothing more to do


def test_an_absurd_opening_is_refused_within_the_bound(robot, poses):
    """An opening far beyond the settings' bound (89 deg at most) needs more increments than the
    core allows: refused as too large and halved, with the work still within the stated bound."""
    x, q = poses[0]
    step = _core.opening_step(robot.core, q, x, 1, np.deg2rad(170.0), 0.008, SupervisorSettings().margins().core())
    assert step.notes[0].code == _core.NoteCode.OPENING_HALVED and step.notes[0].i == _core.Violation.STEP_TOO_LARGE
    assert step.work.linear_steps <= MAX_LINEAR_STEPS and step.work.inverse_kinematics <= MAX_IK


def test_the_per_detection_functions_allocate_nothing():
    """src/core/tests/test_reaction_no_heap.cpp, built against the core's sources: a replaced
    operator new counts the heap allocations of the features, both classifiers, every strategy's
    plan, the elbow-opening step and motor_limited at 500 poses of the bench (none), and counts
    one it makes itself (the counter works)."""
    done = run_cpp_test("test_reaction_no_heap", str(default_model_dir() / CORE_WEIGHTS))
    assert done.returncode == 0 and " 0 heap allocations" in done.stdout, done.stdout + done.stderr
