"""The test Redis (this machine kind runs one on 127.0.0.1:6379) and a check that it answers.

Database 15 keeps the tests' keys apart from anything else on that server."""

from __future__ import annotations

REDIS_URL = "redis://127.0.0.1:6379/15"


def redis_up() -> bool:
    try:
        import redis

        return bool(redis.Redis.from_url(REDIS_URL, socket_connect_timeout=0.5).ping())
    except Exception:  # noqa: BLE001 - any failure means "no Redis to test against"
        return False
