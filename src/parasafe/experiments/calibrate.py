"""``parasafe calibrate``: model corrections and detection thresholds from free-motion logs.

Input: logs of motions without contact in the documented log format (``experiments.robot_log``,
docs/results.md "log.npz"): a robot's own logger can write them, and ``parasafe run`` does. Only
the controller's own arrays are read, and only the rows in "task" mode.

The two steps are docs/estimators.md's ("parasafe calibrate"): the model
corrections by least squares on the inverse dynamics (eq. (4) with F_ext = 0), each factor applied
only where the data determine it (``_identify``); then the thresholds eps_r = floor + accel_gain
|xdd_d| + velocity_gain |xd_d| by linear programming, ``margin`` above the estimate the corrected
model would give (predicted through the estimator's ``model_error_response``, without running it
again), and the calibrated noise, ``margin`` times the largest 1 sigma the online monitor reaches.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import linprog
from scipy.signal import lfilter, savgol_filter

from ..control.detection import ThresholdSettings, noise_level
from ..control.estimators import EstimatorSettings, make_estimator
from ..errors import ConfigError, InputError
from ..model.params import RobotParams
from ..model.robot import COULOMB_SMOOTHING, Robot
from .robot_log import RobotLog, read_log

SAVGOL_WINDOW = 21  # samples (21 ms at 1 kHz): smooths the encoders' quantisation in the second derivative
SAVGOL_ORDER = 3
REST_SPEED = 3.0 * COULOMB_SMOOTHING  # rad/s: below this an active joint is in its stiction band
MARGIN_DEFAULT = 1.5  # thresholds 50 % above the worst free-motion estimate: held-out motions have heavier tails
MAX_RELATIVE_ERROR = 0.1  # a factor is applied only when its standard error is below 10 % of it
MIN_TERM_N = 0.05  # N: a term smaller than this (RMS on the platform) cannot matter for detection: not fitted
MIN_LOGS = 3  # the jackknife over logs needs at least three

# (name in the robot file's [friction], row offset in q per chain: 0 active, 1 passive, kind)
_FRICTION = (
    ("active_viscous", 0, "viscous"),
    ("active_coulomb", 0, "coulomb"),
    ("passive_viscous", 1, "viscous"),
    ("passive_coulomb", 1, "coulomb"),
)


@dataclass
class Calibration:
    """The result: factors on the robot file's parameters and the fitted thresholds."""

    estimator: str
    inertia_scale: float  # multiplies every mass and inertia (identified) or 1.0
    friction_scale: dict  # robot file key -> (3,) factors per chain (1.0 where not identified)
    identified: dict  # parameter -> (factor, standard error) of every fitted factor
    thresholds: ThresholdSettings
    samples: int
    logs: list
    free_F_hat_max: list  # (3,) the largest |F^| of the logs, as logged
    free_F_hat_max_corrected: list  # (3,) the largest |F^| the corrected model predicts
    margin: float

    def apply(self, params: RobotParams) -> RobotParams:
        """The robot file's parameters with the identified corrections."""
        s = self.inertia_scale
        changes: dict[str, np.ndarray | float] = dict(
            m1=params.m1 * s,
            m2=params.m2 * s,
            m_platform=float(params.m_platform * s),
            i1=params.i1 * s,
            i2=params.i2 * s,
            i_platform=float(params.i_platform * s),
        )
        for key, factors in self.friction_scale.items():
            changes[key] = getattr(params, key) * np.asarray(factors, float)
        return params.with_changes(**changes)

    def to_toml(self) -> str:
        th = self.thresholds

        def vec(v) -> str:
            return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"

        lines = [
            "# parasafe calibrate: model corrections and detection thresholds from free-motion logs",
            f"# logs: {', '.join(self.logs)}",
            f"# samples used: {self.samples}; margin over the worst free-motion estimate: {self.margin}",
            f"# largest |F_hat| in the logs: {vec(self.free_F_hat_max)} N, N, Nm; "
            f"with the corrections: {vec(self.free_F_hat_max_corrected)}",
            f'estimator = "{self.estimator}"',
            "",
            "[model]  # factors on the robot file's values (1.0: not identified from these logs)",
            f"inertia_scale = {self.inertia_scale:.6g}",
        ]
        lines += [f"{k}_scale = {vec(v)}" for k, v in self.friction_scale.items()]
        lines += ["", "[identified]  # factor and its standard error, for every factor fitted"]
        lines += [f'"{k}" = {vec(v)}' for k, v in self.identified.items()]
        lines += [
            "",
            "[thresholds]  # eps_r = floor + accel_gain |xdd_d| + velocity_gain |xd_d|, per axis (x, y, phi)",
            f"floor = {vec(th.floor)}  # N, N, Nm",
            f"accel_gain = {vec(th.accel_gain)}  # N per m/s^2, Nm per rad/s^2",
            f"velocity_gain = {vec(th.velocity_gain)}  # N per m/s, Nm per rad/s",
            f"noise = {vec(th.noise)}  # N, N, Nm: the calibrated noise, 1 sigma of F_hat online",
        ]
        return "\n".join(lines) + "\n"


def read_calibration(path: str | Path) -> Calibration:
    """A file written by ``parasafe calibrate`` (``Calibration.to_toml``)."""
    from ..config import load_toml, read_keys, schema_of, settings_from

    path = Path(path)
    raw = load_toml(path)
    try:
        model, th = raw["model"], raw["thresholds"]
        friction = {k: _scales(model, f"{k}_scale", path) for k, _, _ in _FRICTION if f"{k}_scale" in model}
        missing = [k for k in ("floor", "accel_gain", "velocity_gain") if k not in th]  # noise may be absent
        if missing:
            raise KeyError(f"thresholds.{missing[0]}")
        # the thresholds' own bounds and units, as a scenario's [controller.detection.thresholds]
        thresholds = settings_from(
            ThresholdSettings, read_keys(th, schema_of(ThresholdSettings), str(path), "thresholds."), None, str(path)
        )
        cal = Calibration(
            estimator=str(raw["estimator"]),
            inertia_scale=float(model["inertia_scale"]),
            friction_scale=friction,
            identified={k: tuple(v) for k, v in raw.get("identified", {}).items()},
            thresholds=thresholds,
            samples=0,
            logs=[],
            free_F_hat_max=[],
            free_F_hat_max_corrected=[],
            margin=float("nan"),
        )
    except KeyError as exc:
        raise ConfigError(str(path), str(exc.args[0]), None, "missing in the calibration file") from None
    if not (np.isfinite(cal.inertia_scale) and cal.inertia_scale > 0):
        raise ConfigError(str(path), "model.inertia_scale", cal.inertia_scale, "must be > 0")
    return cal


def _scales(model: dict, key: str, path: Path) -> tuple[float, ...]:
    """A friction factor per chain from the file's [model]: three finite numbers > 0."""
    v = model[key]
    try:
        scales = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        scales = ()
    if len(scales) != 3 or not all(np.isfinite(x) and x > 0 for x in scales):
        raise ConfigError(str(path), f"model.{key}", v, "must be 3 finite numbers > 0 (one per chain)")
    return scales


# ------------------------------------------------------------------------------------ input


def _load(source: str | Path | dict) -> RobotLog:
    log = read_log(source)
    if len(log) < 3 * SAVGOL_WINDOW:
        raise ConfigError(log.source, "t", len(log), f"too short: needs at least {3 * SAVGOL_WINDOW} samples")
    return log


def _derivatives(x: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    v = savgol_filter(x, SAVGOL_WINDOW, SAVGOL_ORDER, deriv=1, delta=h, axis=0)
    a = savgol_filter(x, SAVGOL_WINDOW, SAVGOL_ORDER, deriv=2, delta=h, axis=0)
    return v, a


@dataclass
class _Samples:
    """Per sample: the inverse-dynamics terms and the regressors of the friction factors."""

    F_m: np.ndarray  # (n, 3)
    rigid: np.ndarray  # (n, 3) M_x a + C_x xd + g_x of the file's model
    friction: np.ndarray  # (n, 3) F_fr,x of the file's model
    columns: dict  # name -> (n, 3) regressor column (the file's term of that coefficient)
    moving: np.ndarray  # (n,) bool: every active joint out of its stiction band
    xd_d: np.ndarray
    xdd_d: np.ndarray
    F_hat: np.ndarray
    log_index: np.ndarray


def _samples(robot: Robot, logs: list[RobotLog]) -> _Samples:
    p = robot.params
    parts: dict[str, list[Any]] = {
        k: [] for k in ("F_m", "rigid", "friction", "moving", "xd_d", "xdd_d", "F_hat", "log_index")
    }
    columns: dict[str, list] = {}
    for index, log in enumerate(logs):
        t = log.t
        h = float(np.median(np.diff(t)))
        v, a = _derivatives(log.x_est, h)
        vd, ad = _derivatives(log.x_d, h)
        rows = np.flatnonzero(log.task)
        rows = rows[(rows >= SAVGOL_WINDOW) & (rows < len(t) - SAVGOL_WINDOW)]  # no filter edge
        for k in rows:
            q, x = log.q_est[k], log.x_est[k]
            try:
                J_xqa = robot.jacobian_x_qa(q, x)
                J = robot.jacobian_q_x(q, x)
                M, C, g = robot.mass_matrix(q, x), robot.coriolis_matrix(q, x, v[k]), robot.gravity(q, x)
            except InputError as exc:
                raise ConfigError(log.source, "q_est / x_est", int(k), f"sample is not a closed pose ({exc})") from None
            qd = J @ v[k]
            parts["F_m"].append(np.linalg.solve(J_xqa.T, log.tau[k]))
            parts["rigid"].append(M @ a[k] + C @ v[k] + g)
            parts["friction"].append(robot.friction(q, x, v[k]))
            parts["moving"].append(bool(np.all(np.abs(qd[0::3]) > REST_SPEED)))
            parts["xd_d"].append(vd[k])
            parts["xdd_d"].append(ad[k])
            parts["F_hat"].append(log.F_hat[k])
            parts["log_index"].append(index)
            for key, offset, kind in _FRICTION:
                coef = getattr(p, key)
                for i in range(3):
                    r = 3 * i + offset
                    basis = qd[r] if kind == "viscous" else np.tanh(qd[r] / COULOMB_SMOOTHING)
                    columns.setdefault(f"{key}[{i}]", []).append(J[r] * coef[i] * basis)
    arrays = {k: np.asarray(v) for k, v in parts.items()}
    return _Samples(columns={k: np.asarray(v) for k, v in columns.items()}, **arrays)


# ------------------------------------------------------------------------------ the fits


def _lstsq(cols: list[np.ndarray], y: np.ndarray) -> np.ndarray:
    X = np.stack([c.reshape(-1) for c in cols], axis=1)
    return np.linalg.lstsq(X, y.reshape(-1), rcond=None)[0]


# (inertia factor, friction factors per robot file key, every fitted factor -> (factor, standard error))
_Fit = tuple[float, dict[str, list[float]], dict[str, tuple[float, float]]]


def _uncorrected() -> _Fit:
    """``_identify``'s answer when nothing is identified: every factor 1.0."""
    return 1.0, {key: [1.0] * 3 for key, _, _ in _FRICTION}, {}


def _identify(s: _Samples, max_relative_error: float) -> _Fit:
    """Least squares for the factors on the moving samples: (inertia, friction factors, table).

    A factor is fitted only where its term matters for detection (RMS >= ``MIN_TERM_N`` on the
    platform); its standard error comes from a jackknife over the logs (leave one log out), which
    stays honest when the residuals of one motion are correlated; it is applied only when that
    error is below ``max_relative_error`` of it and the factor lies in [1/2, 2] (a correction of
    the robot file, not a new model)."""
    sel = s.moving
    logs = np.unique(s.log_index[sel])
    if len(logs) < MIN_LOGS:
        return _uncorrected()
    candidates = {"inertia": s.rigid, **s.columns}
    names = [n for n, c in candidates.items() if np.sqrt(np.mean(c[sel] ** 2)) >= MIN_TERM_N]
    # what the fitted terms must explain: the motor wrench minus the model's other terms
    fixed = s.rigid * ("inertia" not in names) + s.friction - sum(s.columns[n] for n in names if n != "inertia")
    y = s.F_m - fixed
    theta = _lstsq([candidates[n][sel] for n in names], y[sel])
    fits = []  # jackknife: the fit with each log left out in turn
    for leave in logs:
        keep = sel & (s.log_index != leave)
        fits.append(_lstsq([candidates[n][keep] for n in names], y[keep]))
    jack = np.array(fits)
    se = np.sqrt((len(logs) - 1) / len(logs) * ((jack - jack.mean(axis=0)) ** 2).sum(axis=0))
    table = {n: (float(th), float(e)) for n, th, e in zip(names, theta, se)}
    ok = {n: th for n, (th, e) in table.items() if 0.5 <= th <= 2.0 and e <= max_relative_error * th}
    friction = {key: [ok.get(f"{key}[{i}]", 1.0) for i in range(3)] for key, _, _ in _FRICTION}
    return ok.get("inertia", 1.0), friction, table


def _fit_thresholds(F: np.ndarray, xd_d: np.ndarray, xdd_d: np.ndarray, margin: float) -> ThresholdSettings:
    """Per axis: min mean(f + ka |xdd_d| + kv |xd_d|) s.t. it is >= margin |F| at every sample."""
    fit = np.zeros((3, 3))  # per axis (x, y, phi): floor, accel gain, velocity gain
    lowest = np.array([1e-6, 0.0, 0.0])  # a floor > 0 (ThresholdSettings.floor), gains >= 0
    for j in range(3):
        A = np.stack([np.ones(len(F)), np.abs(xdd_d[:, j]), np.abs(xd_d[:, j])], axis=1)
        need = margin * np.abs(F[:, j])
        res = linprog(A.mean(axis=0), A_ub=-A, b_ub=-need, bounds=[(lo, None) for lo in lowest], method="highs")
        if not res.success:  # pragma: no cover - the floor alone is always feasible
            raise InputError(f"threshold fit failed on axis {j}: {res.message}")
        # x is None only when the solve failed (raised above); held on its bounds, so that the file
        # written reads back (read_calibration checks them)
        fit[j] = np.maximum(np.asarray(res.x, float), lowest)

    def column(c: int) -> tuple[float, float, float]:
        return (float(fit[0, c]), float(fit[1, c]), float(fit[2, c]))

    return ThresholdSettings(floor=column(0), accel_gain=column(1), velocity_gain=column(2))


def calibrate(
    logs: list[str | Path | dict],
    robot: Robot,
    estimator: EstimatorSettings = EstimatorSettings(),
    dt: float = 1e-3,
    margin: float = MARGIN_DEFAULT,
    max_relative_error: float = MAX_RELATIVE_ERROR,
    corrections: bool = True,
) -> Calibration:
    """Fit model corrections and the thresholds of ``estimator`` (the one that ran in the logs) from
    free-motion logs of ``robot`` (the controller's model: the robot file the logs were run with).
    ``corrections=False`` fits the thresholds alone (for a model error that is not systematic)."""
    if not logs:
        raise InputError("calibrate needs at least one free-motion log")
    if not (np.isfinite(margin) and margin >= 1.0):
        raise InputError(f"margin must be >= 1, got {margin!r}")
    loaded = [_load(p) for p in logs]
    s = _samples(robot, loaded)
    if len(s.F_m) == 0:
        raise InputError("no task-mode samples in the logs")
    inertia, friction, table = _identify(s, max_relative_error) if corrections else _uncorrected()
    # the corrected model's motor wrench, minus the file's: what the estimate would change by
    P_file = s.rigid + s.friction
    P_corr = (
        inertia * s.rigid
        + sum((f - 1.0) * s.columns[f"{key}[{i}]"] for key, fs in friction.items() for i, f in enumerate(fs))
        + s.friction
    )
    delta = P_corr - P_file
    est = make_estimator(estimator, dt, robot)
    F_corr = s.F_hat.copy()
    for index in range(len(loaded)):
        rows = s.log_index == index
        for j, (b, a) in enumerate(est.model_error_response()):
            F_corr[rows, j] += lfilter(b, a, delta[rows, j])
    thresholds = _fit_thresholds(F_corr, s.xd_d, s.xdd_d, margin)
    # the noise the fitted floor tolerates: its margin over the largest the online monitor sees
    noise = (margin * np.max([noise_level(lg.F_hat[lg.task], dt) for lg in loaded], axis=0)).round(4)
    thresholds = dataclasses.replace(thresholds, noise=(float(noise[0]), float(noise[1]), float(noise[2])))
    return Calibration(
        estimator=estimator.kind,
        inertia_scale=float(inertia),
        friction_scale=friction,
        identified=dict(table),
        thresholds=thresholds,
        samples=int(len(s.F_m)),
        logs=[lg.source for lg in loaded],
        free_F_hat_max=np.abs(s.F_hat).max(axis=0).round(4).tolist(),
        free_F_hat_max_corrected=np.abs(F_corr).max(axis=0).round(4).tolist(),
        margin=float(margin),
    )
