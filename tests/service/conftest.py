"""Service fixtures: an app over test settings, an httpx client, and test recipes.

``crate`` and ``slab`` are small box recipes registered for the duration of a
test (before the app is made, so they get typed routes). ``crate`` counts its
builds, can be made slow, and estimates its faces; ``slab`` has no estimate, so
the face budget is checked after its build.
"""

import threading
import time
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import AbstractAsyncContextManager, asynccontextmanager

import httpx
import pytest
from fastapi import FastAPI
from pydantic import model_validator

from modellib import Model, recipes
from modellib.errors import ParameterError
from modellib.recipes import RecipeParams, param
from service.app import create_app
from service.config import Settings

BUILDS = {"crate": 0}
_LOCK = threading.Lock()


class CrateParams(RecipeParams):
    size: float = param(1.0, ge=0.1, le=10.0, description="Side", unit="m", step=0.1)
    cells: int = param(2, ge=1, le=64, description="Cells per side", step=1)
    lid: float = param(0.2, ge=0.0, le=1.0, description="Lid thickness ratio", step=0.05)
    delay: float = param(0.0, ge=0.0, le=5.0, description="Seconds to stall", unit="s", step=0.1)

    @model_validator(mode="after")
    def _lid_has_room(self) -> "CrateParams":
        if self.lid * self.size > 5.0:
            raise ParameterError("lid", "lid × size must be at most 5 m")
        return self


class SlabParams(RecipeParams):
    cells: int = param(1, ge=1, le=200, description="Cells per side", step=1)
    levels: int = param(0, ge=0, le=24, description="Subdivision levels", step=1)


def build_crate(p: CrateParams) -> Model:
    """A box of cells with its top named ``lid``."""
    with _LOCK:
        BUILDS["crate"] += 1
    time.sleep(p.delay)
    model = Model.box(size=(p.size,) * 3, cells=(p.cells,) * 3)
    body = model.select(name="body")
    body.select(y=(1.0 - p.lid, 1.0), name="lid")
    return model


def build_slab(p: SlabParams) -> Model:
    """A flat slab, optionally subdivided (MeshTooLargeError past 2M faces)."""
    model = Model.box(size=(1.0, 0.1, 1.0), cells=(p.cells, 1, p.cells))
    model.select(name="slab")
    model.subdivide(levels=p.levels)
    return model


@pytest.fixture
def test_recipes() -> Iterator[dict[str, int]]:
    """Register ``crate`` and ``slab`` for one test; yields the fresh build count."""
    BUILDS["crate"] = 0
    recipes.register(
        name="crate",
        title="Crate",
        version=1,
        params=CrateParams,
        estimate_faces=lambda p: 6 * p.cells**2,
    )(build_crate)
    recipes.register(name="slab", title="Slab", version=1, params=SlabParams)(build_slab)
    yield BUILDS
    recipes.unregister("crate")
    recipes.unregister("slab")


TEST_SETTINGS = {
    "face_budget": 20_000,
    "max_body_bytes": 4096,
    "request_timeout": 60.0,
    "cache_bytes": 8 * 2**20,
    "build_pool": "thread",  # builds see the test recipes
    # one test client fires dozens of distinct builds at once: the admission limits
    # are tested on their own (tests/reliability)
    "max_queued_builds": 1000,
    "max_client_builds": 1000,
}


@pytest.fixture
def settings() -> Settings:
    """Test settings: a thread pool and small limits."""
    return Settings(**TEST_SETTINGS)


@pytest.fixture
def app(test_recipes: dict[str, int], settings: Settings) -> Iterator[FastAPI]:
    app = create_app(settings)
    yield app
    app.state.service.close()


@pytest.fixture
def make_client(
    test_recipes: dict[str, int],
) -> Callable[..., AbstractAsyncContextManager[tuple[FastAPI, httpx.AsyncClient]]]:
    """``async with make_client(**setting_overrides) as (app, client)``: another app."""

    @asynccontextmanager
    async def make(**overrides: object) -> AsyncIterator[tuple[FastAPI, httpx.AsyncClient]]:
        app = create_app(Settings(**{**TEST_SETTINGS, **overrides}))
        try:
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
                yield app, client
        finally:
            app.state.service.close()

    return make


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
async def client(app: FastAPI) -> AsyncIterator[httpx.AsyncClient]:
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
        yield client
