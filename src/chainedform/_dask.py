"""Private: running campaign tasks on Dask (a local cluster by default, or a scheduler).

The comparison campaign (:mod:`chainedform.compare`) and the robustness campaign
(:mod:`chainedform.tracking.campaign`) submit their tasks here; each task returns a list
of records, and the records of all tasks are gathered in completion order.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["run_on_dask"]


def _import_distributed(what: str) -> Any:
    try:
        import dask.distributed as dd
    except ImportError as exc:  # pragma: no cover - a dev dependency
        raise ImportError(
            f"the {what} runs on Dask; install it with: pip install 'chainedform[distributed]'"
        ) from exc
    return dd


def _progress_bar(total: int, desc: str, unit: str) -> Any:
    try:
        from tqdm.auto import tqdm
    except ImportError as exc:  # pragma: no cover - a dev dependency
        raise ImportError(
            "the progress bar needs tqdm; install it with: pip install 'chainedform[distributed]' "
            "(or pass progress=False)"
        ) from exc
    return tqdm(total=total, desc=desc, unit=unit)


def run_on_dask(
    function: Callable[..., list[Any]],
    tasks: Sequence[tuple[Any, ...]],
    *,
    scheduler: str | None,
    n_workers: int,
    threads_per_worker: int = 1,
    progress: bool,
    desc: str,
    unit: str = "task",
    **kwargs: Any,
) -> tuple[list[Any], str]:
    """``function(*task, **kwargs)`` for every task on Dask; the records and where they ran.

    Parameters
    ----------
    function : callable
        Returns a list of records per task.
    tasks : sequence of tuple
        The positional arguments of each call.
    scheduler : str or None
        Address of a running Dask scheduler; ``None`` starts a local cluster of
        ``n_workers`` processes with ``threads_per_worker`` threads each.
    progress : bool
        Show a tqdm bar with one tick per task (``desc`` and ``unit`` label it).
    **kwargs
        Keyword arguments passed to every call.

    Returns
    -------
    records : list
        The records of all tasks, in completion order.
    where : str
        A description of the scheduler, for the campaign's settings.
    """
    dd = _import_distributed(f"{desc} campaign")
    cluster = None
    if scheduler is None:
        cluster = dd.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=threads_per_worker,
            processes=True,
            dashboard_address=":0",  # any free port: no clash with another cluster
            silence_logs=logging.CRITICAL,  # worker heartbeats at shutdown log errors
        )
        client = dd.Client(cluster)
        where = f"local cluster ({n_workers} workers x {threads_per_worker} thread)"
    else:
        client = dd.Client(scheduler)
        where = f"scheduler {scheduler}"
    bar = _progress_bar(len(tasks), desc, unit) if progress else None
    records: list[Any] = []
    try:
        futures = [client.submit(function, *task, pure=False, **kwargs) for task in tasks]
        for future in dd.as_completed(futures):
            records.extend(future.result())
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return records, where
