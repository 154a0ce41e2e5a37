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
"""

from __future__ import annotations

import asyncio
import csv
import functools
import hmac
import io
import json
import logging
from typing import Annotated, Any, Literal
from urllib.parse import urlsplit

import anyio
from fastapi import APIRouter, Body, Depends, FastAPI, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response, StreamingResponse
from fastapi.routing import APIRoute
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

from model import SMGDesign, describe_validation_error, evaluate_stiffness, preset
from model.robots import ROBOT_PRESETS, any_preset, design_from_data
from model.smg.constructions import construction_presets
from optimizer import PRESETS as RUN_PRESETS
from optimizer import resolve_spec
from optimizer.evaluation import front_columns
from optimizer.resources import estimate_resources

from .files import json_safe
from .request_json import JSONBodyError, parse_json
from .settings import Settings
from .storage.store import TERMINAL, QueueFull, RunStore, StorageUnavailable, open_store

__all__ = ["create_app", "Settings"]

log = logging.getLogger("smg.api")


class ApiError(StarletteHTTPException):
    """A client-facing error: status, one-line message, the field it concerns."""

    def __init__(self, status: int, message: str, field: str | None = None, headers: dict | None = None):
        super().__init__(status, message, headers)
        self.message, self.field = message, field


def _error(status: int, message: str, field: str | None = None, headers=None) -> JSONResponse:
    return JSONResponse({"error": {"message": message, "field": field}}, status_code=status, headers=headers)


class _SafeJSONRequest(Request):
    """A request whose JSON body is parsed by `parse_json` (no NaN, bounded depth)."""

    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            try:
                self._json = parse_json(await self.body())
            except JSONBodyError as e:
                raise ApiError(422, str(e), e.field) from None
        return self._json


class SafeJSONRoute(APIRoute):
    """Routes whose typed JSON bodies are read through `_SafeJSONRequest`."""

    def get_route_handler(self):
        handler = super().get_route_handler()

        async def safe_handler(request: Request):
            return await handler(_SafeJSONRequest(request.scope, request.receive))

        return safe_handler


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


_Finite = Annotated[float, Field(allow_inf_nan=False)]


class EvaluateRequest(BaseModel):
    """One design (a design object, or a preset name) at given poses or along its cycle."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={
        "examples": [{"preset": "reference", "poses": [[0.3, 0, 0.991, 0]]}]})

    design: dict[str, Any] | None = Field(None, description="a design in the interchange format (an SMG, or a "
                                                           "Delta with \"robot\": \"delta\")")
    preset: str | None = Field(None, max_length=100, description="or a design preset name, e.g. 'reference', "
                                                                 "'delta-reference'")
    poses: Annotated[list[Annotated[list[_Finite], Field(min_length=3, max_length=6)]],
                     Field(min_length=1, max_length=1000)] | None \
        = Field(None, description="poses [x, y, z, phi] (m, rad; a Delta's [x, y, z]; a described robot's of its "
                                  "motion type); default: the reference pose")
    cycle: Annotated[int, Field(ge=2, le=1001)] | None = Field(None, description="or N samples of the test cycle")
    frequencies: bool = True
    lumped: bool = False


def get_store(request: Request) -> RunStore:
    return request.app.state.store


def require_token(request: Request) -> None:
    """When a token is configured, mutating endpoints need it (401 otherwise)."""
    token = request.app.state.settings.token
    if not token:
        return
    auth = request.headers.get("authorization", "")
    scheme, _, given = auth.partition(" ")
    if not (scheme.lower() == "bearer" and hmac.compare_digest(given.strip().encode(), token.encode())):
        raise ApiError(401, "a valid API token is required (Authorization: Bearer <token>)", "authorization",
                       {"WWW-Authenticate": "Bearer"})


def same_origin_json(request: Request) -> None:
    """Refuse what a foreign web page can make a browser send: a POST that is not
    `application/json` (forms and `text/plain` need no CORS preflight), or any mutating
    request whose `Origin` (or, without one, `Referer`, or `Sec-Fetch-Site`) is not this
    server's own origin (scheme, host and port) or one listed in SMG_ALLOWED_ORIGINS."""
    own = f"{request.url.scheme}://{request.headers.get('host', '')}".lower()
    allowed = request.app.state.settings.origins | {own}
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


StoreDep = Annotated[RunStore, Depends(get_store)]
MUTATING = [Depends(same_origin_json), Depends(require_token)]
RUN_EXAMPLE = {"preset": "thesis", "algorithm": {"population": 40, "generations": 30, "seed": 1}}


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


def _size_check(spec, settings: Settings) -> None:
    """Refuse at submission what the workers could not run: too many evaluations, too much memory."""
    est = estimate_resources(spec)
    if est.evaluations > settings.max_evaluations:
        raise ApiError(422, f"population × generations = {est.evaluations} exceeds this server's limit of "
                            f"{settings.max_evaluations} evaluations", "algorithm")
    if est.memory_bytes > settings.max_run_memory_mb * 1024 * 1024:
        raise ApiError(422, f"this run would need {est.describe()}, over this server's limit of "
                            f"{settings.max_run_memory_mb} MB per run; lower {est.field}", est.field)
    if est.generation_seconds > settings.max_generation_seconds:
        raise ApiError(422, f"one generation would take about {est.generation_seconds:,.0f} s on one core, over "
                            f"this server's limit of {settings.max_generation_seconds:g} s (a cancel waits for the "
                            f"end of a generation); lower {est.time_field}", est.time_field)
    if est.checkpoint_bytes_written > settings.max_checkpoint_gb * 1e9:
        raise ApiError(422, f"this run's checkpoints would write about {est.checkpoint_bytes_written / 1e9:,.0f} GB "
                            f"(each holds the history so far), over this server's limit of "
                            f"{settings.max_checkpoint_gb:g} GB; raise checkpoint_every or lower algorithm.generations",
                       "checkpoint_every")
    if est.seconds > settings.max_run_seconds:
        raise ApiError(422, f"this run would take about {est.seconds / 3600:,.1f} h on one core, over this server's "
                            f"limit of {settings.max_run_seconds / 3600:g} h; lower algorithm.generations or "
                            f"{est.time_field}", "algorithm.generations")


def _runs_router(settings: Settings) -> APIRouter:
    runs = APIRouter(prefix="/runs", tags=["runs"], route_class=SafeJSONRoute)

    def _found(store_: RunStore, run_id: str):
        info = store_.get_run(run_id)
        if info is None:
            raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
        return info

    def _view(info) -> dict:
        d = info.to_dict()
        d["progress"] = info.generation / info.generations if info.generations else 0.0
        d["url"] = f"/runs/{info.id}"
        return json_safe(d)

    @runs.post("", status_code=201, dependencies=MUTATING,
               openapi_extra={"requestBody": {"content": {"application/json": {
                   "schema": {"type": "object"}, "example": RUN_EXAMPLE}}, "required": True}})
    async def submit_run(request: Request, store_: StoreDep):
        """Queue an optimisation run: a run spec (presets allowed: thesis, thesis-cycle, constructions)."""
        data = await request.json()  # a _SafeJSONRequest (the router's route class)
        if not isinstance(data, dict):
            raise ApiError(422, "a run spec must be a JSON object")
        try:
            spec = resolve_spec(data)
        except ValidationError as e:
            msg = describe_validation_error(e).splitlines()[0]
            raise ApiError(422, msg, msg.split(":")[0] if ":" in msg else None) from None
        except KeyError as e:
            raise ApiError(422, str(e).strip("'\""), "preset") from None
        _size_check(spec, settings)
        try:
            info = await anyio.to_thread.run_sync(lambda: store_.create_run(
                spec.model_dump(mode="json"), spec.name, spec.algorithm.generations, settings.max_queued,
                settings.max_runs))
        except QueueFull as e:
            raise ApiError(429, str(e), None, {"Retry-After": "30"}) from None
        return {"id": info.id, "url": f"/runs/{info.id}", "status": info.status}

    @runs.get("")
    def list_runs(store_: StoreDep, status: Literal["queued", "running", "succeeded", "failed", "cancelled"] | None
                  = None, offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
                  limit: Annotated[int, Query(ge=1, le=500)] = 50):
        """Runs, newest first, paged, optionally of one status."""
        items, total = store_.list_runs(status, offset, limit)
        return {"runs": [_view(i) for i in items], "total": total, "offset": offset, "limit": limit}

    @runs.get("/{run_id}")
    async def get_run(run_id: str, store_: StoreDep):
        """Status, generation, evaluations, hypervolume, timestamps, error.

        Answered on the event loop: a one-row read (SQLite in WAL mode never waits for the
        writers), cheaper than a hop to the thread pool under many concurrent clients."""
        return JSONResponse(_view(_found(store_, run_id)))

    @runs.post("/{run_id}/cancel", dependencies=MUTATING)
    def cancel_run(run_id: str, store_: StoreDep):
        """Cancel: a queued run at once, a running one at the end of its current generation."""
        info = store_.request_cancel(run_id)
        if info is None:
            raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
        return _view(info)

    @runs.delete("/{run_id}", status_code=204, dependencies=MUTATING)
    def delete_run(run_id: str, store_: StoreDep):
        """Delete a run and everything stored with it (a worker on it stops)."""
        if not store_.delete_run(run_id):
            raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
        return Response(status_code=204)

    @runs.get("/{run_id}/front")
    def get_front(run_id: str, store_: StoreDep, format: Literal["json", "csv"] = "json"):  # noqa: A002
        """The current Pareto front (one row per member: parameters, objectives, sii)."""
        info = _found(store_, run_id)
        rows = store_.front(run_id)
        if format == "json":
            return {"run": info.id, "status": info.status, "generation": info.generation, "front": json_safe(rows)}
        cols = []
        if not rows:
            spec = store_.spec(run_id)
            try:
                cols = front_columns(resolve_spec(spec)) if spec is not None else []
            except (ValidationError, KeyError, TypeError):
                cols = []
        for r in rows:
            cols += [c for c in r if c not in cols]
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in cols])
        return Response(buf.getvalue(), media_type="text/csv",
                        headers={"Content-Disposition": f'attachment; filename="front-{info.id}.csv"'})

    @runs.get("/{run_id}/history")
    def get_history(run_id: str, store_: StoreDep, offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
                    limit: Annotated[int, Query(ge=1, le=10_000)] = 10_000):
        """Per generation (paged, oldest first): evaluations, hypervolume, non-dominated count,
        best of each objective; `total` records in all."""
        _found(store_, run_id)
        records, total = store_.history_page(run_id, offset, limit)
        return {"run": run_id, "history": json_safe(records), "total": total, "offset": offset, "limit": limit}

    @runs.get("/{run_id}/pareto.png", response_class=Response,
              responses={200: {"content": {"image/png": {}}}})
    async def get_pareto(run_id: str, store_: StoreDep):
        """κ_t against κ_r of the current front, SII as colour, the reference design marked."""
        _found(store_, run_id)
        rows = store_.front(run_id)
        from .plots import pareto_png  # matplotlib only when a plot is asked for

        png = await anyio.to_thread.run_sync(lambda: pareto_png(rows, _reference_kappas()))
        return Response(png, media_type="image/png")

    @runs.get("/{run_id}/events", response_class=StreamingResponse,
              responses={200: {"content": {"text/event-stream": {}}}})
    async def run_events(run_id: str, request: Request, store_: StoreDep,
                         max_seconds: Annotated[float, Query(gt=0, le=3600)] = 3600):
        """Server-Sent Events: a `progress` event whenever the run changes, `end` when it is done
        (at most SMG_MAX_STREAMS open at once: 429 beyond)."""
        _found(store_, run_id)
        state = request.app.state
        if state.streams >= settings.max_streams:
            raise ApiError(429, f"too many open event streams ({settings.max_streams}); poll GET /runs/{{id}} "
                                "instead or try again later", None, {"Retry-After": "10"})

        async def stream():  # counted while it runs (an unstarted stream holds nothing)
            state.streams += 1
            try:
                async for chunk in _events():
                    yield chunk
            finally:
                state.streams -= 1

        async def _events():
            last = None
            loop = asyncio.get_running_loop()
            t_end = loop.time() + max_seconds
            while loop.time() < t_end:
                try:
                    info = await anyio.to_thread.run_sync(store_.get_run, run_id)
                except StorageUnavailable as e:
                    yield f"event: unavailable\ndata: {json.dumps({'error': str(e)})}\n\n"
                    await asyncio.sleep(2.0)
                    continue
                if info is None:
                    yield "event: end\ndata: {\"deleted\": true}\n\n"
                    return
                view = _view(info)
                key = (view["status"], view["generation"], view["updated_at"])
                if key != last:
                    last = key
                    yield f"event: progress\ndata: {json.dumps(view)}\n\n"
                if info.status in TERMINAL:
                    yield f"event: end\ndata: {json.dumps(view)}\n\n"
                    return
                await asyncio.sleep(0.5)

        return StreamingResponse(stream(), media_type="text/event-stream", headers={"Cache-Control": "no-cache"})

    return runs


def _evaluate(req: EvaluateRequest) -> dict:
    """One design at given poses (or along its cycle): 6×6 stiffness, indices, frequencies."""
    import numpy as np

    if req.design is not None and req.preset is not None:
        raise ApiError(422, "give a design or a preset, not both", "design")
    if req.poses is not None and req.cycle is not None:
        raise ApiError(422, "give poses or cycle, not both", "cycle")
    if req.design is not None:
        try:
            design = design_from_data(req.design)
        except ValidationError as e:
            msg = describe_validation_error(e).splitlines()[0]
            raise ApiError(422, f"design.{msg}", "design." + msg.split(":")[0]) from None
        except ValueError as e:
            raise ApiError(422, f"design.{e}", "design.robot") from None
    else:
        name = req.preset or "reference"
        if name not in ROBOT_PRESETS:
            raise ApiError(422, f"unknown design preset {name!r}; known: {ROBOT_PRESETS}", "preset")
        design = any_preset(name)
    if not isinstance(design, SMGDesign):
        return _evaluate_robot(design, req)
    if req.poses is not None and any(len(p) != 4 for p in req.poses):
        raise ApiError(422, "poses: an SMG pose is [x, y, z, phi]", "poses")
    poses = np.array(req.poses, dtype=float) if req.poses else None
    res = evaluate_stiffness(design, poses, cycle=req.cycle)
    freq = None
    if req.frequencies:
        from model.smg.dynamics import natural_frequencies

        freq = natural_frequencies(design, poses, cycle=req.cycle, lumped=req.lumped)
    out = []
    for i in range(res.poses.shape[1]):
        ok = bool(res.ok[0, i])
        out.append({
            "pose": dict(zip(("x", "y", "z", "phi"), map(float, res.poses[0, i]))),
            "reachable": ok, "reason": str(res.reason[0, i]) or None,
            "K": res.K[0, i].tolist() if ok else None,
            "kappa_t": float(res.kappa_t[0, i]) if ok else None,
            "kappa_r": float(res.kappa_r[0, i]) if ok else None,
            "frequencies_hz": freq.frequencies_hz[0, i].tolist() if (freq is not None and ok) else None,
        })
    return {"design": design.name, "results": json_safe(out)}


def _evaluate_robot(design, req: EvaluateRequest) -> dict:
    """`_evaluate` for a Delta or a general description: the same rows, poses of the
    platform's motion type ([x, y, z] for a translational platform; a fourth value must be 0)."""
    from .robot_cli import frequency_rows, stiffness_rows

    try:
        rows = stiffness_rows(design, req.poses, req.cycle)
        freqs = frequency_rows(design, req.poses, req.lumped) if req.frequencies and req.cycle is None else None
    except ValueError as e:
        raise ApiError(422, str(e), "poses") from None
    if req.frequencies and req.cycle is not None:
        from model.delta import DeltaDesign, delta_frequencies
        from model.robot import robot_frequencies

        fn = delta_frequencies if isinstance(design, DeltaDesign) else robot_frequencies
        res = fn(design, cycle=req.cycle, lumped=req.lumped)
        freqs = [{"frequencies_hz": res.frequencies_hz[0, i].tolist() if res.ok[0, i] else None}
                 for i in range(res.poses.shape[1])]
    for i, row in enumerate(rows):
        row["frequencies_hz"] = freqs[i]["frequencies_hz"] if freqs is not None else None
    return {"design": design.name, "robot": design.robot, "results": json_safe(rows)}


def create_app(settings: Settings | None = None, store: RunStore | None = None) -> FastAPI:
    """The application; the store opens `settings.db_url` (default SQLite file)."""
    settings = settings or Settings.from_env()
    store = store or open_store(settings.db_url)
    app = FastAPI(
        title="smg-design", version="0.1.0",
        docs_url="/docs" if settings.docs else None, redoc_url="/redoc" if settings.docs else None,
        description="Structural design optimisation of the McGill SMG: queue NSGA-II runs, watch them, "
                    "download Pareto fronts, evaluate single designs.",
    )
    app.router.route_class = SafeJSONRoute
    app.state.store = store
    app.state.settings = settings
    app.state.streams = 0
    app.add_middleware(_Gate, settings=settings)  # the body limit counts streamed bytes too
    _install_error_handlers(app)
    app.include_router(_runs_router(settings))

    @app.post("/evaluate", tags=["evaluate"], dependencies=[Depends(same_origin_json)])
    def evaluate(req: Annotated[EvaluateRequest, Body(examples=[{"preset": "reference",
                                                                 "poses": [[0.3, 0, 0.991, 0]]}])]):
        """One design at given poses (or along its cycle): 6×6 stiffness, indices, frequencies."""
        return _evaluate(req)

    @app.get("/presets", tags=["presets"])
    def presets():
        """Design presets, run presets and Π-joint construction presets."""
        cons = {j: sorted(v) for j, v in construction_presets().items()}
        return {"designs": ROBOT_PRESETS, "runs": {k: v for k, v in RUN_PRESETS.items()},
                "constructions": cons}

    @app.get("/health", tags=["health"])
    def health(store_: StoreDep):
        """Liveness, with a write to the run store (503 when it cannot take one), and the queue."""
        store_.probe()
        return {"status": "ok", "queued": store_.count("queued"), "running": store_.count("running")}

    from .web import router as web_router

    app.include_router(web_router)
    return app


@functools.cache
def _reference_kappas() -> tuple[float, float]:
    """κ_t, κ_r of the reference design at its reference pose (the mark on the plots)."""
    ref = evaluate_stiffness(preset())
    return float(ref.kappa_t[0, 0]), float(ref.kappa_r[0, 0])
