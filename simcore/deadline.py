"""A cooperative wall-clock deadline for one simulation (the caller's timeout).

A thread cannot be killed, so the loops that may run long (the fixed-step integrator, the event
march, a sweep's runs) call ``check()`` and the run stops with ``DeadlineExceeded`` once the
deadline has passed: its memory is freed as the exception unwinds and no CPU is spent on an
answer nobody waits for. The deadline is a ``time.monotonic()`` instant, which is one clock for
every process of the machine, so it can be handed to a worker process too.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

_DEADLINE: ContextVar[float | None] = ContextVar("simcore_deadline", default=None)


class DeadlineExceeded(Exception):
    """The run passed the deadline its caller set (the caller has answered "too slow")."""


@contextmanager
def until(at: float | None) -> Iterator[None]:
    """Runs inside the block stop at ``at`` (``time.monotonic()`` seconds; None: never)."""
    token = _DEADLINE.set(at)
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def check() -> None:
    """Raise ``DeadlineExceeded`` if the current deadline has passed (about 50 ns otherwise)."""
    at = _DEADLINE.get()
    if at is not None and time.monotonic() > at:
        raise DeadlineExceeded(f"the simulation passed its deadline by "
                               f"{time.monotonic() - at:.3f} s")
