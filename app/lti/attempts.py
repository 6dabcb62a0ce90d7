"""Assignment attempts: policy (best or last), attempt limit, due date, and the score to post."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.lti.models import LtiAttempt, LtiLink, LtiScoreOutbox
from app.lti.outbox import enqueue
from app.store.base import utcnow
from app.store.models import Owner


class AttemptRefused(Exception):
    def __init__(self, message: str, status: int = 409) -> None:
        super().__init__(message)
        self.message = message
        self.status = status


@dataclass(frozen=True)
class AttemptStatus:
    used: int
    limit: int | None
    due_at: datetime | None
    closed_reason: str | None


def _aware(value: datetime | None) -> datetime | None:
    if value is None:
        return None
    return value if value.tzinfo else value.replace(tzinfo=UTC)


def list_attempts(db: Session, link_id: int, owner_id: int) -> list[LtiAttempt]:
    return list(db.scalars(select(LtiAttempt).where(
        LtiAttempt.link_id == link_id, LtiAttempt.owner_id == owner_id)
        .order_by(LtiAttempt.id)))


def status(db: Session, link: LtiLink, owner_id: int, now: datetime | None = None
           ) -> AttemptStatus:
    now = now or utcnow()
    used = int(db.scalar(select(func.count()).select_from(LtiAttempt).where(
        LtiAttempt.link_id == link.id, LtiAttempt.owner_id == owner_id)) or 0)
    due = _aware(link.due_at)
    reason = None
    if due is not None and now > due:
        reason = f"The due date ({due:%Y-%m-%d %H:%M} UTC) has passed."
    elif link.max_attempts is not None and used >= link.max_attempts:
        reason = f"All {link.max_attempts} attempts are used."
    return AttemptStatus(used, link.max_attempts, due, reason)


def policy_score(link: LtiLink, attempts: list[LtiAttempt]) -> float:
    if not attempts:
        return 0.0
    if link.policy == "last":
        return attempts[-1].score
    return max(a.score for a in attempts)


def record_attempt(db: Session, *, link: LtiLink, owner: Owner, submission: dict[str, Any],
                   result: dict[str, Any], score: float, learner: bool) -> LtiAttempt:
    """Store the attempt and (for learners) enqueue the policy score, in one transaction."""
    state = status(db, link, owner.id)
    if state.closed_reason:
        raise AttemptRefused(state.closed_reason)
    attempt = LtiAttempt(link_id=link.id, owner_id=owner.id, number=state.used + 1,
                         submission=submission, score=score, result=result, late=False,
                         created_at=utcnow())
    db.add(attempt)
    db.flush()
    if learner and owner.user_id:
        attempts = list_attempts(db, link.id, owner.id)
        given = round(policy_score(link, attempts) * link.score_maximum, 4)
        exhausted = link.max_attempts is not None and len(attempts) >= link.max_attempts
        passed = sum(1 for t in result.get("tests", []) if t["points"] >= t["max_points"])
        enqueue(db, link=link, owner_id=owner.id, attempt_id=attempt.id, payload={
            "userId": owner.user_id,
            "scoreGiven": given,
            "scoreMaximum": link.score_maximum,
            "activityProgress": "Completed" if exhausted else "Submitted",
            "gradingProgress": "FullyGraded",
            "timestamp": utcnow().isoformat(timespec="milliseconds").replace("+00:00", "Z"),
            "comment": (f"Attempt {attempt.number} ({link.policy} attempt counts): "
                        f"{passed} of {len(result.get('tests', []))} tests passed."),
        })
    db.commit()
    return attempt


def outbox_for_link(db: Session, link_id: int) -> dict[int, LtiScoreOutbox]:
    """The latest outbox row per owner of a link."""
    rows = db.scalars(select(LtiScoreOutbox).where(LtiScoreOutbox.link_id == link_id)
                      .order_by(LtiScoreOutbox.id))
    return {row.owner_id: row for row in rows}
