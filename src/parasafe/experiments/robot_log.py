"""A run's log as a robot's logger writes it: the arrays of ``log.npz`` (docs/results.md) that
calibration reads, checked and typed.

Only what a robot's controller has itself is read (encoders' forward kinematics, motor torques, the
commanded pose, the estimate, the mode); the twin's truth (``x``, ``F_true``, the force sensor) is
not needed, so the logs of a real robot and of ``parasafe run`` read the same way. One row per
control cycle; extra arrays are ignored.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..control.modes import MODE_LIST, Mode
from ..errors import ConfigError

# array -> (columns, unit, meaning); the full table is docs/results.md, "log.npz"
ARRAYS = {
    "t": (None, "s", "sample time"),
    "q_est": (9, "rad", "joint angles of the controller's forward kinematics [qa1, qp1, qc1, ..., qc3]"),
    "x_est": (3, "m, m, rad", "platform pose of the controller's forward kinematics"),
    "tau": (3, "Nm", "motor torques (on a robot: read back from the drives)"),
    "x_d": (3, "m, m, rad", "the commanded (desired) pose"),
    "F_hat": (3, "N, N, Nm", "the estimator's external wrench on the platform coordinates"),
}
# optional: ``mode`` (n,) indices into ``modes`` (the mode names; default: control.modes.MODE_LIST)


@dataclass(frozen=True)
class RobotLog:
    source: str  # the file, or "<log>" for one in memory
    t: np.ndarray
    q_est: np.ndarray
    x_est: np.ndarray
    tau: np.ndarray
    x_d: np.ndarray
    F_hat: np.ndarray
    task: np.ndarray  # (n,) bool: the rows in task mode (all rows when the log has no mode)

    def __len__(self) -> int:
        return len(self.t)


def read_log(source: str | Path | Mapping) -> RobotLog:
    """A log.npz file, a directory holding one, or a mapping of its arrays (a log in memory).
    Raises ConfigError naming the file, the array and what is wrong with it."""
    if isinstance(source, Mapping):
        return _checked({k: np.asarray(v) for k, v in source.items()}, "<log>")
    path = Path(source)
    if path.is_dir():
        path = path / "log.npz"
    if not path.exists():
        raise ConfigError(str(path), "<file>", None, "no such log (a log.npz or a directory holding one)")
    with np.load(path, allow_pickle=False) as z:
        return _checked({k: np.asarray(z[k]) for k in z.files}, str(path))


def _checked(arrays: dict, source: str) -> RobotLog:
    missing = [k for k in ARRAYS if k not in arrays]
    if missing:
        raise ConfigError(source, ", ".join(missing), None, f"missing in the log (needs {', '.join(ARRAYS)})")
    n = len(arrays["t"])
    for k, (cols, _, _) in ARRAYS.items():
        shape = (n,) if cols is None else (n, cols)
        if arrays[k].shape != shape or not np.all(np.isfinite(arrays[k])):
            raise ConfigError(source, k, list(arrays[k].shape), f"must be finite numbers of shape {shape}")
    return RobotLog(source=source, **{k: arrays[k].astype(float) for k in ARRAYS}, task=_task_rows(arrays, source))


def _task_rows(arrays: dict, source: str) -> np.ndarray:
    n = len(arrays["t"])
    if "mode" not in arrays:
        return np.ones(n, bool)
    names = [str(m) for m in arrays["modes"]] if "modes" in arrays else [str(m) for m in MODE_LIST]
    mode = arrays["mode"]
    if mode.shape != (n,) or not np.all((mode >= 0) & (mode < len(names))):
        raise ConfigError(source, "mode", list(mode.shape), f"must be ({n},) indices into modes {names}")
    if str(Mode.TASK) not in names:
        raise ConfigError(source, "modes", names, f"names no {Mode.TASK} mode")
    return mode == names.index(str(Mode.TASK))
