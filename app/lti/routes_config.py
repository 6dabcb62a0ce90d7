"""Tool configuration page: every value an LMS administrator pastes, plus the registered
platforms (without secrets)."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, Response

from app.deps import DbSession
from app.lti.keys import public_pem
from app.lti.platforms import list_platforms
from app.lti.render import render
from app.lti.runtime import get_runtime

router = APIRouter(tags=["lti"])


def tool_values(base_url: str, tool_name: str) -> list[tuple[str, str, str]]:
    """(label, value, where it goes) for the admin's registration form."""
    return [
        ("Tool name", tool_name, "Moodle: Tool name · Sakai: Title"),
        ("Tool URL / Launch URL (target_link_uri)", f"{base_url}/lti/launch",
         "Moodle: Tool URL · Sakai: Launch URL"),
        ("Redirection URI(s)", f"{base_url}/lti/launch", "Moodle: Redirection URI(s) · "
         "Sakai: Tool Redirect Endpoint(s)"),
        ("Initiate login URL (OIDC)", f"{base_url}/lti/login",
         "Moodle: Initiate login URL · Sakai: OpenID Connect Login Initiation URL"),
        ("Public keyset URL (JWKS)", f"{base_url}/.well-known/jwks.json",
         "Moodle: Public keyset · Sakai: Tool Keyset URL"),
        ("Deep Linking (content selection) URL", f"{base_url}/lti/launch",
         "Moodle: Content Selection URL (tick 'Supports Deep Linking')"),
        ("Dynamic Registration URL", f"{base_url}/lti/register",
         "Moodle: Tool URL in 'Manage tools' · Sakai: LTI Advantage Auto Registration"),
        ("Custom parameters (optional)", "due_at=$ResourceLink.submission.endDateTime",
         "Lets the LMS send the activity's due date"),
    ]


@router.get("/lti/config", include_in_schema=False)
def tool_config_page(request: Request, db: DbSession) -> Response:
    # sync: FastAPI runs it in a worker thread (the platform listing is a query)
    rt = get_runtime(request)
    base_url = rt.base_url(request)
    return render("config.html", title="LTI 1.3 tool configuration",
                  values=tool_values(base_url, rt.lti.tool_name),
                  # which LMSs are registered is not public in prod (use shiplab platforms list)
                  platforms=list_platforms(db) if rt.settings.env != "prod" else None,
                  jwks=rt.keys.ring().jwks(), base_url=base_url,
                  public_key=public_pem(rt.keys.ring().current.private_pem or ""))


@router.get("/lti/config.json", include_in_schema=False)
async def tool_config_json(request: Request) -> JSONResponse:
    rt = get_runtime(request)
    base_url = rt.base_url(request)
    return JSONResponse({label: value for label, value, _ in tool_values(base_url,
                                                                          rt.lti.tool_name)})
