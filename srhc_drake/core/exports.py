"""Lazy re-exports for the packages' ``__init__`` modules (PEP 562 module ``__getattr__``).

A package names what a user imports from it (``from srhc_drake import load_scenario``) without
importing the modules that define those names until one is asked for: ``import srhc_drake`` stays
cheap (no pydrake, no numba, none of the upper layers), and importing one module of a
sub-package does not import its siblings. Each exported name maps to ``"module:attribute"``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: dict[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the package ``package``: an attribute ``name`` of
    ``exports`` is ``getattr(import_module(module), attribute)`` for its ``"module:attribute"``,
    imported at the first access and then kept in the package's namespace."""

    def __getattr__(name: str) -> object:
        try:
            target = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        module, _, attribute = target.partition(":")
        value = getattr(importlib.import_module(module), attribute)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
