"""core tables: owners, courses, runs, api tokens, idempotency keys, grading attempts

Revision ID: 0001_core
Revises:
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001_core"
down_revision = None
branch_labels = None
depends_on = None

TS = sa.DateTime(timezone=True)


def upgrade() -> None:
    op.create_table(
        "courses",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("key", sa.String(128), nullable=False),
        sa.Column("title", sa.String(255)),
        sa.Column("lti_issuer", sa.String(255)),
        sa.Column("lti_deployment_id", sa.String(255)),
        sa.Column("lti_context_id", sa.String(255)),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_courses"),
        sa.UniqueConstraint("key", name="uq_courses_key"),
    )
    op.create_table(
        "owners",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("guest_key", sa.String(64)),
        sa.Column("issuer", sa.String(255)),
        sa.Column("deployment_id", sa.String(255)),
        sa.Column("context_id", sa.String(255)),
        sa.Column("user_id", sa.String(255)),
        sa.Column("name", sa.String(255)),
        sa.Column("email", sa.String(255)),
        sa.Column("roles", sa.JSON()),
        sa.Column("course_id", sa.Integer()),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_owners"),
        sa.UniqueConstraint("guest_key", name="uq_owners_guest_key"),
        sa.UniqueConstraint("issuer", "deployment_id", "context_id", "user_id",
                            name="uq_owners_lti"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="SET NULL",
                                name="fk_owners_course_id_courses"),
    )
    op.create_table(
        "runs",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("owner_id", sa.Integer(), nullable=False),
        sa.Column("course_id", sa.Integer()),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("metrics", sa.JSON(), nullable=False),
        sa.Column("criteria", sa.JSON(), nullable=False),
        sa.Column("warnings", sa.JSON(), nullable=False),
        sa.Column("simcore_version", sa.String(32), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_runs"),
        sa.ForeignKeyConstraint(["owner_id"], ["owners.id"], ondelete="CASCADE",
                                name="fk_runs_owner_id_owners"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="SET NULL",
                                name="fk_runs_course_id_courses"),
    )
    op.create_index("ix_runs_owner_id_id", "runs", ["owner_id", "id"])
    op.create_index("ix_runs_course_id_id", "runs", ["course_id", "id"])
    op.create_table(
        "api_tokens",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("course_id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(255), nullable=False),
        sa.Column("prefix", sa.String(32), nullable=False),
        sa.Column("token_hash", sa.String(64), nullable=False),
        sa.Column("scopes", sa.JSON(), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("last_used_at", TS),
        sa.Column("revoked_at", TS),
        sa.PrimaryKeyConstraint("id", name="pk_api_tokens"),
        sa.UniqueConstraint("prefix", name="uq_api_tokens_prefix"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="CASCADE",
                                name="fk_api_tokens_course_id_courses"),
    )
    op.create_table(
        "grade_attempts",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("course_id", sa.Integer()),
        sa.Column("token_id", sa.Integer()),
        sa.Column("owner_id", sa.Integer()),
        sa.Column("assignment_id", sa.String(128)),
        sa.Column("student_id", sa.String(255)),
        sa.Column("assignment", sa.JSON()),
        sa.Column("submission", sa.JSON(), nullable=False),
        sa.Column("score", sa.Float(), nullable=False),
        sa.Column("result", sa.JSON(), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_grade_attempts"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="CASCADE",
                                name="fk_grade_attempts_course_id_courses"),
        sa.ForeignKeyConstraint(["token_id"], ["api_tokens.id"], ondelete="SET NULL",
                                name="fk_grade_attempts_token_id_api_tokens"),
        sa.ForeignKeyConstraint(["owner_id"], ["owners.id"], ondelete="SET NULL",
                                name="fk_grade_attempts_owner_id_owners"),
    )
    op.create_index("ix_grade_attempts_course_id_id", "grade_attempts", ["course_id", "id"])
    op.create_table(
        "idempotency_keys",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("scope", sa.String(64), nullable=False),
        sa.Column("key", sa.String(255), nullable=False),
        sa.Column("endpoint", sa.String(64), nullable=False),
        sa.Column("request_hash", sa.String(64), nullable=False),
        sa.Column("run_id", sa.Integer()),
        sa.Column("attempt_id", sa.Integer()),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_idempotency_keys"),
        sa.UniqueConstraint("scope", "key", name="uq_idempotency_keys_scope_key"),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], ondelete="CASCADE",
                                name="fk_idempotency_keys_run_id_runs"),
        sa.ForeignKeyConstraint(["attempt_id"], ["grade_attempts.id"], ondelete="CASCADE",
                                name="fk_idempotency_keys_attempt_id_grade_attempts"),
    )


def downgrade() -> None:
    op.drop_table("idempotency_keys")
    op.drop_index("ix_grade_attempts_course_id_id", table_name="grade_attempts")
    op.drop_table("grade_attempts")
    op.drop_table("api_tokens")
    op.drop_index("ix_runs_course_id_id", table_name="runs")
    op.drop_index("ix_runs_owner_id_id", table_name="runs")
    op.drop_table("runs")
    op.drop_table("owners")
    op.drop_table("courses")
