"""Strict reading of TOML tables against a declared schema.

The robot file and the scenario file are both read with this module, so that
every malformed key gives the same kind of one-line error: file, key, value,
what is wrong. A schema is a dict of ``Field`` (leaf) or nested dicts (tables).

A settings dataclass declares its file keys itself (``param``, ``table``, ``fixed`` below): a
field is a key of the same name, its metadata holds its doc, the unit a file writes it in and
the bounds a file value must keep. ``schema_of`` turns such a class into the schema the reader,
the docs and ``parasafe scenarios --keys`` use; ``read_keys`` and ``settings_from`` read a table
onto it.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError, InputError

REQUIRED = object()  # sentinel default: the key must be present


@dataclass(frozen=True)
class Field:
    """One key of a TOML table.

    kind: "float", "int", "str", "bool" or "vector" (list of floats).
    length: for vectors, the required length (None = any, checked by the caller).
    per_chain: a vector of length ``length`` that may also be written as one number (per chain).
    per_axis: the same, one entry per platform axis (x, y, phi).
    low/high: inclusive bounds; positive: strictly > 0 (for vectors, every entry).
    choices: allowed strings.
    unit: the unit the file writes the value in ("N/mm", "deg", "m, m, deg" for a vector).
    to_si: factor from that unit to SI (a tuple: per vector entry); None: the value is not a
    quantity (or already SI). ``to_si`` converts a validated value once, at load.
    """

    kind: str
    default: Any = REQUIRED
    doc: str = ""
    length: int | None = None
    per_chain: bool = False
    per_axis: bool = False
    positive: bool = False
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    unit: str = ""
    to_si: float | tuple[float, ...] | None = None


def load_toml(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "<file>", str(path), "no such file")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "<file>", str(path), f"not valid TOML ({exc})") from None


def read_table(table: dict, schema: dict, file: str, prefix: str = "") -> dict:
    """Validate ``table`` against ``schema`` and return the converted values.

    Nested schema dicts are sub-tables; a missing sub-table whose fields all
    have defaults is filled with those defaults.
    """
    if not isinstance(table, dict):
        raise ConfigError(file, prefix.rstrip(".") or "<root>", table, "must be a table")
    unknown = sorted(set(table) - set(schema))
    if unknown:
        key = prefix + unknown[0]
        raise ConfigError(file, key, table[unknown[0]], f"unknown key (allowed: {', '.join(sorted(schema))})")
    out: dict = {}
    for key, spec in schema.items():
        full = prefix + key
        if isinstance(spec, dict):
            out[key] = read_table(table.get(key, {}), spec, file, full + ".")
            continue
        if key not in table:
            if spec.default is REQUIRED:
                raise ConfigError(file, full, None, "missing (required)")
            out[key] = spec.default
            continue
        out[key] = _convert(table[key], spec, file, full)
    return out


def _number(value: Any, file: str, key: str, integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, key, value, "must be a number" if not integer else "must be an integer")
    if integer and not isinstance(value, int):
        raise ConfigError(file, key, value, "must be an integer")
    if not math.isfinite(value):
        raise ConfigError(file, key, value, "must be finite")
    return value


def _check_bounds(x: float, spec: Field, file: str, key: str, shown: Any) -> None:
    if spec.positive and not x > 0:
        raise ConfigError(file, key, shown, "must be > 0")
    if spec.low is not None and x < spec.low:
        raise ConfigError(file, key, shown, f"must be >= {spec.low}")
    if spec.high is not None and x > spec.high:
        raise ConfigError(file, key, shown, f"must be <= {spec.high}")


def _convert(value: Any, spec: Field, file: str, key: str) -> Any:
    if spec.kind in ("float", "int"):
        x = _number(value, file, key, integer=spec.kind == "int")
        _check_bounds(x, spec, file, key, value)
        return float(x) if spec.kind == "float" else int(x)
    if spec.kind == "str":
        if not isinstance(value, str):
            raise ConfigError(file, key, value, "must be a string")
        if spec.choices is not None and value not in spec.choices:
            raise ConfigError(file, key, value, f"must be one of {', '.join(spec.choices)}")
        return value
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(file, key, value, "must be true or false")
        return value
    if spec.kind == "vector":
        if (spec.per_chain or spec.per_axis) and not isinstance(value, list):
            x = _number(value, file, key)
            _check_bounds(x, spec, file, key, value)
            return tuple(float(x) for _ in range(spec.length or 1))
        if not isinstance(value, list):
            raise ConfigError(file, key, value, "must be a list of numbers")
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(file, key, value, f"must have {spec.length} entries")
        out = []
        for v in value:
            x = _number(v, file, key)
            _check_bounds(x, spec, file, key, value)
            out.append(float(x))
        return tuple(out)
    raise AssertionError(f"unknown field kind {spec.kind}")


def _si(v: Any, spec: Field) -> Any:
    """A validated file value in SI (``Field.to_si``)."""
    if spec.to_si is None or v is None:
        return v
    if isinstance(v, tuple):
        factors = spec.to_si if isinstance(spec.to_si, tuple) else (spec.to_si,) * len(v)
        return tuple(float(a) * f for a, f in zip(v, factors))
    assert not isinstance(spec.to_si, tuple), "a scalar has one factor"
    return float(v) * spec.to_si


def markdown_table(schema: dict, prefix: str = "") -> str:
    """The keys of ``schema`` as a Markdown table (key, value, allowed, default, unit and meaning),
    for the file-format docs: generated from the schema, so the docs cannot drift from it."""
    rows = ["| key | value | allowed | default | unit, meaning |", "|---|---|---|---|---|"]
    rows += [
        f"| `{key}` | {value} | {allowed} | {default} | {doc} |"
        for key, value, allowed, default, doc in _schema_rows(schema, prefix)
    ]
    return "\n".join(rows) + "\n"


def _schema_rows(schema: dict, prefix: str) -> list[tuple[str, str, str, str, str]]:
    rows = []
    for key, spec in schema.items():
        if isinstance(spec, dict):
            rows += _schema_rows(spec, prefix + key + ".")
            continue
        default = "required" if spec.default is REQUIRED else f"`{spec.default!r}`"
        rows.append(_leaf_row(prefix + key, spec, default))
    return rows


def _leaf_row(key: str, spec: Field, default: str) -> tuple[str, str, str, str, str]:
    """(key, value, allowed, default, unit and meaning) of one key, for the Markdown tables."""
    if spec.kind == "vector" and (spec.per_chain or spec.per_axis):
        per = "one per chain" if spec.per_chain else "x, y, phi"
        value = f"list of {spec.length} numbers ({per}) or one number for all"
    elif spec.kind == "vector":
        value = "list of numbers" if spec.length is None else f"list of {spec.length} numbers"
    else:
        value = {"float": "number", "int": "integer", "str": "string", "bool": "true or false"}[spec.kind]
    allowed = []
    if spec.positive:
        allowed.append("> 0")
    if spec.low is not None:
        allowed.append(f">= {spec.low:g}")
    if spec.high is not None:
        allowed.append(f"<= {spec.high:g}")
    if spec.choices is not None:
        allowed.append(", ".join(f"`{c}`" for c in spec.choices))
    if spec.kind in ("float", "int", "vector"):
        allowed.append("finite")
    doc = f"{spec.unit}; {spec.doc}" if spec.unit else spec.doc
    return (key, value, " and ".join(allowed) if allowed else "any", default, doc)


# ------------------------------------------------------------------------- settings dataclasses as tables
KEY = "parasafe.key"  # the metadata entry of a settings field: its Field, Sub (a sub-table) or None (no key)
DEG = math.pi / 180.0
# The units a file writes that are not SI: (factor to SI, the SI unit). Every other unit is SI in
# the file as in Python.
UNITS = {"deg": (DEG, "rad"), "N/mm": (1e3, "N/m")}


@dataclass(frozen=True)
class Sub:
    """The metadata of a field that is a sub-table (its type: another settings dataclass)."""

    doc: str
    defaults: str = ""  # where the keys' defaults come from when it is not the class (shown in the docs)


def _units(unit: str) -> list[str]:
    return [u.strip() for u in unit.split(",")] if unit else []


def si_unit(unit: str) -> str:
    """The SI unit of the file unit ``unit`` ("deg" -> "rad", "N/mm, N/mm, Nm/rad" -> "N/m, N/m, Nm/rad")."""
    return ", ".join(UNITS.get(u, (1.0, u))[1] for u in _units(unit))


def _to_si(unit: str) -> float | tuple[float, ...] | None:
    factors = [UNITS.get(u, (1.0, u))[0] for u in _units(unit)]
    if all(f == 1.0 for f in factors):
        return None
    return factors[0] if len(factors) == 1 else tuple(factors)


def param(
    default: Any = dataclasses.MISSING,
    doc: str = "",
    *,
    unit: str = "",
    positive: bool = False,
    low: float | None = None,
    high: float | None = None,
    choices: tuple[str, ...] | None = None,
    per_axis: bool = False,
) -> Any:
    """A settings field that is a file key of the same name. ``default`` is SI; ``unit`` is the unit
    the file writes it in (per vector entry, comma-separated; "deg" and "N/mm" are converted, see
    UNITS), and ``positive``/``low``/``high`` bound the file's value in that unit. ``per_axis``: a
    3-vector that may be written as one number. The type (float, int, bool, str or an enum of
    strings, a tuple of floats, each maybe ``| None``) is the field's annotation."""
    meta = Field(
        "",
        doc=doc,
        unit=unit,
        positive=positive,
        low=low,
        high=high,
        choices=choices,
        per_axis=per_axis,
        to_si=_to_si(unit),
    )
    return dataclasses.field(default=default, metadata={KEY: meta})


def table(default: Any, doc: str, defaults: str = "") -> Any:
    """A settings field that is a sub-table: another settings dataclass (the field's type), with
    ``default`` an instance or None (the table is optional)."""
    return dataclasses.field(default=default, metadata={KEY: Sub(doc, defaults)})


def fixed(default: Any = dataclasses.MISSING, why: str = "", **kw: Any) -> Any:
    """A settings field that is not a file key (``why`` says who sets it: a seed the scenario's
    seed drives, the control cycle the twin fixes, ...); ``kw``: more of ``dataclasses.field``."""
    return dataclasses.field(default=default, metadata={KEY: None, "why": why}, **kw)


@dataclass(frozen=True)
class Table:
    """The schema of a settings dataclass: its keys (Field with the file's default, or Table)."""

    cls: type
    doc: str
    keys: dict[str, Field | Table]
    defaults: str = ""  # where its keys' defaults come from, when not the shown ones


def _unwrap(hint: Any) -> tuple[Any, bool]:
    """(the type, whether ``| None``) of an annotation."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return args[0], len(args) < len(typing.get_args(hint))
    return hint, False


def _kind(hint: Any, where: str) -> tuple[str, int | None, tuple[str, ...] | None]:
    """(Field.kind, vector length, choices of an enum) of an annotation."""
    if hint is bool:
        return "bool", None, None
    if hint is int:
        return "int", None, None
    if hint is float:
        return "float", None, None
    if isinstance(hint, type) and issubclass(hint, enum.StrEnum):
        return "str", None, tuple(m.value for m in hint)
    if hint is str:
        return "str", None, None
    if typing.get_origin(hint) is tuple and all(a is float for a in typing.get_args(hint)):
        return "vector", len(typing.get_args(hint)), None
    raise TypeError(f"{where}: a file key must be float, int, bool, str, a StrEnum or a tuple of floats, got {hint}")


def file_value(spec: Field, si: Any) -> Any:
    """The SI value ``si`` of key ``spec`` in the file's unit (for the docs' defaults)."""
    if spec.to_si is None or si is None:
        return si
    if isinstance(si, tuple):
        factors = spec.to_si if isinstance(spec.to_si, tuple) else (spec.to_si,) * len(si)
        return tuple(float(a) / f for a, f in zip(si, factors))
    assert not isinstance(spec.to_si, tuple), "a scalar has one factor"
    return float(si) / spec.to_si


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def schema_of(cls: type, default: Any = None, doc: str = "", defaults: str = "") -> Table:
    """The keys of settings dataclass ``cls``, each Field's default the value of ``default`` (an
    instance; None: the class's own defaults) in the file's unit. Every field must be declared
    with ``param``, ``table`` or ``fixed``."""
    if default is None:
        try:
            default = cls()
        except TypeError:  # required fields: documented without a default
            default = None
    keys: dict[str, Field | Table] = {}
    for f in dataclasses.fields(cls):
        where = f"{cls.__name__}.{f.name}"
        if KEY not in f.metadata:
            raise TypeError(f"{where}: declare it with config.param, config.table or config.fixed")
        meta = f.metadata[KEY]
        if meta is None:
            continue
        hint, _ = _unwrap(_hints(cls)[f.name])
        value = None if default is None else getattr(default, f.name)
        if isinstance(meta, Sub):
            keys[f.name] = schema_of(hint, value, meta.doc, meta.defaults)
            continue
        kind, length, choices = _kind(hint, where)
        spec = dataclasses.replace(meta, kind=kind, length=length, choices=meta.choices or choices)
        keys[f.name] = dataclasses.replace(spec, default=file_value(spec, value))
    return Table(cls, doc or (cls.__doc__ or "").strip().split("\n")[0], keys, defaults)


def read_keys(table: Any, schema: Table, file: str, prefix: str = "") -> dict:
    """The keys ``table`` writes (a TOML table), validated against ``schema`` and in SI; a sub-table
    as a dict of its own. Keys it does not write are not in the result."""
    if not isinstance(table, dict):
        raise ConfigError(file, prefix.rstrip(".") or "<root>", table, "must be a table")
    unknown = sorted(set(table) - set(schema.keys))
    if unknown:
        key = prefix + unknown[0]
        raise ConfigError(file, key, table[unknown[0]], f"unknown key (allowed: {', '.join(sorted(schema.keys))})")
    out: dict = {}
    for key, value in table.items():
        spec, full = schema.keys[key], prefix + key
        if isinstance(spec, Table):
            out[key] = read_keys(value, spec, file, full + ".")
        else:
            out[key] = _si(_convert(value, spec, file, full), spec)
    return out


def settings_from(cls: type, values: dict, base: Any = None, file: str = "<dict>", prefix: str = "") -> Any:
    """``base`` (default: ``cls()``) with the keys of ``values`` (``read_keys``' result: SI) set; a
    sub-table's keys set on ``base``'s sub-table (or its class's defaults where that is None)."""
    base = cls() if base is None else base
    changes = {}
    for name, value in values.items():
        f = next(f for f in dataclasses.fields(cls) if f.name == name)
        if isinstance(f.metadata.get(KEY), Sub):
            sub = _unwrap(_hints(cls)[name])[0]
            value = settings_from(sub, value, getattr(base, name), file, f"{prefix}{name}.")
        changes[name] = value
    if not changes:
        return base
    try:
        return dataclasses.replace(base, **changes)
    except InputError as exc:  # a rule between keys (the keys themselves were checked)
        raise ConfigError(file, prefix.rstrip(".") or "<root>", values, str(exc)) from None


def toml_value(v: Any) -> str:
    """``v`` as a TOML file writes it (for the docs)."""
    if v is None:
        return "none"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, tuple):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return f"{v:g}"


def keys_markdown(schema: Table) -> str:
    """Every table and key of ``schema`` as a Markdown table (key, value, allowed, default, unit
    and meaning): generated from the settings dataclasses, so the docs cannot drift from them."""
    rows = ["| key | value | allowed | default | unit, meaning |", "|---|---|---|---|---|"]
    for key, spec, default in key_rows(schema):
        if isinstance(spec, Table):
            rows.append(f"| `[{key}]` | table | | | {_cell(spec.doc)} |")
            continue
        k, value, allowed, _, doc = _leaf_row(key, spec, default)
        unit = f" (Python: {si_unit(spec.unit)})" if spec.to_si is not None else ""
        doc = f"{spec.unit}{unit}; {spec.doc}" if spec.unit else spec.doc
        rows.append(f"| `{k}` | {value} | {allowed} | {default} | {_cell(doc)} |")
    return "\n".join(rows) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")  # a bar inside a Markdown table cell


def key_rows(schema: Table, prefix: str = "", defaults: str = "") -> list[tuple[str, Field | Table, str]]:
    """(dotted key, Field or Table, default as a file writes it) of every table and key of ``schema``."""
    rows: list[tuple[str, Field | Table, str]] = []
    for key, spec in schema.keys.items():
        if isinstance(spec, Table):
            rows.append((prefix + key, spec, ""))
            rows += key_rows(spec, prefix + key + ".", spec.defaults or defaults)
        else:
            rows.append((prefix + key, spec, defaults or f"`{toml_value(spec.default)}`"))
    return rows


def json_default(o: object) -> object:
    """``json.dumps(..., default=json_default)``: NumPy scalars and arrays as plain JSON."""
    import numpy as np

    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")
