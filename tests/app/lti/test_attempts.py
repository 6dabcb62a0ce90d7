"""The score and comment an attempt sends to the gradebook (over real HTTP, test platform)."""

from __future__ import annotations

import simcore
from app.grading import get_assignment
from tests.app.lti.flow import Browser, Pair, launch, token_of, wait_for
from tests.support.lti_platform import LEARNER, LaunchSpec


def reference_answers() -> dict[str, str]:
    assignment = get_assignment("paper-turning-circle")
    assert assignment is not None
    metrics = simcore.simulate(assignment.request.to_simcore())["metrics"]
    return {f"answer.{m}": str(metrics[m])
            for m in ("advance_m", "transfer_m", "tactical_diameter_m")}


def test_comment_describes_the_attempt_the_best_policy_kept(pair: Pair) -> None:
    """A perfect attempt, then a worse one: the score stays the best one's, and so must the
    comment (Moodle showed 100 next to "2 of 3 tests passed" of the later attempt)."""
    tool, platform = pair.tool, pair.platform
    platform.add_lineitem("course-1", {"label": "Best", "scoreMaximum": 10,
                                       "resourceLinkId": "best-link"})
    spec = LaunchSpec(user_id="best-student", roles=[LEARNER], resource_link_id="best-link",
                      custom={"shiplab_assignment": "paper-turning-circle",
                              "shiplab_policy": "best", "shiplab_score_maximum": "10"})
    student = Browser()
    answer = launch(student, platform, spec)
    assert answer.status_code == 303
    url = f"{tool.url}/lti/assignment?lt={token_of(answer.headers['location'])}"
    right = reference_answers()
    worse = {**right, "answer.advance_m": "1.0"}  # 2 of 3 right
    for n, form in enumerate((right, worse), start=1):
        assert student.post(url, data=form).status_code == 303
        wait_for(lambda n=n: len([s for s in platform.scores
                                  if s["userId"] == "best-student"]) == n)
    first, second = [s for s in platform.scores if s["userId"] == "best-student"]
    assert first["scoreGiven"] == 10 and first["comment"] == (
        "Attempt 1 (best attempt counts): 3 of 3 tests passed.")
    assert second["scoreGiven"] == 10
    assert second["comment"] == ("Attempt 1 (best attempt counts): 3 of 3 tests passed. "
                                 "Latest attempt: 2."), second["comment"]


def test_comment_under_the_last_policy_is_the_latest_attempt(pair: Pair) -> None:
    tool, platform = pair.tool, pair.platform
    platform.add_lineitem("course-1", {"label": "Last", "scoreMaximum": 3,
                                       "resourceLinkId": "last-link"})
    spec = LaunchSpec(user_id="last-student", roles=[LEARNER], resource_link_id="last-link",
                      custom={"shiplab_assignment": "paper-turning-circle",
                              "shiplab_policy": "last", "shiplab_score_maximum": "3"})
    student = Browser()
    answer = launch(student, platform, spec)
    url = f"{tool.url}/lti/assignment?lt={token_of(answer.headers['location'])}"
    right = reference_answers()
    for n, form in enumerate((right, {**right, "answer.advance_m": "1.0"}), start=1):
        assert student.post(url, data=form).status_code == 303
        wait_for(lambda n=n: len([s for s in platform.scores
                                  if s["userId"] == "last-student"]) == n)
    last = [s for s in platform.scores if s["userId"] == "last-student"][-1]
    assert last["scoreGiven"] == 2
    assert last["comment"] == "Attempt 2 (last attempt counts): 2 of 3 tests passed."
