"""``GET /health``: liveness, proved by a write to the run store, and the queue."""

from __future__ import annotations

from fastapi import APIRouter

from ..storage.models import RunStatus
from .deps import StoreDep
from .errors import error_responses
from .schemas import Health

__all__ = ["router"]

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health, responses=error_responses(503, 500))
def health(store: StoreDep):
    """Liveness, with a write to the run store (503 when it cannot take one), and the queue."""
    store.probe()
    return {"status": "ok", "queued": store.count(RunStatus.QUEUED), "running": store.count(RunStatus.RUNNING)}
