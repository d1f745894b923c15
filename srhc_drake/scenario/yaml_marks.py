"""Where a key sits in a YAML text, and the valid key nearest to a mistyped one.

:func:`key_line` composes the YAML text (``yaml.compose`` with ``yaml.SafeLoader``: the node tree
without constructing any object, every node carrying its ``start_mark``) and walks the mapping
keys and sequence indices of ``path`` down to the key node; its ``start_mark.line + 1`` is the
1-based line shown to the user. :func:`nearest_key` is ``difflib.get_close_matches`` (Ratcliff–
Obershelp similarity ≥ 0.6, Python's standard library) over the valid keys, tried also on the
prefix match so that an abbreviation such as ``goal_tol`` finds ``goal_tolerance``.
:func:`unknown_key_message` joins both into one line: ``unknown key (line 7); did you mean
goal_tolerance?``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence

__all__ = ["key_line", "nearest_key", "unknown_key_message"]


def nearest_key(key: str, valid: Iterable[str]) -> str | None:
    """The valid key nearest to ``key``: a close match by similarity, else the only valid key that
    starts with ``key`` (an abbreviation), else None."""
    valid = sorted(str(v) for v in valid)
    match = difflib.get_close_matches(str(key), valid, n=1, cutoff=0.6)
    if match:
        return match[0]
    starts = [v for v in valid if v.startswith(str(key))]
    return starts[0] if len(starts) == 1 else None


def key_line(text: str | None, path: Sequence[str | int]) -> int | None:
    """1-based line of the key at ``path`` (mapping keys and list indices) in the YAML ``text``;
    None when the text is not given, not parseable, or the path is not found."""
    if text is None:
        return None
    import yaml

    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    line = None
    for step in path:
        if isinstance(node, yaml.MappingNode) and isinstance(step, str):
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == step:
                    line, node = k.start_mark.line + 1, v
                    break
            else:
                return None
        elif isinstance(node, yaml.SequenceNode) and isinstance(step, int):
            if not 0 <= step < len(node.value):
                return None
            node = node.value[step]
            line = node.start_mark.line + 1
        else:
            return None
    return line


def unknown_key_message(
    key: str, valid: Iterable[str], text: str | None, path: Sequence[str | int]
) -> str:
    """``unknown key (line L); did you mean K?`` — each part only when known."""
    msg = "unknown key"
    line = key_line(text, path)
    if line is not None:
        msg += f" (line {line})"
    near = nearest_key(key, valid)
    if near is not None:
        msg += f"; did you mean {near}?"
    return msg
