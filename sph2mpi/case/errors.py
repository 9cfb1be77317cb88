"""One-line case errors, ``"<key.path>: <what is wrong> (got <value>; allowed: <...>)"``.

:func:`translate` turns pydantic's first error into that line: the key path from its location, the
problem from its type and from the field's declared type and bounds (:func:`expected`,
:func:`bounds`, which also write the comments of the default case). Checks raise :func:`refuse`.
"""

import dataclasses
import functools
import types
import typing
from typing import Any, Literal, Mapping

from pydantic_core import PydanticCustomError

_UNSET = object()
_SIGN = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
_BRACKET = {"gt": "(", "ge": "[", "lt": ")", "le": "]"}


class CaseError(ValueError):
    """A case that cannot be run. ``str(err)`` is one line that starts with the key path (``err.path``)."""

    def __init__(self, message: str, path: str | None = None):
        super().__init__(" ".join(str(message).split()))
        self.path = path

    def __reduce__(self):
        return type(self), (str(self), self.path)


def message(problem: str, got: Any = _UNSET, allowed: Any = None) -> str:
    """``"<problem> (got <got>; allowed: <allowed>)"``, each part only when given."""
    text = repr(dict(got) if isinstance(got, Mapping) else got)
    detail = [] if got is _UNSET else [f"got {text if len(text) <= 80 else text[:77] + '...'}"]
    if allowed is not None:
        detail.append(f"allowed: {allowed if isinstance(allowed, str) else ', '.join(map(str, allowed))}")
    return problem + (f" ({'; '.join(detail)})" if detail else "")


def join(path: str, key: Any) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path and key and not key.startswith("[") else f"{path}{key}"


def fail(path: str, problem: str, **detail):
    raise CaseError(f"{path or '<case>'}: {message(problem, **detail)}", path or "<case>")


def refuse(key: str, problem: str, **detail):
    """In a validator: refuse ``key`` (relative to the section validated; ``""``: the section)."""
    raise PydanticCustomError("case", "{text}", {"key": key, "text": message(problem, **detail)})


def strip(ann) -> tuple[Any, bool]:
    """``(annotation without Annotated and None, optional?)``."""
    optional = False
    while typing.get_origin(ann) in (typing.Annotated, typing.Union, types.UnionType):
        args = typing.get_args(ann)
        optional = optional or type(None) in args
        ann = next(a for a in args if a is not type(None))
    return ann, optional


def keys(cls) -> str:
    return getattr(cls, "KEYS", None) or ", ".join(f.name for f in dataclasses.fields(cls) if f.init)


def expected(ann) -> tuple[str, Any]:
    """``(what a value must be, allowed values or None)`` for a field's annotation."""
    ann, optional = strip(ann)
    args, origin = typing.get_args(ann), typing.get_origin(ann)
    item = strip(args[0])[0] if origin is tuple else None
    what = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(ann, "a value")
    allowed = None
    if origin is Literal:
        what, allowed = "a string", list(args)
    elif dataclasses.is_dataclass(ann):
        what, allowed = "a mapping", f"keys {keys(ann)}"
    elif origin is tuple and args[-1] is not Ellipsis:
        what = "a list of two numbers"
    elif origin is tuple:
        what = "a list of mappings" if dataclasses.is_dataclass(item) else "a list"
        allowed = list(typing.get_args(item)) if typing.get_origin(item) is Literal else None
    return what + (" or null" if optional else ""), allowed


def bounds(info) -> str:
    """``"> 0"``, ``">= 0"``, ``"in (0, 1]"``, ... from a field's gt/ge/lt/le (``""`` if none)."""
    b = [(k, getattr(m, k)) for m in info.metadata for k in _SIGN if hasattr(m, k)]   # the lower bound first
    if len(b) == 2:
        (lo, a), (hi, z) = b
        return f"in {_BRACKET[lo]}{a:g}, {z:g}{_BRACKET[hi]}"
    return "".join(f"{_SIGN[k]} {v:g}" for k, v in b)


def _field_at(cls, loc):
    """``(owner class, key, FieldInfo, annotation)`` at an error location (info None: an unknown key)."""
    name = info = None
    ann = cls
    for part in loc:
        item = strip(ann)[0]
        if isinstance(part, int):                                   # an item of a tuple
            ann = typing.get_args(item)[0]
        elif part in getattr(item, "__pydantic_fields__", {}):
            cls, name, info = item, part, item.__pydantic_fields__[part]
            ann = info.annotation
        else:
            return (item if dataclasses.is_dataclass(item) else cls), part, None, None
    return cls, name, info, ann


def translate(exc, root) -> CaseError:
    """The first error of a pydantic ``ValidationError`` (validating ``root``) as a :class:`CaseError`."""
    e = exc.errors(include_url=False)[0]
    kind, loc, got = e["type"], e["loc"], e.get("input")
    if kind == "missing" and isinstance(loc[-1], int):      # a pair with one number
        kind, loc = "tuple_type", loc[:-1]
    path = functools.reduce(join, loc, "")
    owner, name, info, ann = _field_at(root, loc)
    must, allowed = expected(ann)
    if kind == "case":
        path, problem = join(path, e["ctx"]["key"]), e["ctx"]["text"]
    elif kind in ("unexpected_keyword_argument", "extra_forbidden"):
        problem = message("unknown key", allowed=keys(owner).split(", "))
    elif kind.startswith("missing"):
        problem = "missing required key"
    elif kind.startswith(("greater_than", "less_than", "finite")):
        problem = message(f"must be {bounds(info) or 'finite'}", got=float(got) if must.startswith("a number")
                          else got)
    elif kind == "string_pattern_mismatch":
        pattern = e["ctx"]["pattern"].strip("^$")
        problem = message(f"invalid {info.title}", got=got, allowed=f"regex {pattern}")
    elif kind == "too_short":
        problem = message(f"needs at least {e['ctx']['min_length']} entry", got=got)
    elif kind == "literal_error" and isinstance(got, str):
        problem = message(f"unknown {info.title or name.replace('_', ' ')}", got=got, allowed=allowed)
    else:
        problem = message(f"must be {must}", got=got, allowed=allowed)
    return CaseError(f"{path or '<case>'}: {problem}", path or "<case>")
