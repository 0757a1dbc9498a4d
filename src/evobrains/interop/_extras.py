"""The optional ``interop`` extra: one clear line when a package of it is missing."""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["INSTALL", "require"]

INSTALL = "pip install 'evobrains[interop]'"


def require(module: str, what: str, install: str = INSTALL) -> ModuleType:
    """Import ``module`` or raise one ImportError line naming ``what`` needs it and the fix
    (``install``: the command that brings it)."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.split(".")[0]
        raise ImportError(f"{what} needs {top}, which is not installed: {install}") from e
