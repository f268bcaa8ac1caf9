"""Checks of the arguments of the public API: every bad value raises ``InputError`` naming it."""

from __future__ import annotations

import math
from typing import SupportsFloat, SupportsIndex

import numpy as np

from ..errors import InputError


def as_vector(value: object, n: int, name: str) -> np.ndarray:
    """``value`` as a finite float array of shape (n,), else ``InputError``. Strings are not
    numbers: ``["0", "0", "0"]`` is rejected, not converted."""
    # the common case, once per cycle in the twin: already a float array of that shape (a finite
    # sum means every element is finite; anything else takes the full check below)
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,) and math.isfinite(value.sum()):
        return value
    try:
        if isinstance(value, (str, bytes)) or np.asarray(value).dtype.kind in "USO":
            raise TypeError
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array of shape ({n},), got {value!r}") from None
    if a.shape != (n,):
        raise InputError(f"{name} must have shape ({n},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got {a.tolist()}")
    return a


def as_number(
    value: object,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
) -> float:
    """``value`` as a finite float (a real number, not a bool or a string) within the bounds
    ``low``/``high`` (inclusive unless ``low_open``/``high_open``), else ``InputError`` naming
    ``name`` and the value. ``integer``: it must also be a whole number (int or NumPy integer)."""
    lo = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
    hi = "" if high is None else f"{'<' if high_open else '<='} {high:g}"
    bounds = " and ".join(b for b in (lo, hi) if b)
    wanted = ("an integer" if integer else "a finite number") + (f" {bounds}" if bounds else "")
    real = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, real):
        raise InputError(f"{name} = {value!r}: must be {wanted}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name} = {value!r}: must be {wanted}")
    if low is not None and (v <= low if low_open else v < low):
        raise InputError(f"{name} = {value!r}: must be {wanted}")
    if high is not None and (v >= high if high_open else v > high):
        raise InputError(f"{name} = {value!r}: must be {wanted}")
    return v


def check_chain(chain: object) -> int:
    """The chain number 1, 2 or 3, else ``InputError``."""
    if isinstance(chain, bool) or chain not in (1, 2, 3):
        raise InputError(f"chain must be 1, 2 or 3, got {chain!r}")
    return int(chain)


def check_chain_link(chain: object, link: object, s: object) -> tuple[int, int, float]:
    """(chain 1..3, link 1 or 2, fraction s in [0, 1] along the link), else ``InputError``."""
    chain = check_chain(chain)
    if isinstance(link, bool) or link not in (1, 2):
        raise InputError(f"link must be 1 or 2, got {link!r}")
    try:
        # what float() takes, less strings and bools
        if isinstance(s, (str, bytes, bool)) or not isinstance(s, (SupportsFloat, SupportsIndex)):
            raise TypeError
        s = float(s)
    except (TypeError, ValueError):
        raise InputError(f"s must be a number in [0, 1], got {s!r}") from None
    if not 0.0 <= s <= 1.0:
        raise InputError(f"s must be in [0, 1], got {s!r}")
    return chain, int(link), s
