"""The one typed loader: a YAML file (through the safe loader, `safe_yaml`)
or data already in memory (a sweep's cell) checked field by field against a
schema (a dataclass, or a pybind config class such as Drake's
MultibodyPlantConfig) and the limits table (`limits`), then built into the
schema's objects by Drake's `yaml_load_typed`. Every problem is one line
'SOURCE: FIELD: problem' of the caller's error class (an `InputError`)."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path

import yaml

from rolldrake.inputs.errors import InputError
from rolldrake.inputs.limits import (
    CHOICES,
    DEFAULT_MAX_ENTRIES,
    LOG_SAMPLES_PER_STEP,
    MAX_ENTRIES,
    MAX_STRING,
    MIN_ENTRIES,
    RANGES,
    describe,
    in_range,
    table,
)
from rolldrake.inputs.safe_yaml import TOP, brief, clip, join, load_yaml, shown


def load_typed(path_or_data, schema, *, source: str | None = None, defaults=None, error=InputError, kind="input"):
    """A `schema` object from a YAML file (str or Path, read by `safe_yaml.load_yaml`) or from
    its plain data (a mapping); `defaults` (default `schema()`) fills what it leaves out.
    `source` names it in messages (default: the file's name, or '<data>')."""
    if isinstance(path_or_data, (str, Path)):
        source = source or shown(path_or_data)
        data, _ = load_yaml(path_or_data, error, kind=kind)
    else:
        source, data = source or "<data>", path_or_data
        if not isinstance(data, dict):
            raise error(f"{source}: {TOP}: expected a mapping of {kind} fields, got {brief(data)}")
    check_data(data, schema, source, error=error)
    # floats written as floats (an integer 1000 for a float field is fine in the file)
    text = yaml.safe_dump(_floats(data, schema))
    try:
        obj = yaml_load_typed(schema, text, schema() if defaults is None else defaults)
    except Exception as e:  # pydrake's yaml raises several kinds; each becomes one line
        raise error(f"{source}: {TOP}: {clip(str(e) or type(e).__name__, 120)}") from None
    check_whole(obj, source, error)
    return obj


def check_whole(obj, source: str, error=InputError) -> None:
    """The rules on a loaded run scenario as a whole: it logs no finer than its plant steps
    allow (log_period >= plant.time_step / LOG_SAMPLES_PER_STEP; 1e-9 s made a 2 s lift run
    forever), and a `hand` file it names is a small regular text file (`safe_yaml.read_text`:
    a FIFO or a device would hang Drake's parser)."""
    period, step = getattr(obj, "log_period", None), getattr(getattr(obj, "plant", None), "time_step", None)
    if isinstance(period, float) and isinstance(step, float) and 0 < period < step / LOG_SAMPLES_PER_STEP:
        raise error(
            f"{source}: log_period: must be at least plant.time_step / {LOG_SAMPLES_PER_STEP} "
            f"({step / LOG_SAMPLES_PER_STEP:g} s), got {period:g} (every log sample is a simulator event)"
        )
    hand = getattr(obj, "hand", None)
    if isinstance(hand, str) and hand:
        from rolldrake.inputs.paths import resolve
        from rolldrake.inputs.safe_yaml import read_text

        try:
            read_text(resolve(hand), error)
        except InputError as e:
            raise error(f"{source}: hand: {e}") from None


def yaml_load_typed(schema, text: str, defaults):
    from pydrake.common.yaml import yaml_load_typed as load

    return load(schema=schema, data=text, defaults=defaults)


def fields_of(schema) -> list[tuple[str, object]]:
    """(name, type) of a dataclass or of a pybind config class (MultibodyPlantConfig)."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return [(f.name, hints[f.name]) for f in dataclasses.fields(schema)]
    return [(f.name, f.type) for f in schema.__fields__]


def optional(schema) -> tuple[object, bool]:
    """(X, True) for a field typed `X | None`, else (schema, False)."""
    args = typing.get_args(schema)
    if typing.get_origin(schema) is types.UnionType and type(None) in args:
        (inner,) = (a for a in args if a is not type(None))
        return inner, True
    return schema, False


def field_name(obj, name: str) -> str:
    """How an error names field `name` of a loaded object: the command-line
    flag that set it (`obj.flags`, e.g. {"hand": "--hand"}), else 'SOURCE: name'."""
    return getattr(obj, "flags", {}).get(name) or f"{obj.source}: {name}"


def check_flag(flag: str, key: str, value: float, error=InputError) -> None:
    """A command-line value for the field at path pattern `key` is in the
    field's range (`limits.RANGES`); one line naming the flag otherwise."""
    unit = " s" if key == "duration" else ""
    if not (math.isfinite(value) and in_range(key, value)):
        raise error(f"{flag}: must be {describe(key, unit)}, got {value:g}")


def check_data(data, schema, source: str, where: str = "", pattern: str = "", error=InputError) -> None:
    """Plain YAML data has the schema's fields, each of its type and within its
    limits (`limits`: RANGES, CHOICES, MIN_ENTRIES, MAX_ENTRIES); `error`
    'SOURCE: FIELD: problem' otherwise. `where` is the YAML path of `data`,
    `pattern` the same path as a key of the limits table."""

    def fail(problem):
        raise error(f"{source}: {where or TOP}: {problem}")

    schema, is_optional = optional(schema)
    if is_optional and data is None:  # X | None: null, or an X
        return
    origin = typing.get_origin(schema)
    if schema is float or schema is int:
        value = data
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (schema is int and not isinstance(value, int))
        ):
            fail(f"expected {'an integer' if schema is int else 'a number'}, got {brief(value)}")
        try:
            x = float(value)
        except OverflowError:
            fail(f"number out of range, got {brief(value)}")
        if not math.isfinite(x):
            fail(f"must be finite, got {brief(value)}")
        if not in_range(pattern, x):
            fail(f"must be {describe(pattern)}, got {x:g}")
    elif schema is bool:
        if not isinstance(data, bool):
            fail(f"expected true or false, got {brief(data)}")
    elif schema is str:
        if not isinstance(data, str):
            fail(f"expected a string, got {brief(data)}")
        if not data.isprintable() or len(data) > MAX_STRING:
            fail(f"expected one printable line of at most {MAX_STRING} characters, got {brief(data)}")
        if pattern in CHOICES and data not in CHOICES[pattern]:
            fail(f"must be one of {', '.join(repr(c) for c in CHOICES[pattern])}, got {brief(data)}")
    elif origin is list or origin is dict:
        if not isinstance(data, list if origin is list else dict):
            fail(f"expected a {'list' if origin is list else 'mapping'}, got {brief(data)}")
        _check_entries(data, pattern, fail)
        if origin is list:
            (item,) = typing.get_args(schema)
            for k, v in enumerate(data):
                check_data(v, item, source, join(where, k), pattern + "[]", error)
        else:
            _, item = typing.get_args(schema)
            for k, v in data.items():
                if not isinstance(k, str) or not k.isprintable() or not k:
                    fail(f"expected names as keys, got {brief(k)}")
                check_data(v, item, source, join(where, k), f"{pattern}.*" if pattern else "*", error)
    else:  # a dataclass or MultibodyPlantConfig
        fields = dict(fields_of(schema))
        if not isinstance(data, dict):
            fail(f"expected a mapping of {getattr(schema, '__name__', 'scenario')} fields, got {brief(data)}")
        for k, v in data.items():
            if k not in fields:
                key = join(where, k) if isinstance(k, str) else where or TOP
                raise error(f"{source}: {key}: unknown field (one of {', '.join(fields)})")
            check_data(v, fields[k], source, join(where, k), join(pattern, k), error)


def _check_entries(data, pattern: str, fail) -> None:
    lo, hi = MIN_ENTRIES.get(pattern, 0), MAX_ENTRIES.get(pattern, DEFAULT_MAX_ENTRIES)
    if lo == hi and len(data) != lo:
        fail(f"expected {lo} entries, got {len(data)} ({brief(data)})")
    if len(data) > hi:
        fail(f"{len(data)} entries, more than the limit of {hi}")
    if len(data) < lo:
        fail(f"{len(data)} entries, fewer than the least of {lo}")


def _floats(data, schema):
    """The checked data with integers where the schema has floats made floats."""
    schema, is_optional = optional(schema)
    if is_optional and data is None:
        return None
    origin = typing.get_origin(schema)
    if schema is float:
        return float(data)
    if origin is list:
        return [_floats(v, typing.get_args(schema)[0]) for v in data]
    if origin is dict:
        return {k: _floats(v, typing.get_args(schema)[1]) for k, v in data.items()}
    if isinstance(data, dict) and schema not in (str, bool, int):
        fields = dict(fields_of(schema))
        return {k: _floats(v, fields[k]) for k, v in data.items()}
    return data


def reference(schema, defaults=None, pattern: str = "") -> list[tuple[str, str, str, str]]:
    """(field, type, default, limit) of every field of a schema, nested fields as
    'a.b', list entries as 'a[]', mapping values as 'a.*', each limit as the limits
    table says it: the file references are generated from this, so they cannot drift."""
    rows = []
    defaults = schema() if defaults is None and pattern == "" else defaults
    for name, kind in fields_of(schema):
        path = join(pattern, name)
        value = getattr(defaults, name, None)
        inner, _ = optional(kind)
        origin = typing.get_origin(inner)
        if _is_struct(inner):
            rows += reference(inner, value, path)
            continue
        rows.append((path, _type_name(kind), brief(value), _limit(path, inner)))
        if origin is list or origin is dict:
            item = typing.get_args(inner)[-1]
            sub = f"{path}[]" if origin is list else f"{path}.*"
            if _is_struct(item):
                rows += reference(item, item(), sub)
            elif _limit(sub, item):
                rows.append((sub, _type_name(item), "", _limit(sub, item)))
    return rows


def _is_struct(kind) -> bool:
    return dataclasses.is_dataclass(kind) or hasattr(kind, "__fields__")


def _type_name(kind) -> str:
    """'float', 'list[Move]', 'float | None'."""
    args = typing.get_args(kind)
    if typing.get_origin(kind) is types.UnionType:
        return " | ".join("None" if a is type(None) else _type_name(a) for a in args)
    if args:
        return f"{typing.get_origin(kind).__name__}[{', '.join(_type_name(a) for a in args)}]"
    return getattr(kind, "__name__", str(kind))


def _limit(pattern: str, kind=None) -> str:
    if pattern in RANGES or kind in (int, float):
        return describe(pattern)
    return "; ".join(text for p, text in table() if p == pattern)
