"""A package's public names imported from their submodules on first use (PEP 562), so that
importing the package (or any of its submodules) does not load every dependency of it: the
command line then starts without scipy.signal, dask or the compiler unless the command needs
them."""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any


def exports(package: str, where: dict[str, str]) -> Callable[[str], Any]:
    """The module `__getattr__` of `package`: name -> its submodule (relative name)."""

    def __getattr__(name: str) -> Any:  # noqa: N807 - the module hook's name
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(import_module(f".{where[name]}", package), name)

    return __getattr__
