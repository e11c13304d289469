"""A plan's inputs as a vectorised function of time, for integrators and simulators."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array
from ..plans import Plan

__all__ = ["InputFunction", "check_plan", "input_function", "sample_times"]

Outside = Literal["raise", "zero", "hold"]
_OUTSIDE = ("raise", "zero", "hold")


def check_plan(plan: object, name: str = "plan") -> Plan:
    """``plan`` itself if it is a :class:`~chainedform.Plan`, else a ``TypeError``."""
    if not isinstance(plan, Plan):
        hint = " (take one plan of a batch with batch[i])" if hasattr(plan, "plans") else ""
        raise TypeError(f"{name} must be a chainedform Plan, got {type(plan).__name__}{hint}")
    return plan


def sample_times(plan: Plan, t: ArrayLike | None) -> FloatArray:
    """``t`` as a 1-D float array of times in s (default: ``plan.time_grid()``)."""
    if t is None:
        return plan.time_grid()
    times = as_float_array(t, "t")
    if times.ndim != 1:
        raise ValueError(f"t must be a 1-D array of times in s, got shape {times.shape}")
    return times


@dataclass(frozen=True, eq=False)
class InputFunction:
    """The inputs ``u(t)`` of a plan, shape ``S + (2,)`` for times of shape ``S``.

    Right-continuous at switching times, like :meth:`chainedform.Plan.inputs`.
    Build it with :func:`input_function`.

    Parameters
    ----------
    plan : Plan
        The plan whose inputs are evaluated.
    outside : {"raise", "zero", "hold"}
        Times outside ``[plan.t0, plan.t_end]``: a ``ValueError`` (``"raise"``),
        zero inputs (``"zero"``: the system coasts, and a plan that ends at rest
        stays there) or the nearest end's value (``"hold"``).
    """

    plan: Plan
    outside: Outside = "raise"

    def __post_init__(self) -> None:
        check_plan(self.plan)
        if self.outside not in _OUTSIDE:
            raise ValueError(
                f"outside must be one of {', '.join(map(repr, _OUTSIDE))}, got {self.outside!r}"
            )

    @property
    def breakpoints(self) -> FloatArray:
        """Times in s where the input law may switch, shape ``(n_segments + 1,)``.

        Integrators are most accurate when restarted at these times.
        """
        return self.plan.breakpoints

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Inputs at times ``t``.

        Parameters
        ----------
        t : float or array_like, shape S
            Times in s.

        Returns
        -------
        ndarray, shape S + (2,)
            ``(u1, u2)`` at each time.
        """
        if self.outside == "raise":
            return self.plan.inputs(t)
        times = as_float_array(t, "t")
        t0, t_end = self.plan.t0, self.plan.t_end
        out = self.plan.inputs(np.clip(times, t0, t_end))
        if self.outside == "zero":
            out[(times < t0) | (times > t_end)] = 0.0
        return out


def input_function(plan: Plan, *, outside: Outside = "raise") -> InputFunction:
    """The plan's inputs as a vectorised callable ``u(t)``.

    ``u(2.0)`` has shape ``(2,)``; ``u(t)`` with ``t`` of shape ``S`` has shape
    ``S + (2,)``. Use it in a right-hand side for :func:`scipy.integrate.solve_ivp`
    (``lambda t, z: model.rhs(z, u(t))``), or sample it for
    ``control.input_output_response(sys, t, u(t).T, plan.start)`` (python-control
    wants inputs first and interpolates linearly between samples).

    Parameters
    ----------
    plan : Plan
        The plan.
    outside : {"raise", "zero", "hold"}, keyword-only
        What times outside the plan give: an error (default), zero inputs, or the
        value at the nearest end.

    Returns
    -------
    InputFunction
        A callable with the plan's :attr:`~InputFunction.breakpoints`.
    """
    return InputFunction(plan, outside)
