"""Revision 0003_registration on a database that already holds LTI users (SQLite and PostgreSQL):
nothing is lost, and every identity and course is bound to the oldest platform with its issuer."""

from __future__ import annotations

from pathlib import Path

import pytest
from alembic import command
from sqlalchemy import create_engine, text

from app.store.db import _alembic_config, dispose_all, migrate

NOW = "2026-01-01 00:00:00+00:00"
ROWS = [
    "INSERT INTO lti_platforms (id, issuer, client_id, auth_login_url, auth_token_url, "
    "key_set_url, created_at) VALUES (7, 'https://lms.example', 'c1', 'https://lms.example/a', "
    "'https://lms.example/t', 'https://lms.example/k', :now)",
    "INSERT INTO lti_platforms (id, issuer, client_id, auth_login_url, auth_token_url, "
    "key_set_url, created_at) VALUES (9, 'https://lms.example', 'rogue', "
    "'https://lms.example/a', 'https://lms.example/t', 'https://lms.example/k', :now)",
    "INSERT INTO courses (id, key, lti_issuer, lti_deployment_id, lti_context_id, created_at) "
    "VALUES (1, 'lti-old', 'https://lms.example', 'd', 'ctx', :now)",
    "INSERT INTO owners (id, kind, issuer, deployment_id, context_id, user_id, course_id, "
    "created_at) VALUES (1, 'lti', 'https://lms.example', 'd', 'ctx', 'u1', 1, :now)",
    "INSERT INTO owners (id, kind, guest_key, created_at) VALUES (2, 'guest', 'g', :now)",
    "INSERT INTO runs (id, owner_id, course_id, request, metrics, criteria, warnings, "
    "simcore_version, created_at) VALUES (1, 1, 1, '{}', '{}', '[]', '[]', 't', :now)",
    "INSERT INTO api_tokens (id, course_id, name, prefix, token_hash, scopes, created_at) "
    "VALUES (1, 1, 'n', 'slt_x', 'h', '[]', :now)",
]


def upgrade_with_users(url: str) -> dict[str, object]:
    config = _alembic_config(url)
    command.upgrade(config, "0002_lti")
    engine = create_engine(url)
    try:
        with engine.begin() as connection:
            for statement in ROWS:
                connection.execute(text(statement), {"now": NOW})
        dispose_all()
        migrate(url)
        with engine.connect() as connection:
            return {
                "owners": connection.execute(text(
                    "SELECT id, lti_platform_id FROM owners ORDER BY id")).all(),
                "courses": connection.execute(text(
                    "SELECT key, lti_platform_id FROM courses")).all(),
                "runs": connection.execute(text("SELECT count(*) FROM runs")).scalar(),
                "tokens": connection.execute(text("SELECT count(*) FROM api_tokens")).scalar(),
            }
    finally:
        engine.dispose()
        dispose_all()


def check(found: dict[str, object]) -> None:
    assert found["owners"] == [(1, 7), (2, None)]
    assert found["courses"] == [("lti-old", 7)]  # the key autograders use is kept
    assert found["runs"] == 1 and found["tokens"] == 1  # rebuilding owners cascaded nothing


def test_sqlite_upgrade_keeps_users_and_binds_them_to_the_first_platform(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'old.db'}"
    check(upgrade_with_users(url))
    engine = create_engine(url)
    with engine.connect() as connection:
        assert connection.execute(text("PRAGMA foreign_key_check")).all() == []
    engine.dispose()


def test_postgres_upgrade_keeps_users_and_binds_them_to_the_first_platform(pg_url: str) -> None:
    check(upgrade_with_users(pg_url))


def test_same_identity_on_two_platform_rows_is_two_owners(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'two.db'}"
    upgrade_with_users(url)
    engine = create_engine(url)
    with engine.begin() as connection:
        connection.execute(text(
            "INSERT INTO owners (kind, issuer, lti_platform_id, deployment_id, context_id, "
            "user_id, created_at) VALUES ('lti', 'https://lms.example', 9, 'd', 'ctx', 'u1', "
            ":now)"), {"now": NOW})
    with pytest.raises(Exception, match="UNIQUE"), engine.begin() as connection:
        connection.execute(text(
            "INSERT INTO owners (kind, issuer, lti_platform_id, deployment_id, context_id, "
            "user_id, created_at) VALUES ('lti', 'https://lms.example', 9, 'd', 'ctx', 'u1', "
            ":now)"), {"now": NOW})
    engine.dispose()
