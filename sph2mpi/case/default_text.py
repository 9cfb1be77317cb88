"""The commented default case (``python -m sph2mpi --print-default-case``), generated from the schema:
every key with its default and, as its comment, the field's description and what its type allows."""

import dataclasses
import textwrap
import typing

import yaml
from pydantic_core import to_jsonable_python

from sph2mpi.case.errors import bounds, strip
from sph2mpi.case.loading import MERGE_RULES
from sph2mpi.case.schema import SOLVER_DEFAULTS, Case

HEADER = ("sph2mpi default case: every key, what it is, its unit and its allowed values (generated from "
          "sph2mpi/case/schema.py).\n\n" + MERGE_RULES + "\nUnits: SI. Lengths are metres in REAL space "
          "unless stated; times are simulated seconds. Integers are accepted where a real number is "
          "expected; 1e-6 and 1.0e-6 are both numbers. Why the defaults are what they are: "
          "docs/case_defaults.md.")
WIDTH, COLUMN = 105, 27


def _doc(info) -> str:
    """The field's description and what its type allows."""
    ann, optional = strip(info.annotation)
    item = strip(typing.get_args(ann)[0])[0] if typing.get_origin(ann) is tuple else None
    if typing.get_origin(ann) is typing.Literal:
        allowed = " | ".join(map(str, typing.get_args(ann)))
    elif typing.get_origin(item) is typing.Literal:
        allowed = "any of " + ", ".join(typing.get_args(item))
    elif dataclasses.is_dataclass(item):
        allowed = "each: " + "; ".join(f"{k}: {_doc(f)}" for k, f in item.__pydantic_fields__.items())
    elif ann in (bool, int, float):
        allowed = {bool: "true or false", int: f"integer {bounds(info)}".rstrip(), float: bounds(info)}[ann]
    else:
        pattern = any(getattr(m, "pattern", None) for m in info.metadata)
        allowed = "letters, digits, '_', '.', '+', '-'" if pattern else ""
    if optional and allowed:
        allowed += ", or null"
    return "; ".join(t for t in (info.description, allowed) if t)


def _line(out, pad, code, comment, above=False):
    """``code`` and its ``comment``: beside it from COLUMN on if that fits in WIDTH, else wrapped above."""
    line = f"{(pad + code).ljust(COLUMN - 1)} # {comment}"
    if above or len(line) > WIDTH:
        out += textwrap.wrap(comment, WIDTH, initial_indent=pad + "# ", subsequent_indent=pad + "# ")
        line = pad + code
    out.append(line)


def _value(v) -> str:
    return yaml.safe_dump(to_jsonable_python(v), default_flow_style=True, width=10_000).splitlines()[0]


def _emit(obj, out, pad="", head=None):
    """The keys of the section ``obj`` at indent ``pad`` (``head``: the first line's, ``- `` for an item)."""
    for f in (f for f in dataclasses.fields(obj) if f.init):
        name, info, value = f.name, obj.__pydantic_fields__[f.name], getattr(obj, f.name)
        head, comment = head or pad, _doc(info)
        if dataclasses.is_dataclass(value):
            _line(out, head, f"{name}:", comment)
            _emit(value, out, pad + "  ")
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            _line(out, head, f"{name}:", info.description)
            for item in value:
                _emit(item, out, pad + "    ", head=pad + "  - ")
        elif name == "params":
            what = f"a parameter of the {obj.kind} {type(obj).__name__.removesuffix('Spec').lower()}"
            for key, v in value.items():
                _line(out, head, f"{key}: {_value(v)}", what)
        elif name == "solver":
            _line(out, head, f"{name}:", comment, above=True)
            for key, (v, what) in SOLVER_DEFAULTS.items():
                _line(out, pad + "  ", f"{key}: {_value(v)}", what)
        else:
            _line(out, head, f"{name}: {_value(value)}", comment, above=value == ())
        head = None
        if not pad:
            out.append("")


def default_case_text() -> str:
    """The default case as commented YAML (it parses to ``Case()``)."""
    out = [("# " + ln).rstrip() for par in HEADER.splitlines() for ln in
           textwrap.wrap(par, WIDTH - 2, subsequent_indent=" " * (len(par) - len(par.lstrip(" *")))) or [""]]
    out.append("")
    _emit(Case(), out)
    return "\n".join(out).rstrip() + "\n"
