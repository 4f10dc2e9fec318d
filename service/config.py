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
    workers: int = Field(1, ge=1, description="uvicorn worker processes (each has its own cache)")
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
    static_dir: Path = Field(STATIC_DIR, description="directory of the viewer served at /")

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
