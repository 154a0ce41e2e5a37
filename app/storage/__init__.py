"""Run storage: one interface (`RunStore`), SQLAlchemy models in `models`, any SQLAlchemy URL."""

from .store import RunStore, SQLStore, open_store

__all__ = ["RunStore", "SQLStore", "open_store"]
