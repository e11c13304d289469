"""The comparison campaign: every planning method on the same seeded problems.

For the paper's example and ``n`` seeded random problems (rest to rest, and
from moving starts for the methods that accept them), each registered method
(or method variant such as ``"ocp:n_intervals=400"``) plans every problem with
the same total duration. Per method the campaign reports planning time
(median, p95; measured per plan call in the Dask worker), energy and its ratio
to the lowest energy any method found for the problem, peak inputs, the end
error re-checked by the independent simulator, and failures with their reasons.

Runs on Dask (``pip install 'chainedform[distributed]'``): a local cluster by
default, or an existing scheduler by address, through the same code path.

Besides the registered methods, ``"control_ocp"`` runs python-control's
``control.optimal.solve_ocp`` on the same problems (``pip install 'chainedform[control]'``;
see :data:`BASELINES`). Every variant's options are checked before the campaign starts.

Examples
--------
>>> from chainedform.compare import make_problems, run_campaign
>>> result = run_campaign(make_problems(20, seed=1))      # doctest: +SKIP
>>> print(result.to_markdown())                          # doctest: +SKIP
>>> result.write("compare_out")                          # doctest: +SKIP
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from typing import Any

from .._validation import positive_float
from ..planners import available_methods
from ._baselines import BASELINES, Baseline
from ._methods import (
    EXTRA_VARIANTS,
    MethodVariant,
    check_variant,
    default_variants,
    parse_variant,
    plan_variant,
    variant_options,
)
from ._plots import plot_energy_ratios, plot_time_vs_ratio
from ._problems import PROBLEM_KINDS, Problem, make_problems, paper_problem
from ._report import CampaignResult, MethodSummary
from ._runner import RUN_STATUSES, RunRecord, run_problem, run_tasks

__all__ = [
    "BASELINES",
    "EXTRA_VARIANTS",
    "PROBLEM_KINDS",
    "RUN_STATUSES",
    "Baseline",
    "CampaignResult",
    "MethodSummary",
    "MethodVariant",
    "Problem",
    "RunRecord",
    "check_variant",
    "default_variants",
    "make_problems",
    "paper_problem",
    "parse_variant",
    "plan_variant",
    "plot_energy_ratios",
    "plot_time_vs_ratio",
    "run_campaign",
    "run_problem",
    "variant_options",
]


def _variants(methods: Sequence[str | MethodVariant] | None) -> list[MethodVariant]:
    names: Sequence[str | MethodVariant] = default_variants() if methods is None else methods
    if isinstance(names, str):
        raise TypeError("methods must be a sequence of method names, not one string")
    out = [m if isinstance(m, MethodVariant) else parse_variant(m) for m in names]
    if not out:
        raise ValueError(f"methods must not be empty; available: {', '.join(available_methods())}")
    labels = [v.label for v in out]
    if len(set(labels)) != len(labels):
        raise ValueError(f"methods must have distinct labels, got {labels}")
    return out


def run_campaign(
    problems: Sequence[Problem],
    methods: Sequence[str | MethodVariant] | None = None,
    *,
    scheduler: str | None = None,
    n_workers: int = 2,
    threads_per_worker: int = 1,
    end_tolerance: float = 1e-6,
    repeats: int = 1,
    progress: bool = True,
    settings: dict[str, Any] | None = None,
) -> CampaignResult:
    """Run every method on every problem on Dask and collect the results.

    Parameters
    ----------
    problems : sequence of Problem
        E.g. from :func:`make_problems`.
    methods : sequence of str or MethodVariant, optional
        Method names or variants ``"name:key=value,..."`` (registered methods or the
        baselines of :data:`BASELINES`); default: every registered method
        (:func:`chainedform.available_methods`) plus the variants of
        :data:`EXTRA_VARIANTS` (see :func:`default_variants`).
    scheduler : str, optional
        Address of an existing Dask scheduler (``"tcp://host:8786"``); its
        workers need chainedform installed. Default: a new local cluster.
    n_workers, threads_per_worker : int
        Size of the local cluster (ignored with ``scheduler``).
    end_tolerance : float, default 1e-6
        Largest simulated end error ``max abs(z(T) - goal)`` of an ``ok`` run.
    repeats : int, default 1
        Plan calls per run; the fastest is reported (use > 1 for sub-ms methods).
    progress : bool, default True
        Show a tqdm progress bar (one tick per problem).
    settings : dict, optional
        Extra entries recorded in :attr:`CampaignResult.settings` (e.g. the seed).

    Returns
    -------
    CampaignResult

    Raises
    ------
    ValueError
        Before anything runs, for an unknown method, a malformed variant or a bad option
        value (see :func:`check_variant`).
    ImportError
        When Dask, or the library of a requested baseline, is missing.
    """
    problems = tuple(problems)
    if not problems or not all(isinstance(p, Problem) for p in problems):
        raise TypeError("problems must be a non-empty sequence of Problem (see make_problems)")
    if len({p.index for p in problems}) != len(problems):
        raise ValueError("problems must have distinct indices")
    variants = _variants(methods)
    for variant in variants:
        check_variant(variant, problems[0])
    tol = positive_float(end_tolerance, "end_tolerance")
    for name, value in (
        ("n_workers", n_workers),
        ("threads_per_worker", threads_per_worker),
        ("repeats", repeats),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ValueError(f"scheduler must be an address like 'tcp://host:8786', got {scheduler!r}")
    records, where = run_tasks(
        problems,
        variants,
        scheduler=scheduler,
        n_workers=n_workers,
        threads_per_worker=threads_per_worker,
        end_tolerance=tol,
        repeats=repeats,
        progress=progress,
    )
    from .. import __version__

    info: dict[str, Any] = {
        "scheduler": where,
        "end_tolerance": tol,
        "repeats": repeats,
        "chainedform": __version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    info.update(settings or {})
    return CampaignResult(problems, tuple(v.label for v in variants), tuple(records), info)
