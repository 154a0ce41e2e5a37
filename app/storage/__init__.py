"""Run storage: one interface (`RunStore`), SQLAlchemy models in `models`, any SQLAlchemy URL."""

from .models import STATUSES, TERMINAL, RunStatus
from .store import QueueFull, RunStore, SQLStore, StorageUnavailable, open_store

__all__ = ["RunStore", "SQLStore", "open_store", "StorageUnavailable", "QueueFull", "RunStatus", "STATUSES",
           "TERMINAL"]
