"""The REST API (FastAPI): runs queued for the workers, their progress and fronts, one-off
evaluations, presets, health and the web page.

Errors are JSON ``{"error": {"message": ..., "field": ...}}`` with a 4xx status; run specs
are validated with the optimiser's own spec (422 with the field path).  When the
environment variable SMG_API_TOKEN is set, every mutating endpoint needs
``Authorization: Bearer <token>`` (401 otherwise).  Limits (environment, defaults):
SMG_MAX_EVALUATIONS population × generations per run (2 000 000, else 422),
SMG_MAX_QUEUED queued runs per server (100, else 429), SMG_MAX_REQUEST_BYTES request body
size (1 000 000, else 413).  Nothing a user sends becomes a filesystem path.
"""

from __future__ import annotations

import asyncio
import csv
import functools
import io
import json
import os
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import anyio
from fastapi import APIRouter, Body, Depends, FastAPI, HTTPException, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from pydantic import BaseModel, Field, ValidationError

from model import SMGDesign, describe_validation_error, evaluate_stiffness, preset
from model.constructions import construction_presets
from model.design import PRESETS as DESIGN_PRESETS
from optimizer import PRESETS as RUN_PRESETS
from optimizer import resolve_spec

from .files import json_safe
from .storage.store import TERMINAL, RunStore, open_store

__all__ = ["create_app", "Settings"]


@dataclass(frozen=True)
class Settings:
    db_url: str | None = None
    token: str | None = None
    max_evaluations: int = 2_000_000
    max_queued: int = 100
    max_request_bytes: int = 1_000_000

    @classmethod
    def from_env(cls, db_url: str | None = None) -> Settings:
        env = os.environ
        return cls(
            db_url=db_url or env.get("SMG_DB"),
            token=env.get("SMG_API_TOKEN") or None,
            max_evaluations=int(env.get("SMG_MAX_EVALUATIONS", 2_000_000)),
            max_queued=int(env.get("SMG_MAX_QUEUED", 100)),
            max_request_bytes=int(env.get("SMG_MAX_REQUEST_BYTES", 1_000_000)),
        )


class ApiError(Exception):
    def __init__(self, status: int, message: str, field: str | None = None):
        super().__init__(message)
        self.status, self.message, self.field = status, message, field


def _error(status: int, message: str, field: str | None = None, headers=None) -> JSONResponse:
    return JSONResponse({"error": {"message": message, "field": field}}, status_code=status, headers=headers)


class EvaluateRequest(BaseModel):
    """One design (a design object, or a preset name) at given poses or along its cycle."""

    design: dict[str, Any] | None = Field(None, description="a design in the interchange format")
    preset: str | None = Field(None, description="or a design preset name, e.g. 'reference'")
    poses: Annotated[list[Annotated[list[float], Field(min_length=4, max_length=4)]], Field(max_length=1000)] | None \
        = Field(None, description="poses [x, y, z, phi] (m, rad); default: the reference pose")
    cycle: Annotated[int, Field(ge=2, le=1001)] | None = Field(None, description="or N samples of the test cycle")
    frequencies: bool = True
    lumped: bool = False

    model_config = {"json_schema_extra": {"examples": [{"preset": "reference", "poses": [[0.3, 0, 0.991, 0]]}]}}


class _BodyLimit:
    """Pure ASGI middleware: refuse a declared body over the limit with 413 before reading it."""

    def __init__(self, app, limit: int):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http":
            for name, value in scope.get("headers", ()):
                if name == b"content-length":
                    try:
                        size = int(value)
                    except ValueError:
                        return await _error(400, "content-length: not a number", "content-length")(scope, receive, send)
                    if size > self.limit:
                        return await _error(413, f"request body over {self.limit} bytes")(scope, receive, send)
        await self.app(scope, receive, send)


def get_store(request: Request) -> RunStore:
    return request.app.state.store


def require_token(request: Request) -> None:
    """When SMG_API_TOKEN is set, mutating endpoints need it (401 otherwise)."""
    token = request.app.state.settings.token
    if not token:
        return
    auth = request.headers.get("authorization", "")
    given = auth[7:] if auth.lower().startswith("bearer ") else request.headers.get("x-api-token")
    if given != token:
        raise ApiError(401, "a valid API token is required (Authorization: Bearer <token>)", "authorization")


StoreDep = Annotated[RunStore, Depends(get_store)]
RUN_EXAMPLE = {"preset": "thesis", "algorithm": {"population": 40, "generations": 30, "seed": 1}}


def create_app(settings: Settings | None = None, store: RunStore | None = None) -> FastAPI:
    """The application; the store opens `settings.db_url` (default SQLite file)."""
    settings = settings or Settings.from_env()
    store = store or open_store(settings.db_url)
    app = FastAPI(
        title="smg-design", version="0.1.0",
        description="Structural design optimisation of the McGill SMG: queue NSGA-II runs, watch them, "
                    "download Pareto fronts, evaluate single designs.",
    )
    app.state.store = store
    app.state.settings = settings

    @app.exception_handler(ApiError)
    async def _api_error(_request, exc: ApiError):
        headers = {"WWW-Authenticate": "Bearer"} if exc.status == 401 else None
        return _error(exc.status, exc.message, exc.field, headers)

    @app.exception_handler(HTTPException)
    async def _http_error(_request, exc: HTTPException):
        return _error(exc.status_code, str(exc.detail))

    @app.exception_handler(RequestValidationError)
    async def _validation(_request, exc: RequestValidationError):
        errs = exc.errors()
        first = errs[0] if errs else {"loc": (), "msg": "invalid request"}
        loc = ".".join(str(p) for p in first.get("loc", ()) if p not in ("body", "query", "path"))
        return _error(422, f"{loc + ': ' if loc else ''}{first.get('msg')}", loc or None)

    app.add_middleware(_BodyLimit, limit=settings.max_request_bytes)

    async def body_json(request: Request) -> Any:
        raw = await request.body()
        if len(raw) > settings.max_request_bytes:
            raise ApiError(413, f"request body over {settings.max_request_bytes} bytes")
        try:
            return json.loads(raw or b"null")
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise ApiError(422, f"the body is not valid JSON: {e}") from None

    runs = APIRouter(prefix="/runs", tags=["runs"])

    def _found(store_: RunStore, run_id: str):
        info = store_.get_run(run_id)
        if info is None:
            raise ApiError(404, f"no run {run_id!r}", "run_id")
        return info

    def _view(info, request: Request | None = None) -> dict:
        d = info.to_dict()
        d["progress"] = info.generation / info.generations if info.generations else 0.0
        d["url"] = f"/runs/{info.id}"
        return json_safe(d)

    @runs.post("", status_code=201, dependencies=[Depends(require_token)],
               openapi_extra={"requestBody": {"content": {"application/json": {
                   "schema": {"type": "object"}, "example": RUN_EXAMPLE}}, "required": True}})
    async def submit_run(request: Request, store_: StoreDep):
        """Queue an optimisation run: a run spec (presets allowed: thesis, thesis-cycle, constructions)."""
        data = await body_json(request)
        if not isinstance(data, dict):
            raise ApiError(422, "a run spec must be a JSON object")
        try:
            spec = resolve_spec(data)
        except ValidationError as e:
            msg = describe_validation_error(e).splitlines()[0]
            raise ApiError(422, msg, msg.split(":")[0] if ":" in msg else None) from None
        except KeyError as e:
            raise ApiError(422, str(e).strip("'\""), "preset") from None
        size = spec.algorithm.population * spec.algorithm.generations
        if size > settings.max_evaluations:
            raise ApiError(422, f"population × generations = {size} exceeds this server's limit of "
                                f"{settings.max_evaluations} evaluations", "algorithm")
        if store_.count("queued") >= settings.max_queued:
            raise ApiError(429, f"the queue is full ({settings.max_queued} queued runs); try again later")
        info = await anyio.to_thread.run_sync(
            lambda: store_.create_run(spec.model_dump(mode="json"), spec.name, spec.algorithm.generations))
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

    @runs.post("/{run_id}/cancel", dependencies=[Depends(require_token)])
    def cancel_run(run_id: str, store_: StoreDep):
        """Cancel: a queued run at once, a running one between two generations."""
        _found(store_, run_id)
        return _view(store_.request_cancel(run_id))

    @runs.delete("/{run_id}", status_code=204, dependencies=[Depends(require_token)])
    def delete_run(run_id: str, store_: StoreDep):
        """Delete a run and everything stored with it (a worker on it stops)."""
        if not store_.delete_run(run_id):
            raise ApiError(404, f"no run {run_id!r}", "run_id")
        return Response(status_code=204)

    @runs.get("/{run_id}/front")
    def get_front(run_id: str, store_: StoreDep, format: Literal["json", "csv"] = "json"):  # noqa: A002
        """The current Pareto front (one row per member: parameters, objectives, sii)."""
        info = _found(store_, run_id)
        rows = store_.front(run_id)
        if format == "json":
            return {"run": info.id, "status": info.status, "generation": info.generation, "front": json_safe(rows)}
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
    def get_history(run_id: str, store_: StoreDep):
        """Per generation: evaluations, hypervolume, non-dominated count, best of each objective."""
        _found(store_, run_id)
        return {"run": run_id, "history": json_safe(store_.history(run_id))}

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
    async def run_events(run_id: str, store_: StoreDep, max_seconds: Annotated[float, Query(gt=0, le=3600)] = 3600):
        """Server-Sent Events: a `progress` event whenever the run changes, `end` when it is done."""
        _found(store_, run_id)

        async def stream():
            last = None
            loop = asyncio.get_running_loop()
            t_end = loop.time() + max_seconds
            while loop.time() < t_end:
                info = await anyio.to_thread.run_sync(store_.get_run, run_id)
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

    app.include_router(runs)

    @app.post("/evaluate", tags=["evaluate"])
    def evaluate(req: Annotated[EvaluateRequest, Body(examples=[{"preset": "reference",
                                                                 "poses": [[0.3, 0, 0.991, 0]]}])]):
        """One design at given poses (or along its cycle): 6×6 stiffness, indices, frequencies."""
        if req.design is not None and req.preset is not None:
            raise ApiError(422, "give a design or a preset, not both", "design")
        if req.poses is not None and req.cycle is not None:
            raise ApiError(422, "give poses or cycle, not both", "cycle")
        if req.design is not None:
            try:
                design = SMGDesign.model_validate(req.design)
            except ValidationError as e:
                msg = describe_validation_error(e).splitlines()[0]
                raise ApiError(422, f"design.{msg}", "design." + msg.split(":")[0]) from None
        else:
            name = req.preset or "reference"
            if name not in DESIGN_PRESETS:
                raise ApiError(422, f"unknown design preset {name!r}", "preset")
            design = preset(name)
        import numpy as np

        poses = np.array(req.poses, dtype=float) if req.poses else None
        if poses is not None and not np.all(np.isfinite(poses)):
            raise ApiError(422, "poses: non-finite values", "poses")
        res = evaluate_stiffness(design, poses, cycle=req.cycle)
        freq = None
        if req.frequencies:
            from model.dynamics import natural_frequencies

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

    @app.get("/presets", tags=["presets"])
    def presets():
        """Design presets, run presets and Π-joint construction presets."""
        cons = {j: sorted(v) for j, v in construction_presets().items()}
        return {"designs": sorted(DESIGN_PRESETS), "runs": {k: v for k, v in RUN_PRESETS.items()},
                "constructions": cons}

    @app.get("/health", tags=["health"])
    def health(store_: StoreDep):
        """Liveness and the queue's size."""
        return {"status": "ok", "queued": store_.count("queued"), "running": store_.count("running")}

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def index():
        from .web import index_html

        return HTMLResponse(index_html())

    return app


@functools.cache
def _reference_kappas() -> tuple[float, float]:
    """κ_t, κ_r of the reference design at its reference pose (the mark on the plots)."""
    ref = evaluate_stiffness(preset())
    return float(ref.kappa_t[0, 0]), float(ref.kappa_r[0, 0])
