"""Server-side launch sessions: the launch token is a random id; its record lives in the key-value
store (``app.lti.storage``: the database, or Redis with ``SHIPLAB_REDIS_URL``, so every replica
sees a revocation at once).

- **Opaque**: the token is 32 random bytes; the store keeps only its SHA-256, so neither the token
  nor a copy of the store reveals or rebuilds the other.
- **Revocable**: ``revoke`` (logout) deletes the record. One LMS user (platform, ``sub``) has one
  live session: a pointer record names the current one, and a session that is not the current one
  is refused. A relaunch therefore supersedes the previous session at once (an instructor who
  relaunches as a learner loses the dashboard), even when two launches race (the last pointer
  written wins, and only it is valid).
- **Short-lived**: the record expires ``idle_s`` after its last renewal; each use renews it (written
  at most every ``renew_every_s``), never beyond ``max_s`` after the launch.

Synchronous (the store is): call it from a worker thread.
"""

from __future__ import annotations

import hashlib
import secrets
import time
from dataclasses import asdict
from typing import Any

from app.lti.runtime import LtiRuntime
from app.lti.session import LaunchSession
from app.lti.storage import KvStore

SESSION_KEY = "launch-session:"
USER_KEY = "launch-session-user:"
TOKEN_BYTES = 32
# A token longer than this is not ours: refused without hashing it.
MAX_TOKEN_CHARS = 128


def _digest(value: str) -> str:
    return hashlib.sha256(value.encode()).hexdigest()


class LaunchSessionStore:
    def __init__(self, kv: KvStore, *, idle_s: int, max_s: int) -> None:
        self._kv = kv
        self.max_s = max_s
        self.idle_s = min(idle_s, max_s)
        # Renewing costs a write: not on every request, but often enough that the idle timeout
        # stays close to its setting.
        self.renew_every_s = min(60.0, self.idle_s / 4)

    def issue(self, session: LaunchSession, *, subject: str) -> str:
        """A new token for ``session`` of the LMS user ``subject`` (the id_token's ``sub``);
        every earlier session of that user on that platform stops working."""
        token = secrets.token_urlsafe(TOKEN_BYTES)
        token_hash = _digest(token)
        user_key = USER_KEY + _digest(f"{session.platform_id}\n{subject}")
        now = time.time()
        record = {"session": asdict(session), "user_key": user_key, "created_at": now,
                  "renewed_at": now}
        previous = self._kv.get(user_key)
        self._kv.set(SESSION_KEY + token_hash, record, self.idle_s)
        self._kv.set(user_key, token_hash, self.max_s)
        if isinstance(previous, str) and previous != token_hash:
            self._kv.delete(SESSION_KEY + previous)
        return token

    def read(self, token: str | None) -> LaunchSession | None:
        """The live session of ``token`` (renewed by this use), or None."""
        if not token or len(token) > MAX_TOKEN_CHARS:
            return None
        token_hash = _digest(token)
        record = self._kv.get(SESSION_KEY + token_hash)
        if not isinstance(record, dict):
            return None
        now = time.time()
        # The store's own expiry normally removed these already; check anyway (clock of record).
        if now >= record["created_at"] + self.max_s or now >= record["renewed_at"] + self.idle_s:
            self._kv.delete(SESSION_KEY + token_hash)
            return None
        if self._kv.get(record["user_key"]) != token_hash:  # superseded by a newer launch
            self._kv.delete(SESSION_KEY + token_hash)
            return None
        if now - record["renewed_at"] >= self.renew_every_s:
            record["renewed_at"] = now
            remaining = record["created_at"] + self.max_s - now
            self._kv.set(SESSION_KEY + token_hash, record, max(1, int(min(self.idle_s, remaining))))
        return _session(record["session"])

    def revoke(self, token: str | None) -> bool:
        """End the session of ``token`` (logout); False if it was not live."""
        if not token or len(token) > MAX_TOKEN_CHARS:
            return False
        token_hash = _digest(token)
        record = self._kv.get(SESSION_KEY + token_hash)
        if not isinstance(record, dict):
            return False
        self._kv.delete(SESSION_KEY + token_hash)
        if self._kv.get(record["user_key"]) == token_hash:
            self._kv.delete(record["user_key"])
        return True


def _session(data: dict[str, Any]) -> LaunchSession:
    return LaunchSession(**{**data, "mentees": tuple(data.get("mentees") or ())})


def launch_sessions(rt: LtiRuntime) -> LaunchSessionStore:
    return LaunchSessionStore(rt.kv, idle_s=rt.lti.launch_token_idle_s,
                              max_s=rt.lti.launch_token_ttl_s)
