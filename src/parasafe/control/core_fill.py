"""A core config struct filled from a settings dataclass, field by field, by name (docs/core.md,
"Configuration by field name")."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def writable(config: Any) -> set[str]:
    """The fields of a core config struct."""
    return {n for n, v in vars(type(config)).items() if isinstance(v, property) and v.fset is not None}


def fill(config: Any, settings: Any = None, **extra: Any) -> Any:
    """``config`` with every field of the dataclass ``settings`` by name, then ``extra`` (what the
    config carries beside the settings); AssertionError unless that sets exactly the config's fields."""
    values = {} if settings is None else {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)}
    values |= extra
    fields = writable(config)
    assert set(values) == fields, f"{type(config).__name__}: {sorted(set(values) ^ fields)}"
    for name, value in values.items():
        setattr(config, name, np.asarray(value, float) if isinstance(value, tuple | list | np.ndarray) else value)
    return config


def fill_some(config: Any, settings: Any = None, **extra: Any) -> Any:
    """``config`` with the fields of the dataclass ``settings`` it has (nested dataclasses into
    nested structs), then ``extra``: an estimator's settings hold design inputs the cycle does not
    read (the gains are designed from them)."""
    values = {} if settings is None else {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)}
    for name, value in (values | extra).items():
        if name not in writable(config):
            continue
        if dataclasses.is_dataclass(value):
            fill_some(getattr(config, name), value)
        else:
            setattr(config, name, np.asarray(value, float) if isinstance(value, tuple | list | np.ndarray) else value)
    return config
