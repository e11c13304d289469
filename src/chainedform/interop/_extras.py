"""Lazy imports of the optional libraries the bridges use."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["require"]


def require(module: str, *, library: str, extra: str, needed_by: str) -> Any:
    """Import ``module`` or raise an ``ImportError`` naming the extra that installs it.

    Parameters
    ----------
    module : str
        Module to import (``"control"``, ``"casadi"``, ``"pandas"``).
    library : str
        The library's name as users know it (``"python-control"``).
    extra : str
        The chainedform extra that installs it (``pip install 'chainedform[extra]'``).
    needed_by : str
        The function that needs it, for the message.

    Returns
    -------
    module
        The imported module.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{needed_by} needs {library}; install it with: pip install 'chainedform[{extra}]'"
        ) from exc
