"""Jobs on a pool of worker processes: every study's way to use every core.

:func:`map_jobs` runs a top-level function over many argument tuples on any
:class:`concurrent.futures.Executor`, on a local pool of forked processes
(:func:`local_pool`, :func:`available_cores`) or in this process, and gives
the results back in the jobs' order.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed

from .. import _validate as _v

__all__ = ["map_jobs", "local_pool", "available_cores"]


def _progress_bar(total: int, enabled: bool, desc: str):
    """A tqdm bar, or None when progress is off or tqdm is not installed."""
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm  # noqa: PLC0415 - optional (the 'test' extra)
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, unit="run")


def map_jobs(func, jobs: Sequence, *, executor: Executor | None = None,
             progress: bool = False, desc: str = "", on_result=None) -> list:
    """``[func(job) for job in jobs]``, serially or on ``executor``, in the jobs' order.

    The engine of :func:`sweep`, :func:`monte_carlo` and ``pwlcomp bench``.
    ``func`` must be a top-level function and each job plain data, so that
    they pickle to worker processes. If one job raises, the others are
    cancelled and the exception propagates.

    Parameters
    ----------
    func : callable
        ``func(job) -> result``.
    jobs : sequence
        The jobs.
    executor : concurrent.futures.Executor, optional
        Where they run (``None``: this process).
    progress : bool
        Show a tqdm progress bar (none if tqdm is not installed).
    desc : str
        The bar's label.
    on_result : callable, optional
        ``on_result(i, result)`` in this process as each job finishes (in
        the order they finish), e.g. to report progress.

    Returns
    -------
    list
        The results, in the order of ``jobs``.

    Raises
    ------
    TypeError
        If ``executor`` is not an Executor.
    """
    if executor is not None and not isinstance(executor, Executor):
        # dask's ClientExecutor is an Executor; anything else with submit() is refused
        raise TypeError(
            f"executor must be a concurrent.futures.Executor or None, got {executor!r}"
        )
    jobs = list(jobs)
    results = [None] * len(jobs)
    bar = _progress_bar(len(jobs), progress, desc)
    try:
        if executor is None:
            for i, job in enumerate(jobs):
                results[i] = func(job)
                if on_result is not None:
                    on_result(i, results[i])
                if bar is not None:
                    bar.update(1)
        else:
            futures = {executor.submit(func, job): i for i, job in enumerate(jobs)}
            try:
                for fut in as_completed(futures):
                    i = futures[fut]
                    results[i] = fut.result()
                    if on_result is not None:
                        on_result(i, results[i])
                    if bar is not None:
                        bar.update(1)
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise
    finally:
        if bar is not None:
            bar.close()
    return results


def available_cores() -> int:
    """The processors this process may run on (its affinity mask, else ``os.cpu_count()``).

    Returns
    -------
    int
        At least 1.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def local_pool(workers: int | None = None) -> Executor | None:
    """A process pool of ``workers`` (default: :func:`available_cores`), or None for one.

    On Linux the workers are forked, so they start in milliseconds with
    everything this process has imported and compiled (numba's loop
    included: call :func:`pwlcomp.simulation.fused.continuous.warm_up` first);
    elsewhere they are the platform's default and import pwlcomp themselves. (A process that runs
    threads of its own may prefer to pass its own executor: a forked child
    inherits no thread, only their locks.)

    Parameters
    ----------
    workers : int, optional
        How many worker processes; 1 (or a single core) gives None: run here.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor or None
    """
    n = available_cores() if workers is None else _v.integer("workers", workers, minimum=1)
    if n <= 1:
        return None
    ctx = None
    if sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods():
        ctx = mp.get_context("fork")
    return ProcessPoolExecutor(max_workers=n, mp_context=ctx)
