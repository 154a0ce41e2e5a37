"""What every router shares: the route class that reads JSON bodies safely, and the
dependencies for the run store, the settings, the same-origin check and the API token.

* `SafeJSONRoute`: a typed JSON body is parsed by `app.request_json.parse_json` (no NaN or
  Infinity, at most 64 levels deep, no NUL character, no integer past Python's digit limit),
  never by `json.loads` alone.  A body that cannot be parsed is refused with 422 by the
  route's last dependency, so that the security checks (403, 415, 401) answer first, as
  they do for any other request, before the body is looked at.
* `same_origin_json` and `require_token` guard every mutating endpoint (`MUTATING`).
* `StoreDep` and `SettingsDep`: the application's run store and settings (`app.state`).
"""

from __future__ import annotations

import hmac
from collections.abc import Sequence
from typing import Annotated, Any
from urllib.parse import urlsplit

from fastapi import Depends, Request
from fastapi.routing import APIRoute

from ..request_json import JSONBodyError, parse_json
from ..settings import Settings
from ..storage.store import RunStore
from .errors import ApiError

__all__ = ["SafeJSONRoute", "get_store", "get_settings", "StoreDep", "SettingsDep", "same_origin_json",
           "require_token", "MUTATING", "refuse_unparsable_body"]


class _SafeJSONRequest(Request):
    """A request whose JSON body is parsed by `parse_json` (no NaN, bounded depth).

    A body that cannot be parsed reads as None the first time (FastAPI reading it for a typed
    body parameter; `refuse_unparsable_body` then answers 422 after the security
    dependencies), and raises that 422 (`ApiError`) at every later call."""

    _json_error: ApiError | None = None

    async def json(self) -> Any:
        if self._json_error is not None:
            raise self._json_error
        if not hasattr(self, "_json"):
            try:
                self._json = parse_json(await self.body())
            except JSONBodyError as e:
                self._json_error = ApiError(422, str(e), e.field)
                return None
        return self._json


async def refuse_unparsable_body(request: Request) -> None:
    """422 for a body `parse_json` refused (the last dependency of every `SafeJSONRoute`)."""
    error = getattr(request, "_json_error", None)
    if error is not None:
        raise error


class SafeJSONRoute(APIRoute):
    """Routes whose typed JSON bodies are read through `_SafeJSONRequest`."""

    def __init__(self, path: str, endpoint, *, dependencies: Sequence[Any] | None = None, **kwargs):
        dependencies = list(dependencies or [])
        if not any(getattr(d, "dependency", None) is refuse_unparsable_body for d in dependencies):
            dependencies.append(Depends(refuse_unparsable_body))
        super().__init__(path, endpoint, dependencies=dependencies, **kwargs)

    def get_route_handler(self):
        handler = super().get_route_handler()

        async def safe_handler(request: Request):
            return await handler(_SafeJSONRequest(request.scope, request.receive))

        return safe_handler


async def get_store(request: Request) -> RunStore:
    """The application's run store."""
    return request.app.state.store


async def get_settings(request: Request) -> Settings:
    """The application's settings (the operator's configuration)."""
    return request.app.state.settings


StoreDep = Annotated[RunStore, Depends(get_store)]
SettingsDep = Annotated[Settings, Depends(get_settings)]


def require_token(request: Request, settings: SettingsDep) -> None:
    """When a token is configured, mutating endpoints need it (401 otherwise)."""
    token = settings.token
    if not token:
        return
    auth = request.headers.get("authorization", "")
    scheme, _, given = auth.partition(" ")
    if not (scheme.lower() == "bearer" and hmac.compare_digest(given.strip().encode(), token.encode())):
        raise ApiError(401, "a valid API token is required (Authorization: Bearer <token>)", "authorization",
                       {"WWW-Authenticate": "Bearer"})


def same_origin_json(request: Request, settings: SettingsDep) -> None:
    """Refuse what a foreign web page can make a browser send: a POST that is not
    `application/json` (forms and `text/plain` need no CORS preflight), or any mutating
    request whose `Origin` (or, without one, `Referer`, or `Sec-Fetch-Site`) is not this
    server's own origin (scheme, host and port) or one listed in SMG_ALLOWED_ORIGINS."""
    own = f"{request.url.scheme}://{request.headers.get('host', '')}".lower()
    allowed = settings.origins | {own}
    origin = request.headers.get("origin")
    referer = request.headers.get("referer")
    if origin is None and referer:
        parts = urlsplit(referer)
        origin = f"{parts.scheme}://{parts.netloc}"
    if origin is not None and origin.rstrip("/").lower() not in allowed:
        raise ApiError(403, f"cross-origin request refused (from {origin[:100]}); the page must be served "
                            "by this server, or its origin listed in SMG_ALLOWED_ORIGINS", "origin")
    if request.headers.get("sec-fetch-site") == "cross-site":
        raise ApiError(403, "cross-site request refused", "origin")
    if request.method == "POST":
        media = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if media != "application/json":
            raise ApiError(415, "send the body as JSON with Content-Type: application/json", "content-type")


#: the dependencies of every mutating endpoint, in this order: forgery first, then the token
MUTATING = [Depends(same_origin_json), Depends(require_token)]
