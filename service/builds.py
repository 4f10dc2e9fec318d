"""The build side: from canonical parameters to a built model and its encodings, in a pool.

A result is built once and encoded per format: `build_model` (in a worker)
checks the recipe's estimates, builds, encodes the format asked for and
`freeze` s the model, so that any other format is `export_model` from the frozen
model later, in any process, without building again. The frozen model travels
and is stored as a `Built` under the pseudo-format `MODEL`.

`Builder` admits each job (`service.admission`: bounded queue, per-client share,
abandoned builds dropped before they start) and runs it on the healing
`service.pool.BuildPool` under a CPU budget. Estimates run in the worker, not on
the event loop: a parameter set over the face budget, or whose estimated CPU
time (`estimate_seconds`) is over the budget, is refused before any work with
a 422 naming the parameters whose reset lowers the estimate. `KeyIndex`
remembers the parameters behind each key asked for, so that a content address
can be rebuilt after its bytes were evicted. Nothing here knows HTTP:
`service.responses` turns a `Built` into answers.
"""

import io
import json
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from modellib import Model, export, recipes
from modellib.errors import MeshTooLargeError, ParameterError, ProcModelError
from modellib.recipes import Recipe, RecipeParams

from . import metrics
from .admission import Admission, Ticket
from .config import Settings
from .errors import RejectedParamsError, blamed_loc
from .pool import BuildPool, BuildTimeout

_INDEX_ENTRIES = 16_384  # key -> parameters, to rebuild an evicted content address
MODEL = "model"  # the pseudo-format of a frozen model in the stores


@dataclass(frozen=True)
class Cost:
    """CPU seconds of a build: ``fixed + per_face * estimated faces + sum(per_unit[field] *
    value)`` (the last for steps whose cost is not in faces, such as each leg's)."""

    fixed: float
    per_face: float
    per_unit: dict[str, float] = field(default_factory=dict)


#: Each recipe's `Cost`: an upper bound with a margin of 1.5 or more over its worst
#: case in its schema as measured here (2 cores, ``bench/REPORT.md``: Luggage 1.7 s at
#: 64 legs and 16k faces, egg human 3.9 s at an estimate of 982k faces, human 1.6 s
#: at 485k); `DEFAULT_COST` for the others.
COSTS: dict[str, Cost] = {
    "table": Cost(0.1, 2e-5),
    "chair": Cost(0.1, 2e-5),
    "egg_human": Cost(0.3, 6e-6),
    "human": Cost(0.3, 1.2e-5),
    "luggage": Cost(0.3, 2e-5, {"num_legs": 0.04}),
}
DEFAULT_COST = Cost(0.3, 2e-5)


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


class EstimateRejection(RejectedParamsError):
    """Refused by an estimate, before any build (not counted as a build)."""


def freeze(model: Model, metadata: dict[str, Any]) -> bytes:
    """``model`` (arrays and named selections) and its export ``metadata`` as bytes.

    `thaw` gives back a model whose every export is byte for byte the original's.
    """
    selections = model.selections
    names = list(selections)
    parents = []
    masks = np.zeros((len(names), model.num_faces), dtype=bool)
    for row, selection in enumerate(selections.values()):
        parent = model.named_parent(selection)
        parents.append(None if parent is None else parent.name)
        masks[row] = selection.face_mask()
    head = {"names": names, "parents": parents, "metadata": metadata, "faces": model.num_faces}
    out = io.BytesIO()
    np.savez(
        out,
        head=np.frombuffer(json.dumps(head).encode(), dtype=np.uint8),
        vertices=model.vertices,
        corners=model.corners.astype(np.int32 if model.num_vertices < 2**31 else np.int64),
        offsets=model.offsets,
        masks=np.packbits(masks, axis=1),
    )
    return out.getvalue()


def thaw(data: bytes) -> tuple[Model, dict[str, Any]]:
    """The model and metadata of `freeze` bytes."""
    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        head = json.loads(arrays["head"].tobytes())
        model = Model(arrays["vertices"], arrays["corners"].astype(np.int64), arrays["offsets"])
        masks = np.unpackbits(arrays["masks"], axis=1, count=head["faces"]).astype(bool)
    for name, parent, mask in zip(head["names"], head["parents"], masks, strict=True):
        (model.root if parent is None else model.selection(parent)).where(mask, name)
    return model, head["metadata"]


def estimate_seconds(recipe: Recipe, params: RecipeParams) -> float | None:
    """CPU seconds the build of ``params`` would take (`COSTS`), None without a face estimate."""
    if recipe.estimate_faces is None:
        return None
    cost = COSTS.get(recipe.name, DEFAULT_COST)
    units = sum(rate * getattr(params, name) for name, rate in cost.per_unit.items())
    return cost.fixed + cost.per_face * recipe.estimate_faces(params) + units


def _culprits(recipe: Recipe, params: RecipeParams, estimate: Any, value: float) -> list[str]:
    """The changed fields whose reset to the default lowers ``estimate(params)``."""
    defaults = recipe.Params()
    return [
        name
        for name in type(params).model_fields
        if getattr(params, name) != getattr(defaults, name)
        and estimate(params.model_copy(update={name: getattr(defaults, name)})) < value
    ]


def check_estimates(
    recipe: Recipe, params: RecipeParams, face_budget: int, cpu_seconds: float
) -> None:
    """Refuse (`EstimateRejection`) a build over the face budget or the CPU budget by
    the recipe's estimates, naming the parameters to lower."""
    if recipe.estimate_faces is None:
        return
    faces = recipe.estimate_faces(params)
    if faces > face_budget:
        culprits = _culprits(recipe, params, recipe.estimate_faces, faces)
        named = f"; lower {', '.join(culprits)}" if culprits else ""
        raise EstimateRejection(
            "face_budget",
            f"the model would have about {faces} faces, over the face budget of "
            f"{face_budget}{named}",
            culprits,
        )
    seconds = estimate_seconds(recipe, params)
    if cpu_seconds > 0 and seconds is not None and seconds > cpu_seconds:

        def cost(p: RecipeParams) -> float:
            return estimate_seconds(recipe, p) or 0.0

        culprits = _culprits(recipe, params, cost, seconds)
        named = f"; lower {', '.join(culprits)}" if culprits else ""
        raise EstimateRejection(
            "cpu_budget",
            f"the build would take about {seconds:.1f} s of CPU, over the budget of "
            f"{cpu_seconds:g} s{named}",
            culprits,
        )


def _counts(model: Model) -> tuple[int, int, int]:
    return model.num_faces, len(model.corners) - 2 * model.num_faces, model.num_vertices


def build_model(
    name: str, params: RecipeParams, fmt: str, key: str, face_budget: int, cpu_seconds: float
) -> tuple[Built, Built]:
    """Build recipe ``name``: the frozen model and its encoding as ``fmt``; runs in a worker.

    Raises `EstimateRejection` before building when an estimate is over budget,
    `MeshTooLargeError` when the model has more than ``face_budget`` faces.
    """
    recipe = recipes.get(name)
    check_estimates(recipe, params, face_budget, cpu_seconds)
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
    frozen = freeze(model, metadata)
    build_ms = (built - start) * 1e3
    counts = _counts(model)
    return (
        Built(frozen, *counts, build_ms, (time.perf_counter() - encoded) * 1e3),
        Built(body, *counts, build_ms, (encoded - built) * 1e3),
    )


def export_model(frozen: Built, fmt: str) -> Built:
    """Encode a frozen model as ``fmt`` (no build); runs in a worker."""
    start = time.perf_counter()
    model, metadata = thaw(frozen.body)
    body = export.export(model, fmt, metadata=metadata)
    encode_ms = (time.perf_counter() - start) * 1e3
    return Built(body, frozen.faces, frozen.triangles, frozen.vertices, 0.0, encode_ms)


class Builder:
    """Admission, estimates and worker pool: `build` and `export` make `Built` results.

    Attributes
    ----------
    builds : number of builds run (estimates passed), also counted in ``procmod_builds_total``
    exports : number of encodings made from a frozen model (no build)
    admission : the `Admission` in front of the pool (bounded queue, per-client share)
    pool : the `BuildPool` (healing, recycled, CPU-bounded workers)
    inline : build in the calling thread, blocking it (a Celery worker process is the pool)
    """

    def __init__(self, settings: Settings, inline: bool = False):
        self.face_budget = settings.face_budget
        self.cpu_seconds = settings.build_cpu_seconds
        self.builds = 0
        self.exports = 0
        self.inline = inline
        self.admission = Admission(
            settings.build_workers, settings.max_queued_builds, settings.max_client_builds
        )
        self.pool = BuildPool(
            settings.build_pool,
            settings.build_workers,
            cpu_seconds=settings.build_cpu_seconds,
            max_tasks=settings.worker_max_builds,
            max_rss=settings.worker_max_rss,
            preload=[__name__],
        )

    def close(self) -> None:
        """Stop the worker pool (running builds finish first); a later build starts a new one."""
        self.pool.close()

    async def build(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        key: str,
        fmt: export.Format,
        client: str | None = None,
    ) -> tuple[Built, Built]:
        """Build ``recipe`` at ``canonical`` parameters: the frozen model and ``fmt``'s bytes.

        ``client`` (its address) is charged for the build; None (a batch item) is
        neither limited nor abandoned. Raises `RejectedParamsError` when the
        parameters cannot be built (over a budget, rejected by the recipe, or a
        library error the build met, such as a threshold not reached: each
        deterministic for the parameters),
        `BusyError`, `BuildAbandonedError` and `BuildCrashedError`.
        """
        params = _validate(recipe, canonical)
        job = (recipe.name, params, fmt.name, key, self.face_budget, self.cpu_seconds)
        try:
            frozen, built = await self._run(key, client, build_model, job)
        except EstimateRejection as error:
            raise RejectedParamsError(error.kind, error.msg, error.fields) from None
        except MeshTooLargeError as error:
            self._count(recipe)
            raise RejectedParamsError("face_budget", str(error)) from None
        except ParameterError as error:
            self._count(recipe)
            fields = [error.param] if error.param in recipe.Params.model_fields else []
            raise RejectedParamsError("parameter", str(error), fields) from None
        except ProcModelError as error:  # the recipe could not build these parameters
            self._count(recipe)
            named = str(error).partition(":")[0]
            fields = [named] if named in recipe.Params.model_fields else []
            raise RejectedParamsError("build", str(error), fields) from None
        except BuildTimeout as error:
            self._count(recipe)
            raise RejectedParamsError(
                "cpu_budget",
                f"the build took more than its CPU budget of {error.seconds:g} s; "
                "lower the level of detail",
            ) from None
        self._count(recipe)
        seconds = (built.build_ms + built.encode_ms) / 1e3
        metrics.BUILD_SECONDS.labels(recipe.name).observe(seconds)
        self.admission.took(seconds)
        return frozen, built

    async def export(
        self, frozen: Built, key: str, fmt: export.Format, client: str | None = None
    ) -> Built:
        """Encode the frozen model of ``key`` as ``fmt`` in the pool (no build)."""
        built = await self._run(key, client, export_model, (frozen, fmt.name))
        self.exports += 1
        return built

    def _count(self, recipe: Recipe) -> None:
        self.builds += 1
        metrics.BUILDS.labels(recipe.name).inc()

    async def _run(self, key: str, client: str | None, fn: Any, job: tuple[Any, ...]) -> Any:
        if self.inline:
            return fn(*job)
        ticket: Ticket = self.admission.admit(key, client)
        try:
            await ticket.start()
            with metrics.BUILDS_IN_FLIGHT.track_inprogress():
                return await self.pool.run(key, fn, *job)
        finally:
            ticket.release()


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
