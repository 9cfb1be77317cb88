"""Case files: YAML read safely, merged over the default case, validated by :mod:`sph2mpi.case.schema`.

A case file holds only the keys it changes. :func:`parse_case` merges it over the default case
(``Case().to_dict()``) by these rules (:data:`MERGE_RULES`, also the default case's header):
"""

import copy
import os
import re
from pathlib import Path
from typing import Any, Mapping

import yaml
from pydantic import TypeAdapter, ValidationError

from sph2mpi.case.errors import CaseError, fail, join, translate
from sph2mpi.case.schema import Case, option_value

MERGE_RULES = """\
A case file holds only the keys it changes; it is merged over this file:
  * maps merge key by key and the case file wins; unknown keys are errors;
  * lists (fluid, output.fields, output.gauges, output.probes) replace the default list;
  * a map whose `kind` changes (transform, transform.bottom) replaces the default map as a whole,
    because its parameters belong to the kind; a transform keeps its `bottom` (the scene's bed);
  * solver options are flattened to PETSc option names and merged option by option.
A case may also hold a `quick:` block: case keys (same rules) for a coarse, short variant, merged over
the case by `python -m sph2mpi CASE.yaml --quick`. `--set KEY=VALUE` merges one key over everything."""
__doc__ += "\n" + MERGE_RULES + "\n"


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys, anchors and aliases (a few hundred bytes of nested
    aliases expand to gigabytes), and reads ``1e-6`` as a float (YAML 1.2, not a string)."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            raise yaml.composer.ComposerError(None, None, "anchors and aliases (&name, *name) are not "
                                              "allowed in a case file", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, (list, dict, set)):
                raise yaml.constructor.ConstructorError(None, None, "a key must be a name or number, "
                                                        f"not {type(key).__name__}", key_node.start_mark)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}",
                                                        key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes strings such as ``"1e-08"`` which :class:`_Loader` would read as floats."""


for _cls in (_Loader, _Dumper):
    _cls.add_implicit_resolver("tag:yaml.org,2002:float",
                               re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                               list("-+0123456789"))


def load_yaml(path: str | os.PathLike) -> dict:
    """A YAML case file's mapping; :class:`CaseError` (naming the file, and the line of a YAML error) for
    a missing or unreadable file, bad YAML, duplicate keys, anchors or aliases, no mapping, no keys."""
    name = os.fspath(path)
    try:
        data = yaml.load(Path(name).read_text(encoding="utf-8"), Loader=_Loader)
    except FileNotFoundError:
        raise CaseError(f"{name}: case file not found", name) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{name}: cannot read the case file: {exc}", name) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{name}:{mark.line + 1}:{mark.column + 1}" if mark else name
        syntax = isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError))
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        raise CaseError(f"{where}: YAML {'syntax ' if syntax else ''}error: {problem}", where) from None
    except yaml.YAMLError as exc:
        raise CaseError(f"{name}: YAML error: {exc}", name) from None
    if data is None or data == {}:
        fail(name, "the case file holds no keys (it would run the whole default case into runs/case/); "
             "give the keys that differ from python -m sph2mpi --print-default-case")
    if not isinstance(data, dict):
        fail(name, "a case file must hold a mapping of keys", got=type(data).__name__)
    return data


def _flatten_options(raw: Any, path: str, prefix: str = "") -> dict:
    """Join nested option keys with ``_`` (values untouched); ``{pc: {type: ilu}} -> {pc_type: ilu}``."""
    if not isinstance(raw, Mapping):
        fail(path, "must be a mapping of PETSc options", got=raw)
    out = {}
    for key, value in raw.items():
        kpath = join(path, str(key))
        if not isinstance(key, str) or not re.fullmatch(r"[a-z0-9_]+", key):
            fail(kpath, "invalid PETSc option name (lower-case letters, digits and '_', no leading '-')",
                 got=key)
        sub = (_flatten_options(value, kpath, f"{prefix}{key}_") if isinstance(value, Mapping)
               else {prefix + key: value})
        for name, v in sub.items():
            if name in out:
                fail(kpath, f"sets the PETSc option {name!r} twice")
            out[name] = v
    return out


class _Item(int):
    """A list index in ``--set`` overrides (``fluid[0].level=...``): merged into that list item."""


def _merge(default: Any, user: Any, path: str = "") -> Any:
    """User over default by :data:`MERGE_RULES`; a mapping of :class:`_Item` keys (from
    :func:`dotted_overrides`) is merged into those items of the default's list."""
    if path == "solver":                     # option by option, values as text
        flat = {**_flatten_options(default, path), **_flatten_options(user, path)}
        for name, value in flat.items():
            if not (value is None or isinstance(value, (str, bool, int, float))):
                fail(join(path, name), "a PETSc option value must be a string, number, true/false or null",
                     got=value)
        return {name: option_value(value) for name, value in flat.items()}
    if isinstance(user, Mapping) and user and all(isinstance(k, _Item) for k in user):
        items = list(default) if isinstance(default, (list, tuple)) else []
        for k, value in user.items():
            if not 0 <= k < len(items):
                fail(f"{path}[{k}]", f"no such item: {path} has {len(items)} (indices 0 to "
                     f"{len(items) - 1})" if items else
                     f"no such item: {path} is empty" if isinstance(default, (list, tuple)) else
                     f"no such item: {path} is not a list here")
            items[k] = _merge(items[k], value, f"{path}[{k}]")
        return items
    if not (isinstance(default, Mapping) and isinstance(user, Mapping)):
        return copy.deepcopy(user)
    if "kind" in user and user["kind"] != default.get("kind"):
        out = copy.deepcopy(dict(user))
        if "bottom" in default and "bottom" not in user:   # the bed is the scene's, not the kind's
            out["bottom"] = copy.deepcopy(default["bottom"])
        return out
    out = copy.deepcopy(dict(default))
    for key, value in user.items():
        out[key] = (_merge(default[key], value, join(path, str(key))) if key in default
                    else copy.deepcopy(value))
    return out


def dotted_overrides(pairs) -> dict:
    """``["resolution.dx=0.02", "time.end=5"]`` -> ``{"resolution": {"dx": 0.02}, "time": {"end": 5}}``
    (each value read as YAML); a list item is addressed by its index, ``fluid[0].wave.rows=still``
    (merged into that item of the case's list). Raises :class:`CaseError` naming a malformed pair."""
    out: dict = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not re.fullmatch(r"[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*", key.strip()):
            fail("--set", "expects KEY=VALUE with a dotted key, e.g. resolution.dx=0.02 or "
                 "fluid[0].level=0.3", got=pair)
        parts = [_Item(i) if i else name for name, i in re.findall(r"([A-Za-z_]\w*)|\[(\d+)\]", key)]
        try:
            value = yaml.load(text, Loader=_Loader)
        except yaml.YAMLError:
            fail(f"--set {key}", "the value is not valid YAML", got=text)
        node = out
        for name in parts[:-1]:
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                fail(f"--set {key}", f"{name!r} was already set to a value, not a mapping")
        node[parts[-1]] = value
    return out


_ADAPTER = TypeAdapter(Case)
_DEFAULT = Case().to_dict()


def parse_case(source: str | os.PathLike | Mapping, quick: bool = False,
               overrides: Mapping | None = None) -> Case:
    """Parse and validate a case: ``source`` (a YAML file's path, or a mapping) merged over the default
    case; with ``quick``, its ``quick:`` block (a coarse, short variant; an error if it has none)
    merged over it; then ``overrides`` (e.g. from ``--set``). Returns the :class:`Case`, its
    ``source`` the merged case as YAML text. Raises :class:`CaseError` (one line, the key path first)."""
    if isinstance(source, Mapping):
        raw = dict(source)
    elif isinstance(source, (str, os.PathLike)):
        if isinstance(source, str) and "\n" in source:
            fail("source", "parse_case takes a path or a mapping, not YAML text", got=source)
        raw = load_yaml(source)
    else:
        fail("source", "must be a path or a mapping", got=source)
    if "quick" in raw:
        variant = raw.pop("quick")
        if not isinstance(variant, Mapping):
            fail("quick", "must be a mapping of case keys (the coarse, short variant)", got=variant)
        if quick:
            if "quick" in variant:
                fail("quick.quick", "a quick variant cannot have its own quick variant")
            raw = _merge(raw, variant, "")
    elif quick:
        fail("quick", "this case has no quick variant (a 'quick:' block of case keys)")
    if overrides:
        raw = _merge(raw, overrides, "")
    try:
        case = _ADAPTER.validate_python(_merge(_DEFAULT, raw))
    except ValidationError as exc:
        raise translate(exc, Case) from None
    object.__setattr__(case, "source", yaml.dump(case.to_dict(), Dumper=_Dumper, sort_keys=False,
                                                 default_flow_style=None))
    return case
