"""LTI Dynamic Registration 1.0 (Moodle >= 3.10, Sakai): the LMS opens
``/lti/register?openid_configuration=…&registration_token=…``; the tool reads the platform's
OpenID configuration, posts its client registration, stores the platform and deployment it gets
back, and tells the LMS window to close (``org.imsglobal.lti.close``).

Policy: in prod the OpenID configuration URL must start with one of
``SHIPLAB_LTI_REGISTRATION_ALLOWED_PREFIXES`` (otherwise anybody could register a "platform");
dev accepts any http(s) URL.
"""

from __future__ import annotations

import functools
from typing import Any
from urllib.parse import urlparse

import httpx
from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from app.deps import DbSession
from app.lti.platforms import PlatformError, add_platform
from app.lti.render import render
from app.lti.runtime import LtiRuntime, get_runtime

router = APIRouter(tags=["lti"])
TOOL_CONF = "https://purl.imsglobal.org/spec/lti-tool-configuration"
PLATFORM_CONF = "https://purl.imsglobal.org/spec/lti-platform-configuration"
WANTED_SCOPES = (
    "https://purl.imsglobal.org/spec/lti-ags/scope/lineitem",
    "https://purl.imsglobal.org/spec/lti-ags/scope/lineitem.readonly",
    "https://purl.imsglobal.org/spec/lti-ags/scope/result.readonly",
    "https://purl.imsglobal.org/spec/lti-ags/scope/score",
    "https://purl.imsglobal.org/spec/lti-nrps/scope/contextmembership.readonly",
)


class RegistrationFailed(Exception):
    pass


def client_registration(base_url: str, rt: LtiRuntime, platform_conf: dict[str, Any]
                        ) -> dict[str, Any]:
    """The tool's OpenID client registration with the LTI tool configuration (DR §3.3)."""
    supported = set(platform_conf.get("scopes_supported") or WANTED_SCOPES)
    scopes = [s for s in WANTED_SCOPES if s in supported]
    launch = f"{base_url}/lti/launch"
    return {
        "application_type": "web",
        "response_types": ["id_token"],
        "grant_types": ["implicit", "client_credentials"],
        "initiate_login_uri": f"{base_url}/lti/login",
        "redirect_uris": [launch],
        "client_name": rt.lti.tool_name,
        "jwks_uri": f"{base_url}/.well-known/jwks.json",
        "token_endpoint_auth_method": "private_key_jwt",
        "scope": " ".join(scopes),
        TOOL_CONF: {
            "domain": urlparse(base_url).netloc,
            "description": rt.lti.tool_description,
            "target_link_uri": launch,
            "custom_parameters": {"due_at": "$ResourceLink.submission.endDateTime"},
            "claims": ["iss", "sub", "name", "given_name", "family_name", "email"],
            "messages": [
                {"type": "LtiDeepLinkingRequest", "target_link_uri": launch,
                 "label": f"Add a {rt.lti.tool_name} assignment",
                 "supported_types": ["ltiResourceLink"]},
                {"type": "LtiResourceLinkRequest", "target_link_uri": launch,
                 "label": rt.lti.tool_name},
            ],
        },
    }


def _check_config_url(url: str, rt: LtiRuntime) -> None:
    parsed = urlparse(url)
    if parsed.scheme not in ("http", "https") or not parsed.netloc:
        raise RegistrationFailed("openid_configuration must be an absolute http(s) URL")
    prefixes = rt.lti.registration_allowed_prefixes
    if rt.settings.env == "prod":
        if parsed.scheme != "https":
            raise RegistrationFailed("openid_configuration must use https")
        if not prefixes:
            raise RegistrationFailed(
                "Dynamic Registration is disabled: set SHIPLAB_LTI_REGISTRATION_ALLOWED_PREFIXES "
                "to the LMS URL(s) allowed to register (or use shiplab platforms add)")
    if prefixes and not any(url.startswith(p) for p in prefixes):
        raise RegistrationFailed("this LMS is not in SHIPLAB_LTI_REGISTRATION_ALLOWED_PREFIXES")


async def register(rt: LtiRuntime, base_url: str, config_url: str,
                   registration_token: str | None) -> tuple[dict[str, Any], dict[str, Any]]:
    _check_config_url(config_url, rt)
    async with httpx.AsyncClient(timeout=rt.lti.http_timeout_s) as client:
        try:
            conf_response = await client.get(config_url, headers={"Accept": "application/json"})
            conf_response.raise_for_status()
            conf = conf_response.json()
        except (httpx.HTTPError, ValueError) as exc:
            raise RegistrationFailed(f"could not read the platform configuration: {exc}") from exc
        issuer = conf.get("issuer")
        if not isinstance(issuer, str) or not config_url.startswith(issuer):
            raise RegistrationFailed("the configuration's issuer is not a prefix of its URL")
        for name in ("authorization_endpoint", "token_endpoint", "jwks_uri",
                     "registration_endpoint"):
            if not isinstance(conf.get(name), str):
                raise RegistrationFailed(f"the platform configuration lacks {name}")
        body = client_registration(base_url, rt, conf)
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        if registration_token:
            headers["Authorization"] = f"Bearer {registration_token}"
        try:
            answer = await client.post(conf["registration_endpoint"], json=body, headers=headers)
        except httpx.HTTPError as exc:
            raise RegistrationFailed(f"the registration request failed: {exc}") from exc
        if answer.status_code not in (200, 201):
            raise RegistrationFailed(
                f"the platform refused the registration ({answer.status_code}): "
                f"{answer.text[:300]}")
        try:
            result = answer.json()
        except ValueError as exc:
            raise RegistrationFailed("the platform's registration answer is not JSON") from exc
    if not result.get("client_id"):
        raise RegistrationFailed("the platform's answer has no client_id")
    return conf, result


@router.get("/lti/register", include_in_schema=False)
async def dynamic_registration(request: Request, db: DbSession,
                               openid_configuration: str = "",
                               registration_token: str | None = None) -> Response:
    rt = get_runtime(request)
    base_url = rt.base_url(request)
    if not openid_configuration:
        return render("registered.html", 400, title="Dynamic Registration", ok=False,
                      message="Open this URL from your LMS's tool registration page "
                              "(it adds ?openid_configuration=…).")
    try:
        conf, result = await register(rt, base_url, openid_configuration, registration_token)
        tool_conf = result.get(TOOL_CONF) or {}
        deployment = tool_conf.get("deployment_id")
        product = (conf.get(PLATFORM_CONF) or {}).get("product_family_code")
        info = await run_in_threadpool(functools.partial(
            add_platform, db, issuer=conf["issuer"], client_id=str(result["client_id"]),
            deployment_ids=[str(deployment)] if deployment else [],
            auth_login_url=conf["authorization_endpoint"],
            auth_token_url=conf["token_endpoint"],
            key_set_url=conf["jwks_uri"], name=product,
            auth_audience=conf.get("authorization_server")))
    except (RegistrationFailed, PlatformError) as exc:
        return render("registered.html", 400, title="Dynamic Registration", ok=False,
                      message=str(exc))
    return render("registered.html", title="Dynamic Registration", ok=True, platform=info,
                  message=f"{rt.lti.tool_name} is registered with {info.issuer} "
                          f"(client id {info.client_id}).")
