"""registration links; LTI identities and courses bound to their platform row

Revision ID: 0003_registration
Revises: 0002_lti

- ``lti_admin_links``: one-time registration / administrator-login links (secret hashes only).
- ``owners.lti_platform_id`` and ``courses.lti_platform_id`` (unique with the deployment and
  context, like the owners' key): an LTI identity is now the
  (platform row, deployment, context, user), not the issuer string, so a second registration
  under an existing issuer never reaches the accounts of the first. Existing rows are given the
  oldest platform with their issuer (the registration that existed first); rows whose issuer has
  no platform any more keep NULL and are never matched again.

SQLite cannot drop a table constraint, so ``owners`` and ``courses`` are rebuilt (batch mode).
Rebuilding drops the old table, and with foreign keys on, SQLite's implicit ``DELETE`` would
cascade into ``runs``, ``api_tokens``, attempts...; foreign keys are switched off for the
rebuild, and the migration refuses to run (rolls back) if that was not possible on a non-empty
database.
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003_registration"
down_revision = "0002_lti"
branch_labels = None
depends_on = None

TS = sa.DateTime(timezone=True)
PLATFORM_FK = "lti_platforms.id"


def _sqlite_foreign_keys_off() -> None:
    bind = op.get_bind()
    bind.exec_driver_sql("PRAGMA foreign_keys=OFF")  # a no-op inside an open transaction
    still_on = bind.exec_driver_sql("PRAGMA foreign_keys").scalar()
    has_rows = bind.exec_driver_sql("SELECT EXISTS (SELECT 1 FROM owners) OR "
                                    "EXISTS (SELECT 1 FROM courses)").scalar()
    if still_on and has_rows:
        raise RuntimeError("0003_registration: could not switch SQLite foreign keys off; "
                           "rebuilding owners/courses now would cascade deletes. Run "
                           "`alembic upgrade` on its own connection (no open transaction).")


def upgrade() -> None:
    op.create_table(
        "lti_admin_links",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("purpose", sa.String(16), nullable=False),
        sa.Column("secret_hash", sa.String(64), nullable=False),
        sa.Column("issuer", sa.String(255)),
        sa.Column("allow_existing_issuer", sa.Boolean(), nullable=False),
        sa.Column("platform_id", sa.Integer()),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("expires_at", TS, nullable=False),
        sa.Column("used_at", TS),
        sa.Column("revoked_at", TS),
        sa.PrimaryKeyConstraint("id", name="pk_lti_admin_links"),
        sa.UniqueConstraint("secret_hash", name="uq_lti_admin_links_secret_hash"),
        sa.ForeignKeyConstraint(["platform_id"], [PLATFORM_FK], ondelete="SET NULL",
                                name="fk_lti_admin_links_platform_id_lti_platforms"),
    )
    sqlite = op.get_bind().dialect.name == "sqlite"
    if sqlite:
        _sqlite_foreign_keys_off()
    with op.batch_alter_table("owners") as batch:
        batch.add_column(sa.Column("lti_platform_id", sa.Integer()))
        batch.create_foreign_key("fk_owners_lti_platform_id_lti_platforms", "lti_platforms",
                                 ["lti_platform_id"], ["id"], ondelete="SET NULL")
        batch.drop_constraint("uq_owners_lti", type_="unique")
        batch.create_unique_constraint("uq_owners_lti_platform", [
            "lti_platform_id", "deployment_id", "context_id", "user_id"])
    with op.batch_alter_table("courses") as batch:
        batch.add_column(sa.Column("lti_platform_id", sa.Integer()))
        batch.create_foreign_key("fk_courses_lti_platform_id_lti_platforms", "lti_platforms",
                                 ["lti_platform_id"], ["id"], ondelete="SET NULL")
        batch.create_unique_constraint("uq_courses_lti_platform", [
            "lti_platform_id", "lti_deployment_id", "lti_context_id"])
    op.execute("UPDATE owners SET lti_platform_id = (SELECT MIN(p.id) FROM lti_platforms p "
               "WHERE p.issuer = owners.issuer) WHERE kind = 'lti'")
    op.execute("UPDATE courses SET lti_platform_id = (SELECT MIN(p.id) FROM lti_platforms p "
               "WHERE p.issuer = courses.lti_issuer) WHERE lti_issuer IS NOT NULL")
    if sqlite:
        op.get_bind().exec_driver_sql("PRAGMA foreign_keys=ON")


def downgrade() -> None:
    sqlite = op.get_bind().dialect.name == "sqlite"
    if sqlite:
        _sqlite_foreign_keys_off()
    with op.batch_alter_table("courses") as batch:
        batch.drop_constraint("uq_courses_lti_platform", type_="unique")
        batch.drop_constraint("fk_courses_lti_platform_id_lti_platforms", type_="foreignkey")
        batch.drop_column("lti_platform_id")
    with op.batch_alter_table("owners") as batch:
        batch.drop_constraint("uq_owners_lti_platform", type_="unique")
        batch.drop_constraint("fk_owners_lti_platform_id_lti_platforms", type_="foreignkey")
        batch.drop_column("lti_platform_id")
        batch.create_unique_constraint("uq_owners_lti", [
            "issuer", "deployment_id", "context_id", "user_id"])
    op.drop_table("lti_admin_links")
    if sqlite:
        op.get_bind().exec_driver_sql("PRAGMA foreign_keys=ON")
