"""Loading a scenario: a shipped name or a YAML file or text, read strictly, then validated.

The text is parsed first by :func:`strict_yaml` (``yaml.SafeLoader``; no duplicate keys, anchors,
aliases or merge keys) and checked against the dataclass schema of
:mod:`srhc_drake.scenario.model` by :func:`check_types`, so that an unknown key or a wrong type is
reported with its dotted field name; then Drake's typed loader
(``pydrake.common.yaml.yaml_load_typed``) builds the :class:`~srhc_drake.scenario.model.Scenario`
and :func:`~srhc_drake.scenario.validation.validate_scenario` checks it.
"""

# No `from __future__ import annotations`: check_types reads the dataclasses' field types.
import dataclasses
import os
import re
import typing
from pathlib import Path

from srhc_drake.core.checks import is_number, shown
from srhc_drake.core.errors import InputError
from srhc_drake.scenario.model import SCENARIO_DIR, Scenario
from srhc_drake.scenario.world_settings import resolve_paths
from srhc_drake.scenario.yaml_marks import unknown_key_message

__all__ = [
    "MAX_SCENARIO_BYTES",
    "check_types",
    "is_scenario_path",
    "list_scenarios",
    "load_scenario",
    "read_text_file",
    "scenario_from_yaml",
    "strict_yaml",
]


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def check_types(
    raw: object, schema: typing.Any, prefix: str = "", text: str | None = None, path: tuple = ()
) -> None:
    """Check the raw YAML mapping against the dataclass ``schema`` before Drake's loader builds it,
    so that an unknown key or a wrongly typed value is reported with its full dotted field name
    (Drake's own error names neither). An unknown key gets its line in ``text`` and the nearest
    valid key (:func:`srhc_drake.scenario.yaml_marks.unknown_key_message`)."""
    where = prefix.rstrip(".") or "scenario"
    if not isinstance(raw, dict):
        raise InputError(where, f"must be a mapping, got {type(raw).__name__}")
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        name = f"{prefix}{key}"
        if key not in hints:
            raise InputError(name, unknown_key_message(key, hints, text, (*path, key)))
        t = hints[key]
        if dataclasses.is_dataclass(t):
            check_types(value, t, name + ".", text, (*path, key))
        elif t is float:
            if not is_number(value):
                raise InputError(name, f"must be a number, got {shown(value)}")
        elif t is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(name, f"must be an integer, got {shown(value)}")
        elif t is bool:
            if not isinstance(value, bool):
                raise InputError(name, f"must be true or false, got {shown(value)}")
        elif t is str:
            if not isinstance(value, str):
                raise InputError(name, f"must be a string, got {shown(value)}")
        elif typing.get_origin(t) is list:
            if not isinstance(value, list):
                raise InputError(name, f"must be a list, got {shown(value)}")
            (item,) = typing.get_args(t)
            for j, v in enumerate(value):
                if dataclasses.is_dataclass(item):
                    check_types(v, item, f"{name}[{j}].", text, (*path, key, j))
                elif item is float and not is_number(v):
                    raise InputError(f"{name}[{j}]", f"must be a number, got {shown(v)}")
                elif typing.get_origin(item) is list:
                    if not isinstance(v, list) or not all(is_number(e) for e in v):
                        raise InputError(
                            f"{name}[{j}]", f"must be a list of numbers, got {shown(v)}"
                        )


#: the largest scenario file or text read (a scenario is a few hundred bytes; 10⁴ obstacles fit)
MAX_SCENARIO_BYTES = 4 * 2**20


_YAML12_FLOAT = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


def strict_yaml(text: str) -> typing.Any:
    """Parse YAML with ``yaml.SafeLoader`` (no code-execution tags), refusing what makes a scenario
    ambiguous or unbounded: a duplicate key (the last one would silently win), an anchor, an
    alias or a merge key ``<<`` (an alias bomb expands a few hundred bytes into gigabytes; the
    refusal comes at the first anchor, before anything is expanded)."""
    import yaml

    class Loader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            event = self.peek_event()
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                line = event.start_mark.line + 1
                raise InputError(
                    "scenario", f"YAML anchors and aliases are not accepted (line {line})"
                )
            return super().compose_node(parent, index)

        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                line = key_node.start_mark.line + 1
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise InputError(
                        "scenario", f"YAML merge keys '<<' are not accepted (line {line})"
                    )
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:
                    raise InputError(
                        "scenario", f"a mapping key must be a name (line {line})"
                    ) from None
                if dup:
                    raise InputError(str(key), f"duplicate key (line {line})")
            return super().construct_mapping(node, deep=deep)

    # floats as YAML 1.2 writes them (Drake's loader): 1.0e308 and 1e5 too, not only 1.0e+308
    Loader.yaml_implicit_resolvers = {
        k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+0123456789."))
    return yaml.load(text, Loader=Loader)  # noqa: S506 - a SafeLoader subclass


def read_text_file(path: str | os.PathLike, field: str, limit: int = MAX_SCENARIO_BYTES) -> str:
    """The UTF-8 text of an input file (a scenario, a ``--plan``), with one-line answers naming
    ``field`` for what is not a readable regular file of at most ``limit`` bytes (a directory, a
    FIFO or device such as /dev/null, a missing file, a path too long, unreadable bytes)."""
    import stat

    text = str(path)
    path = Path(text)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(field, f"file not found: {shown(text)}") from None
    except OSError as exc:
        raise InputError(field, f"cannot read {shown(text)}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(field, f"{shown(text)} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(field, f"{shown(text)} is not a regular file (a FIFO or device)")
    if st.st_size > limit:
        raise InputError(field, f"file is {st.st_size} bytes, more than the limit {limit}")
    try:
        return path.read_text()
    except UnicodeDecodeError:
        raise InputError(field, f"{shown(text)} is not UTF-8 text") from None
    except OSError as exc:
        raise InputError(field, f"cannot read {shown(text)}: {exc.strerror}") from None


def _read_scenario_file(path: Path, text: str) -> str:
    """The text of a scenario file (:func:`read_text_file`, field ``scenario``)."""
    return read_text_file(text, "scenario")


def _load_typed(*, data: str | None = None, filename: str | None = None) -> Scenario:
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    if filename is not None:
        data = _read_scenario_file(Path(filename), filename)
    if data is None:
        raise TypeError("_load_typed needs data or filename")
    if len(data) > MAX_SCENARIO_BYTES:
        raise InputError("scenario", f"more than {MAX_SCENARIO_BYTES} bytes of YAML")
    try:
        raw = strict_yaml(data)
        if raw is None or (isinstance(raw, dict) and not raw):
            # an empty file (or only comments): Drake's loader fails with a TypeError about
            # NoneType (issue 25, item 6)
            raise InputError("scenario", "the scenario file is empty (no YAML mapping)")
        if not isinstance(raw, dict):
            raise InputError(
                "scenario",
                f"the file's top level must be a mapping of fields, not a {type(raw).__name__}",
            )
        check_types(raw, Scenario, text=data)
        return yaml_load_typed(schema=Scenario, data=data)
    except InputError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise InputError("scenario", f"YAML syntax error{where}: {problem}") from None
    except RuntimeError as exc:  # Drake's loader reports unknown keys and wrong types
        msg = " ".join(str(exc).split())
        unknown = re.search(r"The fields \[(.*?)\] were unknown", msg)
        if unknown:
            raise InputError(unknown.group(1).replace("'", ""), "unknown key") from None
        raise InputError("scenario", msg) from None
    except (TypeError, ValueError, AssertionError, KeyError) as exc:
        raise InputError("scenario", " ".join(str(exc).split())) from None


def is_scenario_path(text: str) -> bool:
    """True when ``text`` names a file: it contains a path separator or ends in .yaml / .yml.
    Anything else is a scenario name (one of :func:`list_scenarios`), never a path."""
    return "/" in text or "\\" in text or text.endswith((".yaml", ".yml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario by shipped name (``paper_fig2``, one of
    :func:`list_scenarios`) or by an explicit YAML path (with a ``/`` or a ``.yaml`` / ``.yml``
    suffix); a name is never resolved as a path."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or is_scenario_path(text):
        path = Path(text)
        scenario = _load_typed(filename=str(path))
        resolve_paths(scenario.world, path.resolve().parent)
        if not scenario.name:
            scenario.name = path.stem
    else:
        if text not in list_scenarios():
            raise InputError(
                "scenario",
                f"unknown scenario {shown(text)}; shipped: {', '.join(list_scenarios())} "
                "(a file needs a path with '/' or a .yaml suffix)",
            )
        scenario = _load_typed(filename=str(SCENARIO_DIR / f"{text}.yaml"))
        resolve_paths(scenario.world, SCENARIO_DIR)
        if not scenario.name:
            scenario.name = text
    return scenario.validate()


def scenario_from_yaml(text: str) -> Scenario:
    """Load and validate a scenario from YAML text."""
    return _load_typed(data=text).validate()
