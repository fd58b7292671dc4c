"""Optional parts of jigsolve (``pip install 'jigsolve[robot]'``, ``'jigsolve[dask]'``) and the message when one
is asked for but missing."""

from __future__ import annotations

import importlib
from types import ModuleType


class MissingExtra(ImportError):
    """An optional part is asked for but its extra is not installed: the message says what to install."""


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module``, or raise MissingExtra saying that ``what`` needs ``jigsolve[extra]``."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(f"{what} needs {module}: pip install 'jigsolve[{extra}]'") from None
