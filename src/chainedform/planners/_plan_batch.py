"""Private: :func:`plan_batch`, the typed entry point for planning ``N`` problems at once."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..model import ChainedForm
from ._registry import _is_batch, plan

if TYPE_CHECKING:
    from ..batch import BatchPlan
    from ..polynomial_batch import PolynomialBatchPlan

__all__ = ["plan_batch"]


def plan_batch(
    start: ArrayLike,
    goal: ArrayLike,
    *,
    model: ChainedForm | None = None,
    method: str = "state_switching",
    **options: Any,
) -> BatchPlan | PolynomialBatchPlan:
    """Plan ``N`` problems in one vectorised call: :func:`plan` for 2-D arrays, typed.

    Parameters
    ----------
    start, goal : array_like, shape (N, n) or (N, n k); one of them may be 1-D
        Start and goal of each problem (positions at rest or full states); a 1-D
        ``start`` or ``goal`` is shared by every problem.
    model : ChainedForm, optional
    method : str
        A method that declares batches on ``model`` (see :func:`methods`, column
        ``batch``).
    **options
        As for :func:`plan`.

    Returns
    -------
    BatchPlan or PolynomialBatchPlan
        ``batch[i]`` is the :class:`~chainedform.Plan` of problem ``i``.

    Raises
    ------
    ValueError
        If neither ``start`` nor ``goal`` is 2-D (use :func:`plan` for one problem), or
        the method plans one problem at a time; and as :func:`plan`.
    """
    if not (_is_batch(start) or _is_batch(goal)):
        raise ValueError(
            "plan_batch needs start or goal of shape (N, n) (one row per problem), got "
            f"shapes {np.shape(start)} and {np.shape(goal)}; use plan() for one problem"
        )
    from ..batch import BatchPlan
    from ..polynomial_batch import PolynomialBatchPlan

    result = plan(start, goal, model=model, method=method, **options)
    if not isinstance(result, (BatchPlan, PolynomialBatchPlan)):
        raise ValueError(
            f"method {method!r} returned {type(result).__name__}, not a batch; plan its "
            "problems one at a time with plan()"
        )
    return result
