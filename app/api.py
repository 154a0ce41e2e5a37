"""The REST API (FastAPI): runs queued for the workers, their progress and fronts, one-off
evaluations, presets, health and the web page.

Every error is JSON ``{"error": {"message": ..., "field": ...}}``: 4xx for the client's
mistakes (422 with the field path), 503 with ``Retry-After`` when the run store cannot
serve (read-only, full, missing database), 500 only for a bug (logged, no internals).
Mutating endpoints (``POST``, ``DELETE``) need ``Content-Type: application/json`` on a
POST and no foreign ``Origin`` (cross-site request forgery), and the API token when one
is configured (``Authorization: Bearer <token>``, compared in constant time).  Limits:
see :class:`app.settings.Settings`; a request body is counted as it streams, however it
is framed.  Nothing a user sends becomes a filesystem path or a network address.

The routes live in `app.routes`, one router per resource, with their request and response
models (`app.routes.schemas`, all in the OpenAPI schema at ``/openapi.json``) and their
dependencies (`app.routes.deps`: the run store, the settings, the same-origin check, the
token); this module assembles them behind the `_Gate` middleware and the error handlers.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from model import describe_validation_error

from .routes import ROUTERS
from .routes.deps import SafeJSONRoute, get_settings, get_store, require_token, same_origin_json
from .routes.errors import ApiError, error_responses
from .routes.schemas import EvaluateRequest, RunRequest
from .settings import Settings
from .storage.store import RunStore, StorageUnavailable, open_store

__all__ = ["create_app", "Settings", "ApiError", "SafeJSONRoute", "same_origin_json", "require_token", "get_store",
           "get_settings", "EvaluateRequest", "RunRequest"]

log = logging.getLogger("smg.api")


def _error(status: int, message: str, field: str | None = None, headers=None) -> JSONResponse:
    return JSONResponse({"error": {"message": message, "field": field}}, status_code=status, headers=headers)


class _Gate:
    """Pure ASGI middleware in front of everything: only the configured host names (a DNS
    rebinding page names its own), a body over the limit refused (413) — a declared one before
    it is read, a streamed one as its bytes arrive — and on every response ``nosniff`` and
    ``X-Frame-Options: DENY``; all errors in JSON."""

    def __init__(self, app, settings: Settings):
        self.app, self.settings = app, settings

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        host = headers.get(b"host", b"").decode("latin-1").strip().lower()
        name = host[1:].split("]")[0] if host.startswith("[") else host.rsplit(":", 1)[0] if host.count(":") == 1 \
            else host
        hosts = self.settings.hosts
        if "*" not in hosts and name not in hosts:
            return await _error(400, f"this server does not answer to the host {host[:100]!r}; an operator lists its "
                                     "public names in SMG_ALLOWED_HOSTS", "host")(scope, receive, send)
        length = headers.get(b"content-length")
        if length is not None:
            try:
                size = int(length)
            except ValueError:
                return await _error(400, "content-length: not a number", "content-length")(scope, receive, send)
            if size > self.settings.max_request_bytes:
                return await _error(413, "request body too large")(scope, receive, send)

        received = 0
        limit = self.settings.max_request_bytes

        async def counted():  # however the body is framed (chunked: no Content-Length)
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise ApiError(413, "request body too large")
            return message

        async def secured(message):
            if message["type"] == "http.response.start":
                have = {k.lower() for k, _ in message.get("headers", [])}
                extra = [(k, v) for k, v in ((b"x-content-type-options", b"nosniff"), (b"x-frame-options", b"DENY"))
                         if k not in have]
                message = {**message, "headers": list(message.get("headers", [])) + extra}
            await send(message)

        await self.app(scope, counted, secured)


class _Errors:
    """What `describe_validation_error` reads of a pydantic ValidationError: its errors."""

    def __init__(self, errors: list[dict]):
        self._errors = errors

    def errors(self) -> list[dict]:
        return self._errors


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(StarletteHTTPException)
    async def _http_error(_request, exc: StarletteHTTPException):
        if isinstance(exc, ApiError):
            return _error(exc.status_code, exc.message, exc.field, exc.headers)
        messages = {404: "no such route", 405: "method not allowed on this route",
                    413: "request body too large"}
        message = messages.get(exc.status_code, str(exc.detail))
        return _error(exc.status_code, message, None, getattr(exc, "headers", None))

    @app.exception_handler(RequestValidationError)
    async def _validation(_request, exc: RequestValidationError):
        errs = exc.errors()
        first = errs[0] if errs else {"loc": (), "msg": "invalid request"}
        where = tuple(first.get("loc", ()))
        if where == ("body",) and first.get("type") == "missing":
            return _error(422, "this request needs a JSON body (an object)")
        if len(where) > 1 and where[0] == "body" and "type" in first:
            # a field of a typed body: said as the run spec's own errors are (the CLI's too):
            # "path: message (got value)", without pydantic's "Value error, " or union tags
            line = describe_validation_error(_Errors([{**first, "loc": where[1:]}])).splitlines()[0]
            field = line.split(": ", 1)[0]
            return _error(422, line if len(line) <= 1000 else line[:1000] + "…", field)
        loc = ".".join(str(p) for p in first.get("loc", ()) if p not in ("body", "query", "path"))
        return _error(422, f"{loc + ': ' if loc else ''}{first.get('msg')}", loc or None)

    @app.exception_handler(StorageUnavailable)
    async def _storage(_request, exc: StorageUnavailable):
        log.warning("%s", exc)
        return _error(503, str(exc), None, {"Retry-After": "5"})

    @app.exception_handler(RecursionError)
    async def _too_deep(_request, _exc):
        return _error(422, "the request is nested too deeply")

    @app.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception):
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return _error(500, "internal error (logged on the server)")


def create_app(settings: Settings | None = None, store: RunStore | None = None) -> FastAPI:
    """The application; the store opens `settings.db_url` (default SQLite file)."""
    settings = settings or Settings.from_env()
    store = store or open_store(settings.db_url)
    app = FastAPI(
        title="smg-design", version="0.1.0",
        docs_url="/docs" if settings.docs else None, redoc_url="/redoc" if settings.docs else None,
        description="Structural design optimisation of the McGill SMG: queue NSGA-II runs, watch them, "
                    "download Pareto fronts, evaluate single designs. Every error is "
                    "`{\"error\": {\"message\", \"field\"}}`.",
        responses=error_responses(400, 500),
    )
    app.router.route_class = SafeJSONRoute
    app.state.store = store
    app.state.settings = settings
    app.state.streams = 0
    app.add_middleware(_Gate, settings=settings)  # the body limit counts streamed bytes too
    _install_error_handlers(app)
    for router in ROUTERS:
        app.include_router(router)
    from .routes.inspect import router as inspect_router  # the design studio's endpoints

    app.include_router(inspect_router)

    from .web import router as web_router

    app.include_router(web_router)
    return app
