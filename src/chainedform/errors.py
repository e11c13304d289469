"""Exception types raised by chainedform.

Every exception about bad input subclasses a built-in (``ValueError`` or
``TypeError``), so callers may catch either the specific type or the built-in.
"""

from __future__ import annotations

__all__ = [
    "ChartError",
    "InfeasibleError",
    "NotAtRestError",
    "PlanFormatError",
    "SolverError",
]


class NotAtRestError(ValueError):
    """A state that must be an equilibrium (zero velocities) is not."""


class PlanFormatError(ValueError):
    """A plan file is malformed, of another format, or of an unsupported version."""


class InfeasibleError(ValueError):
    """The requested constraints cannot be met; the message says what would work."""


class ChartError(ValueError):
    """A physical state or trajectory leaves the chart where the chained form is valid."""


class SolverError(RuntimeError):
    """A numerical solver (ODE integrator or optimiser) failed."""
