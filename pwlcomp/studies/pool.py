"""Jobs on a pool of worker processes: every study's way to use every core.

:func:`map_jobs` runs a top-level function over many argument tuples on any
:class:`concurrent.futures.Executor`, on a local pool of forked processes
(:func:`local_pool`, :func:`available_cores`) or in this process, and gives
the results back in the jobs' order.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait

from .. import _stop
from .. import _validate as _v

__all__ = ["map_jobs", "local_pool", "available_cores", "end_workers"]

#: how often (s) :func:`map_jobs` looks for a swallowed interrupt while its jobs run
POLL = 0.2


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
    cancelled and the exception propagates. If this process is interrupted
    (``KeyboardInterrupt``, ``SystemExit``) while a process pool works, its
    workers are stopped at once (:func:`end_workers`) before the interrupt
    propagates.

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
                _stop.check()  # an interrupt a C callback swallowed (pwlcomp._stop)
                results[i] = func(job)
                if on_result is not None:
                    on_result(i, results[i])
                if bar is not None:
                    bar.update(1)
        else:
            futures: dict = {}
            try:
                for i, job in enumerate(jobs):
                    futures[executor.submit(func, job)] = i
                pending = set(futures)
                while pending:
                    # woken every POLL seconds, not only when a job ends: an interrupt a C
                    # callback swallowed (pwlcomp._stop; one that lands while the pool
                    # forks its workers is) acts at once, not after the next long job
                    done, pending = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
                    _stop.check()
                    for fut in sorted(done, key=futures.__getitem__):
                        i = futures[fut]
                        results[i] = fut.result()
                        if on_result is not None:
                            on_result(i, results[i])
                        if bar is not None:
                            bar.update(1)
            except BaseException as exc:
                for fut in futures:
                    fut.cancel()
                if _interrupt(exc) and isinstance(executor, ProcessPoolExecutor):
                    end_workers(executor)  # Ctrl-C, SIGTERM: the workers end now
                raise
    finally:
        if bar is not None:
            bar.close()
    return results


def _interrupt(exc: BaseException) -> bool:
    """An interrupt: KeyboardInterrupt or SystemExit, or a SystemError caused by one
    (numba's dispatcher wraps a Ctrl-C that arrives inside compiled code)."""
    if isinstance(exc, (KeyboardInterrupt, SystemExit)):
        return True
    return isinstance(exc, SystemError) and isinstance(exc.__cause__ or exc.__context__,
                                                       (KeyboardInterrupt, SystemExit))


def end_workers(executor: Executor, grace: float = 2.0) -> None:
    """Stop a process pool's workers at once: their running jobs are abandoned.

    What :func:`map_jobs` does when it is interrupted (Ctrl-C, or SIGTERM turned
    into ``KeyboardInterrupt`` by the command line): shutting the pool down
    normally would wait for every running job, and a worker stopped inside the
    pool's queue lock would leave the others blocked on it for ever (``pwlcomp
    bench`` printed "interrupted" and never exited). Each worker is sent
    SIGTERM, and SIGKILL if it has not exited within ``grace`` seconds; the pool
    is then broken (it takes no more jobs).

    Parameters
    ----------
    executor : concurrent.futures.Executor
        The pool (another kind of executor is only shut down, without waiting:
        its workers are not this process's to end).
    grace : float
        Seconds the workers get to exit after SIGTERM, in all.
    """
    if not isinstance(executor, ProcessPoolExecutor):
        executor.shutdown(wait=False, cancel_futures=True)
        return
    procs = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except (OSError, ValueError, AttributeError):  # already gone, or closed
            pass
    deadline = time.monotonic() + grace
    for p in procs:
        try:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)
        except (OSError, ValueError, AttributeError):
            pass
    # A worker ended while it wrote a result leaves half a message in the result pipe, and
    # the pool's manager thread blocked in recv() for the rest of it: the interpreter then
    # waited for that thread at exit for ever (seen 1 run in 5 of reproduce + SIGTERM). With
    # the workers gone, this process's own copy is the pipe's last write end: closing it
    # turns the wait into end-of-file, which the manager takes as a broken pool, and exits.
    writer = getattr(getattr(executor, "_result_queue", None), "_writer", None)
    if writer is not None and not any(_alive(p) for p in procs):
        try:
            writer.close()
        except OSError:
            pass


def _alive(proc) -> bool:
    try:
        return proc.is_alive()
    except (OSError, ValueError, AttributeError):  # closed: not running
        return False


def _worker_init() -> None:
    """A worker's start: its signals (:func:`_worker_signals`) and BLAS on one thread."""
    _worker_signals()
    _one_blas_thread()


def _one_blas_thread() -> None:
    """Cap this worker's BLAS at one thread, for good. The pool runs a worker per core,
    and OpenBLAS starts a thread per core in each: on N cores N workers would share
    them with N * N threads that wait for a core (and spin while they wait). On the
    2-core machine the effect is small: ``pwlcomp bench`` 0.95-1.00x (two sets of five
    pairs, within the machine's noise); the results are the same."""
    try:
        from threadpoolctl import threadpool_limits  # noqa: PLC0415 - workers only
    except ImportError:  # pragma: no cover - a dependency; without it, no cap
        return
    threadpool_limits(limits=1, user_api="blas")


def _worker_signals() -> None:
    """A worker's signals: Ctrl-C is the parent's to handle (it ends the workers), and
    SIGTERM ends the worker (a forked worker inherits the command's SIGTERM handler,
    which would raise KeyboardInterrupt inside its job and keep it alive). On Linux
    the worker also gets SIGTERM when its parent dies (a parent killed outright, by
    SIGTERM without a handler or SIGKILL, would leave its forked workers blocked on
    the job queue for ever: they hold its write end themselves)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            import ctypes  # noqa: PLC0415 - Linux only

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):  # no libc prctl: the parent's interrupt only
            return
        parent = mp.parent_process()
        if parent is not None and os.getppid() != parent.pid:  # it died before prctl
            os._exit(1)


#: prctl's option: the signal a process gets when its parent dies (linux/prctl.h)
_PR_SET_PDEATHSIG = 1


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
    inherits no thread, only their locks.) The workers ignore Ctrl-C and die on
    SIGTERM: an interrupt is the parent's, which ends them (:func:`map_jobs`).
    Each runs BLAS on one thread (threadpoolctl): the pool is the parallelism.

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
    return ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init)
