"""Packages whose public names load on first use (PEP 562).

A package's namespace is its public face (``pipeline.sweep``, ``pipeline.atmosphere``), but a
command that only reads a file must not pay for every module behind that face: ``gustpipe
validate`` of a sweep file needs the sweep file's model, not the executors, the index tables
and their plots. :func:`public_face` gives a package ``__getattr__`` and ``__dir__`` that import
the module holding a name when the name is first used.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping


def public_face(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``, whose public names live in ``homes``.

    Parameters
    ----------
    package : str
        The package's dotted name (its ``__name__``) [-].
    homes : mapping of str to str
        Public name → dotted name of the module that defines it [-].

    Returns
    -------
    tuple of callable
        ``(__getattr__, __dir__)`` to assign in the package's ``__init__``.
    """
    names = dict(homes)

    def __getattr__(name: str) -> object:
        try:
            home = names[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(home), name)
        setattr(sys.modules[package], name, value)  # later lookups are plain attribute reads
        return value

    def __dir__() -> list[str]:
        return sorted(set(names) | set(vars(sys.modules[package])))

    return __getattr__, __dir__
