"""Plots of a campaign: energy-ratio distributions and planning time against energy ratio.

Both take ``ax=`` (a new figure when omitted) and return the artists they drew;
they never call ``plt.show()``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes

if TYPE_CHECKING:
    from ._report import CampaignResult

__all__ = ["LINTHRESH", "plot_energy_ratios", "plot_time_vs_ratio"]

#: Linear range of the symmetric-log ratio axes: excess energies below 1e-4 look like 0.
LINTHRESH = 1e-4


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots(figsize=(7, 4.5))
    return new


def plot_energy_ratios(result: CampaignResult, ax: Axes | None = None) -> dict[str, Any]:
    """Empirical distribution (ECDF) of ``energy / best energy - 1`` per method.

    The x axis is symmetric-log (linear below :data:`LINTHRESH`), so the best
    found (0) and near-optimal runs (1e-3) stay apart from ratios of 10 or 100.

    Parameters
    ----------
    result : CampaignResult
    ax : Axes, optional

    Returns
    -------
    dict
        ``"ax"`` and ``"lines"`` (method label -> Line2D); methods without an
        ``ok`` run are left out.
    """
    ax = _axes(ax)
    lines = {}
    for method, ratios in result.energy_ratios().items():
        if ratios.size == 0:
            continue
        x = np.sort(ratios) - 1.0
        x = np.concatenate([x[:1], x])
        y = np.arange(0, x.size) / (x.size - 1)
        (lines[method],) = ax.step(x, y, where="post", label=f"{method} (n={x.size - 1})")
    ax.set_xscale("symlog", linthresh=LINTHRESH)
    top = max((float(np.max(line.get_xdata())) for line in lines.values()), default=1.0)
    # A little room left of 0 so the best-found runs do not hide under the axis.
    ax.set_xlim(-0.3 * LINTHRESH, max(3.0 * top, 10 * LINTHRESH))
    ax.axvline(0.01, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("energy / lowest energy found for the problem  -  1   (symlog)")
    ax.set_ylabel("fraction of problems")
    ax.set_title("Energy ratio per method (dashed: ratio 1.01)")
    if lines:
        ax.legend(fontsize="small")
    return {"ax": ax, "lines": lines}


def plot_time_vs_ratio(result: CampaignResult, ax: Axes | None = None) -> dict[str, Any]:
    """Planning time (log) against ``energy / best energy - 1`` (symlog), one point per ``ok`` run.

    Parameters
    ----------
    result : CampaignResult
    ax : Axes, optional

    Returns
    -------
    dict
        ``"ax"`` and ``"points"`` (method label -> PathCollection).
    """
    ax = _axes(ax)
    best = result.best_energy()
    points = {}
    for method in result.methods:
        runs = [r for r in result.records if r.method == method and r.status == "ok"]
        runs = [r for r in runs if best[r.problem] > 0]
        if not runs:
            continue
        t = np.array([r.plan_time for r in runs])
        excess = np.array([r.energy / best[r.problem] - 1.0 for r in runs])
        points[method] = ax.scatter(t, excess, s=10, alpha=0.6, label=method)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=LINTHRESH)
    top = max(
        (float(np.max(np.asarray(p.get_offsets())[:, 1])) for p in points.values()), default=1.0
    )
    ax.set_ylim(-0.3 * LINTHRESH, max(3.0 * top, 10 * LINTHRESH))
    ax.set_xlabel("planning time per call [s]")
    ax.set_ylabel("energy / lowest energy found  -  1   (symlog)")
    ax.set_title("Planning time against energy ratio")
    if points:
        ax.legend(fontsize="small")
    return {"ax": ax, "points": points}
