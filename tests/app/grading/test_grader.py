"""The grader against reference values computed here with simcore directly (not the grader)."""

from __future__ import annotations

import math

import pytest

import simcore
from app.grading import Assignment, Submission, get_assignment, grade, list_assignments

REQUIRED = {"paper-turning-circle", "zigzag-10-10-imo", "rudder-area-design-td4l"}


def reference(request: dict) -> dict:
    return simcore.simulate(request)["metrics"]


def test_catalogue_has_the_required_assignments() -> None:
    assert {a.id for a in list_assignments()} >= REQUIRED


def test_turning_circle_score_and_tests() -> None:
    assignment = get_assignment("paper-turning-circle")
    metrics = reference(assignment.request.to_simcore())
    answers = {
        "advance_m": metrics["advance_m"] * 1.01,           # inside 2 %
        "transfer_m": metrics["transfer_m"] * 1.05,          # outside 2 %: too high
        "tactical_diameter_m": metrics["tactical_diameter_m"] * 0.99,
    }
    result = grade(assignment, Submission(answers=answers))
    assert [(t.points, t.max_points) for t in result.tests] == [(1, 1), (0, 1), (1, 1)]
    assert result.score == pytest.approx(2 / 3, abs=1e-6)
    assert "too high" in result.tests[1].message
    assert str(round(metrics["transfer_m"], 1)) not in result.tests[1].message  # not revealed
    assert result.metrics == {} and result.criteria == []  # the reference is the answer key


def test_missing_and_wrongly_typed_answers_score_zero() -> None:
    assignment = get_assignment("paper-turning-circle")
    result = grade(assignment, Submission(answers={"advance_m": True}))
    assert result.score == 0 and len(result.tests) == 3
    assert "No answer" in result.tests[1].message


@pytest.mark.parametrize("area_m2", [4.0, 5.83, 12.0])
def test_rudder_design_is_scored_on_the_resimulated_design(area_m2: float) -> None:
    assignment = get_assignment("rudder-area-design-td4l")
    request = assignment.request.to_simcore()
    request["ship"]["rudder_area_m2"] = area_m2
    td_over_l = reference(request)["tactical_diameter_over_length"]
    expected = 1 if td_over_l <= 4 else 0
    result = grade(assignment, Submission(design={"ship.rudder_area_m2": area_m2}))
    assert result.points == expected and result.max_points == 1
    assert result.score == expected
    assert result.metrics["tactical_diameter_over_length"] == pytest.approx(td_over_l)


def test_design_outside_bounds_is_not_simulated() -> None:
    assignment = get_assignment("rudder-area-design-td4l")
    result = grade(assignment, Submission(design={"ship.rudder_area_m2": 50.0}))
    assert result.score == 0
    assert any("outside the allowed" in t.message for t in result.tests)
    assert all(t.points == 0 for t in result.tests)


def test_inline_assignment_with_criterion_question() -> None:
    spec = Assignment.model_validate({
        "title": "inline", "request": {
            "ship": {"preset": "paper-table1"},
            "manoeuvre": {"kind": "turning_circle", "speed_kn": 15, "rudder_deg": -20}},
        "questions": [{"criterion": "advance", "points": 2},
                      {"metric": "time_to_90_deg_s", "abs_tol": 0.5, "points": 1}],
        "reveal_reference": True,
    })
    response = simcore.simulate(spec.request.to_simcore())
    passed = next(c["passed"] for c in response["criteria"] if c["name"] == "advance")
    t90 = response["metrics"]["time_to_90_deg_s"]
    result = grade(spec, Submission(answers={"advance": passed, "time_to_90_deg_s": t90 + 2}))
    assert [t.points for t in result.tests] == [2, 0]
    assert result.score == pytest.approx(2 / 3)
    assert "reference" in result.tests[1].message  # revealed when the assignment says so
    wrong = grade(spec, Submission(answers={"advance": not passed, "time_to_90_deg_s": t90}))
    assert [t.points for t in wrong.tests] == [0, 1]


def test_assignment_must_ask_something() -> None:
    with pytest.raises(ValueError):
        Assignment.model_validate({"request": {"ship": {"preset": "paper-table1"},
                                               "manoeuvre": {"kind": "turning_circle"}}})


def test_zigzag_overshoots_and_imo_criterion() -> None:
    assignment = get_assignment("zigzag-10-10-imo")
    response = simcore.simulate(assignment.request.to_simcore())
    metrics = response["metrics"]
    meets = next(c["passed"] for c in response["criteria"] if c["name"] == "first_overshoot")
    answers = {"first_overshoot_deg": metrics["first_overshoot_deg"] + 0.4,  # inside ±0.5°
               "second_overshoot_deg": metrics["second_overshoot_deg"] - 0.6,  # outside
               "first_overshoot": meets}
    result = grade(assignment, Submission(answers=answers))
    assert [t.points for t in result.tests] == [1, 0, 1]
    assert result.score == pytest.approx(2 / 3)
    assert "too low" in result.tests[1].message


def test_pullout_stability_assignment_is_inside_the_linear_range_and_graded() -> None:
    assignment = get_assignment("pullout-stability")
    response = simcore.simulate(assignment.request.to_simcore())
    assert response["warnings"] == []  # the question is asked where the model holds
    metrics = response["metrics"]
    # Marginally stable ship: after the pull-out the yaw rate decays with the slow pole T1 of
    # the model (the fast pole T2 ~ 2 s is long gone after ~500 s).
    t1_s = response["model"]["nomoto"]["T1_s"]
    assert 0 < metrics["yaw_rate_ratio"] < 0.05
    assert metrics["yaw_rate_ratio"] == pytest.approx(
        math.exp(-metrics["duration_s"] / t1_s), rel=0.05)
    right = {"initial_yaw_rate_deg_s": metrics["initial_yaw_rate_deg_s"] * 1.02,
             "final_yaw_rate_deg_s": metrics["final_yaw_rate_deg_s"] * 0.97,
             "yaw_rate_ratio": metrics["yaw_rate_ratio"] + 0.001}
    assert grade(assignment, Submission(answers=right)).score == pytest.approx(1.0)
    wrong = {**right, "final_yaw_rate_deg_s": 0.0}  # "it stops turning at once": not so
    result = grade(assignment, Submission(answers=wrong))
    assert [t.points for t in result.tests] == [1, 0, 1]
