"""Service settings: one pydantic-settings `Settings`, read from ``PROCMOD_*`` variables.

`get_settings()` reads the environment once; tests build their own `Settings`
and pass it to `service.app.create_app`.
"""

from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

#: The viewer, package data of ``service`` (``service/static``), wherever it is installed.
STATIC_DIR = Path(str(resources.files(__package__) / "static"))


class Settings(BaseSettings):
    """Every knob of the service; each field is also the variable ``PROCMOD_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="PROCMOD_", extra="ignore")

    host: str = Field("127.0.0.1", description="interface uvicorn binds")
    port: int = Field(8000, ge=0, le=65535, description="TCP port")
    workers: int = Field(
        1, ge=1, description="uvicorn worker processes (own memory caches, one persistent store)"
    )
    cache_bytes: int = Field(
        256 * 2**20, ge=0, description="bytes of encoded models kept in the in-process LRU"
    )
    face_budget: int = Field(1_000_000, ge=1, description="most polygon faces one model may have")
    request_timeout: float = Field(
        30.0, gt=0, description="seconds a request waits for a build before 503 + Retry-After"
    )
    max_body_bytes: int = Field(65_536, ge=1, description="largest accepted request body, bytes")
    cors_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list, description="allowed CORS origins, comma-separated ('*' for any)"
    )
    build_pool: Literal["thread", "process"] = Field(
        "process", description="worker pool that runs the builds: process or thread"
    )
    build_workers: int = Field(2, ge=1, description="builds running at once, per uvicorn worker")
    max_queued_builds: int = Field(
        32, ge=0, description="builds waiting for a worker beyond those running (429 above)"
    )
    max_client_builds: int = Field(
        8, ge=1, description="builds one client address may have queued or running (429 above)"
    )
    build_cpu_seconds: float = Field(
        30.0,
        ge=0,
        description="CPU seconds one build may use in a process worker; parameter sets "
        "estimated above it are refused (422); 0: no limit",
    )
    worker_max_builds: int = Field(
        200, ge=0, description="builds a process worker runs before it is replaced (0: never)"
    )
    worker_max_rss: int = Field(
        768 * 2**20,
        ge=0,
        description="resident bytes past which a process worker is replaced after its build "
        "(0: never)",
    )
    read_timeout: float = Field(
        5.0, gt=0, description="seconds a client has to send a request's headers, and its body"
    )
    static_dir: Path = Field(STATIC_DIR, description="directory of the viewer served at /")
    data_dir: str = Field(
        "~/.cache/procmod",
        description="folder of the persistent store (models and key records); a temporary "
        "folder when it cannot be made, none when empty",
    )
    data_bytes: int = Field(
        2 * 2**30, ge=0, description="bytes of model files the persistent store keeps"
    )
    redis_url: str = Field(
        "", description="Redis shared by replicas (cache, single flight, batches); none: local"
    )
    redis_share_bytes: int = Field(
        4 * 2**20, ge=0, description="largest model stored in Redis (larger ones are rebuilt)"
    )
    redis_ttl: int = Field(
        7 * 86400, ge=1, description="seconds model bytes live in Redis (records stay)"
    )
    redis_timeout: float = Field(
        0.5, gt=0, description="seconds a Redis call may take before it counts as down"
    )
    redis_retry: float = Field(
        5.0, gt=0, description="seconds Redis is skipped after it failed, before a retry"
    )
    lock_seconds: float = Field(
        10.0, gt=0, description="lifetime of a build lock in Redis (renewed while building)"
    )
    batch_max_items: int = Field(1000, ge=1, description="most items in one batch (413 above)")
    batch_max_queued: int = Field(
        10_000, ge=1, description="most batch items waiting at once, all batches (429 above)"
    )
    batch_time_limit: float = Field(
        120.0, gt=0, description="seconds one batch build may run on a worker"
    )
    batch_visibility: float = Field(
        600.0,
        gt=0,
        description="seconds before a killed worker's batch builds are handed out again",
    )
    batch_expires: int = Field(86400, ge=1, description="seconds a batch's record is kept")

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _split_origins(cls, value: object) -> object:
        if isinstance(value, str):
            return [origin.strip() for origin in value.split(",") if origin.strip()]
        return value


@lru_cache
def get_settings() -> Settings:
    """The process's settings, read from the environment on first use."""
    return Settings()
