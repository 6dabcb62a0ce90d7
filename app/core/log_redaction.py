"""Keep bearer secrets that travel in URLs out of the access log.

After an LTI launch the lab carries a signed launch token in ``?lt=…`` (see
``app.lti.session``: inside a third-party iframe no cookie can be relied on). uvicorn's access
log prints each request's full path, so without this filter every launch token would be copied
into log files and log aggregators, where anyone who can read logs could replay it for its
lifetime.
"""

from __future__ import annotations

import logging
import re

SECRET_PARAMS = ("lt",)
_PATTERN = re.compile(r"(?<=[?&])(" + "|".join(map(re.escape, SECRET_PARAMS)) + r")=[^&#\s\"]*")
REDACTED = "[redacted]"


def redact_url(text: str) -> str:
    return _PATTERN.sub(lambda m: f"{m.group(1)}={REDACTED}", text)


class RedactSecretParams(logging.Filter):
    """Rewrites a record's arguments (uvicorn.access: client, method, path, version, status)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple):
            record.args = tuple(redact_url(a) if isinstance(a, str) else a for a in record.args)
        elif isinstance(record.msg, str):
            record.msg = redact_url(record.msg)
        return True


def install(logger_name: str = "uvicorn.access") -> None:
    logger = logging.getLogger(logger_name)
    if not any(isinstance(f, RedactSecretParams) for f in logger.filters):
        logger.addFilter(RedactSecretParams())
