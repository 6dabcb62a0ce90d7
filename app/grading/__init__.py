"""Assignments, their catalogue and the grader (used by ``/api/v1/grade`` and by LTI)."""

from app.grading.catalogue import assignment_ids, get_assignment, list_assignments
from app.grading.grader import GradeResult, TestResult, grade
from app.grading.spec import Assignment, Submission

__all__ = ["Assignment", "GradeResult", "Submission", "TestResult", "assignment_ids",
           "get_assignment", "grade", "list_assignments"]
