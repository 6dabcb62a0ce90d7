"""Runs simcore off the event loop, with a bounded pool and a bounded queue.

By default a thread pool of ``sim_workers`` threads runs ``simcore.simulate``: cheap, shared
cache, nothing to start. With ``sim_processes > 0`` (``SHIPLAB_SIM_PROCESSES``) a pool of that
many processes runs it instead, so simulations no longer share the event loop's GIL: on a
2-core machine distinct (uncached) requests went from ~420 to ~540 req/s in bench_api; worth it
with one uvicorn worker on several cores, pointless with ``--workers`` already filling them.

At most ``sim_queue_limit`` simulations may wait; beyond that the caller gets ``Overloaded``
(→ 503) instead of an ever-growing queue, and each run has a wall-clock timeout (→ 503) so a
pathological input cannot hold a request open forever. The result cache lives in the serving
process whatever the pool.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import multiprocessing
import threading
from collections import OrderedDict
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import orjson

log = logging.getLogger("shiplab.runner")


class Overloaded(Exception):
    """Too many simulations waiting, or one took longer than the timeout."""


class SimulationFailed(Exception):
    """simcore raised something other than InvalidRequest: a numerical failure for this input."""


def _warm_up() -> None:
    """Process-pool initializer: import the science stack before the first request needs it."""
    import simcore  # noqa: F401


class SimRunner:
    def __init__(self, workers: int, queue_limit: int, timeout_s: float,
                 processes: int = 0) -> None:
        self.processes = processes
        self.workers = workers
        self.timeout_s = timeout_s
        self._pool_lock = threading.Lock()
        self._slots = threading.BoundedSemaphore((processes or workers) + queue_limit)
        self._pool = self._new_pool()

    def _new_pool(self) -> Executor:
        if self.processes > 0:
            # forkserver: children start from a clean interpreter, not a copy of a process
            # holding database connections, locks and an event loop.
            return ProcessPoolExecutor(max_workers=self.processes, initializer=_warm_up,
                                       mp_context=multiprocessing.get_context("forkserver"))
        return ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="simcore")

    async def simulate(self, request: dict[str, Any], key: str | None = None) -> dict[str, Any]:
        """simcore.simulate through the result cache (looked up here, on the loop: µs)."""
        key = key or request_key(request)
        found = CACHE.get(key)
        if found is None:
            found = await self.call(_simulate, request)
            CACHE.put(key, found)
        return found

    async def call(self, fn: Any, *args: Any) -> Any:
        """``fn(*args)`` in the pool (picklable arguments when the pool is processes)."""
        if not self._slots.acquire(blocking=False):
            raise Overloaded("too many simulations in progress; retry shortly")
        try:
            future = self._submit(fn, *args)
        except BaseException:
            self._slots.release()
            raise
        # The slot is freed when the work really ends, not when a waiting client gives up.
        future.add_done_callback(lambda _f: self._slots.release())
        try:
            return await asyncio.wait_for(asyncio.shield(future), self.timeout_s)
        except TimeoutError:
            raise Overloaded(f"the simulation took longer than {self.timeout_s:g} s") from None
        except BrokenProcessPool:
            # A child died (killed for memory, say): every pending call fails with this. Start
            # a new pool for the next requests; this one is answered as busy, not as a 500.
            self._replace_broken_pool()
            raise Overloaded("a simulation worker stopped; retry shortly") from None

    def _submit(self, fn: Any, *args: Any) -> asyncio.Future[Any]:
        try:
            return asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)
        except BrokenProcessPool:
            self._replace_broken_pool()
            return asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)

    def _replace_broken_pool(self) -> None:
        with self._pool_lock:
            pool = self._pool
            if isinstance(pool, ProcessPoolExecutor) and getattr(pool, "_broken", False):
                log.warning("simulation process pool broken; starting a new one")
                self._pool = self._new_pool()
                pool.shutdown(wait=False, cancel_futures=True)

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


def request_key(request: dict[str, Any]) -> str:
    """Canonical SHA-256 of a request (also the idempotency fingerprint)."""
    return hashlib.sha256(orjson.dumps(request, option=orjson.OPT_SORT_KEYS)).hexdigest()


class ResultCache:
    """Small LRU of simulate() results by canonical request: simcore is deterministic, and the
    same request comes back often (every learner starts from the preset; GET regenerates the
    series of a stored run). Results are shared: treat them as read-only."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> dict[str, Any] | None:
        with self._lock:
            found = self._items.get(key)
            if found is not None:
                self._items.move_to_end(key)
            return found

    def put(self, key: str, value: dict[str, Any]) -> None:
        if self.size <= 0:
            return
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)


CACHE = ResultCache(size=512)


def _simulate(request: dict[str, Any]) -> dict[str, Any]:
    import simcore

    try:
        return simcore.simulate(request)
    except simcore.InvalidRequest:
        raise
    except Exception as exc:  # noqa: BLE001 - numerical failure for a client's input, not a 500
        log.exception("simcore failed on a validated request: %.2000s",
                      json.dumps(request, sort_keys=True, default=str))
        raise SimulationFailed(f"{type(exc).__name__}: {exc}") from exc


_runners: dict[tuple[int, int, float, int], SimRunner] = {}
_lock = threading.Lock()


def get_runner(workers: int, queue_limit: int, timeout_s: float,
               processes: int = 0) -> SimRunner:
    key = (workers, queue_limit, timeout_s, processes)
    with _lock:
        runner = _runners.get(key)
        if runner is None:
            runner = _runners[key] = SimRunner(workers, queue_limit, timeout_s, processes)
        return runner


def runner_for(settings: Any) -> SimRunner:
    """The runner the settings describe (``sim_*``), shared by every request of the process."""
    return get_runner(settings.sim_workers, settings.sim_queue_limit, settings.sim_timeout_s,
                      settings.sim_processes)
