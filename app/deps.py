"""Annotated FastAPI dependencies shared by the API, the pages and LTI.

``CurrentOwner`` resolves who is asking, in this order:
1. ``request.state.owner_id`` set by a middleware (LTI's cookieless sessions);
2. ``request.session["owner_id"]`` (signed Starlette session cookie);
3. otherwise a new guest owner is created and remembered in the session.
``OptionalOwner`` does 1-2 only (read endpoints must not create guests for every anonymous GET).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from app.core.config import Settings, get_settings
from app.store import repo
from app.store.db import get_session_factory
from app.store.models import Owner

SESSION_OWNER_KEY = "owner_id"


def get_app_settings(request: Request) -> Settings:
    settings = getattr(request.app.state, "settings", None)
    return settings if isinstance(settings, Settings) else get_settings()


SettingsDep = Annotated[Settings, Depends(get_app_settings)]


def get_db(settings: SettingsDep) -> Iterator[Session]:
    session = get_session_factory(str(settings.database_url))()
    try:
        yield session
    finally:
        session.close()


DbSession = Annotated[Session, Depends(get_db)]


def _session(request: Request) -> dict[str, object] | None:
    # request.session raises when SessionMiddleware is absent (e.g. a bare test app).
    return request.scope.get("session")


def find_current_owner(request: Request, db: Session) -> Owner | None:
    state_owner = getattr(request.state, "owner_id", None)
    if state_owner is not None:
        owner = repo.get_owner(db, int(state_owner))
        if owner is not None:
            return owner
    session = _session(request)
    if session is not None:
        raw = session.get(SESSION_OWNER_KEY)
        if isinstance(raw, int) or (isinstance(raw, str) and raw.isdigit()):
            owner = repo.get_owner(db, int(raw))
            if owner is not None:
                return owner
    return None


def get_optional_owner(request: Request, db: DbSession) -> Owner | None:
    return find_current_owner(request, db)


def get_current_owner(request: Request, db: DbSession) -> Owner:
    owner = find_current_owner(request, db)
    if owner is not None:
        return owner
    owner = repo.create_guest_owner(db)
    session = _session(request)
    if session is not None:
        session[SESSION_OWNER_KEY] = owner.id
    return owner


CurrentOwner = Annotated[Owner, Depends(get_current_owner)]
OptionalOwner = Annotated[Owner | None, Depends(get_optional_owner)]
