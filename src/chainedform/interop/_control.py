"""python-control bridges: systems of the chained form and of vehicles, plan responses."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from ..model import ChainedForm
from ..plans import Plan
from ._extras import require
from ._inputs import check_plan, sample_times

if TYPE_CHECKING:
    from ..vehicles._base import Vehicle

__all__ = ["plan_response", "to_control"]


def _control(needed_by: str) -> Any:
    return require("control", library="python-control", extra="control", needed_by=needed_by)


def to_control(system: ChainedForm | Vehicle, *, name: str | None = None) -> Any:
    """A python-control ``NonlinearIOSystem`` of a chained form or of a vehicle.

    Parameters
    ----------
    system : ChainedForm or Vehicle
        A :class:`~chainedform.ChainedForm`: states named by its
        :attr:`~chainedform.ChainedForm.state_labels` (``xi1, xi2, xi3, xi1', ...``),
        inputs ``u1, u2``, dynamics :meth:`~chainedform.ChainedForm.rhs`. A vehicle
        (:class:`~chainedform.Hovercraft`, :class:`~chainedform.Unicycle`, ...): its
        physical model ``vehicle.dynamics(q, f)``, states ``vehicle.state_names``
        (SI units, e.g. ``x, y, th, x', y', th'`` in m, rad, m/s, rad/s) and inputs
        ``vehicle.input_names`` (e.g. ``F`` in N and ``tau`` in N m); its
        constructor parameters are the system's ``params``, so
        ``params={"mass": 6.0}`` in a simulation changes the mass for that run.
    name : str, optional, keyword-only
        System name (default ``"chained_form"``, or the vehicle's kind).

    Returns
    -------
    control.NonlinearIOSystem
        Continuous-time, outputs equal to the states.

    Raises
    ------
    ImportError
        Without python-control (``pip install 'chainedform[control]'``).
    TypeError
        If ``system`` is neither a chained form nor a vehicle.
    """
    ct = _control("to_control")
    if isinstance(system, ChainedForm):
        model = system

        def chained_update(t: float, x: Any, u: Any, params: Any) -> Any:
            return model.rhs(x, u)

        labels = list(model.state_labels)
        return ct.nlsys(
            chained_update,
            None,
            inputs=list(model.input_names),
            states=labels,
            outputs=labels,
            name=name or "chained_form",
        )
    from ..vehicles._base import Vehicle  # the runtime class, for isinstance

    if isinstance(system, Vehicle):
        return _vehicle_system(ct, system, name)
    raise TypeError(
        f"to_control: system must be a ChainedForm or a vehicle (Hovercraft, Unicycle, ...), "
        f"got {type(system).__name__}"
    )


def _vehicle_system(ct: Any, vehicle: Vehicle, name: str | None) -> Any:
    defaults = vehicle.params()
    factory = type(vehicle)

    def vehicle_update(t: float, x: Any, u: Any, params: Any) -> Any:
        # A run's params override the vehicle's own parameters, name by name.
        current = vehicle if not params or params == defaults else factory(**{**defaults, **params})
        return current.dynamics(x, u)

    states = list(vehicle.state_names)
    return ct.nlsys(
        vehicle_update,
        None,
        inputs=list(vehicle.input_names),
        states=states,
        outputs=states,
        params=dict(defaults),
        name=name or vehicle.kind,
    )


def plan_response(plan: Plan, t: ArrayLike | None = None) -> Any:
    """The plan's exact states and inputs as a python-control ``TimeResponseData``.

    Parameters
    ----------
    plan : Plan
        The plan.
    t : array_like, shape (m,), optional
        Times in s within ``[plan.t0, plan.t_end]`` (default
        :meth:`~chainedform.Plan.time_grid`, which contains every breakpoint).

    Returns
    -------
    control.TimeResponseData
        State-first arrays as python-control uses: ``time`` ``(m,)``, ``states`` and
        ``outputs`` ``(n_states, m)`` labelled with ``plan.model.state_labels``,
        ``inputs`` ``(2, m)`` labelled ``u1, u2``. ``response.plot()`` and
        ``response.to_pandas()`` work as on any python-control response.

    Raises
    ------
    ImportError
        Without python-control (``pip install 'chainedform[control]'``).
    """
    ct = _control("plan_response")
    times = sample_times(check_plan(plan), t)
    states = plan.states(times).T
    labels = list(plan.model.state_labels)
    return ct.TimeResponseData(
        times,
        states,
        states,
        plan.inputs(times).T,
        issiso=False,
        output_labels=labels,
        state_labels=labels,
        input_labels=list(plan.model.input_names),
        title="chainedform plan",
        sysname="plan",
    )
