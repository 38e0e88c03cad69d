"""The one place `safety_gymnasium` (and so `omnisafe`, which imports it) is imported.

safety-gymnasium 1.0.0 declares dataclass fields with numpy arrays as defaults (e.g.
`color: np.array = COLOR['goal']`), which Python 3.11's `dataclasses` rejects as mutable
defaults, so a plain `import safety_gymnasium` fails. While (and only while) that import runs,
we turn such defaults into `default_factory` copies: every instance gets its own array, and
every other dataclass in the process keeps the standard check (a dataclass defined by
another thread during that import would be lenient too). Nothing else is changed or silenced.
"""

import dataclasses
import functools
import importlib
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

import numpy as np

_IMPORT_LOCK = threading.Lock()


def _as_factory(default: np.ndarray) -> Any:
    return functools.partial(np.copy, default)


def _ndarray_default_to_factory(cls: type, name: str) -> None:
    """Rewrite the class attribute `name` of `cls` if it is an ndarray default."""
    default = cls.__dict__.get(name, dataclasses.MISSING)
    if isinstance(default, np.ndarray):
        setattr(cls, name, dataclasses.field(default_factory=_as_factory(default)))
    elif isinstance(default, dataclasses.Field) and isinstance(default.default, np.ndarray):
        default.default_factory = _as_factory(default.default)
        default.default = dataclasses.MISSING


@contextmanager
def ndarray_defaults_as_factories() -> Iterator[None]:
    """Within the block, dataclasses accept ndarray defaults as per-instance copies."""
    original = dataclasses._get_field  # type: ignore[attr-defined]

    def get_field(cls: type, a_name: str, a_type: Any, *args: Any) -> Any:
        _ndarray_default_to_factory(cls, a_name)
        return original(cls, a_name, a_type, *args)

    dataclasses._get_field = get_field  # type: ignore[attr-defined]
    try:
        yield
    finally:
        dataclasses._get_field = original  # type: ignore[attr-defined]


def import_safety_gymnasium(submodule: str = "") -> ModuleType:
    """`safety_gymnasium` or one of its submodules (e.g. "builder"), fixed for Python 3.11.

    Import every part of safety_gymnasium through here: a submodule the package does not
    import itself (like `builder`) would otherwise meet the plain dataclass check later.
    """
    name = f"safety_gymnasium.{submodule}" if submodule else "safety_gymnasium"
    with _IMPORT_LOCK:
        module = sys.modules.get(name)
        if module is not None:
            return module
        with ndarray_defaults_as_factories():
            return importlib.import_module(name)


def import_omnisafe(submodule: str = "") -> ModuleType:
    """`omnisafe` or one of its submodules; it imports safety_gymnasium, so fix that first."""
    import_safety_gymnasium()
    return importlib.import_module(f"omnisafe.{submodule}" if submodule else "omnisafe")
