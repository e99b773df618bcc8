"""Spec models: pydantic v2 models with mjrotor's field types and mjrotor's error messages.

Every YAML format mjrotor reads (airframe, propeller database, reference, sweep) is declared once
as a :class:`SpecModel`: its fields carry their type, range, unit, default and documentation, and
from that one declaration come the validation, the defaults and the JSON Schema
(:func:`json_schema`). Validation errors are translated (:func:`validate`) into the one-line form
mjrotor always used: ``file:line: field.path: what was expected (did you mean ...?)``.

Field types are ``Annotated`` markers that validate with mjrotor's own messages and give the JSON
Schema their range: :class:`Num` (a finite number, optionally positive / bounded, with a unit),
:class:`Int`, :class:`Text`, :class:`Flag`, :class:`Choice` (case-insensitive names with a
did-you-mean), :class:`Vec` (a list of n numbers). A cross-field check raises :func:`bad`
(optionally naming a sub-field: ``bad("...", "cutoff_cell_voltage")``).
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, GetCoreSchemaHandler, GetJsonSchemaHandler, ValidationError
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError, core_schema

from .suggest import suggest
from .yamlio import SpecError, excerpt

ERROR_TYPE = "mjrotor"
M = TypeVar("M", bound="SpecModel")


class SpecModel(BaseModel):
    """Base of every spec section: unknown keys are refused; ``what`` names it in messages."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, use_attribute_docstrings=False)
    what: ClassVar[str] = "a mapping"

    def given(self, name: str) -> bool:
        """Whether the field was written in the spec (not a default)."""
        return name in self.model_fields_set


class FieldProblem(SpecError):
    """A bad field (message and field path; the caller adds the file and the line)."""

    def __init__(self, message: str, path: str | None = None) -> None:
        super().__init__(message, path, None)


def bad(message: str, sub: str | None = None) -> PydanticCustomError:
    """The error a validator raises; ``sub`` names a field below the one validated (a model
    validator's check on one of its fields)."""
    return PydanticCustomError(ERROR_TYPE, "{message}", {"message": message, "sub": sub})


# ---------------------------------------------------------------------------------------------
# how values are described


def kind(value: Any) -> str:
    """What a value is, for 'expected X, got Y' (a long text is cut to an excerpt)."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, str):
        return f"the string {excerpt(value)!r}"
    if isinstance(value, int) and abs(value) > 10**18:
        return f"an integer of {len(str(abs(value)))} digits"
    return f"{type(value).__name__} {excerpt(repr(value))}"


def fmt(values: Any) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


# ---------------------------------------------------------------------------------------------
# field types


class _Marker:
    """An Annotated marker: validates with :meth:`check`, documents itself with :meth:`json`."""

    def what(self) -> str:  # "a positive number (kg)": used in 'expected ...' and 'missing; expected ...'
        raise NotImplementedError

    def check(self, value: Any) -> Any:
        raise NotImplementedError

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.any_schema()

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(self.check, json_schema_input_schema=self.input_schema())

    def __get_pydantic_json_schema__(self, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler) -> dict:
        out = dict(handler(schema))
        out.setdefault("x-expected", self.what())
        return out


def _finite(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise bad(f"expected {what}, got {kind(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise bad(f"expected {what}, got {kind(value)}, too large for a number") from None
    if not math.isfinite(x):
        raise bad(f"expected {what}, got a non-finite number ({value})")
    return x


@dataclass(frozen=True)
class Num(_Marker):
    """A finite number; ``positive`` (> 0), ``nonnegative`` (>= 0), ``minimum``/``maximum``
    (inclusive) bound it; ``unit`` (and any words after it) goes into every message."""

    unit: str = ""
    positive: bool = False
    nonnegative: bool = False
    minimum: float | None = None
    maximum: float | None = None
    bounds: str = ""  # the range in words, for a value outside [minimum, maximum]
    reason: str = ""  # why the range, appended to that message

    def what(self) -> str:
        what = "a positive number" if self.positive else "a non-negative number" if self.nonnegative else "a number"
        return what + (f" ({self.unit})" if self.unit else "")

    def check(self, value: Any) -> float:
        what = self.what()
        x = _finite(value, what)
        if (self.positive and x <= 0) or (self.nonnegative and x < 0):
            raise bad(f"expected {what}, got {value}")
        low = self.minimum is not None and x < self.minimum
        if low or (self.maximum is not None and x > self.maximum):
            if self.bounds:
                expected = self.bounds
            else:
                limit = f"at least {self.minimum:g}" if low else f"at most {self.maximum:g}"
                expected = f"{what} of {limit}"
            raise bad(f"expected {expected}, got {value}" + (f" ({self.reason})" if self.reason else ""))
        return x

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.float_schema(
            gt=0.0 if self.positive else None,
            ge=self.minimum if self.minimum is not None else (0.0 if self.nonnegative else None),
            le=self.maximum,
        )


@dataclass(frozen=True)
class Int(_Marker):
    """A whole number (YAML integer; a float with no fraction is not accepted) in [minimum, maximum]."""

    description: str = "a whole number"
    minimum: int | None = None
    maximum: int | None = None

    def what(self) -> str:
        return self.description

    def check(self, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad(f"expected {self.what()}, got {kind(value)}")
        if (self.minimum is not None and value < self.minimum) or (self.maximum is not None and value > self.maximum):
            raise bad(f"expected {self.what()}, got {kind(value)}")
        return value

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.int_schema(ge=self.minimum, le=self.maximum)


@dataclass(frozen=True)
class Text(_Marker):
    """A string; ``pattern`` (a regular expression) and ``rule`` (its words) restrict it."""

    pattern: str | None = None
    rule: str = ""
    max_length: int | None = None

    def what(self) -> str:
        return "a string" + (f" ({self.rule})" if self.rule else "")

    def check(self, value: Any) -> str:
        import re

        if not isinstance(value, str):
            raise bad(f"expected {self.what()}, got {kind(value)}")
        if self.max_length is not None and len(value) > self.max_length:
            raise bad(f"expected {self.what()} of at most {self.max_length} characters, got {len(value)}")
        if self.pattern is not None and re.fullmatch(self.pattern, value) is None:
            raise bad(f"expected {self.what()}, got {kind(value)}")
        return value

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.str_schema(pattern=self.pattern, max_length=self.max_length)


@dataclass(frozen=True)
class Flag(_Marker):
    def what(self) -> str:
        return "true or false"

    def check(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise bad(f"expected true or false, got {kind(value)}")
        return value

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.bool_schema()


@dataclass(frozen=True)
class Choice(_Marker):
    """One of a fixed set of names, case-insensitive (returned lower-case); ``noun`` names the
    thing in 'unknown <noun> ...'; without it the message is 'expected a or b, got ...'."""

    choices: tuple[str, ...]
    noun: str = ""
    aliases: tuple[str, ...] = ()  # also accepted (e.g. layout aliases), listed after the choices
    hint: str = ""  # words after the list

    def what(self) -> str:
        return " or ".join(self.choices) if len(self.choices) == 2 and not self.noun else "one of " + ", ".join(
            self.choices + self.aliases
        )

    def check(self, value: Any) -> str:
        names = self.choices + self.aliases
        if isinstance(value, str) and value.lower() in names:
            return value.lower()
        if self.noun:
            if not isinstance(value, str):
                raise bad(f"expected a {self.noun} name such as {self.choices[0]}, got {kind(value)}")
            raise bad(
                f"unknown {self.noun} {excerpt(repr(value))}{suggest(value.lower(), names)}; "
                f"expected one of {', '.join(names)}"
                + self.hint
            )
        shown = excerpt(value) if isinstance(value, str) else value
        raise bad(f"expected {self.what()}{self.hint}, got {excerpt(repr(shown))}")

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.literal_schema(list(self.choices + self.aliases))


@dataclass(frozen=True)
class Vec(_Marker):
    """A list of exactly ``n`` finite numbers (``unit`` in the messages)."""

    n: int
    unit: str = ""
    nonnegative: bool = False

    def what(self) -> str:
        return f"a list of {self.n} numbers" + (f" ({self.unit})" if self.unit else "")

    def check(self, value: Any) -> tuple[float, ...]:
        what = self.what()
        if not isinstance(value, list | tuple) or len(value) != self.n:
            extra = f" of length {len(value)}" if isinstance(value, list | tuple) else ""
            raise bad(f"expected {what}, got {kind(value)}{extra}")
        out = tuple(_finite(v, what) for v in value)
        if self.nonnegative and min(out) < 0:
            raise bad(f"expected {what}, each >= 0, got {list(value)}")
        return out

    def input_schema(self) -> core_schema.CoreSchema:
        item = core_schema.float_schema(ge=0.0 if self.nonnegative else None)
        return core_schema.list_schema(item, min_length=self.n, max_length=self.n)


# ---------------------------------------------------------------------------------------------
# validation with mjrotor's messages


LineMap = dict[str, int]


def validate(model: type[M], data: Any, lines: Mapping[str, int] | None = None) -> M:
    """``model`` validated from ``data``; FieldProblem (message, path) with mjrotor's wording.

    The error reported is the first unknown key if there is one (as a reader scanning the file
    would see it), else the first error in the order the model declares its fields."""
    if not isinstance(data, Mapping):
        raise FieldProblem(f"expected {model.what}, got {kind(data)}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise translate(exc, model) from None


def translate(exc: ValidationError, model: type[BaseModel]) -> FieldProblem:
    errors = exc.errors(include_url=False)
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(first["loc"])
    kind_ = first["type"]
    ctx = first.get("ctx") or {}
    if kind_ == ERROR_TYPE:
        sub = ctx.get("sub")
        return FieldProblem(str(ctx["message"]), join_path(loc, sub))
    if kind_ == "extra_forbidden":
        owner = model_at(model, loc[:-1])
        allowed = field_names(owner) if owner is not None else []
        key = str(loc[-1])
        return FieldProblem(
            f"unknown key {excerpt(key)!r}{suggest(key, allowed)}; allowed keys: {', '.join(allowed)}",
            join_path(loc),
        )
    if kind_ == "missing":
        info = field_at(model, loc)
        return FieldProblem(f"missing; expected {expected_of(info)}", join_path(loc))
    if kind_ in ("model_type", "model_attributes_type", "dict_type"):
        owner = model_at(model, loc)
        what = owner.what if owner is not None and issubclass(owner, SpecModel) else "a mapping"
        return FieldProblem(f"expected {what}, got {kind(first.get('input'))}", join_path(loc))
    if kind_ in PYDANTIC_TYPES:
        return FieldProblem(f"expected {PYDANTIC_TYPES[kind_]}, got {kind(first.get('input'))}", join_path(loc))
    if kind_ == "list_type":
        return FieldProblem(f"expected a list, got {kind(first.get('input'))}", join_path(loc))
    return FieldProblem(str(first["msg"]), join_path(loc))  # a type pydantic checks itself (none today)


PYDANTIC_TYPES = {
    "string_type": "a string",
    "bool_type": "true or false",
    "int_type": "a whole number",
    "float_type": "a number",
    "dict_type": "a mapping",
    "list_type": "a list",
}


def join_path(loc: Sequence[Any], sub: str | None = None) -> str | None:
    """('rotors', 3, 'spin') -> 'rotors[3].spin'."""
    out = ""
    for step in loc:
        if isinstance(step, int):
            out += f"[{step}]"
        else:
            out += f".{step}" if out else str(step)
    if sub:
        out += sub if sub.startswith("[") else (f".{sub}" if out else sub)
    return out or None


def field_names(model: type[BaseModel]) -> list[str]:
    return [info.alias or name for name, info in model.model_fields.items()]


def _strip(annotation: Any) -> Any:
    """The model/list/dict type inside Optional[...] / Annotated[...]."""
    while True:
        origin = get_origin(annotation)
        if origin is typing.Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in get_args(annotation) if a is not type(None)]
            annotation = args[0] if len(args) == 1 else annotation
            if len(args) != 1:
                return annotation
        else:
            return annotation


def _child_type(annotation: Any, step: Any) -> Any:
    annotation = _strip(annotation)
    origin = get_origin(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel) and isinstance(step, str):
        info = _field(annotation, step)
        return None if info is None else info.annotation
    if origin in (list, tuple) and isinstance(step, int):
        return get_args(annotation)[0]
    if origin is dict and isinstance(step, str):
        return get_args(annotation)[1]
    return None


def _field(model: type[BaseModel], key: str) -> FieldInfo | None:
    for name, info in model.model_fields.items():
        if key in (name, info.alias):
            return info
    return None


def model_at(model: type[BaseModel], loc: Sequence[Any]) -> type[BaseModel] | None:
    annotation: Any = model
    for step in loc:
        annotation = _child_type(annotation, step)
        if annotation is None:
            return None
    annotation = _strip(annotation)
    return annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None


def field_at(model: type[BaseModel], loc: Sequence[Any]) -> FieldInfo | None:
    owner = model_at(model, loc[:-1]) if loc else None
    return _field(owner, str(loc[-1])) if owner is not None else None


def expected_of(info: FieldInfo | None) -> str:
    """What a field holds, in words: its marker's description or its section's ``what``."""
    if info is None:
        return "a value"
    for meta in info.metadata:
        if isinstance(meta, _Marker):
            return meta.what()
    inner = _strip(info.annotation)
    if get_origin(inner) is typing.Annotated:
        for meta in get_args(inner)[1:]:
            if isinstance(meta, _Marker):
                return meta.what()
    if isinstance(inner, type) and issubclass(inner, SpecModel):
        return inner.what
    if info.description:
        return info.description
    return "a value"


# ---------------------------------------------------------------------------------------------
# JSON Schema


def json_schema(model: type[BaseModel], *, title: str, schema_id: str | None = None) -> dict:
    """The JSON Schema (draft 2020-12) of a spec model, for editors and validators."""
    out = model.model_json_schema(mode="validation")
    head: dict[str, Any] = {"$schema": "https://json-schema.org/draft/2020-12/schema"}
    if schema_id:
        head["$id"] = schema_id
    head["title"] = title
    out.pop("title", None)
    return {**head, **out}


def schema_paths(model: type[BaseModel]) -> tuple[dict[str, tuple[str, ...]], set[str]]:
    """The mappings of a spec and their keys (``"rotors[]"``: an element of a list), and the
    fields whose value is a list that may be indexed - for field paths such as
    ``rotors[*].tilt_deg`` (the sweep's ``fields``)."""
    mappings: dict[str, tuple[str, ...]] = {}
    lists: set[str] = set()

    def visit(m: type[BaseModel], at: str) -> None:
        mappings[at] = tuple(field_names(m))
        for name, info in m.model_fields.items():
            key = info.alias or name
            here = f"{at}.{key}" if at else key
            walk(info.annotation, list(info.metadata), here)

    def walk(annotation: Any, metadata: list[Any], here: str) -> None:
        inner = _strip(annotation)
        metas = metadata + (list(get_args(inner)[1:]) if get_origin(inner) is typing.Annotated else [])
        if get_origin(inner) is typing.Annotated:
            inner = _strip(get_args(inner)[0])
        depth = next((getattr(m, "list_depth", None) for m in metas if hasattr(m, "list_depth")), None)
        if any(isinstance(m, Vec) for m in metas):
            depth = 1
        if depth:
            lists.add(here)
            for k in range(1, depth):
                lists.add(here + "[]" * k)
            return
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            visit(inner, here)
        elif get_origin(inner) in (list, tuple):
            lists.add(here)
            walk(get_args(inner)[0], [], here + "[]")

    visit(model, "")
    return mappings, lists


Validator = Callable[[Any], Any]
