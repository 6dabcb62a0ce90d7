"""Runs simcore off the event loop, with a bounded pool and a bounded queue.

A thread pool of ``sim_workers`` threads (numpy/scipy release the GIL in their kernels) runs
``simcore.simulate``. At most ``sim_queue_limit`` simulations may wait; beyond that the caller
gets ``Overloaded`` (→ 503) instead of an ever-growing queue, and each run has a wall-clock
timeout (→ 503) so a pathological input cannot hold a request open forever.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import orjson

log = logging.getLogger("shiplab.runner")


class Overloaded(Exception):
    """Too many simulations waiting, or one took longer than the timeout."""


class SimulationFailed(Exception):
    """simcore raised something other than InvalidRequest: a numerical failure for this input."""


class SimRunner:
    def __init__(self, workers: int, queue_limit: int, timeout_s: float) -> None:
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="simcore")
        self._slots = threading.BoundedSemaphore(workers + queue_limit)
        self.timeout_s = timeout_s

    async def simulate(self, request: dict[str, Any]) -> dict[str, Any]:
        return await self.call(simulate_cached, request)

    async def call(self, fn: Any, *args: Any) -> Any:
        if not self._slots.acquire(blocking=False):
            raise Overloaded("too many simulations in progress; retry shortly")
        try:
            future = asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)
        except BaseException:
            self._slots.release()
            raise
        # The slot is freed when the work really ends, not when a waiting client gives up.
        future.add_done_callback(lambda _f: self._slots.release())
        try:
            return await asyncio.wait_for(asyncio.shield(future), self.timeout_s)
        except TimeoutError:
            raise Overloaded(f"the simulation took longer than {self.timeout_s:g} s") from None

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


def simulate_cached(request: dict[str, Any], key: str | None = None) -> dict[str, Any]:
    """simcore.simulate through the cache; runs in a worker thread."""
    key = key or request_key(request)
    found = CACHE.get(key)
    if found is None:
        found = _simulate(request)
        CACHE.put(key, found)
    return found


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


_runners: dict[tuple[int, int, float], SimRunner] = {}
_lock = threading.Lock()


def get_runner(workers: int, queue_limit: int, timeout_s: float) -> SimRunner:
    key = (workers, queue_limit, timeout_s)
    with _lock:
        runner = _runners.get(key)
        if runner is None:
            runner = _runners[key] = SimRunner(workers, queue_limit, timeout_s)
        return runner
