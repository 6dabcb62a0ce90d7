"""OIDC login initiation, launch, platform-storage confirmation and the tool's JWKS."""

from __future__ import annotations

from typing import Annotated
from urllib.parse import urlparse

from fastapi import APIRouter, Depends, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, RedirectResponse, Response

from app.lti.adapter import LtiRequest, set_partitioned_cookie
from app.lti.identity import open_session
from app.lti.launch import (
    LaunchRefused,
    ShipLabMessageLaunch,
    confirm_storage_binding,
    login,
    new_window_url,
    restore_launch,
    validate_launch,
)
from app.lti.render import inline_script_hashes, page_csp, refused, render
from app.lti.runtime import LtiRuntime, get_runtime
from app.lti.session import TOKEN_COOKIE, LaunchSession, add_token
from app.lti.sessions_store import launch_sessions

router = APIRouter(tags=["lti"])
Runtime = Annotated[LtiRuntime, Depends(get_runtime)]


def _framed(request: Request) -> bool:
    return request.headers.get("sec-fetch-dest") in ("iframe", "frame")


def _origin(url: str) -> str:
    parsed = urlparse(url)
    return f"{parsed.scheme}://{parsed.netloc}"


@router.api_route("/lti/login", methods=["GET", "POST"], include_in_schema=False)
async def lti_login(request: Request, rt: Runtime) -> Response:
    base_url = rt.base_url(request)
    req = await LtiRequest.from_request(request, secure=base_url.startswith("https://"))
    try:
        result = await run_in_threadpool(login, rt, req, base_url, framed=_framed(request))
    except LaunchRefused as exc:
        return refused(exc.message, exc.status)
    if result.check_cookies_html is not None:
        page = Response(result.check_cookies_html, media_type="text/html")
        page.headers["Content-Security-Policy"] = page_csp(
            request, script_hashes=inline_script_hashes(result.check_cookies_html))
        page.headers["Cache-Control"] = "no-store"
        return result.cookies.apply(page)
    if result.storage_target and result.binding:
        page = render("login_storage.html", title="Connecting", auth_url=result.auth_url,
                      state=result.state, binding=result.binding,
                      storage_target=result.storage_target,
                      platform_origin=_origin(result.auth_url),
                      new_window_url=new_window_url(base_url, dict(req.params)))
        return result.cookies.apply(page)
    # LMSs keep their session cookie SameSite=Lax: a GET redirect reaches their auth endpoint.
    return result.cookies.apply(RedirectResponse(result.auth_url, status_code=302))


def _finish(rt: LtiRuntime, launch: ShipLabMessageLaunch, base_url: str) -> str:
    """Open the session of a validated launch; returns where to send the browser (303)."""
    claims = dict(launch.get_launch_data())
    with rt.factory() as db:
        session, link = open_session(db, launch.platform.id, claims, launch.get_launch_id())
        has_assignment = bool(link and link.assignment_id)
    token = launch_sessions(rt).issue(session, subject=str(claims["sub"]))
    path = landing_path(session, launch.is_deep_link_launch(), has_assignment)
    return add_token(base_url + path, token)


def landing_path(session: LaunchSession, deep_link: bool, has_assignment: bool) -> str:
    """Deep Linking -> the picker; instructors and mentors -> the course dashboard; learners ->
    their assignment, or the lab itself for a plain link."""
    if deep_link:
        return "/lti/deep-link"
    if session.is_instructor or session.is_mentor:
        return "/lti/dashboard"
    if has_assignment:
        return "/lti/assignment"
    return "/"


def _redirect_with_session(location: str) -> Response:
    response = RedirectResponse(location, status_code=303)
    token = location.rsplit("lt=", 1)[-1]
    set_partitioned_cookie(response, TOKEN_COOKIE, token, None)
    return response


@router.post("/lti/launch", include_in_schema=False)
async def lti_launch(request: Request, rt: Runtime) -> Response:
    base_url = rt.base_url(request)
    req = await LtiRequest.from_request(request, secure=base_url.startswith("https://"))
    if not req.get_param("id_token"):
        return refused("launch without id_token", 400)

    def work() -> tuple[str, ShipLabMessageLaunch]:
        launch = validate_launch(rt, req, base_url)
        if launch.needs_storage_binding:
            return "", launch
        return _finish(rt, launch, base_url), launch

    try:
        location, launch = await run_in_threadpool(work)
    except LaunchRefused as exc:
        return refused(exc.message, exc.status, exc.new_window_url)
    if not location:
        row = launch.state_row
        platform_origin = _origin(launch.platform.auth_login_url)
        return render("launch_storage.html", title="Checking launch", state=row.state,
                      storage_target=row.storage_target, platform_origin=platform_origin,
                      new_window_url=new_window_url(base_url, row.login_params))
    return _redirect_with_session(location)


@router.post("/lti/launch/confirm", include_in_schema=False)
async def lti_launch_confirm(request: Request, rt: Runtime) -> Response:
    base_url = rt.base_url(request)
    form = await request.form()
    state, binding = str(form.get("state") or ""), str(form.get("binding") or "")
    if not state or not binding:
        return refused("state mismatch: the course page did not return this launch's state", 400)

    def work() -> str:
        launch_id = confirm_storage_binding(rt, state, binding)
        launch = restore_launch(rt, launch_id, base_url)
        return _finish(rt, launch, base_url)

    try:
        location = await run_in_threadpool(work)
    except LaunchRefused as exc:
        return refused(exc.message, exc.status)
    return _redirect_with_session(location)


@router.get("/.well-known/jwks.json", include_in_schema=False)
async def jwks(rt: Runtime) -> JSONResponse:
    response = JSONResponse(rt.keys.ring().jwks())
    response.headers["Cache-Control"] = "public, max-age=300"
    return response
