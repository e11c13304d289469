"""A plan's exact states and inputs as a pandas DataFrame."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..plans import Plan
from ._extras import require
from ._inputs import check_plan, sample_times

__all__ = ["to_dataframe"]


def to_dataframe(plan: Plan, t: ArrayLike | None = None) -> Any:
    """The plan's exact states and inputs at times ``t``, one row per time.

    Parameters
    ----------
    plan : Plan
        The plan.
    t : array_like, shape (m,), optional
        Times in s within ``[plan.t0, plan.t_end]`` (default
        :meth:`~chainedform.Plan.time_grid`, which contains every breakpoint).

    Returns
    -------
    pandas.DataFrame
        ``m`` rows; columns ``t`` (s), the states named by
        ``plan.model.state_labels`` (``xi1, xi2, xi3, xi1', xi2', xi3'`` for the
        paper's system), then ``u1`` and ``u2`` (right-continuous at switches).

    Raises
    ------
    ImportError
        Without pandas (``pip install 'chainedform[dataframe]'``).
    """
    pd = require("pandas", library="pandas", extra="dataframe", needed_by="to_dataframe")
    times = sample_times(check_plan(plan), t)
    columns = ["t", *plan.model.state_labels, *plan.model.input_names]
    data = np.column_stack([times, plan.states(times), plan.inputs(times)])
    return pd.DataFrame(data, columns=columns)
