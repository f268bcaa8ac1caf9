"""One run's log from the bridge's two halves, and its bridge.json.

The twin's rows are the lock-step run's (``sim.runner.GroundTruthLog``: row k is sample k and the
torque applied from it on). The controller's records join them by the measurement's sequence
number: row k gets what the controller computed from sample k (its pose estimate, x_d, F^, mode).
A sample the controller never used (lost, late or after its death) keeps the previous row's
values, and ``fresh`` says so. What the controller's command does not carry (q_est, xd_est,
eps_r_t) is NaN until the compiled controller's log record does.
"""

from __future__ import annotations

import numpy as np

MODE_TASK = 0  # control.modes: the index of "task" in sim.runner.MODES


def merge_logs(twin: dict[str, np.ndarray], records: np.ndarray) -> dict[str, np.ndarray]:
    """The run's log: the twin's arrays plus the controller's per row (module docstring)."""
    log = dict(twin)
    n = len(twin["t"])
    seq = np.asarray(twin["seq"], np.int64)
    fresh = records[records["fresh"] == 1] if len(records) else records
    index = {int(s): i for i, s in enumerate(fresh["seq"])} if len(fresh) else {}
    rows = np.array([index.get(int(s), -1) for s in seq], np.int64)
    used = rows >= 0
    # forward fill: a row without its own controller cycle shows what the controller said last
    last = np.maximum.accumulate(np.where(used, np.arange(n), -1)) if n else np.zeros(0, np.int64)
    src = np.where(last >= 0, rows[np.maximum(last, 0)], -1)
    have = src >= 0
    for key, field in (("x_est", "x"), ("x_d", "x_d"), ("F_hat", "F_hat")):
        a = np.full((n, 3), np.nan)
        if have.any():
            a[have] = fresh[field][src[have]]
        log[key] = a
    mode = np.full(n, MODE_TASK, np.int8)
    if have.any():
        mode[have] = fresh["mode"][src[have]]
    log["mode"] = mode
    log["q_est"] = np.full((n, 9), np.nan)
    log["xd_est"] = np.full((n, 3), np.nan)
    log["eps_r_t"] = np.full((n, 3), np.nan)
    log["fresh"] = used
    latency = np.full(n, np.nan)
    if used.any():
        latency[used] = (fresh["start_ns"][rows[used]] - twin["send_ns"][used]) * 1e-3
    latency[:1] = np.nan  # sample 0 waits for the controller's loop to start (docs/protocol.md, "The session")
    log["latency_us"] = latency  # the twin's send to the controller's cycle start (one host only)
    return log


def percentiles(values: np.ndarray) -> dict[str, float | None]:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not v.size:
        return {"median": None, "p99": None, "p99.9": None, "max": None}
    q = np.percentile(v, [50, 99, 99.9])
    return {
        "median": round(float(q[0]), 1),
        "p99": round(float(q[1]), 1),
        "p99.9": round(float(q[2]), 1),
        "max": round(float(v.max()), 1),
    }


def bridge_summary(control: dict | None, twin: dict, log: dict[str, np.ndarray], faults: dict) -> dict:
    """bridge.json: the controller loop's deadline statistics (top level, the keys scripts read),
    the packets of both directions, the watchdog events, and the twin loop's own pacing.

    ``control``: the controller's control.json (None when it was killed before writing it);
    ``twin``: the twin's twin.json."""
    link = control["link"] if control else {}
    counters = control["counters"] if control else {}
    stats = control["stats"] if control else {}
    cmds = twin["commands"]
    meas = {
        "sent": twin["measurements_injected"]["sent"],
        "received": link.get("received"),
        "corrupt": link.get("corrupt"),
        "duplicated": link.get("duplicated"),
        "reordered": link.get("reordered"),
        "lost": link.get("lost"),
        # arrived after their read deadline, or superseded by a newer one before the loop read them
        "late": (counters.get("late", 0) + link.get("superseded", 0)) if control else None,
        "stale_cycles": counters.get("stale"),
    }

    def total(key: str) -> int | None:
        if meas[key] is None:
            return None
        return int(meas[key]) + int(cmds[key])

    return {
        "cycles": stats.get("cycles"),
        "missed_deadlines": stats.get("missed_deadlines"),
        "missed_deadlines_fraction": stats.get("missed_deadlines_fraction"),
        "max_consecutive_missed": stats.get("max_consecutive_missed"),
        "deadline_us": stats.get("deadline_us"),
        "jitter_us": stats.get("jitter_us"),
        "compute_us": stats.get("compute_us"),
        "packets": {
            "lost": total("lost"),
            "late": total("late"),
            "duplicated": total("duplicated"),
            "corrupt": total("corrupt"),
            "reordered": total("reordered"),
            "measurements": meas,
            "commands": cmds,
        },
        "watchdog_events": twin["watchdog_events"],
        "latency_us": percentiles(log["latency_us"]),
        "controller": None
        if control is None
        else {"ended": control["ended"], "realtime": control["realtime"], "counters": counters},
        "twin": {"ended": twin["ended"], "realtime": twin["realtime"], **twin["stats"]},
        "faults": faults,
    }
