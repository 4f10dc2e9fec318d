"""The tiers a model's bytes and key record are kept in, behind the in-process LRU.

A result is named by its content key and format. Three tiers hold it, nearest first:

1. process memory: the `service.cache.ByteLRU` of ready responses (`service.responses`);
2. `LocalStore`: a folder on this machine (``PROCMOD_DATA_DIR``), so a content
   address outlives the process and is shared by the ``--workers`` of one machine;
3. `RedisStore` (``PROCMOD_REDIS_URL``): shared by every replica, with a size
   policy (bytes over ``PROCMOD_REDIS_SHARE_BYTES`` are not shared: the others
   rebuild them from the record) and a TTL on bytes only, so that under
   ``maxmemory-policy volatile-lru`` Redis evicts bytes and locks, never records.

Each tier keeps the same two things: per format, the bytes with the counts of
their `Built` (`pack`), and per key, its `Record` (recipe and canonical
parameters) to rebuild from. Redis is reached through a `Breaker`: a call that
fails (refused, timed out) answers "not there" and, after one timeout or a few
failures, Redis is skipped for a jittered cool-down, then tried again with one
call. No Redis error leaves this module. The key names (``pm1:...``) and the
layout of the folder are versioned, so a change of format moves to new names.
"""

import asyncio
import json
import logging
import os
import random
import tempfile
import time
from collections.abc import Awaitable, Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

import redis.asyncio as aioredis
from redis.asyncio.retry import Retry
from redis.backoff import NoBackoff
from redis.exceptions import RedisError, ResponseError
from redis.exceptions import TimeoutError as RedisTimeoutError

from modellib import recipes
from modellib.recipes import Recipe

from . import metrics
from .builds import Built
from .config import Settings
from .errors import RejectedParamsError

log = logging.getLogger(__name__)
T = TypeVar("T")

PREFIX = "pm1"
ERROR_SECONDS = 60  # a deterministic failure is remembered this long, so waiters answer 422
_META = tuple(f.name for f in fields(Built) if f.name != "body")


def bytes_key(name: str) -> str:
    """Redis key of one result's bytes; ``name`` is ``<key>:<format>``."""
    return f"{PREFIX}:bytes:{name}"


def record_key(key: str) -> str:
    """Redis key of the record behind a content key (no TTL)."""
    return f"{PREFIX}:rec:{key}"


def error_key(name: str) -> str:
    """Redis key of a deterministic failure of ``<key>:<format>`` (short TTL)."""
    return f"{PREFIX}:err:{name}"


def pack(built: Built) -> bytes:
    """``built`` as one value: a JSON line of its counts and timings, then its bytes."""
    meta = {name: getattr(built, name) for name in _META}
    return json.dumps(meta, separators=(",", ":")).encode() + b"\n" + built.body


def unpack(data: bytes | None) -> Built | None:
    """The `Built` of a `pack` value, or None for nothing or a value of another layout."""
    if not data:
        return None
    head, _, body = data.partition(b"\n")
    try:
        meta = json.loads(head)
        return Built(body=body, **{name: meta[name] for name in _META})
    except (ValueError, KeyError, TypeError):
        return None


@dataclass(frozen=True, slots=True)
class Record:
    """What a content key stands for: recipe name and canonical parameters."""

    recipe: str
    params: dict[str, Any]

    def dumps(self) -> bytes:
        return json.dumps(asdict(self), sort_keys=True, separators=(",", ":")).encode()

    @classmethod
    def loads(cls, data: bytes | None) -> "Record | None":
        if not data:
            return None
        try:
            value = json.loads(data)
            return cls(str(value["recipe"]), dict(value["params"]))
        except (ValueError, KeyError, TypeError):
            return None

    def resolve(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and parameters, when they still make ``key`` (same recipe
        version and library version), else None."""
        try:
            recipe = recipes.get(self.recipe)
        except recipes.UnknownRecipeError:
            return None
        return (recipe, self.params) if recipes.model_key(recipe, self.params) == key else None


class LocalStore:
    """A folder of content-addressed files: ``v1/<ab>/<key>.json`` and ``<key>.<format>``.

    Writes go to a temporary name first and are renamed, so readers (other
    processes too) see whole files or none. Model files past ``max_bytes`` are
    pruned, least recently written first; records are small and kept. The
    methods block on the disk: callers run them in a thread.
    """

    def __init__(self, folder: Path, max_bytes: int):
        self.folder = folder
        self.max_bytes = max_bytes
        self._nbytes: int | None = None  # model bytes on disk, counted on first write

    @classmethod
    def open(cls, settings: Settings) -> "LocalStore | None":
        """The store at ``settings.data_dir`` (``~`` expanded), else in a temporary
        folder when that cannot be written, or None when the setting is empty."""
        if not settings.data_dir.strip():
            return None
        fallback = Path(tempfile.gettempdir()) / f"procmod-{os.getuid()}"
        for folder in (Path(settings.data_dir).expanduser(), fallback):
            try:
                (folder / "v1").mkdir(parents=True, exist_ok=True)
                if os.access(folder / "v1", os.W_OK):
                    return cls(folder, settings.data_bytes)
            except OSError:
                continue
        log.warning("no writable folder for the persistent store; running without it")
        return None

    def _path(self, key: str, suffix: str) -> Path:
        return self.folder / "v1" / key[:2] / f"{key}.{suffix}"

    def _read(self, path: Path) -> bytes | None:
        try:
            return path.read_bytes()
        except OSError:
            return None

    def _write(self, path: Path, data: bytes) -> bool:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".", suffix=".tmp")
            with os.fdopen(fd, "wb") as out:
                out.write(data)
            os.replace(temporary, path)
            return True
        except OSError as error:
            log.warning("persistent store: cannot write %s: %s", path.name, error)
            return False

    def get(self, name: str) -> Built | None:
        """The result ``<key>:<format>``, or None."""
        key, _, fmt = name.partition(":")
        return unpack(self._read(self._path(key, fmt)))

    def put(self, name: str, built: Built) -> None:
        """Keep the result ``<key>:<format>`` (pruning old files past the budget)."""
        key, _, fmt = name.partition(":")
        data = pack(built)
        if len(data) > self.max_bytes or not self._write(self._path(key, fmt), data):
            return
        if self._nbytes is None:
            self._nbytes = sum(size for _, size, _ in self._models())
        else:
            self._nbytes += len(data)
        if self._nbytes > self.max_bytes:
            self._prune(int(self.max_bytes * 0.9))

    def keep(self, results: list[tuple[str, Built]], key: str, record: Record) -> None:
        """`put` each ``(name, built)`` of ``key`` and its record: one call, one thread hop."""
        for name, built in results:
            self.put(name, built)
        self.put_record(key, record)

    def get_record(self, key: str) -> Record | None:
        return Record.loads(self._read(self._path(key, "json")))

    def put_record(self, key: str, record: Record) -> None:
        path = self._path(key, "json")
        if not path.exists():
            self._write(path, record.dumps())

    def _models(self) -> list[tuple[float, int, Path]]:
        found = []
        for path in (self.folder / "v1").glob("*/*.*"):
            if path.suffix != ".json" and not path.name.startswith("."):
                try:
                    stat = path.stat()
                except OSError:
                    continue
                found.append((stat.st_mtime, stat.st_size, path))
        return found

    def _prune(self, target: int) -> None:
        models = sorted(self._models())
        total = sum(size for _, size, _ in models)
        for _, size, path in models:
            if total <= target:
                break
            path.unlink(missing_ok=True)
            total -= size
        self._nbytes = total


class Breaker:
    """Closed, open for a jittered cool-down after failures, then one trial call.

    ``failures`` consecutive failures, or one timeout, open it.
    """

    def __init__(self, cooldown: float, failures: int = 3):
        self.cooldown = cooldown
        self.failures = failures
        self._failed = 0
        self._open_until = 0.0
        self._trial = False

    @property
    def closed(self) -> bool:
        return self._open_until == 0.0

    def allow(self) -> bool:
        """Whether to call now: always when closed; once (the trial) after the cool-down."""
        if self._open_until == 0.0:
            return True
        if self._trial or time.monotonic() < self._open_until:
            return False
        self._trial = True
        return True

    def success(self) -> None:
        self._failed = 0
        self._open_until = 0.0
        self._trial = False

    def failure(self, timeout: bool) -> None:
        self._failed += 1
        self._trial = False
        if timeout or self._failed >= self.failures or self._open_until:
            jitter = random.uniform(0.8, 1.2)
            self._open_until = time.monotonic() + self.cooldown * jitter


_TIMEOUTS = (TimeoutError, asyncio.TimeoutError, RedisTimeoutError)


class RedisStore:
    """The shared tier: bytes (with a TTL, size-limited) and records (no TTL) in Redis.

    Every call goes through `call`, which answers its default when Redis is
    down, refusing, or skipped by the breaker.
    """

    def __init__(self, settings: Settings):
        self.url = settings.redis_url
        self.share_bytes = settings.redis_share_bytes
        self.ttl = settings.redis_ttl
        self.timeout = settings.redis_timeout
        self.breaker = Breaker(settings.redis_retry)
        self.client = self.connect()

    def connect(self, **overrides: Any) -> aioredis.Redis:
        """A new client with short timeouts and no retries (the breaker decides)."""
        options: dict[str, Any] = {
            "socket_timeout": self.timeout,
            "socket_connect_timeout": self.timeout,
            "retry": Retry(NoBackoff(), 0),
            "retry_on_error": [],
            **overrides,
        }
        return aioredis.Redis.from_url(self.url, **options)

    @property
    def degraded(self) -> bool:
        """Whether Redis is being skipped (the last calls failed)."""
        return not self.breaker.closed

    async def call(self, op: Callable[[aioredis.Redis], Awaitable[T]], default: T) -> T:
        """``await op(client)``, or ``default`` when Redis is skipped or the call fails.

        A command Redis refuses (out of memory under ``maxmemory``, say) is "not
        shared", not an outage: it answers the default without opening the breaker.
        """
        if not self.breaker.allow():
            return default
        try:
            result = await op(self.client)
        except ResponseError as error:
            self.breaker.success()
            log.info("redis refused a command: %s", error)
            return default
        except (RedisError, OSError, *_TIMEOUTS) as error:
            self.breaker.failure(isinstance(error, _TIMEOUTS))
            metrics.REDIS_ERRORS.inc()
            log.warning("redis unreachable (%s); answering locally", type(error).__name__)
            return default
        self.breaker.success()
        return result

    async def ping(self) -> bool:
        return bool(await self.call(lambda r: r.ping(), False))

    async def get(self, name: str) -> Built | None:
        """The shared result ``<key>:<format>``, or None."""
        return unpack(await self.call(lambda r: r.get(bytes_key(name)), None))

    async def put(self, name: str, built: Built, record: Record) -> bool:
        """Share a result and its record; returns whether the bytes were shared
        (not when over the size policy, or Redis is down)."""
        data = pack(built)
        shared = len(data) <= self.share_bytes
        key = name.partition(":")[0]

        async def write(r: aioredis.Redis) -> bool:
            async with r.pipeline(transaction=True) as pipe:
                if shared:
                    pipe.set(bytes_key(name), data, ex=self.ttl)
                pipe.set(record_key(key), record.dumps())
                await pipe.execute()
            return shared

        return await self.call(write, False)

    async def get_record(self, key: str) -> Record | None:
        return Record.loads(await self.call(lambda r: r.get(record_key(key)), None))

    async def put_error(self, name: str, error: RejectedParamsError) -> None:
        """Remember a deterministic failure briefly, so waiters answer it too."""
        value = json.dumps({"kind": error.kind, "msg": error.msg, "fields": list(error.fields)})
        await self.call(lambda r: r.set(error_key(name), value, ex=ERROR_SECONDS), None)

    async def get_error(self, name: str) -> RejectedParamsError | None:
        data = await self.call(lambda r: r.get(error_key(name)), None)
        if not data:
            return None
        try:
            value = json.loads(data)
            return RejectedParamsError(value["kind"], value["msg"], value["fields"])
        except (ValueError, KeyError, TypeError):
            return None

    async def close(self) -> None:
        try:
            await self.client.aclose()
        except (RedisError, OSError, RuntimeError):
            pass
