"""Many runs in parallel (joblib; Ray as the backend on a cluster) with a progress bar."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable, Sequence

from joblib import Parallel, delayed, parallel_config
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

BACKENDS = ("joblib", "ray")


def default_workers() -> int:
    return max(1, min(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1, 8))


@contextlib.contextmanager
def backend_context(backend: str, workers: int):
    """joblib's default process pool, or the same job on a Ray cluster (``ray`` extra)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "joblib":
        with parallel_config(backend="loky", n_jobs=workers):
            yield
        return
    try:
        import ray
        from ray.util.joblib import register_ray
    except ImportError:
        raise ValueError("backend 'ray' needs the ray extra: pip install 'parasafe[ray]'") from None
    started = False
    if not ray.is_initialized():
        ray.init(address=os.environ.get("RAY_ADDRESS"), num_cpus=None if os.environ.get("RAY_ADDRESS") else workers,
                 include_dashboard=False, log_to_driver=False)
        started = True
    register_ray()
    try:
        with parallel_config(backend="ray", n_jobs=workers):
            yield
    finally:
        if started:
            ray.shutdown()


def progress_bar(transient: bool = False) -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TimeRemainingColumn(), transient=transient)


def parallel_map(fn: Callable, items: Sequence | Iterable, description: str = "runs", workers: int | None = None,
                 backend: str = "joblib", show: bool = True) -> list:
    """[fn(item) for item in items], in parallel, in order, with a progress bar."""
    items = list(items)
    workers = workers or default_workers()
    out: list = [None] * len(items)
    if workers == 1 or len(items) <= 1:
        with progress_bar() as bar:
            task = bar.add_task(description, total=len(items), visible=show)
            for i, it in enumerate(items):
                out[i] = fn(it)
                bar.advance(task)
        return out
    with backend_context(backend, workers), progress_bar() as bar:
        task = bar.add_task(description, total=len(items), visible=show)
        gen = Parallel(return_as="generator_unordered")(delayed(_indexed)(fn, i, it) for i, it in enumerate(items))
        for i, result in gen:
            out[i] = result
            bar.advance(task)
    return out


def _indexed(fn, i, item):
    return i, fn(item)
