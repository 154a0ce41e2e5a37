"""``/runs``: queue optimisation runs, list them, watch them, cancel and delete them, download
their fronts, histories and plots."""

from __future__ import annotations

import asyncio
import csv
import functools
import io
import json
from typing import Annotated, Literal

import anyio
from fastapi import APIRouter, Body, Query, Request
from fastapi.responses import JSONResponse, Response, StreamingResponse
from pydantic import ValidationError

from model import describe_validation_error, evaluate_stiffness, preset
from optimizer import resolve_spec
from optimizer.evaluation import front_columns
from optimizer.resources import estimate_resources
from optimizer.run import check_runnable

from ..files import csv_cell, json_safe
from ..settings import Settings
from ..storage.models import TERMINAL, RunStatus
from ..storage.store import QueueFull, RunStore, StorageUnavailable
from .deps import MUTATING, SafeJSONRoute, SettingsDep, StoreDep
from .errors import ApiError, error_responses
from .schemas import FrontPage, HistoryPage, RunCreated, RunList, RunRequest, RunView

__all__ = ["router"]

router = APIRouter(prefix="/runs", tags=["runs"], route_class=SafeJSONRoute,
                   responses=error_responses(422, 503, 500))
_MUTATING_ERRORS = (401, 403, 415)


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


def _found(store: RunStore, run_id: str):
    info = store.get_run(run_id)
    if info is None:
        raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
    return info


def _view(info) -> dict:
    """A `RunView` as a dict (JSON-ready)."""
    d = info.to_dict()
    d["progress"] = info.generation / info.generations if info.generations else 0.0
    d["url"] = f"/runs/{info.id}"
    return json_safe(d)


@functools.cache
def _reference_kappas() -> tuple[float, float]:
    """κ_t, κ_r of the reference design at its reference pose (the mark on the plots)."""
    ref = evaluate_stiffness(preset())
    return float(ref.kappa_t[0, 0]), float(ref.kappa_r[0, 0])


@router.post("", status_code=201, response_model=RunCreated, dependencies=MUTATING,
             responses=error_responses(*_MUTATING_ERRORS, 413, 429))
async def submit_run(run: Annotated[RunRequest, Body(description="a run spec, whole or in part; a preset fills "
                                                                 "in the rest")],
                     store: StoreDep, settings: SettingsDep):
    """Queue an optimisation run: a run spec (presets allowed: see GET /presets).

    The fields given override the preset's (nested objects merged key by key); the spec is
    then checked whole, and refused (422) when the workers could not run it within this
    server's limits (evaluations, memory, time, checkpoint volume)."""
    given = run.given()

    def checked():  # off the event loop: the spec's choices and its base design evaluated
        spec = resolve_spec(given)
        _size_check(spec, settings)
        check_runnable(spec)
        return spec

    try:
        spec = await anyio.to_thread.run_sync(checked)
    except ValidationError as e:
        msg = describe_validation_error(e).splitlines()[0]
        raise ApiError(422, msg, msg.split(":")[0] if ":" in msg else None) from None
    except KeyError as e:
        raise ApiError(422, str(e).strip("'\""), "preset") from None
    except (ValueError, TypeError, OverflowError) as e:  # the base design cannot be evaluated
        msg = str(e).splitlines()[0][:1000] if str(e) else type(e).__name__
        raise ApiError(422, msg, msg.split(":")[0] if ":" in msg else "robot") from None
    try:
        info = await anyio.to_thread.run_sync(lambda: store.create_run(
            spec.model_dump(mode="json"), spec.name, spec.algorithm.generations, settings.max_queued,
            settings.max_runs))
    except QueueFull as e:
        raise ApiError(429, str(e), None, {"Retry-After": "30"}) from None
    return RunCreated(id=info.id, url=f"/runs/{info.id}", status=info.status)


@router.get("", response_model=RunList)
def list_runs(store: StoreDep, status: RunStatus | None = None,
              offset: Annotated[int, Query(ge=0, le=10**9)] = 0, limit: Annotated[int, Query(ge=1, le=500)] = 50):
    """Runs, newest first, paged, optionally of one status."""
    items, total = store.list_runs(status, offset, limit)
    return {"runs": [_view(i) for i in items], "total": total, "offset": offset, "limit": limit}


@router.get("/{run_id}", response_model=RunView, responses=error_responses(404))
async def get_run(run_id: str, store: StoreDep):
    """Status, generation, evaluations, hypervolume, timestamps, error.

    Answered on the event loop: a one-row read (SQLite in WAL mode never waits for the
    writers), cheaper than a hop to the thread pool under many concurrent clients; the
    answer is built as a `RunView` without validating it again."""
    return JSONResponse(_view(_found(store, run_id)))


@router.post("/{run_id}/cancel", response_model=RunView, dependencies=MUTATING,
             responses=error_responses(*_MUTATING_ERRORS, 404))
def cancel_run(run_id: str, store: StoreDep):
    """Cancel: a queued run at once, a running one at the end of its current generation."""
    info = store.request_cancel(run_id)
    if info is None:
        raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
    return _view(info)


@router.delete("/{run_id}", status_code=204, response_class=Response, dependencies=MUTATING,
               responses={204: {"description": "deleted"}, **error_responses(401, 403, 404)})
def delete_run(run_id: str, store: StoreDep):
    """Delete a run and everything stored with it (a worker on it stops)."""
    if not store.delete_run(run_id):
        raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
    return Response(status_code=204)


@router.get("/{run_id}/front", response_model=FrontPage,
            responses={200: {"description": "the front as JSON (format=json), or as CSV (format=csv): a header "
                                            "row, then one row per member",
                             "content": {"text/csv": {"schema": {"type": "string"}}}},
                       **error_responses(404)})
def get_front(run_id: str, store: StoreDep, format: Literal["json", "csv"] = "json"):  # noqa: A002
    """The current Pareto front (one row per member: parameters, objectives, sii).

    The rows are answered as stored (`FrontPage` describes what the workers write): a stored
    value is data, shown, never a reason for an error."""
    info = _found(store, run_id)
    rows = store.front(run_id)
    if format == "json":
        return JSONResponse({"run": info.id, "status": info.status, "generation": info.generation,
                             "front": json_safe(rows)})
    cols = []
    if not rows:
        spec = store.spec(run_id)
        try:
            resolved = resolve_spec(spec) if spec is not None else None
            if resolved is None:
                cols = []
            elif resolved.by_variables:
                from optimizer.robot_evaluation import robot_front_columns

                cols = robot_front_columns(resolved)
            else:
                cols = front_columns(resolved)
        except (ValidationError, KeyError, TypeError):
            cols = []
    for r in rows:
        cols += [c for c in r if c not in cols and c != "design"]  # (each design is in the JSON front)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([csv_cell(c) for c in cols])
    for r in rows:
        w.writerow(["" if r.get(c) is None else csv_cell(r.get(c)) for c in cols])
    return Response(buf.getvalue(), media_type="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="front-{info.id}.csv"'})


@router.get("/{run_id}/history", response_model=HistoryPage, responses=error_responses(404))
def get_history(run_id: str, store: StoreDep, offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
                limit: Annotated[int, Query(ge=1, le=10_000)] = 10_000):
    """Per generation (paged, oldest first): evaluations, hypervolume, non-dominated count,
    best of each objective; `total` records in all.

    The records are answered as stored (`HistoryRecord` describes what the workers write)."""
    _found(store, run_id)
    records, total = store.history_page(run_id, offset, limit)
    return JSONResponse({"run": run_id, "history": json_safe(records), "total": total, "offset": offset,
                         "limit": limit})


@router.get("/{run_id}/pareto.png", response_class=Response,
            responses={200: {"description": "a PNG image",
                             "content": {"image/png": {"schema": {"type": "string", "format": "binary"}}}},
                       **error_responses(404)})
async def get_pareto(run_id: str, store: StoreDep):
    """κ_t against κ_r of the current front, SII as colour, the reference design marked."""
    _found(store, run_id)
    rows = store.front(run_id)
    from ..plots import pareto_png  # matplotlib only when a plot is asked for

    png = await anyio.to_thread.run_sync(lambda: pareto_png(rows, _reference_kappas()))
    return Response(png, media_type="image/png")


_EVENTS_DOC = ("Server-Sent Events (text/event-stream), until the run ends or `max_seconds` pass: `event: progress` "
               "whenever the run changes and `event: end` when it is over, each with a `RunView` as JSON in its "
               "`data` (`end` of a deleted run: `{\"deleted\": true}`); `event: unavailable` with "
               "`{\"error\": message}` while the store cannot answer (the stream goes on).")


@router.get("/{run_id}/events", response_class=StreamingResponse,
            responses={200: {"description": _EVENTS_DOC,
                             "content": {"text/event-stream": {"schema": {"type": "string"}}}},
                       **error_responses(404, 429)})
async def run_events(run_id: str, request: Request, store: StoreDep, settings: SettingsDep,
                     max_seconds: Annotated[float, Query(gt=0, le=3600)] = 3600):
    """Server-Sent Events: a `progress` event whenever the run changes, `end` when it is done
    (at most SMG_MAX_STREAMS open at once: 429 beyond).  Each event's data is a `RunView`."""
    _found(store, run_id)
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
                info = await anyio.to_thread.run_sync(store.get_run, run_id)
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
