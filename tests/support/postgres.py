"""A uniquely named, throw-away database on the machine's PostgreSQL (127.0.0.1:5432, trust).

Used by the multi-node tests and the API bench; never by the default (SQLite) path.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

PG_ADMIN = os.environ.get("SHIPLAB_TEST_PG_ADMIN", "postgresql://postgres@127.0.0.1:5432/postgres")


def admin_connection() -> Any:
    """Autocommit connection to the admin database; raises psycopg.OperationalError if down."""
    import psycopg

    return psycopg.connect(PG_ADMIN, autocommit=True, connect_timeout=3)


@contextmanager
def temporary_database(prefix: str = "shiplab_test") -> Iterator[str]:
    """Creates ``<prefix>_<pid>_<random>``, yields its URL, drops it (and its sessions) after."""
    name = f"{prefix}_{os.getpid()}_{secrets.token_hex(4)}"
    with admin_connection() as admin:
        admin.execute(f'CREATE DATABASE "{name}"')
    try:
        yield f"{PG_ADMIN.rsplit('/', 1)[0]}/{name}"
    finally:
        with admin_connection() as admin:
            admin.execute("SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                          "WHERE datname = %s AND pid <> pg_backend_pid()", (name,))
            admin.execute(f'DROP DATABASE IF EXISTS "{name}"')
