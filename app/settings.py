"""The service's settings: the operator's configuration, read from the environment.

Every limit that protects the host is here, with its environment variable; none of them
can be set by a client (a run spec names no address, no path, no limit of the server).
"""

from __future__ import annotations

from pydantic import AliasChoices, Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings"]


class Settings(BaseSettings):
    """`smg serve`'s and `smg worker`'s configuration (environment variables in brackets)."""

    model_config = SettingsConfigDict(env_prefix="SMG_", frozen=True, populate_by_name=True, extra="ignore")

    db_url: str | None = Field(None, validation_alias=AliasChoices("db_url", "SMG_DB"),
                               description="SQLAlchemy URL of the run store [SMG_DB]; default: SQLite file "
                                           "smg-runs.sqlite in the working folder")
    token: str | None = Field(None, validation_alias=AliasChoices("token", "SMG_API_TOKEN"),
                              description="API token for every mutating endpoint [SMG_API_TOKEN]; unset: none")
    max_evaluations: int = Field(2_000_000, ge=1, description="population × generations per run")
    max_queued: int = Field(100, ge=0, description="queued runs per server (429 beyond)")
    max_request_bytes: int = Field(1_000_000, ge=1024, description="request body size, however framed (413)")
    max_run_memory_mb: int = Field(3072, ge=64, description="a run's estimated worker memory (422 beyond)")
    worker_memory_mb: int | None = Field(4096, ge=256, description="each worker's address-space limit; "
                                                                   "0 or unset: none")
    max_attempts: int = Field(3, ge=1, description="times a run may take its worker down before it is failed")
    dask_scheduler: str | None = Field(None, description="dask.distributed scheduler address for the workers' "
                                                         "evaluations; unset: in the worker process")
    allowed_origins: str = Field("", description="comma-separated extra origins (scheme://host:port) allowed to "
                                                 "call mutating endpoints besides the server's own")
    allowed_hosts: str = Field("", description="comma-separated host names this server answers to besides "
                                               "127.0.0.1, localhost and ::1 (the Host header; DNS rebinding); "
                                               "'*' for any")
    max_runs: int = Field(10_000, ge=1, description="runs stored in all (429 beyond: delete some)")
    max_run_seconds: float = Field(4 * 3600.0, gt=0, description="a run's estimated time on one core (422 beyond)")
    max_generation_seconds: float = Field(60.0, gt=0, description="one generation's estimated time (422 beyond): "
                                                                  "what a cancel or a shutdown may wait")
    max_checkpoint_gb: float = Field(20.0, gt=0, description="what a run's checkpoints may write in all (each "
                                                              "holds the history so far: 422 beyond)")
    max_streams: int = Field(100, ge=1, description="concurrent event streams (/runs/{id}/events; 429 beyond)")
    max_connections: int = Field(200, ge=1, description="concurrent connections uvicorn accepts (503 beyond)")
    docs: bool = Field(False, description="serve the interactive /docs and /redoc pages (they load scripts from a "
                                          "CDN); /openapi.json is always served")

    @field_validator("worker_memory_mb", mode="before")
    @classmethod
    def _zero_is_none(cls, v):
        return None if v in (0, "0", "") else v

    @field_validator("token", "dask_scheduler", "db_url", mode="before")
    @classmethod
    def _empty_is_none(cls, v):
        return None if v == "" else v

    @property
    def origins(self) -> set[str]:
        return {o.strip().rstrip("/") for o in self.allowed_origins.split(",") if o.strip()}

    @property
    def hosts(self) -> set[str]:
        """Host names (no port) the server answers to."""
        return {"127.0.0.1", "localhost", "::1"} | {h.strip().lower() for h in self.allowed_hosts.split(",")
                                                      if h.strip()}

    @classmethod
    def from_env(cls, db_url: str | None = None) -> Settings:
        """The environment's settings, with `db_url` (a command-line --db) taking precedence."""
        return cls(**({"db_url": db_url} if db_url else {}))
