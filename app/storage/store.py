"""The run store: one interface, one SQLAlchemy implementation for any URL.

* SQLite (the default, a file): WAL journal, a busy timeout, and ``BEGIN IMMEDIATE`` for
  every writing transaction (claims included), so that two workers never claim one run
  and writers wait instead of failing with "database is locked"; reads use deferred
  transactions and do not wait for writers (WAL).
* PostgreSQL: claims select with ``FOR UPDATE SKIP LOCKED``.
* The schema is created and upgraded by Alembic (`app/storage/migrations`) on open.

A claimed run is held under a lease that its worker renews (heartbeat, and every
recorded generation); a run whose lease has expired can be claimed again (and the
reaper returns it to "queued"): the new worker resumes from the last checkpoint.
"""

from __future__ import annotations

import abc
import uuid
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from types import SimpleNamespace

from sqlalchemy import and_, create_engine, delete, event, func, or_, select, update
from sqlalchemy.orm import Session, sessionmaker

from .models import Checkpoint, FrontMember, GenerationRecord, Run

__all__ = ["RunStore", "SQLStore", "RunInfo", "Claim", "open_store", "now_utc", "DEFAULT_DB"]

DEFAULT_DB = "sqlite:///smg-runs.sqlite"
TERMINAL = ("succeeded", "failed", "cancelled")


def now_utc() -> datetime:
    return datetime.now(UTC)


def _aware(t: datetime | None) -> datetime | None:
    if t is None:
        return None
    return t if t.tzinfo is not None else t.replace(tzinfo=UTC)


@dataclass
class RunInfo:
    id: str
    name: str
    status: str
    generation: int
    generations: int
    evaluations: int
    hypervolume: float | None
    created_at: str
    started_at: str | None
    finished_at: str | None
    updated_at: str
    error: str | None
    attempts: int
    worker: str | None
    cancel_requested: bool

    def to_dict(self) -> dict:
        return dict(self.__dict__)  # flat fields: no need for asdict's deep copy


@dataclass
class Claim:
    run: RunInfo
    spec: dict
    checkpoint: bytes | None


_INFO_COLUMNS = ("id", "name", "status", "generation", "generations", "evaluations", "hypervolume", "created_at",
                 "started_at", "finished_at", "updated_at", "error", "attempts", "worker", "cancel_requested")


def _info(r) -> RunInfo:
    iso = lambda t: _aware(t).isoformat() if t is not None else None  # noqa: E731
    return RunInfo(r.id, r.name, r.status, r.generation, r.generations, r.evaluations, r.hypervolume,
                   iso(r.created_at), iso(r.started_at), iso(r.finished_at), iso(r.updated_at), r.error,
                   r.attempts, r.worker, bool(r.cancel_requested))


class RunStore(abc.ABC):
    """What the API and the workers need of a store."""

    @abc.abstractmethod
    def create_run(self, spec: dict, name: str, generations: int) -> RunInfo: ...

    @abc.abstractmethod
    def get_run(self, run_id: str) -> RunInfo | None: ...

    @abc.abstractmethod
    def list_runs(self, status: str | None = None, offset: int = 0, limit: int = 50) -> tuple[list[RunInfo], int]: ...

    @abc.abstractmethod
    def count(self, status: str) -> int: ...

    @abc.abstractmethod
    def request_cancel(self, run_id: str) -> RunInfo | None: ...

    @abc.abstractmethod
    def delete_run(self, run_id: str) -> bool: ...

    @abc.abstractmethod
    def claim(self, worker: str, lease_seconds: float) -> Claim | None: ...

    @abc.abstractmethod
    def heartbeat(self, run_id: str, worker: str, lease_seconds: float) -> bool: ...

    @abc.abstractmethod
    def record_generation(self, run_id: str, worker: str, lease_seconds: float, record: dict, front: list[dict],
                          checkpoint: bytes | None = None) -> bool: ...

    @abc.abstractmethod
    def finish(self, run_id: str, worker: str, status: str, error: str | None = None) -> bool: ...

    @abc.abstractmethod
    def release(self, run_id: str, worker: str) -> bool: ...

    @abc.abstractmethod
    def reap(self) -> int: ...

    @abc.abstractmethod
    def history(self, run_id: str) -> list[dict]: ...

    @abc.abstractmethod
    def front(self, run_id: str) -> list[dict]: ...

    @abc.abstractmethod
    def spec(self, run_id: str) -> dict | None: ...


def upgrade(engine) -> None:
    """Create or upgrade the schema to the newest Alembic revision."""
    from alembic import command
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(Path(__file__).with_name("migrations")))
    with engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "head")


class SQLStore(RunStore):
    """The store on any SQLAlchemy URL (see the module doc)."""

    def __init__(self, url: str = DEFAULT_DB, busy_timeout_s: float = 60.0):
        self.url = url
        self.sqlite = url.startswith("sqlite")
        if self.sqlite:
            self.engine = create_engine(url, connect_args={"timeout": busy_timeout_s, "check_same_thread": False})
            self.writer = create_engine(url, connect_args={"timeout": busy_timeout_s, "check_same_thread": False})
            for eng, immediate in ((self.engine, False), (self.writer, True)):
                self._sqlite_events(eng, immediate, busy_timeout_s)
        else:
            self.engine = create_engine(url, pool_pre_ping=True)
            self.writer = self.engine
        upgrade(self.writer)
        self._read = sessionmaker(self.engine, expire_on_commit=False)
        self._write = sessionmaker(self.writer, expire_on_commit=False)

    @staticmethod
    def _sqlite_events(engine, immediate: bool, timeout: float) -> None:
        @event.listens_for(engine, "connect")
        def _connect(dbapi_conn, _record):
            dbapi_conn.isolation_level = None  # let SQLAlchemy emit BEGIN itself
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute(f"PRAGMA busy_timeout={int(timeout * 1000)}")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.execute("PRAGMA synchronous=NORMAL")
            cur.close()

        @event.listens_for(engine, "begin")
        def _begin(conn):
            conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")

    # -- runs ----------------------------------------------------------------------------
    def create_run(self, spec: dict, name: str, generations: int) -> RunInfo:
        t = now_utc()
        run = Run(id=str(uuid.uuid4()), name=name[:200], status="queued", spec=spec, created_at=t, updated_at=t,
                  generation=0, generations=generations, evaluations=0, attempts=0, cancel_requested=0)
        with self._write() as s, s.begin():
            s.add(run)
        return _info(run)

    def get_run(self, run_id: str) -> RunInfo | None:
        # a Core select of the run's columns (no ORM identity map): the API's hottest read
        with self.engine.connect() as c:
            row = c.execute(select(*[getattr(Run, k) for k in _INFO_COLUMNS]).where(Run.id == run_id)).first()
        return _info(SimpleNamespace(**dict(zip(_INFO_COLUMNS, row)))) if row is not None else None

    def spec(self, run_id: str) -> dict | None:
        with self._read() as s:
            r = s.get(Run, run_id)
            return dict(r.spec) if r is not None else None

    def list_runs(self, status=None, offset=0, limit=50):
        with self._read() as s:
            q = select(Run)
            c = select(func.count()).select_from(Run)
            if status is not None:
                q = q.where(Run.status == status)
                c = c.where(Run.status == status)
            rows = s.scalars(q.order_by(Run.created_at.desc(), Run.id).offset(offset).limit(limit)).all()
            return [_info(r) for r in rows], int(s.scalar(c))

    def count(self, status: str) -> int:
        with self._read() as s:
            return int(s.scalar(select(func.count()).select_from(Run).where(Run.status == status)))

    def request_cancel(self, run_id: str) -> RunInfo | None:
        with self._write() as s, s.begin():
            r = s.get(Run, run_id)
            if r is None:
                return None
            if r.status == "queued":
                r.status, r.finished_at = "cancelled", now_utc()
            elif r.status == "running":
                r.cancel_requested = 1
            r.updated_at = now_utc()
            return _info(r)

    def delete_run(self, run_id: str) -> bool:
        with self._write() as s, s.begin():
            r = s.get(Run, run_id)
            if r is None:
                return False
            for model in (Checkpoint, FrontMember, GenerationRecord):
                s.execute(delete(model).where(model.run_id == run_id))
            s.delete(r)
            return True

    # -- the queue -----------------------------------------------------------------------
    def claim(self, worker: str, lease_seconds: float) -> Claim | None:
        t = now_utc()
        with self._write() as s, s.begin():
            q = (select(Run)
                 .where(or_(Run.status == "queued",
                            and_(Run.status == "running", Run.lease_expires_at < t)))
                 .order_by(Run.created_at, Run.id).limit(1))
            if not self.sqlite:
                q = q.with_for_update(skip_locked=True)
            r = s.scalars(q).first()
            if r is None:
                return None
            r.status, r.worker = "running", worker
            r.lease_expires_at = t + timedelta(seconds=lease_seconds)
            r.attempts += 1
            r.started_at = r.started_at or t
            r.updated_at = t
            ck = s.get(Checkpoint, r.id)
            return Claim(_info(r), dict(r.spec), bytes(ck.data) if ck is not None else None)

    def _owned(self, s: Session, run_id: str, worker: str) -> Run | None:
        r = s.get(Run, run_id)
        if r is None or r.status != "running" or r.worker != worker:
            return None
        return r

    def heartbeat(self, run_id: str, worker: str, lease_seconds: float) -> bool:
        """Renew the lease; False when the run is no longer ours or its cancel was asked."""
        with self._write() as s, s.begin():
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.lease_expires_at = now_utc() + timedelta(seconds=lease_seconds)
            return not r.cancel_requested

    def record_generation(self, run_id, worker, lease_seconds, record, front, checkpoint=None) -> bool:
        """One generation's progress, history record and front (and a checkpoint), atomically."""
        t = now_utc()
        with self._write() as s, s.begin():
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            g = int(record["generation"])
            r.generation, r.evaluations = g, int(record["evaluations"])
            r.hypervolume = float(record["hypervolume"])
            r.updated_at, r.lease_expires_at = t, t + timedelta(seconds=lease_seconds)
            s.execute(delete(GenerationRecord).where(GenerationRecord.run_id == run_id,
                                                     GenerationRecord.generation >= g))
            s.add(GenerationRecord(run_id=run_id, generation=g, record=record))
            s.execute(delete(FrontMember).where(FrontMember.run_id == run_id))
            s.add_all([FrontMember(run_id=run_id, position=i, row=row) for i, row in enumerate(front)])
            if checkpoint is not None:
                ck = s.get(Checkpoint, run_id)
                if ck is None:
                    s.add(Checkpoint(run_id=run_id, generation=g, data=checkpoint, created_at=t))
                else:
                    ck.generation, ck.data, ck.created_at = g, checkpoint, t
            return True

    def finish(self, run_id: str, worker: str, status: str, error: str | None = None) -> bool:
        if status not in TERMINAL:
            raise ValueError(f"finish: {status!r} is not a final status")
        with self._write() as s, s.begin():
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.status, r.error, r.finished_at = status, error, now_utc()
            r.updated_at, r.lease_expires_at, r.cancel_requested = now_utc(), None, 0
            return True

    def release(self, run_id: str, worker: str) -> bool:
        """A stopping worker hands its run back to the queue (it resumes from its checkpoint)."""
        with self._write() as s, s.begin():
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.status, r.worker, r.lease_expires_at, r.updated_at = "queued", None, None, now_utc()
            return True

    def reap(self) -> int:
        """Return runs whose lease expired to the queue (a reclaim resumes them)."""
        t = now_utc()
        with self._write() as s, s.begin():
            res = s.execute(update(Run).where(Run.status == "running", Run.lease_expires_at < t)
                            .values(status="queued", worker=None, updated_at=t))
            return int(res.rowcount or 0)

    # -- results -------------------------------------------------------------------------
    def history(self, run_id: str) -> list[dict]:
        with self._read() as s:
            rows = s.scalars(select(GenerationRecord).where(GenerationRecord.run_id == run_id)
                             .order_by(GenerationRecord.generation)).all()
            return [dict(r.record) for r in rows]

    def front(self, run_id: str) -> list[dict]:
        with self._read() as s:
            rows = s.scalars(select(FrontMember).where(FrontMember.run_id == run_id)
                             .order_by(FrontMember.position)).all()
            return [dict(r.row) for r in rows]


def open_store(url: str | None = None) -> SQLStore:
    """The store at `url` (default: SQLite file smg-runs.sqlite in the working directory)."""
    return SQLStore(url or DEFAULT_DB)

