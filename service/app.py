"""The FastAPI application factory: routers, middleware, error handlers, static mount.

`create_app` snapshots the recipe registry (one typed build route per recipe),
makes the `ModelService` (cache and worker pool), puts the cache-hit fast path
in front of everything (`ServiceApp`) and mounts the viewer at ``/`` after the
``/api`` and ``/healthz`` routes: the package data ``service/static``
(`Settings.static_dir`), found through ``importlib.resources`` wherever the
package is installed. An app without its viewer is an error at creation, never a
silent 404 at ``/``.
"""

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles
from starlette.types import Receive, Scope, Send

import modellib
from modellib import recipes

from .batches import Batches
from .config import Settings, get_settings
from .errors import add_handlers
from .fastpath import CacheHitMiddleware
from .limits import RequestLimits, RequestLimitsMiddleware
from .methods import MethodsMiddleware
from .responses import ModelService
from .routes import batches, health, models
from .routes.recipes import recipe_router

EXPOSED_HEADERS = [
    "ETag",
    "Content-Location",
    "Server-Timing",
    "X-Cache",
    "X-Face-Count",
    "X-Triangle-Count",
    "X-Vertex-Count",
    "Retry-After",
]


class ServiceApp(FastAPI):
    """A FastAPI app whose outermost ASGI layer is ``hits``, the cache-hit fast path
    (`CacheHitMiddleware`, made by `create_app` over `routed`): a hit pays for none of
    FastAPI's and Starlette's own layers (their telemetry, error and exception
    middleware) nor the app's middleware."""

    hits: CacheHitMiddleware

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await self.hits(scope, receive, send)

    async def routed(self, scope: Scope, receive: Receive, send: Send) -> None:
        """FastAPI's own answer: its middleware stack, then the routes."""
        await super().__call__(scope, receive, send)


def create_app(settings: Settings | None = None) -> ServiceApp:
    """A new app over ``settings`` (default: `get_settings()`, from the environment)."""
    settings = settings or get_settings()
    service = ModelService(settings)
    jobs = Batches(settings, service.tiers)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        warming = asyncio.ensure_future(asyncio.to_thread(service.builder.pool.warm))
        # the schema and FastAPI's per-route state (built lazily, ~0.1 s) now, not on
        # the event loop of the first request, where it stalls every other answer
        app.openapi()
        yield
        warming.cancel()
        await jobs.close()
        await service.tiers.close()
        service.close()

    app = ServiceApp(
        title="procmod",
        version=modellib.__version__,
        summary="Procedural 3D models on request, as glTF, OBJ, STL, PLY or USDZ.",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.service = service
    app.state.batches = jobs
    served = [recipes.get(name) for name in recipes.names()]
    app.include_router(health.router)
    app.include_router(recipe_router(served))
    app.include_router(models.router)
    app.include_router(batches.router)
    add_handlers(app)
    limits = RequestLimits(settings.max_body_bytes, settings.read_timeout)
    cors = bool(settings.cors_origins)
    app.hits = CacheHitMiddleware(app.routed, service, served, limits, cors)
    # behind the cache hits, the last added runs first: CORS, methods, limits, the routes
    app.add_middleware(RequestLimitsMiddleware, limits=limits)
    app.add_middleware(MethodsMiddleware, api=app)
    if cors:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Content-Type", "If-None-Match"],
            expose_headers=EXPOSED_HEADERS,
        )
    app.mount("/", viewer_files(settings.static_dir), name="static")
    return app


def viewer_files(directory: Path) -> StaticFiles:
    """The viewer's files in ``directory``, served with ``index.html`` at ``/``.

    Raises `RuntimeError` when ``directory`` has no ``index.html`` (a package
    built without its data, or a wrong ``PROCMOD_STATIC_DIR``).
    """
    if not (directory / "index.html").is_file():
        raise RuntimeError(
            f"the viewer is missing: no index.html in {directory} (PROCMOD_STATIC_DIR; "
            "the package ships it as service/static)"
        )
    return StaticFiles(directory=directory, html=True)
