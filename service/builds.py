"""The build side: from canonical parameters to encoded model bytes, in a worker pool.

`Builder` re-validates the canonical parameters, rejects a build the face
budget cannot take (before any work when the recipe estimates its faces), and
runs `build_model` in a worker pool of threads or processes, replacing a pool
whose worker died. `KeyIndex` remembers the parameters behind each key asked
for, so that a content address can be rebuilt after its bytes were evicted.
Nothing here knows HTTP: `service.responses` turns a `Built` into answers.
"""

import asyncio
import json
import multiprocessing
import time
from collections import OrderedDict
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from modellib import export, recipes
from modellib.errors import MeshTooLargeError, ParameterError
from modellib.recipes import Recipe, RecipeParams

from . import metrics
from .config import Settings
from .errors import RejectedParamsError, blamed_loc

_INDEX_ENTRIES = 16_384  # key -> parameters, to rebuild an evicted content address


@dataclass(frozen=True, slots=True)
class Built:
    """What a worker returns: the encoded bytes and what it took to make them.

    ``faces`` counts the model's polygons, ``triangles`` those of its fan
    triangulation (a polygon of n corners is n - 2 of them).
    """

    body: bytes
    faces: int
    triangles: int
    vertices: int
    build_ms: float
    encode_ms: float


def build_model(name: str, params: RecipeParams, fmt: str, key: str, face_budget: int) -> Built:
    """Build recipe ``name`` and encode it as ``fmt``; runs in a pool worker.

    Raises `MeshTooLargeError` when the model has more than ``face_budget`` faces.
    """
    recipe = recipes.get(name)
    start = time.perf_counter()
    model = recipe.build(params)
    built = time.perf_counter()
    if model.num_faces > face_budget:
        raise MeshTooLargeError(
            f"faces: the model has {model.num_faces} faces, over the face budget of {face_budget}"
        )
    metadata = {
        "recipe": name,
        "recipe_version": recipe.version,
        "params": params.model_dump(mode="json"),
        "key": key,
        **recipe.measure(params, model),  # size and the recipe's own measures, in metres
    }
    body = export.export(model, fmt, metadata=metadata)
    encoded = time.perf_counter()
    triangles = len(model.corners) - 2 * model.num_faces
    return Built(
        body,
        model.num_faces,
        triangles,
        model.num_vertices,
        (built - start) * 1e3,
        (encoded - built) * 1e3,
    )


class Builder:
    """Face budget and worker pool: `build` turns canonical parameters into a `Built`.

    Attributes
    ----------
    builds : number of builds started (requests that reached the pool), also counted
        in ``procmod_builds_total``
    pool : the running worker pool, or None before the first build and after `close`
    inline : build in the calling thread, blocking it (a Celery worker process is the pool)
    """

    def __init__(self, settings: Settings, inline: bool = False):
        self.face_budget = settings.face_budget
        self.builds = 0
        self.inline = inline
        self.pool: Executor | None = None
        self._pool_kind = settings.build_pool
        self._pool_size = settings.build_workers

    def _executor(self) -> Executor:
        if self.pool is None:
            if self._pool_kind == "process":
                context = multiprocessing.get_context("forkserver")
                context.set_forkserver_preload([__name__])  # workers share the imports
                self.pool = ProcessPoolExecutor(self._pool_size, mp_context=context)
            else:
                self.pool = ThreadPoolExecutor(self._pool_size, thread_name_prefix="procmod-build")
        return self.pool

    def close(self) -> None:
        """Stop the worker pool (running builds finish first); a later build starts a new one."""
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None

    async def build(
        self, recipe: Recipe, canonical: dict[str, Any], key: str, fmt: export.Format
    ) -> Built:
        """Build ``recipe`` at ``canonical`` parameters as ``fmt``, named ``key``.

        Raises `RejectedParamsError` when the parameters cannot be built: over
        the face budget, or rejected by the recipe.
        """
        params = _validate(recipe, canonical)
        self._check_estimate(recipe, params)
        self.builds += 1
        metrics.BUILDS.labels(recipe.name).inc()
        job = (recipe.name, params, fmt.name, key, self.face_budget)
        try:
            with metrics.BUILDS_IN_FLIGHT.track_inprogress():
                built = await self._run(job)
        except MeshTooLargeError as error:
            raise RejectedParamsError("face_budget", str(error)) from None
        except ParameterError as error:
            fields = [error.param] if error.param in recipe.Params.model_fields else []
            raise RejectedParamsError("parameter", str(error), fields) from None
        seconds = (built.build_ms + built.encode_ms) / 1e3
        metrics.BUILD_SECONDS.labels(recipe.name).observe(seconds)
        return built

    async def _run(self, job: tuple[Any, ...]) -> Built:
        if self.inline:
            return build_model(*job)
        loop = asyncio.get_running_loop()
        try:
            return await loop.run_in_executor(self._executor(), build_model, *job)
        except BrokenProcessPool:  # a worker died (e.g. out of memory): start afresh
            self.close()
            return await loop.run_in_executor(self._executor(), build_model, *job)

    def _check_estimate(self, recipe: Recipe, params: RecipeParams) -> None:
        """Reject before any work when the recipe's face estimate is over budget.

        The parameters named are those whose reset to the default lowers the estimate.
        """
        if recipe.estimate_faces is None:
            return
        estimate = recipe.estimate_faces(params)
        if estimate <= self.face_budget:
            return
        defaults = recipe.Params()
        culprits = [
            name
            for name in type(params).model_fields
            if getattr(params, name) != getattr(defaults, name)
            and recipe.estimate_faces(params.model_copy(update={name: getattr(defaults, name)}))
            < estimate
        ]
        named = f"; lower {', '.join(culprits)}" if culprits else ""
        raise RejectedParamsError(
            "face_budget",
            f"the model would have about {estimate} faces, over the face budget of "
            f"{self.face_budget}{named}",
            culprits,
        )


def _validate(recipe: Recipe, canonical: dict[str, Any]) -> RecipeParams:
    try:
        return recipe.params(canonical)
    except ValidationError as error:  # only when rounding crossed a bound
        first = error.errors()[0]
        fields = [str(name) for name in blamed_loc(first)[:1]]
        raise RejectedParamsError(first["type"], first["msg"], fields) from None


class KeyIndex:
    """The recipe and canonical parameters behind the most recent keys asked for."""

    def __init__(self, entries: int = _INDEX_ENTRIES):
        self.entries = entries
        self._params: OrderedDict[str, tuple[str, str]] = OrderedDict()

    def remember(self, key: str, name: str, canonical: dict[str, Any]) -> None:
        """Note that ``key`` is recipe ``name`` at ``canonical`` (the oldest key goes past
        ``entries``)."""
        self._params[key] = (name, json.dumps(canonical))
        self._params.move_to_end(key)
        if len(self._params) > self.entries:
            self._params.popitem(last=False)

    def lookup(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and canonical parameters behind ``key``, or None for a key not seen
        (or whose recipe has since gone or changed version)."""
        found = self._params.get(key)
        if found is None:
            return None
        name, text = found
        try:
            recipe = recipes.get(name)
        except recipes.UnknownRecipeError:
            return None
        canonical = json.loads(text)
        return (recipe, canonical) if recipes.model_key(recipe, canonical) == key else None
