"""
The executors of the design evaluations: LocalMap, DaskMap and make_mapper.

Each pool, cluster and client is closed at the end of its test (or module), on failure too.
The Dask tests run on a LocalCluster of two worker processes bound to 127.0.0.1; they are
skipped only if ``distributed`` is not installed (scripts/setup-venv.sh installs it).
"""

import functools
import os
import signal
import sys
import time
import types

from design_helpers import exit_on, exit_once, fail_on, pid, value
import pytest
from rrr_redundancy.design.executors import (DaskMap, DesignEvaluationError, LocalMap,
                                             make_mapper)

ITEMS = [0.5 * i - 2.0 for i in range(12)]
EXPECTED = list(map(value, ITEMS))


@pytest.mark.parametrize('workers', [1, 2])
def test_local_map_gives_the_builtin_map(workers):
    with LocalMap(workers) as mapper:
        assert mapper(value, ITEMS) == EXPECTED
        assert mapper(value, iter(ITEMS[:3])) == EXPECTED[:3]     # reused, any iterable
        assert mapper(value, []) == []


def test_local_map_defaults_to_all_cores_and_refuses_after_close():
    mapper = LocalMap()
    assert mapper.workers == len(os.sched_getaffinity(0))
    mapper.close()
    mapper.close()                                                # idempotent
    with pytest.raises(RuntimeError, match='closed'):
        mapper(value, ITEMS)


@pytest.mark.parametrize('workers', [1, 2])
def test_an_evaluation_that_raises_names_its_design(workers):
    bad = ITEMS[7]
    with LocalMap(workers) as mapper:
        with pytest.raises(DesignEvaluationError) as info:
            mapper(functools.partial(fail_on, bad), ITEMS)
        err = info.value
        assert err.item == bad and err.index == 7
        assert repr(bad) in str(err) and 'ValueError: infeasible design' in str(err)
        assert isinstance(err.__cause__, ValueError)
        assert mapper(value, ITEMS) == EXPECTED                   # the pool is still in use


def test_a_worker_that_dies_names_its_design_and_the_next_call_works():
    bad = ITEMS[5]
    with LocalMap(2) as mapper:
        assert mapper(value, ITEMS[:2]) == EXPECTED[:2]           # a pool that has run
        with pytest.raises(DesignEvaluationError) as info:
            mapper(functools.partial(exit_on, bad), ITEMS)
        err = info.value
        assert err.item == bad and err.index == 5, str(err)
        assert 'worker process died (BrokenProcessPool)' in str(err)
        assert 'next call starts a new one' in str(err)
        assert type(err.__cause__).__name__ == 'BrokenProcessPool'
        assert mapper(value, ITEMS) == EXPECTED                   # a new pool


def test_a_worker_killed_while_idle_does_not_fail_the_next_call():
    with LocalMap(2) as mapper:
        victim = mapper(pid, ITEMS)[0]
        os.kill(victim, signal.SIGKILL)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:       # until the pool has noticed and reaped it
            try:
                os.kill(victim, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
        assert mapper(value, ITEMS) == EXPECTED                   # on a new pool


def test_a_function_the_workers_cannot_import_is_reported(monkeypatch):
    ghost = types.ModuleType('ghost_design_module')     # importable here only
    exec('def double(x):\n    return 2 * x\n', ghost.__dict__)
    monkeypatch.setitem(sys.modules, ghost.__name__, ghost)
    with LocalMap(2) as mapper:
        with pytest.raises(DesignEvaluationError) as info:
            mapper(ghost.double, ITEMS)
        assert info.value.index == 0 and 'twice' in str(info.value)
        assert 'importable' in str(info.value)
        assert mapper(value, ITEMS) == EXPECTED


def test_differential_evolution_takes_the_mapper():
    from scipy.optimize import differential_evolution, rosen
    kwargs = {'bounds': [(-2.0, 2.0)] * 3, 'maxiter': 4, 'popsize': 5, 'polish': False,
              'updating': 'deferred', 'rng': 3}
    serial = differential_evolution(rosen, **kwargs)
    with LocalMap(2) as mapper:
        parallel = differential_evolution(rosen, workers=mapper, **kwargs)
    assert parallel.fun == serial.fun and list(parallel.x) == list(serial.x)
    assert parallel.nfev == serial.nfev


@pytest.mark.parametrize('workers', [0, -1, 1.5, '2', True])
def test_make_mapper_refuses_bad_workers(workers):
    with pytest.raises(ValueError, match='workers') as info:
        make_mapper(workers=workers)
    assert repr(workers) in str(info.value)


def test_make_mapper_refuses_workers_with_a_scheduler():
    with pytest.raises(ValueError) as info:
        make_mapper(workers=2, scheduler='tcp://127.0.0.1:8786')
    assert 'workers (2)' in str(info.value) and "'tcp://127.0.0.1:8786'" in str(info.value)


def test_make_mapper_gives_a_local_map():
    with make_mapper(workers=1) as mapper:
        assert isinstance(mapper, LocalMap) and mapper.workers == 1
        assert mapper(value, ITEMS) == EXPECTED


def test_dask_map_without_dask_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, 'distributed', None)          # import fails
    with pytest.raises(ImportError, match=r"pip install 'rrr_redundancy\[dask\]'"):
        DaskMap('tcp://127.0.0.1:1')


# --- Dask ------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def cluster():
    """Yield a LocalCluster of two single-threaded worker processes on 127.0.0.1."""
    distributed = pytest.importorskip(
        'distributed', reason='distributed is not installed (pip install dask distributed)')
    local = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                     host='127.0.0.1', dashboard_address=None)
    try:
        yield local
    finally:
        local.close()


def test_dask_map_gives_the_results_of_local_map(cluster):
    import numpy as np
    from scipy.optimize import rosen
    vectors = list(np.random.default_rng(5).uniform(-2.0, 2.0, (10, 3)))  # as scipy's DE maps
    with LocalMap(2) as local:
        expected = local(value, ITEMS)
        expected_rosen = local(rosen, vectors)
    with make_mapper(scheduler=cluster.scheduler_address) as mapper:
        assert isinstance(mapper, DaskMap)
        assert mapper(value, ITEMS) == expected == EXPECTED
        assert mapper(rosen, vectors) == expected_rosen
        assert mapper(value, ITEMS[:1]) == EXPECTED[:1]
        assert mapper(value, []) == []


def test_dask_map_names_the_design_that_raises(cluster):
    bad = ITEMS[3]
    with DaskMap(cluster.scheduler_address, retries=1) as mapper:
        with pytest.raises(DesignEvaluationError) as info:
            mapper(functools.partial(fail_on, bad), ITEMS)
        err = info.value
        assert err.item == bad and err.index == 3
        assert 'ValueError: infeasible design' in str(err)
        assert isinstance(err.__cause__, ValueError)


def test_dask_map_survives_a_killed_worker(cluster, tmp_path):
    marker = tmp_path / 'killed'
    func = functools.partial(exit_once, str(marker), ITEMS[4])
    with DaskMap(cluster.scheduler_address) as mapper:
        assert mapper(func, ITEMS) == EXPECTED
    assert marker.exists()                                        # a worker did die


def test_dask_map_names_the_design_that_kills_every_worker(cluster):
    bad = ITEMS[2]
    with DaskMap(cluster.scheduler_address) as mapper:
        with pytest.raises(DesignEvaluationError) as info:
            mapper(functools.partial(exit_on, bad), ITEMS)
        err = info.value
        assert err.item == bad and err.index == 2
        assert 'KilledWorker' in str(err) and type(err.__cause__).__name__ == 'KilledWorker'
        assert mapper(value, ITEMS) == EXPECTED                   # the cluster goes on
