"""The run store: one interface, one SQLAlchemy implementation for any URL.

* SQLite (the default, a file): WAL journal, a busy timeout, and ``BEGIN IMMEDIATE`` for
  every writing transaction (claims included), so that two workers never claim one run
  and writers wait instead of failing with "database is locked"; reads use deferred
  transactions and do not wait for writers (WAL).
* PostgreSQL: claims select with ``FOR UPDATE SKIP LOCKED``.
* The schema is created and upgraded by Alembic (`app/storage/migrations`) on open.

A claimed run is held under a lease that its worker renews (heartbeat, and every
recorded generation); a run whose lease has expired can be claimed again (and the
reaper returns it to "queued"): the new worker resumes from the last checkpoint.  A run
whose lease expired `max_attempts` times (its worker died each time: killed, out of
memory) is not tried again but failed with that reason, so that it cannot block the queue.
A run handed back by a stopping worker (`release`) has not used up an attempt.

Every database fault (read-only, full, locked for too long, vanished file, lost
connection) leaves the store as :class:`StorageUnavailable`, with a one-line reason and
never the SQL statement: callers retry later (the workers with backoff, the API with 503).
An SQLite file that was deleted or replaced while open is noticed before every write
(otherwise SQLite would go on writing into the deleted inode, and the runs would be lost).
"""

from __future__ import annotations

import abc
import contextlib
import functools
import os
import uuid
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from types import SimpleNamespace

from sqlalchemy import and_, create_engine, delete, event, func, make_url, or_, select, text, update
from sqlalchemy.exc import ArgumentError, DBAPIError, NoSuchModuleError, SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

from .models import TERMINAL, Checkpoint, FrontMember, GenerationRecord, Run, RunStatus, ServiceProbe

__all__ = ["RunStore", "SQLStore", "RunInfo", "Claim", "open_store", "now_utc", "DEFAULT_DB", "StorageUnavailable",
           "QueueFull", "RECORDED", "CANCEL", "LOST", "MAX_ATTEMPTS", "RunStatus", "TERMINAL"]

DEFAULT_DB = "sqlite:///smg-runs.sqlite"
MAX_ATTEMPTS = 3
#: outcomes of `record_generation`
RECORDED, CANCEL, LOST = "recorded", "cancel", "lost"


class StorageUnavailable(Exception):
    """The database cannot serve the request now (read-only, full, locked, gone): retry later."""


class QueueFull(Exception):
    """`create_run` refused: the queue already holds `max_queued` runs."""


def _reason(exc: BaseException) -> str:
    """A database error's first line, without the SQL statement or parameters."""
    orig = getattr(exc, "orig", None) or exc
    line = (str(orig).strip().splitlines() or [type(orig).__name__])[0]
    return line[:200]


def _translated(method):
    """Database faults raised by `method` leave it as StorageUnavailable."""

    @functools.wraps(method)
    def wrapper(*args, **kwargs):
        try:
            return method(*args, **kwargs)
        except (DBAPIError, SQLAlchemyError, OSError) as e:
            if isinstance(e, StorageUnavailable):
                raise
            raise StorageUnavailable(f"the run store is unavailable: {_reason(e)}") from e

    return wrapper


def _sqlite_file(url: str) -> Path | None:
    """The database file of an SQLite URL (None for an in-memory database)."""
    db = make_url(url).database or ""
    if db.startswith("file:"):
        db = db[5:].split("?", 1)[0]
    if db in ("", ":memory:") or "mode=memory" in url:
        return None
    return Path(db).resolve()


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
    status: RunStatus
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
    return RunInfo(r.id, r.name, RunStatus(r.status), r.generation, r.generations, r.evaluations, r.hypervolume,
                   iso(r.created_at), iso(r.started_at), iso(r.finished_at), iso(r.updated_at), r.error,
                   r.attempts, r.worker, bool(r.cancel_requested))


class RunStore(abc.ABC):
    """What the API and the workers need of a store."""

    @abc.abstractmethod
    def create_run(self, spec: dict, name: str, generations: int, max_queued: int | None = None,
                   max_runs: int | None = None) -> RunInfo:
        """Queue a run; QueueFull when `max_queued` runs are already queued or `max_runs` are
        stored (checked atomically)."""

    @abc.abstractmethod
    def get_run(self, run_id: str) -> RunInfo | None: ...

    @abc.abstractmethod
    def list_runs(self, status: RunStatus | None = None, offset: int = 0,
                  limit: int = 50) -> tuple[list[RunInfo], int]: ...

    @abc.abstractmethod
    def count(self, status: RunStatus) -> int: ...

    @abc.abstractmethod
    def request_cancel(self, run_id: str) -> RunInfo | None: ...

    @abc.abstractmethod
    def delete_run(self, run_id: str) -> bool: ...

    @abc.abstractmethod
    def claim(self, worker: str, lease_seconds: float, max_attempts: int = MAX_ATTEMPTS) -> Claim | None:
        """The oldest queued run (or one whose lease expired), now leased to `worker`."""

    @abc.abstractmethod
    def heartbeat(self, run_id: str, worker: str, lease_seconds: float) -> bool: ...

    @abc.abstractmethod
    def record_generation(self, run_id: str, worker: str, lease_seconds: float, record: dict, front: list[dict],
                          checkpoint: bytes | None = None) -> str:
        """RECORDED, CANCEL (recorded, and a cancel was asked) or LOST (not ours any more)."""

    @abc.abstractmethod
    def finish(self, run_id: str, worker: str, status: RunStatus, error: str | None = None) -> bool:
        """End a run this worker holds with a final status (one of TERMINAL)."""

    @abc.abstractmethod
    def release(self, run_id: str, worker: str) -> bool: ...

    @abc.abstractmethod
    def reap(self, max_attempts: int = MAX_ATTEMPTS) -> int: ...

    @abc.abstractmethod
    def probe(self) -> None:
        """Prove that the store takes writes now; StorageUnavailable otherwise."""

    @abc.abstractmethod
    def history(self, run_id: str) -> list[dict]: ...

    @abc.abstractmethod
    def history_page(self, run_id: str, offset: int = 0, limit: int = 10_000) -> tuple[list[dict], int]:
        """A page of the history (oldest first) and the number of records in all."""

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
        self.file = _sqlite_file(url) if self.sqlite else None
        try:
            if self.sqlite:
                args = {"timeout": busy_timeout_s, "check_same_thread": False}
                self.engine = create_engine(url, connect_args=args)
                self.writer = create_engine(url, connect_args=args)
                for eng, immediate in ((self.engine, False), (self.writer, True)):
                    self._sqlite_events(eng, immediate, busy_timeout_s)
            else:
                self.engine = create_engine(url, pool_pre_ping=True)
                self.writer = self.engine
            upgrade(self.writer)
        except (ArgumentError, NoSuchModuleError) as e:
            raise ValueError(f"the database URL {url[:100]!r} is not one SQLAlchemy can open: {_reason(e)}") from None
        except (DBAPIError, SQLAlchemyError) as e:
            raise StorageUnavailable(f"cannot open the run store: {_reason(e)}") from e
        self._identity = self._file_identity()
        self._read = sessionmaker(self.engine, expire_on_commit=False)
        self._write = sessionmaker(self.writer, expire_on_commit=False)

    @staticmethod
    def _sqlite_events(engine, immediate: bool, timeout: float) -> None:
        @event.listens_for(engine, "connect")
        def _connect(dbapi_conn, _record):
            dbapi_conn.isolation_level = None  # let SQLAlchemy emit BEGIN itself
            cur = dbapi_conn.cursor()
            with contextlib.suppress(Exception):  # a read-only database keeps its journal mode
                cur.execute("PRAGMA journal_mode=WAL")
            cur.execute(f"PRAGMA busy_timeout={int(timeout * 1000)}")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.execute("PRAGMA synchronous=NORMAL")
            cur.close()

        @event.listens_for(engine, "begin")
        def _begin(conn):
            conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")

    def _file_identity(self):
        if self.file is None:
            return None
        st = os.stat(self.file)
        return st.st_dev, st.st_ino

    def _check_file(self) -> None:
        """The SQLite file we opened is still there (not deleted, not replaced)."""
        if self.file is None:
            return
        try:
            same = self._file_identity() == self._identity
        except OSError:
            same = False
        if not same:
            raise StorageUnavailable(f"the run store is unavailable: the database file {self.file.name} "
                                     "was deleted or replaced while the service was running")

    @contextlib.contextmanager
    def _tx(self):
        """A writing transaction (BEGIN IMMEDIATE on SQLite), after checking the file."""
        self._check_file()
        with self._write() as s, s.begin():
            yield s

    # -- runs ----------------------------------------------------------------------------
    @_translated
    def create_run(self, spec: dict, name: str, generations: int, max_queued: int | None = None,
                   max_runs: int | None = None) -> RunInfo:
        t = now_utc()
        run = Run(id=str(uuid.uuid4()), name=name[:200], status=RunStatus.QUEUED, spec=spec, created_at=t, updated_at=t,
                  generation=0, generations=generations, evaluations=0, attempts=0, cancel_requested=0)
        with self._tx() as s:
            if max_queued is not None or max_runs is not None:
                if not self.sqlite:  # SQLite's BEGIN IMMEDIATE already serialises the writers
                    s.execute(text("SELECT pg_advisory_xact_lock(724701)"))
            if max_queued is not None:
                queued = s.scalar(select(func.count()).select_from(Run).where(Run.status == RunStatus.QUEUED))
                if queued >= max_queued:
                    raise QueueFull(f"the queue is full ({max_queued} queued runs); try again later")
            if max_runs is not None and s.scalar(select(func.count()).select_from(Run)) >= max_runs:
                raise QueueFull(f"the store holds its limit of {max_runs} runs; delete finished runs first")
            s.add(run)
        return _info(run)

    @_translated
    def get_run(self, run_id: str) -> RunInfo | None:
        # a Core select of the run's columns (no ORM identity map): the API's hottest read
        with self.engine.connect() as c:
            row = c.execute(select(*[getattr(Run, k) for k in _INFO_COLUMNS]).where(Run.id == run_id)).first()
        return _info(SimpleNamespace(**dict(zip(_INFO_COLUMNS, row)))) if row is not None else None

    @_translated
    def spec(self, run_id: str) -> dict | None:
        with self._read() as s:
            r = s.get(Run, run_id)
            return dict(r.spec) if r is not None else None

    @_translated
    def list_runs(self, status: RunStatus | None = None, offset: int = 0, limit: int = 50):
        # the listed columns only: never the specs, which may be large
        q = select(*[getattr(Run, k) for k in _INFO_COLUMNS])
        c = select(func.count()).select_from(Run)
        if status is not None:
            q = q.where(Run.status == status)
            c = c.where(Run.status == status)
        with self.engine.connect() as conn:
            rows = conn.execute(q.order_by(Run.created_at.desc(), Run.id).offset(offset).limit(limit)).all()
            total = int(conn.execute(c).scalar())
        return [_info(SimpleNamespace(**dict(zip(_INFO_COLUMNS, r)))) for r in rows], total

    @_translated
    def count(self, status: RunStatus) -> int:
        with self._read() as s:
            return int(s.scalar(select(func.count()).select_from(Run).where(Run.status == status)))

    @_translated
    def request_cancel(self, run_id: str) -> RunInfo | None:
        with self._tx() as s:
            r = self._get(s, run_id)
            if r is None:
                return None
            if r.status == RunStatus.QUEUED:
                r.status, r.finished_at = RunStatus.CANCELLED, now_utc()
            elif r.status == RunStatus.RUNNING:
                r.cancel_requested = 1
            r.updated_at = now_utc()
            return _info(r)

    @_translated
    def delete_run(self, run_id: str) -> bool:
        with self._tx() as s:
            r = self._get(s, run_id)
            if r is None:
                return False
            for model in (Checkpoint, FrontMember, GenerationRecord):
                s.execute(delete(model).where(model.run_id == run_id))
            s.delete(r)
            return True

    # -- the queue -----------------------------------------------------------------------
    def _get(self, s: Session, run_id: str) -> Run | None:
        """The run's row, locked for this transaction on PostgreSQL (SQLite locks the file)."""
        return s.get(Run, run_id, with_for_update=not self.sqlite)

    @staticmethod
    def _give_up(r: Run, t: datetime) -> None:
        r.status, r.finished_at, r.updated_at = RunStatus.FAILED, t, t
        r.worker, r.lease_expires_at, r.cancel_requested = None, None, 0
        r.error = (f"not retried: its worker stopped without finishing it {r.attempts} times (killed, or out "
                   f"of memory?), the last time at generation {r.generation}")

    @_translated
    def claim(self, worker: str, lease_seconds: float, max_attempts: int = MAX_ATTEMPTS) -> Claim | None:
        t = now_utc()
        with self._tx() as s:
            while True:
                q = (select(Run)
                     .where(or_(Run.status == RunStatus.QUEUED,
                                and_(Run.status == RunStatus.RUNNING, Run.lease_expires_at < t)))
                     .order_by(Run.created_at, Run.id).limit(1))
                if not self.sqlite:
                    q = q.with_for_update(skip_locked=True)
                r = s.scalars(q).first()
                if r is None:
                    return None
                if r.status == RunStatus.RUNNING and r.attempts >= max_attempts:
                    self._give_up(r, t)  # it took its worker down every time: the next run's turn
                    s.flush()
                    continue
                break
            r.status, r.worker = RunStatus.RUNNING, worker
            r.lease_expires_at = t + timedelta(seconds=lease_seconds)
            r.attempts += 1
            r.started_at = r.started_at or t
            r.updated_at = t
            ck = s.get(Checkpoint, r.id)
            return Claim(_info(r), dict(r.spec), bytes(ck.data) if ck is not None else None)

    def _owned(self, s: Session, run_id: str, worker: str) -> Run | None:
        """The run if `worker` holds it; a run the reaper returned to the queue while its live
        worker could not write (a storage outage longer than the lease) is taken back."""
        r = self._get(s, run_id)
        if r is None or r.worker != worker:
            return None
        if r.status == RunStatus.QUEUED:  # reaped, not claimed by anyone since: this worker is alive
            r.status = RunStatus.RUNNING
            return r
        return r if r.status == RunStatus.RUNNING else None

    @_translated
    def heartbeat(self, run_id: str, worker: str, lease_seconds: float) -> bool:
        """Renew the lease; False when the run is no longer ours or its cancel was asked."""
        with self._tx() as s:
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.lease_expires_at = now_utc() + timedelta(seconds=lease_seconds)
            return not r.cancel_requested

    @_translated
    def record_generation(self, run_id, worker, lease_seconds, record, front, checkpoint=None) -> str:
        """One generation's progress, history record and front (and a checkpoint), atomically."""
        t = now_utc()
        with self._tx() as s:
            r = self._owned(s, run_id, worker)
            if r is None:
                return LOST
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
            return CANCEL if r.cancel_requested else RECORDED

    @_translated
    def finish(self, run_id: str, worker: str, status: RunStatus, error: str | None = None) -> bool:
        if status not in TERMINAL:
            raise ValueError(f"finish: {status!r} is not a final status")
        status = RunStatus(status)
        with self._tx() as s:
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.status, r.error, r.finished_at = status, error, now_utc()
            r.updated_at, r.lease_expires_at, r.cancel_requested = now_utc(), None, 0
            return True

    @_translated
    def release(self, run_id: str, worker: str) -> bool:
        """A stopping worker hands its run back to the queue (it resumes from its checkpoint);
        the attempt is given back too."""
        with self._tx() as s:
            r = self._owned(s, run_id, worker)
            if r is None:
                return False
            r.status, r.worker, r.lease_expires_at, r.updated_at = RunStatus.QUEUED, None, None, now_utc()
            r.attempts = max(r.attempts - 1, 0)
            return True

    @_translated
    def reap(self, max_attempts: int = MAX_ATTEMPTS) -> int:
        """Runs whose lease expired: back to the queue (a reclaim resumes them), or failed
        once they have taken their worker down `max_attempts` times."""
        t = now_utc()
        with self._tx() as s:
            expired = and_(Run.status == RunStatus.RUNNING, Run.lease_expires_at < t)
            for r in s.scalars(select(Run).where(expired, Run.attempts >= max_attempts)).all():
                self._give_up(r, t)
            s.flush()
            # the worker is kept: if it is alive after all (its store was unreachable), it takes the
            # run back at its next write without using up an attempt; otherwise the next claim does
            res = s.execute(update(Run).where(expired).values(status=RunStatus.QUEUED, updated_at=t))
            return int(res.rowcount or 0)

    @_translated
    def probe(self) -> None:
        """A write within a couple of seconds (SQLite: a short busy timeout of its own, so that a
        long writer makes the probe answer 'unavailable' quickly instead of waiting a minute)."""
        self._check_file()
        if self.sqlite and getattr(self, "_probe_session", None) is None:
            probe_engine = create_engine(self.url, connect_args={"timeout": 2.0, "check_same_thread": False})
            self._sqlite_events(probe_engine, True, 2.0)
            self._probe_session = sessionmaker(probe_engine, expire_on_commit=False)
        session = self._probe_session if self.sqlite else self._write
        with session() as s, s.begin():
            row = s.get(ServiceProbe, 1)
            if row is None:
                s.add(ServiceProbe(id=1, probed_at=now_utc()))
            else:
                row.probed_at = now_utc()

    # -- results -------------------------------------------------------------------------
    @_translated
    def history(self, run_id: str) -> list[dict]:
        with self._read() as s:
            rows = s.scalars(select(GenerationRecord).where(GenerationRecord.run_id == run_id)
                             .order_by(GenerationRecord.generation)).all()
            return [dict(r.record) for r in rows]

    @_translated
    def history_page(self, run_id: str, offset: int = 0, limit: int = 10_000) -> tuple[list[dict], int]:
        with self._read() as s:
            q = select(GenerationRecord.record).where(GenerationRecord.run_id == run_id)
            total = int(s.scalar(select(func.count()).select_from(GenerationRecord)
                                 .where(GenerationRecord.run_id == run_id)))
            rows = s.execute(q.order_by(GenerationRecord.generation).offset(offset).limit(limit)).scalars().all()
            return [dict(r) for r in rows], total

    @_translated
    def front(self, run_id: str) -> list[dict]:
        with self._read() as s:
            rows = s.scalars(select(FrontMember).where(FrontMember.run_id == run_id)
                             .order_by(FrontMember.position)).all()
            return [dict(r.row) for r in rows]


def open_store(url: str | None = None) -> SQLStore:
    """The store at `url` (default: SQLite file smg-runs.sqlite in the working directory)."""
    return SQLStore(url or DEFAULT_DB)

