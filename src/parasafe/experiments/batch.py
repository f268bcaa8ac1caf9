"""Many runs in parallel (joblib; Ray as the backend on a cluster) with a progress bar."""

from __future__ import annotations

import contextlib
import csv
import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from joblib import Parallel, delayed, parallel_config
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..errors import InputError
from .metrics import RunMetrics

BACKENDS = ("joblib", "ray")


def default_workers() -> int:
    return max(1, min(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1, 8))


@contextlib.contextmanager
def ray_session(workers: int):
    """A Ray cluster when RAY_ADDRESS is set, else a local Ray instance with ``workers`` CPUs
    (shut down afterwards). Ray is the optional ``ray`` extra."""
    try:
        import ray
    except ImportError:
        raise InputError("backend 'ray' needs the ray extra: pip install 'parasafe[ray]'") from None
    started = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        ray.init(address=address, num_cpus=None if address else workers, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def progress_bar(transient: bool = False) -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        transient=transient,
    )


def parallel_map(
    fn: Callable,
    items: Sequence | Iterable,
    description: str = "runs",
    workers: int | None = None,
    backend: str = "joblib",
    show: bool = True,
) -> list:
    """[fn(item) for item in items], in parallel, in order, with a progress bar."""
    items = list(items)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be a whole number >= 1 (or None: all cores), got {workers!r}")
    workers = workers or default_workers()
    if backend not in BACKENDS:
        raise InputError(f"backend must be one of {BACKENDS}, got {backend!r}")
    runner = _serial if workers == 1 or len(items) <= 1 else (_ray_unordered if backend == "ray" else _joblib_unordered)
    out: list = [None] * len(items)
    with progress_bar() as bar:
        task = bar.add_task(description, total=len(items), visible=show)
        for i, result in runner(fn, items, workers):
            out[i] = result
            bar.advance(task)
    return out


def _serial(fn, items, workers):
    for i, it in enumerate(items):
        yield i, fn(it)


def _joblib_unordered(fn, items, workers):
    with parallel_config(backend="loky", n_jobs=workers):
        yield from Parallel(return_as="generator_unordered")(delayed(_indexed)(fn, i, it) for i, it in enumerate(items))


def _ray_unordered(fn, items, workers):
    # Ray's joblib backend returns nothing before every task is done, so the runs go to Ray's
    # own task API: results arrive as they finish and the progress bar moves.
    # the task is a plain function and ``fn`` its argument: ray.remote takes no partial or bound method
    with ray_session(workers) as ray:
        task = ray.remote(num_cpus=1)(_indexed)
        pending = [task.remote(fn, i, it) for i, it in enumerate(items)]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for r in done:
                yield ray.get(r)


def _indexed(fn, i, item):
    return i, fn(item)


# ------------------------------------------------------------------ several scenarios, one summary
SUMMARY_COLUMNS = (
    "scenario",
    "file",
    "obstacle",
    "strategy",
    "requested_speed_m_s",
    "peak_speed_m_s",
    "contact_body",
    "contact_point_speed_m_s",
    "detected",
    "detection_delay_ms",
    "max_contact_force_N",
    "max_squeeze_N",
    "released",
    "reaction_to_release_ms",
    "zero_g_triggered",
    "fault",
    "iso_region",
    "iso_limit_N",
    "iso_status",
    "iso_permitted_speed_m_s",
    "iso_speed_ok",
    "warnings",
    "out",
)


def summary_row(m: RunMetrics, file: str, out: str) -> dict:
    """One row of a batch's summary.csv: the metrics of the same names, the obstacle's kind, the
    ISO/TS 15066 check's figures (``iso_*``), the warnings in one cell."""
    iso = m.iso_ts_15066
    row = {k: getattr(m, k, None) for k in SUMMARY_COLUMNS}
    row.update(
        {f"iso_{k}": getattr(iso, k) for k in ("region", "limit_N", "status", "permitted_speed_m_s", "speed_ok")}
        if iso is not None
        else {},
        file=file,
        out=out,
        obstacle="none" if m.obstacle is None else m.obstacle.kind,
        warnings="; ".join(m.warnings),
    )
    return row


def _run_one(job: tuple) -> RunMetrics:
    from .run import run, write

    scenario, out, model_dir = job
    res = run(scenario, model_dir=model_dir)
    write(res, out)
    return res.metrics


def run_batch(scenarios: Sequence, out, model_dir=None, workers: int | None = None, show: bool = True) -> list[dict]:
    """Run every scenario (in parallel), write each to ``out``/<name>/ and ``out``/summary.csv;
    returns the summary rows. Scenarios of the same name get ``_2``, ``_3``... directories."""
    out = Path(out)
    dirs: list[Path] = []
    seen: dict[str, int] = {}  # scenario name -> how many of that name so far
    for sc in scenarios:
        seen[sc.name] = seen.get(sc.name, 0) + 1
        dirs.append(out / (sc.name if seen[sc.name] == 1 else f"{sc.name}_{seen[sc.name]}"))
    jobs = [(sc, d, model_dir) for sc, d in zip(scenarios, dirs)]
    metrics = parallel_map(_run_one, jobs, "scenario runs", workers, show=show)
    rows = [summary_row(m, sc.source, str(d)) for m, sc, d in zip(metrics, scenarios, dirs)]
    write_csv(out / "summary.csv", rows, SUMMARY_COLUMNS)
    return rows


def write_csv(path: str | Path, rows: Sequence[dict], columns: Sequence[str] | None = None) -> None:
    """``rows`` as a CSV file with ``columns`` (default: the first row's keys), its directory made."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0] if columns is None else columns))
        w.writeheader()
        w.writerows(rows)
