"""lti tables: platforms, deployments, login states, used tokens, kv, links, attempts, outbox

Revision ID: 0002_lti
Revises: 0001_core
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002_lti"
down_revision = "0001_core"
branch_labels = None
depends_on = None

TS = sa.DateTime(timezone=True)


def upgrade() -> None:
    op.create_table(
        "lti_platforms",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("issuer", sa.String(255), nullable=False),
        sa.Column("client_id", sa.String(255), nullable=False),
        sa.Column("name", sa.String(255)),
        sa.Column("auth_login_url", sa.String(1024), nullable=False),
        sa.Column("auth_token_url", sa.String(1024), nullable=False),
        sa.Column("auth_audience", sa.String(1024)),
        sa.Column("key_set_url", sa.String(1024), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_lti_platforms"),
        sa.UniqueConstraint("issuer", "client_id", name="uq_lti_platforms_issuer"),
    )
    op.create_table(
        "lti_deployments",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("platform_id", sa.Integer(), nullable=False),
        sa.Column("deployment_id", sa.String(255), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_lti_deployments"),
        sa.ForeignKeyConstraint(["platform_id"], ["lti_platforms.id"], ondelete="CASCADE",
                                name="fk_lti_deployments_platform_id_lti_platforms"),
        sa.UniqueConstraint("platform_id", "deployment_id", name="uq_lti_deployments_platform"),
    )
    op.create_table(
        "lti_login_states",
        sa.Column("state", sa.String(128), nullable=False),
        sa.Column("nonce", sa.String(128), nullable=False),
        sa.Column("platform_id", sa.Integer(), nullable=False),
        sa.Column("login_params", sa.JSON(), nullable=False),
        sa.Column("storage_target", sa.String(255)),
        sa.Column("binding_hash", sa.String(64)),
        sa.Column("launch_id", sa.String(128)),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("expires_at", TS, nullable=False),
        sa.Column("used_at", TS),
        sa.PrimaryKeyConstraint("state", name="pk_lti_login_states"),
        sa.ForeignKeyConstraint(["platform_id"], ["lti_platforms.id"], ondelete="CASCADE",
                                name="fk_lti_login_states_platform_id_lti_platforms"),
        sa.UniqueConstraint("nonce", name="uq_lti_login_states_nonce"),
    )
    op.create_table(
        "lti_used_tokens",
        sa.Column("token_hash", sa.String(64), nullable=False),
        sa.Column("expires_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("token_hash", name="pk_lti_used_tokens"),
    )
    op.create_table(
        "lti_kv",
        sa.Column("key", sa.String(255), nullable=False),
        sa.Column("value", sa.Text(), nullable=False),
        sa.Column("expires_at", TS),
        sa.PrimaryKeyConstraint("key", name="pk_lti_kv"),
    )
    op.create_table(
        "lti_links",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("platform_id", sa.Integer(), nullable=False),
        sa.Column("deployment_id", sa.String(255), nullable=False),
        sa.Column("context_id", sa.String(255), nullable=False),
        sa.Column("resource_link_id", sa.String(255), nullable=False),
        sa.Column("course_id", sa.Integer()),
        sa.Column("title", sa.String(255)),
        sa.Column("assignment_id", sa.String(128)),
        sa.Column("policy", sa.String(16), nullable=False),
        sa.Column("max_attempts", sa.Integer()),
        sa.Column("due_at", TS),
        sa.Column("score_maximum", sa.Float(), nullable=False),
        sa.Column("lineitem_url", sa.String(1024)),
        sa.Column("lineitems_url", sa.String(1024)),
        sa.Column("ags_scopes", sa.JSON(), nullable=False),
        sa.Column("nrps_url", sa.String(1024)),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("updated_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_lti_links"),
        sa.ForeignKeyConstraint(["platform_id"], ["lti_platforms.id"], ondelete="CASCADE",
                                name="fk_lti_links_platform_id_lti_platforms"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="SET NULL",
                                name="fk_lti_links_course_id_courses"),
        sa.UniqueConstraint("platform_id", "deployment_id", "resource_link_id",
                            name="uq_lti_links_resource"),
    )
    op.create_table(
        "lti_attempts",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("link_id", sa.Integer(), nullable=False),
        sa.Column("owner_id", sa.Integer(), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("submission", sa.JSON(), nullable=False),
        sa.Column("score", sa.Float(), nullable=False),
        sa.Column("result", sa.JSON(), nullable=False),
        sa.Column("late", sa.Boolean(), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_lti_attempts"),
        sa.ForeignKeyConstraint(["link_id"], ["lti_links.id"], ondelete="CASCADE",
                                name="fk_lti_attempts_link_id_lti_links"),
        sa.ForeignKeyConstraint(["owner_id"], ["owners.id"], ondelete="CASCADE",
                                name="fk_lti_attempts_owner_id_owners"),
    )
    op.create_index("ix_lti_attempts_link_owner", "lti_attempts", ["link_id", "owner_id", "id"])
    op.create_table(
        "lti_score_outbox",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("link_id", sa.Integer(), nullable=False),
        sa.Column("owner_id", sa.Integer(), nullable=False),
        sa.Column("attempt_id", sa.Integer()),
        sa.Column("payload", sa.JSON(), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("tries", sa.Integer(), nullable=False),
        sa.Column("next_try_at", TS, nullable=False),
        sa.Column("last_error", sa.Text()),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("sent_at", TS),
        sa.PrimaryKeyConstraint("id", name="pk_lti_score_outbox"),
        sa.ForeignKeyConstraint(["link_id"], ["lti_links.id"], ondelete="CASCADE",
                                name="fk_lti_score_outbox_link_id_lti_links"),
        sa.ForeignKeyConstraint(["owner_id"], ["owners.id"], ondelete="CASCADE",
                                name="fk_lti_score_outbox_owner_id_owners"),
        sa.ForeignKeyConstraint(["attempt_id"], ["lti_attempts.id"], ondelete="SET NULL",
                                name="fk_lti_score_outbox_attempt_id_lti_attempts"),
    )
    op.create_index("ix_lti_score_outbox_status_next", "lti_score_outbox",
                    ["status", "next_try_at"])


def downgrade() -> None:
    op.drop_index("ix_lti_score_outbox_status_next", table_name="lti_score_outbox")
    op.drop_table("lti_score_outbox")
    op.drop_index("ix_lti_attempts_link_owner", table_name="lti_attempts")
    op.drop_table("lti_attempts")
    op.drop_table("lti_links")
    op.drop_table("lti_kv")
    op.drop_table("lti_used_tokens")
    op.drop_table("lti_login_states")
    op.drop_table("lti_deployments")
    op.drop_table("lti_platforms")
