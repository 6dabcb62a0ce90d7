"""Dependencies of the LTI pages: the launch session (from the launch token) and its link."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException, Request

from app.lti.session import LaunchSession


def get_launch_session(request: Request) -> LaunchSession:
    session = getattr(request.state, "lti", None)
    if not isinstance(session, LaunchSession):
        raise HTTPException(401, "This page needs a launch from your course (LTI). Open the "
                                 "activity again from the LMS.")
    return session


def get_instructor_session(request: Request) -> LaunchSession:
    session = get_launch_session(request)
    if not session.is_instructor:
        raise HTTPException(403, "Only instructors of this course can open this page.")
    return session


Launch = Annotated[LaunchSession, Depends(get_launch_session)]
InstructorLaunch = Annotated[LaunchSession, Depends(get_instructor_session)]
