"""Building a :class:`Config` from TOML text and ``dotted.key=value`` overrides, turning
validation errors into one clear line, and printing a resolved config back as commented TOML."""

import difflib
import json
import math
import re
import sys
import tomllib
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from legsim.core.config import Config
from legsim.core.errors import LegsimInputError, clip

MAX_DEPTH = 16  # nesting of tables and lists; the config's deepest (control.pid.schedule.kp_scale's rows) is 6
MAX_DIGITS = sys.get_int_max_str_digits() or 4300  # Python's limit on the digits of an integer it reads
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1  # TOML integers are 64-bit signed


def parse_toml(text: str, source: str) -> dict:
    """Parse TOML text; ``source`` names the file in the error message (malformed TOML, an
    integer of more than MAX_DIGITS digits, nesting deeper than MAX_DEPTH)."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise LegsimInputError(f"{source}: malformed TOML: {err}") from None
    except (ValueError, RecursionError) as err:
        long_number = re.search(rf"\d{{{MAX_DIGITS + 1}}}", text)
        where = f"{source}: line {text.count(chr(10), 0, long_number.start()) + 1}" if long_number else source
        raise LegsimInputError(f"{where}: {_unreadable(err)}") from None
    check_value(table, source)
    return table


def toml_value(text: str, source: str = "value") -> Any:
    """``text`` read as a TOML value (number, "string", true/false, [list], {table}); text that is
    not TOML is kept as a bare string. ``source`` names it in the error message (an integer of
    more than MAX_DIGITS digits, nesting deeper than MAX_DEPTH)."""
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except (ValueError, RecursionError) as err:
        raise LegsimInputError(f"{source}: {_unreadable(err)}") from None
    check_value(value, source)
    return value


def _unreadable(err: Exception) -> str:
    """Why tomllib failed outside its own errors: a nesting too deep for its recursion, or an
    integer with more digits than Python converts."""
    if isinstance(err, RecursionError):
        return f"tables or lists nested too deep; at most {MAX_DEPTH} levels"
    if "digits" in str(err):
        return f"an integer of more than {MAX_DIGITS} digits; no config value needs more than 19"
    return f"unreadable value: {' '.join(str(err).split())}"


def check_value(value: Any, source: str) -> None:
    """LegsimInputError when tables and lists in ``value`` nest deeper than MAX_DEPTH (deeper
    values would exhaust the recursion of the code that copies and validates them) or an
    integer lies outside TOML's 64-bit range (such an integer cannot be written back)."""
    level = [value]
    for _ in range(MAX_DEPTH + 1):
        big = next((v for v in level if isinstance(v, int) and not _INT64_MIN <= v <= _INT64_MAX), None)
        if big is not None:
            raise LegsimInputError(f"{source}: the integer {_digits(big)} lies outside TOML's 64-bit range "
                                   f"{_INT64_MIN} .. {_INT64_MAX}")  # fmt: skip
        containers = [item for item in level if isinstance(item, (dict, list))]
        if not containers:
            return
        level = [v for item in containers for v in (item.values() if isinstance(item, dict) else item)]
    raise LegsimInputError(f"{source}: tables or lists nested more than {MAX_DEPTH} levels deep")


def _digits(number: int) -> str:
    """An integer as the user may have written it (clipped); hexadecimal when it has too many
    decimal digits for Python to print."""
    try:
        return clip(str(number))
    except ValueError:
        return clip(hex(number))


def parse_override(assignment: str) -> tuple[str, Any]:
    """Split ``"a.b.c=value"``; the value is read as a TOML value, or kept as a bare string."""
    key, sep, raw = assignment.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise LegsimInputError(f"--set {assignment!r}: expected dotted.key=value, e.g. contact.mu_static=1.0")
    if key.count(".") >= MAX_DEPTH:
        raise LegsimInputError(f"--set {clip(key)}: a key of more than {MAX_DEPTH} parts; the deepest config key has 4")
    return key, toml_value(raw, f"--set {clip(key)}")


def apply_override(raw: dict, key: str, value: Any) -> None:
    """Set ``raw[a][b][c] = value`` for key ``"a.b.c"``, creating tables as needed."""
    *parents, leaf = key.split(".")
    table = raw
    for i, part in enumerate(parents):
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise LegsimInputError(f"--set {key}: {'.'.join(parents[: i + 1])} is a value, not a table")
    table[leaf] = value


def build_config(raw: dict) -> Config:
    """Validate a nested dict into a frozen Config or raise LegsimInputError with one line."""
    try:
        return Config.model_validate(raw)
    except ValidationError as err:
        raise LegsimInputError(describe_validation_error(err)) from None


def describe_validation_error(err: ValidationError) -> str:
    """One line for the first error: the dotted key, what was wrong and what is allowed."""
    first = err.errors(include_url=False)[0]
    kind, ctx, got, loc = first["type"], first.get("ctx", {}), first.get("input"), first["loc"]
    if kind == "extra_forbidden":
        model, path = _walk(Config, loc[:-1])
        return _unknown_key(model, path, str(loc[-1]))
    if kind == "value_error":
        where, text = ".".join(str(part) for part in loc), str(ctx.get("error", first["msg"]))
        named = not where or text.startswith(f"{where}.")  # the check's message names its key already
        return f"config error: {'' if named else where + ': '}{text}"
    model, path = _walk(Config, loc)
    if isinstance(got, float) and not math.isfinite(got):  # inf or nan, whatever else the field takes
        kind = "finite_number"
    elif len(loc) > len(path) and isinstance(loc[len(path)], str):  # a union field: number or list
        kind = "number_or_list"
    elif kind == "missing" and len(loc) > len(path):  # a list too short for its tuple field
        kind = "too_short"
    elif kind == "tuple_type" and path and _list_element_model(model.model_fields[path[-1]].annotation):
        kind = "table_list"
    unit = _unit_of(model, path[-1]) if path else ""
    default = _default_of(model, path[-1]) if path else ""
    return f"config error: {'.'.join(path) or 'config'} = {_show(got)}: {_allowed(kind, ctx, unit)}{default}"


def _walk(model: type[BaseModel], loc: tuple) -> tuple[type[BaseModel], list[str]]:
    """Follow an error location through nested sections: the innermost section holding the last
    field, and the field path (union branch tags and tuple indices that follow are dropped)."""
    path: list[str] = []
    parts = list(loc)
    while parts:
        part = parts.pop(0)
        if not isinstance(part, str) or part not in model.model_fields:
            break
        path.append(part)
        annotation = model.model_fields[part].annotation
        element = _list_element_model(annotation)
        if element is not None and parts and isinstance(parts[0], int):  # a list of tables
            path.append(str(parts.pop(0)))
            model = element
        elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
            model = annotation
        else:
            break
    return model, path


def _list_element_model(annotation) -> type[BaseModel] | None:
    """The table type of a ``tuple[Section, ...]`` field, else None."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is tuple and args and isinstance(args[0], type) and issubclass(args[0], BaseModel):
        return args[0]
    return None


def _unknown_key(model: type[BaseModel], path: list[str], bad: str) -> str:
    fields = list(model.model_fields)
    close = difflib.get_close_matches(bad, fields, n=1, cutoff=0.5)
    hint = f"did you mean {'.'.join(path + close[:1])}?" if close else f"allowed: {', '.join(fields)}"
    return f"config error: unknown key {'.'.join(path + [bad])}: {hint}"


def _unit_of(model: type[BaseModel], name: str) -> str:
    info = model.model_fields.get(name)
    extra = info.json_schema_extra if info is not None else None
    unit = extra.get("unit", "") if isinstance(extra, dict) else ""
    return "" if unit in ("", "-") else f" [{unit}]"


def _default_of(model: type[BaseModel], name: str) -> str:
    info = model.model_fields.get(name)
    if info is None or isinstance(info.default, BaseModel):
        return ""
    return f" (default {'unset' if info.default is None else _toml_value(info.default)})"


_BOUND_WORDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}


def _allowed(kind: str, ctx: dict, unit: str) -> str:
    if kind in _BOUND_WORDS:
        bound = next(iter(ctx.values()))
        return f"must be {_BOUND_WORDS[kind]} {bound if isinstance(bound, int) else format(bound, 'g')}{unit}"
    if kind in ("float_type", "float_parsing", "int_type", "int_from_float"):
        return f"expected a {'whole ' if kind.startswith('int') else ''}number{unit}"
    if kind == "literal_error":
        return f"allowed values are {ctx.get('expected')}"
    if kind == "finite_number":
        return f"must be a finite number{unit}"
    if kind == "number_or_list":
        return f"expected a number or a list of 3 numbers (abad, hip, knee){unit}"
    if kind in ("tuple_type", "too_short", "too_long"):
        return f"expected a list of numbers{unit} of the default's length"
    if kind == "table_list":
        return "expected a list of tables, [{ key = value, ... }, ...]"
    if kind in ("model_type", "dict_type"):
        return "expected a table of keys"
    if kind == "bool_type":
        return "expected true or false"
    if kind == "string_type":
        return "expected a quoted string"
    return kind.replace("_", " ")


def _show(value: Any) -> str:
    """The value as the user wrote it, cut to a readable length (errors.clip)."""
    return clip(json.dumps(value, default=str) if isinstance(value, (str, list, tuple, dict)) else repr(value))


def to_toml(config: BaseModel) -> str:
    """Render a (resolved) config as TOML with every key and a ``# [unit] description`` comment;
    a value that differs from its default says so (``default 1.2``)."""
    lines: list[str] = []
    _emit_table(config, [], lines)
    return "\n".join(lines).strip() + "\n"


def _emit_table(section: BaseModel, path: list[str], lines: list[str]) -> None:
    fields = type(section).model_fields
    subsections = [name for name in fields if isinstance(getattr(section, name), BaseModel)]
    if path:
        lines += ["", f"[{'.'.join(path)}]"]
    for name, info in fields.items():
        if name in subsections:
            continue
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        unit = extra.get("unit", "-")
        comment = f"[{unit}] {info.description}" if unit != "-" else info.description
        value = getattr(section, name)
        if value is None:  # TOML has no null: an unset optional key is shown commented out
            lines.append(f"# {name} = (unset)  # {comment}")
            continue
        if value != info.default:
            comment += f" (default {_toml_value(info.default) if info.default is not None else 'unset'})"
        lines.append(f"{name} = {_toml_value(value)}  # {comment}")
    for name in subsections:
        _emit_table(getattr(section, name), path + [name], lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):  # a TOML basic string: JSON escapes, but no surrogate pairs, and DEL escaped
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, dict):  # a table of names (robot_file.joint_map ...): an inline table
        return "{ " + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + " }" if value else "{}"
    if isinstance(value, BaseModel):  # an element of a list of tables: an inline table, unset keys left out
        items = (f"{k} = {_toml_value(v)}" for k, v in value.model_dump().items() if v is not None)
        return "{ " + ", ".join(items) + " }"
    return "[" + ", ".join(_toml_value(v) for v in value) + "]"
