"""
Executors for the design evaluations: map-like callables ``mapper(func, items) -> list``.

scipy's ``differential_evolution(..., workers=mapper, updating='deferred')`` takes any callable
that maps ``func`` over an iterable and keeps the order; the design search also calls
``mapper(func, designs)`` directly. Each evaluation is independent and takes 20-300 ms, so the
designs of one call are spread over processes:

* :class:`LocalMap`: the cores of this machine, a :class:`concurrent.futures.ProcessPoolExecutor`
  created at the first call and reused (or no pool at all with one worker);
* :class:`DaskMap`: an existing Dask distributed cluster (the optional extra
  ``pip install 'rrr_redundancy[dask]'``), which survives the loss of a worker.

Both return the same list for the same deterministic ``func`` and items, and both raise
:class:`DesignEvaluationError` naming the design that failed, with the cause chained.
:func:`make_mapper` picks one from the command-line style options ``workers`` / ``scheduler``.

``func`` and the items must be picklable (module-level functions and classes, or
:func:`functools.partial` of them; Dask uses cloudpickle), and ``func`` must be importable in
the worker processes: LocalMap starts them with ``forkserver`` by default, so they import it
afresh with this process's ``sys.path``.
"""

from __future__ import annotations

import concurrent.futures
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
import signal
from typing import Any, Callable, Iterable, List, Optional

__all__ = ['DaskMap', 'DEFAULT_DASK_RETRIES', 'DesignEvaluationError', 'LocalMap',
           'default_workers', 'make_mapper']

#: retries of a Dask task whose evaluation raised (worker loss is handled by the scheduler)
DEFAULT_DASK_RETRIES = 2

_DASK_MISSING = ('DaskMap needs the optional packages dask and distributed: '
                 "pip install 'rrr_redundancy[dask]' (or: pip install dask distributed)")


class DesignEvaluationError(RuntimeError):
    """
    The evaluation of one design failed: it raised, or its worker process died.

    The original exception is chained (``__cause__``).

    Attributes
    ----------
    item : object
        The design (item) whose evaluation failed.
    index : int
        Its position in the items of the call.

    """

    def __init__(self, item: Any, index: int, reason: str):
        super().__init__(f'design {item!r} (item {index}) failed: {reason}')
        self.item = item
        self.index = index


def default_workers() -> int:
    """Return the number of cores this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not Linux
        return max(1, os.cpu_count() or 1)


def _check_workers(workers) -> Optional[int]:
    """Return ``workers`` if it is a positive int or None, else raise ValueError naming it."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f'workers must be a positive integer or None, got {workers!r}')
    return workers


def _describe(exc: BaseException) -> str:
    """Return ``'TypeName: message'`` of an exception (the name alone if it has no message)."""
    text = str(exc)
    return f'{type(exc).__name__}: {text}' if text else type(exc).__name__


# ---------------------------------------------------------------------------------------------
# The worker side of LocalMap: each worker process owns a slot of a shared array, where it keeps
# the index of the item it is evaluating (-1 when idle) and whether the pool terminated it. When
# a worker dies, the pool terminates the others (SIGTERM) and fails every pending future with
# BrokenProcessPool; the slot whose item is set but that was not terminated names the culprit.

_IDLE = -1
_slot = None          # (array, offset) of this worker process's slot


def _on_sigterm(signum, frame):
    """Mark this worker's slot as terminated by the pool, then die of SIGTERM as usual."""
    if _slot is not None:
        array, offset = _slot
        array[offset + 1] = 1
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.kill(os.getpid(), signal.SIGTERM)


def _init_worker(array, counter):
    """Claim a slot of ``array`` for this worker process (pool initializer)."""
    global _slot
    with counter.get_lock():
        slot = counter.value
        counter.value += 1
    _slot = (array, 2 * slot)
    array[2 * slot] = _IDLE
    array[2 * slot + 1] = 0
    signal.signal(signal.SIGTERM, _on_sigterm)


def _evaluate(func, index, item):
    """Return ``func(item)``, with ``index`` in this worker's slot while it runs."""
    array, offset = _slot
    array[offset] = index
    try:
        return func(item)
    finally:
        array[offset] = _IDLE


class _Pool:
    """A ProcessPoolExecutor and the slots of its workers."""

    def __init__(self, workers: int, context):
        self.array = context.Array('q', [_IDLE, 0] * workers, lock=False)
        self.counter = context.Value('i', 0)
        self.executor = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_init_worker,
            initargs=(self.array, self.counter))

    def died_in(self) -> List[int]:
        """Return the indices of the items whose worker died (call after shutdown)."""
        started = min(self.counter.value, len(self.array) // 2)
        return sorted(self.array[2 * s] for s in range(started)
                      if self.array[2 * s] != _IDLE and not self.array[2 * s + 1])

    def shutdown(self):
        """Shut the executor down, waiting for its processes, cancelling what did not start."""
        self.executor.shutdown(wait=True, cancel_futures=True)


class LocalMap:
    """
    Map over designs with the local cores; ``LocalMap(workers)(func, items) -> list``.

    ``workers=None`` uses every core this process may run on (``os.sched_getaffinity``);
    ``workers=1`` evaluates in this process, with no pool; otherwise a ProcessPoolExecutor of
    ``workers`` processes is created at the first call and reused by the next ones until
    :meth:`close` (or the end of a ``with`` block).

    Errors: if evaluations raise, the first failing design in the order of the items is named
    in a :class:`DesignEvaluationError` chained to its exception; the designs not started yet
    are cancelled and the call returns once the running ones have finished, the pool stays in
    use. If a worker process dies (``os._exit``, a signal, the out-of-memory killer), the pool
    is broken: the error names the design that worker was evaluating, chained to the
    BrokenProcessPool, and the broken pool is shut down and discarded, never reused; the next
    call creates a new pool (so a search may go on, at the cost of starting the workers
    again). A pool that broke while none of its workers was evaluating a design of the call
    (a worker killed while idle, say) is replaced and the call run again, once: only if the
    new pool breaks that way too is the first design not evaluated named in the error.

    Parameters
    ----------
    workers : int or None
        Number of worker processes (positive), or None for all cores.
    start_method : str
        The multiprocessing start method of the workers: ``'forkserver'`` (the default: safe
        in a process with threads, such as a ROS node or a Dask client), ``'spawn'`` or
        ``'fork'``.

    """

    def __init__(self, workers: Optional[int] = None, *, start_method: str = 'forkserver'):
        workers = _check_workers(workers)
        self.workers = default_workers() if workers is None else workers
        if start_method not in multiprocessing.get_all_start_methods():
            raise ValueError(f'start_method must be one of '
                             f'{multiprocessing.get_all_start_methods()}, got {start_method!r}')
        self.start_method = start_method
        self._pool: Optional[_Pool] = None
        self._closed = False

    def __repr__(self) -> str:
        """Return ``LocalMap(workers=N)``."""
        return f'LocalMap(workers={self.workers})'

    def __enter__(self) -> 'LocalMap':
        """Return this mapper."""
        return self

    def __exit__(self, *exc_info) -> None:
        """Close the pool."""
        self.close()

    def close(self) -> None:
        """Shut the worker processes down; the mapper cannot be called afterwards."""
        self._closed = True
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown()

    def __call__(self, func: Callable[[Any], Any], items: Iterable[Any]) -> List[Any]:
        """Return ``[func(item) for item in items]``, evaluated in the workers, in order."""
        if self._closed:
            raise RuntimeError('LocalMap is closed: create a new one')
        items = list(items)
        if self.workers == 1:
            return [self._run_here(func, i, item) for i, item in enumerate(items)]
        if not items:
            return []
        try:
            return self._run_on_pool(func, items)
        except _NoCulprit:          # no design of this call killed it: once more, on a new pool
            pass
        try:
            return self._run_on_pool(func, items)
        except _NoCulprit as again:
            raise DesignEvaluationError(
                items[again.index], again.index,
                'a worker process died (BrokenProcessPool) twice, on two pools, while no design '
                'was being evaluated in it (at start-up, or while unpickling its task: is the '
                'function importable in the worker processes?); this design is the first one '
                'not evaluated; the pool was discarded, the next call starts a new one'
            ) from again.__cause__

    def _get_pool(self) -> _Pool:
        """Return the pool, created if there is none."""
        if self._pool is None:
            self._pool = _Pool(self.workers, multiprocessing.get_context(self.start_method))
        return self._pool

    def _run_on_pool(self, func, items):
        """Return the results of ``items`` evaluated on the pool; see the class docstring."""
        pool = self._get_pool()
        futures = []
        try:
            for i, item in enumerate(items):
                futures.append(pool.executor.submit(_evaluate, func, i, item))
            results = []
            for i, future in enumerate(futures):
                try:
                    results.append(future.result())
                except BrokenProcessPool as exc:
                    self._broken(pool, items, i, exc)
                except Exception as exc:
                    raise DesignEvaluationError(items[i], i, _describe(exc)) from exc
            return results
        except BrokenProcessPool as exc:     # from submit: the pool is broken
            self._broken(pool, items, len(futures), exc)
        finally:
            for future in futures:           # on error: nothing of this call goes on running
                future.cancel()
            if self._pool is pool:
                concurrent.futures.wait(futures)

    @staticmethod
    def _run_here(func, index, item):
        """Return ``func(item)`` evaluated in this process."""
        try:
            return func(item)
        except Exception as exc:
            raise DesignEvaluationError(item, index, _describe(exc)) from exc

    def _broken(self, pool: _Pool, items, first_failed: int, exc: BrokenProcessPool):
        """Discard the broken ``pool``; raise the error naming the design that killed it."""
        self._pool = None
        pool.shutdown()
        culprits = [i for i in pool.died_in() if 0 <= i < len(items)]
        if not culprits:
            raise _NoCulprit(first_failed) from exc
        reason = 'its worker process died (BrokenProcessPool)'
        if len(culprits) > 1:
            reason += f'; the workers evaluating the items {culprits[1:]} died too'
        reason += '; the pool was discarded, the next call starts a new one'
        raise DesignEvaluationError(items[culprits[0]], culprits[0], reason) from exc


class _NoCulprit(Exception):
    """The pool broke while none of its workers was evaluating a design of the call."""

    def __init__(self, index: int):
        super().__init__(index)
        self.index = index     #: the first design of the call not evaluated


class DaskMap:
    """
    Map over designs on an existing Dask distributed cluster; ``DaskMap(address)(func, items)``.

    Connects a :class:`distributed.Client` to the scheduler at ``address`` (not made the
    default client); each call submits ``client.map(func, items, pure=False,
    retries=retries)`` and gathers the results in the order of the items. Dask pickles
    ``func`` and the items with cloudpickle, so a deterministic ``func`` gives exactly the
    results of :class:`LocalMap`.

    A worker that is lost (killed, crashed) does not lose the run: the scheduler runs its tasks
    again on the other workers, up to ``distributed.scheduler.allowed-failures`` (3 by default)
    losses per task, after which the task fails with ``KilledWorker``. ``retries`` is separate:
    it is the number of times a task whose evaluation *raised* is run again. The default,
    :data:`DEFAULT_DASK_RETRIES` = 2, rides over transient failures on a remote worker (an
    out-of-memory error, a file system hiccup) while a deterministic failure costs only two
    more evaluations (well under a second) before it is reported. A failure is raised as
    :class:`DesignEvaluationError` naming the first failing design in order; the tasks of the
    call still pending are cancelled. When workers died, every task that was on one of them
    is marked ``KilledWorker``: those are run again one at a time, and the first that fails
    alone is named.

    :meth:`close` (or the end of a ``with`` block) closes the client, never the cluster.

    Parameters
    ----------
    address : str
        The scheduler's address, e.g. ``'tcp://127.0.0.1:8786'``.
    retries : int
        Retries of a task whose evaluation raised (>= 0).

    """

    def __init__(self, address: str, *, retries: int = DEFAULT_DASK_RETRIES):
        if not isinstance(address, str) or not address:
            raise ValueError(f'the Dask scheduler address must be a non-empty string, '
                             f'got {address!r}')
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f'retries must be an integer >= 0, got {retries!r}')
        try:
            import distributed
        except ImportError as exc:
            raise ImportError(_DASK_MISSING) from exc
        self.address = address
        self.retries = retries
        self.client = distributed.Client(address, set_as_default=False)

    def __repr__(self) -> str:
        """Return ``DaskMap('address')``."""
        return f'DaskMap({self.address!r})'

    def __enter__(self) -> 'DaskMap':
        """Return this mapper."""
        return self

    def __exit__(self, *exc_info) -> None:
        """Close the client."""
        self.close()

    def close(self) -> None:
        """Close the client (the cluster goes on running)."""
        self.client.close()

    def __call__(self, func: Callable[[Any], Any], items: Iterable[Any]) -> List[Any]:
        """Return ``[func(item) for item in items]``, evaluated on the cluster, in order."""
        items = list(items)
        if not items:
            return []
        futures = self.client.map(func, items, pure=False, retries=self.retries)
        try:
            error = None
            try:        # waits for every task; the results of the failed ones are left out
                results = self.client.gather(futures, errors='skip')
                if len(results) == len(futures):
                    return results
            except Exception as exc:            # a task cancelled, the connection lost
                error = exc
            failed = [i for i, f in enumerate(futures) if f.done() and f.status != 'finished']
            killed = [i for i in failed if futures[i].status == 'error' and
                      type(futures[i].exception()).__name__ == 'KilledWorker']
            if len(killed) > 1:
                # the tasks that were on a worker when it died are all marked: run each one
                # alone, in order, and name the first that fails by itself
                for i in killed:
                    alone = self.client.submit(func, items[i], pure=False, retries=0)
                    try:
                        alone.result()
                    except Exception as exc:
                        raise DesignEvaluationError(items[i], i, _describe(exc)) from exc
            for i in failed:                     # the first failing design in order
                try:
                    futures[i].result()
                except Exception as exc:
                    raise DesignEvaluationError(items[i], i, _describe(exc)) from exc
            raise error or RuntimeError('Dask gathered fewer results than designs')
        finally:
            self.client.cancel([f for f in futures if not f.done()])


def make_mapper(workers: Optional[int] = None, scheduler: Optional[str] = None):
    """
    Return the mapper for the options ``workers`` (local processes) or ``scheduler`` (Dask).

    Parameters
    ----------
    workers : int or None
        Local worker processes (positive), None for all cores; must be None with a scheduler.
    scheduler : str or None
        The address of a Dask scheduler: then the designs are evaluated on that cluster.

    Returns
    -------
    LocalMap or DaskMap
        ``DaskMap(scheduler)`` if a scheduler is given, else ``LocalMap(workers)``; use it as a
        context manager (or call ``close()``) to release its processes or client.

    """
    if scheduler is not None:
        if workers is not None:
            raise ValueError(f'give either workers ({workers!r}) or scheduler ({scheduler!r}), '
                             f'not both: the workers of a Dask cluster are set on the cluster')
        return DaskMap(scheduler)
    return LocalMap(_check_workers(workers))
