"""One build per result across replicas, and the tiers a miss goes through.

`Tiers.fetch` is what a miss of the in-process LRU runs: the bytes of that
format from the local folder, then Redis; else the frozen model of the key
(local folder, Redis, or one build under `Flight`), encoded in that format.
A build encodes the format it was asked for and freezes the model, so the
other formats of a key are encoded from it, never built again; everything is
written back to both tiers. One fetch per (key, format) and one model per key
run at a time in a process, so many local waiters are one Redis waiter.

`Flight.run` is the cross-replica single flight (``wave2.md`` §5). Builds are
pure functions of their key, so the lock only saves work: a lost or doubled
lock costs one extra build, never a wrong answer, and everything fails open.

- The owner takes ``pm1:lock:<key>`` (one lock per result, whatever the formats
  asked for) with ``SET NX PX`` and a random
  token, renews it every third of its lifetime while it builds, shares the
  result, releases the lock by compare-and-delete, then publishes on
  ``pm1:done:<key>``. If it dies, the lock expires.
- The others wait: one pattern subscription per process (``pm1:done:*``)
  wakes local futures; each waiter re-checks the shared bytes after
  registering, so no wake-up is lost, and polls with backoff (25 ms to 500 ms)
  while the subscription is down. When the lock is gone without a result they
  try to take it. A deterministic failure (`RejectedParamsError`) is shared
  briefly, so waiters answer the same 422 instead of rebuilding.
- Redis unreachable: build here (`RedisStore.call` answers its default).
"""

import asyncio
import contextlib
import logging
import secrets
import threading
from collections.abc import Awaitable, Callable
from typing import Any

import redis
from redis.exceptions import RedisError

from modellib import export
from modellib.recipes import Recipe

from . import metrics
from .builds import MODEL, Builder, Built, KeyIndex
from .config import Settings
from .errors import RejectedParamsError
from .store import PREFIX, LocalStore, Record, RedisStore

log = logging.getLogger(__name__)

# KEYS[1] the lock, ARGV[1] the token: delete only our own lock
_RELEASE = """if redis.call('get', KEYS[1]) == ARGV[1] then
  return redis.call('del', KEYS[1]) else return 0 end"""
# ARGV[2] the lifetime in ms: extend only our own lock
_RENEW = """if redis.call('get', KEYS[1]) == ARGV[1] then
  return redis.call('pexpire', KEYS[1], ARGV[2]) else return 0 end"""
_POLL_FIRST, _POLL_LAST = 0.025, 0.5
_LISTENING_WAIT = 1.0  # even when subscribed, look again this often
_UNREACHABLE: Any = object()


def lock_key(name: str) -> str:
    return f"{PREFIX}:lock:{name}"


def done_channel(name: str) -> str:
    return f"{PREFIX}:done:{name}"


class Flight:
    """Cross-replica single flight over ``store`` (see the module docstring).

    Parameters
    ----------
    lock_seconds : lifetime of a lock; renewed while its owner builds
    wait_seconds : longest a waiter waits for another replica before it builds itself
    blocking : the builds block the event loop (a Celery worker builds in its own
        thread), so a thread renews the lock meanwhile
    """

    def __init__(
        self, store: RedisStore, lock_seconds: float, wait_seconds: float, blocking: bool = False
    ):
        self.store = store
        self.blocking = blocking
        self.lock_ms = max(1, int(lock_seconds * 1000))
        self.wait_seconds = wait_seconds
        self._release = store.client.register_script(_RELEASE)
        self._renew = store.client.register_script(_RENEW)
        self._waiters: dict[str, set[asyncio.Future[None]]] = {}
        self._listener: asyncio.Task[None] | None = None
        self.listening = False

    async def run(
        self,
        name: str,
        build: Callable[[], Awaitable[Built]],
        recheck: Callable[[], Awaitable[Built | None]],
    ) -> Built:
        """The result ``name`` (a key): ``build()`` here under the lock, or
        what another replica shared (``recheck()``, which may raise its failure).

        ``build`` must share its result before it returns.
        """
        lock_ms = self.lock_ms
        token = secrets.token_hex(16)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.wait_seconds
        delay = _POLL_FIRST
        while True:
            got = await self.store.call(
                lambda r: r.set(lock_key(name), token, nx=True, px=lock_ms), _UNREACHABLE
            )
            if got is _UNREACHABLE:
                return await build()  # Redis down (or refusing): fail open
            if got:
                return await self._own(name, token, lock_ms, build)
            self._listen()
            future = loop.create_future()
            self._waiters.setdefault(name, set()).add(future)
            try:
                found = await recheck()  # after registering: a wake-up cannot slip between
                if found is not None:
                    metrics.FLIGHT_WAITS.inc()
                    return found
                left = await self.store.call(lambda r: r.pttl(lock_key(name)), None)
                if left is None or loop.time() > deadline:
                    return await build()  # Redis gone, or the owner takes too long
                if left == -2:
                    continue  # released (or expired) without a result: take the lock
                wait = _LISTENING_WAIT if self.listening else delay
                if left > 0:
                    wait = min(wait, left / 1000 + 0.05)
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(future, min(wait, max(0.0, deadline - loop.time())))
                delay = min(delay * 2, _POLL_LAST)
            finally:
                self._forget(name, future)
            found = await recheck()
            if found is not None:
                metrics.FLIGHT_WAITS.inc()
                return found

    async def _own(
        self, name: str, token: str, lock_ms: int, build: Callable[[], Awaitable[Built]]
    ) -> Built:
        if self.blocking:
            stop = threading.Event()
            thread = threading.Thread(
                target=self._keep_blocking, args=(name, token, lock_ms, stop), daemon=True
            )
            thread.start()
            renewer = _Stopper(stop)
        else:
            renewer = asyncio.create_task(self._keep(name, token, lock_ms))
        outcome = b"failed"
        try:
            built = await build()
            outcome = b"ok"
            return built
        except RejectedParamsError as error:
            await self.store.put_error(name, error)
            outcome = b"rejected"
            raise
        finally:
            renewer.cancel()
            # released first, then announced: a woken waiter finds the lock gone
            finish = asyncio.ensure_future(self._finish(name, token, outcome))
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.shield(finish)

    async def _finish(self, name: str, token: str, outcome: bytes) -> None:
        await self.store.call(lambda r: self._release(keys=[lock_key(name)], args=[token]), 0)
        await self.store.call(lambda r: r.publish(done_channel(name), outcome), 0)

    async def _keep(self, name: str, token: str, lock_ms: int) -> None:
        """Renew the lock every third of its lifetime while it is ours."""
        while True:
            await asyncio.sleep(lock_ms / 3000)
            kept = await self.store.call(
                lambda r: self._renew(keys=[lock_key(name)], args=[token, lock_ms]), None
            )
            if kept == 0:
                log.info("lock on %s lost while building; building on", name)
                return

    def _keep_blocking(self, name: str, token: str, lock_ms: int, stop: threading.Event) -> None:
        """`_keep` for a build that blocks the loop: a thread with its own client."""
        client = redis.Redis.from_url(
            self.store.url,
            socket_timeout=self.store.timeout,
            socket_connect_timeout=self.store.timeout,
        )
        renew = client.register_script(_RENEW)
        try:
            while not stop.wait(lock_ms / 3000):
                try:
                    if renew(keys=[lock_key(name)], args=[token, lock_ms]) == 0:
                        return
                except (RedisError, OSError):
                    continue  # the lock may expire: only an extra build
        finally:
            client.close()

    def _forget(self, name: str, future: asyncio.Future[None]) -> None:
        waiters = self._waiters.get(name)
        if waiters is not None:
            waiters.discard(future)
            if not waiters:
                del self._waiters[name]

    def _wake(self, name: str | None = None) -> None:
        """Wake the waiters of ``name`` (every waiter when None)."""
        names = list(self._waiters) if name is None else [name]
        for each in names:
            for future in self._waiters.get(each, ()):
                if not future.done():
                    future.set_result(None)

    def _listen(self) -> None:
        if self._listener is None or self._listener.done():
            self._listener = asyncio.create_task(self._subscribe())

    async def _subscribe(self) -> None:
        """One pattern subscription per process, dispatched to local futures;
        resubscribes with backoff after a failure (the waiters poll meanwhile)."""
        client = self.store.connect(socket_timeout=None)
        prefix = done_channel("")
        backoff = 0.1
        try:
            while True:
                pubsub = client.pubsub()
                try:
                    await pubsub.psubscribe(done_channel("*"))
                    self.listening, backoff = True, 0.1
                    self._wake()  # cover the gap before this subscription
                    while True:
                        message = await pubsub.get_message(
                            ignore_subscribe_messages=True, timeout=5.0
                        )
                        if message is not None:
                            channel = message["channel"].decode()
                            self._wake(channel.removeprefix(prefix))
                except (RedisError, OSError, TimeoutError):
                    pass
                finally:
                    self.listening = False
                    with contextlib.suppress(RedisError, OSError, RuntimeError):
                        await pubsub.aclose()
                await asyncio.sleep(backoff)
                backoff = min(backoff * 2, 5.0)
        finally:
            with contextlib.suppress(RedisError, OSError, RuntimeError):
                await client.aclose()

    async def close(self) -> None:
        if self._listener is not None:
            self._listener.cancel()
            with contextlib.suppress(asyncio.CancelledError, RedisError, OSError):
                await self._listener


class _Stopper:
    """`cancel` for a renewing thread, as for the renewing task."""

    def __init__(self, stop: threading.Event):
        self.stop = stop

    def cancel(self) -> None:
        self.stop.set()


class Tiers:
    """The tiers behind the in-process LRU: local folder, Redis, then one build.

    Attributes
    ----------
    local : the `LocalStore`, or None (``PROCMOD_DATA_DIR`` empty)
    shared : the `RedisStore`, or None (no ``PROCMOD_REDIS_URL``)
    flight : the `Flight` over ``shared``, or None
    """

    def __init__(
        self, settings: Settings, builder: Builder, index: KeyIndex, blocking: bool = False
    ):
        self.builder = builder
        self.index = index
        self.local = LocalStore.open(settings)
        self.shared = RedisStore(settings) if settings.redis_url else None
        self.flight = (
            None
            if self.shared is None
            else Flight(self.shared, settings.lock_seconds, 2 * settings.request_timeout, blocking)
        )
        self._inflight: dict[str, asyncio.Future[Built]] = {}
        self._models: dict[str, asyncio.Future[tuple[Built, tuple[str, Built] | None]]] = {}

    @property
    def degraded(self) -> bool:
        """Whether Redis is configured and being skipped."""
        return self.shared is not None and self.shared.degraded

    async def health(self) -> str:
        """``ok``, or ``degraded`` when Redis is configured and unreachable."""
        if self.shared is None:
            return "ok"
        await self.shared.ping()  # skipped while the breaker is open; its trial after
        return "degraded" if self.shared.degraded else "ok"

    async def fetch(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        key: str,
        fmt: export.Format,
        client: str | None = None,
    ) -> Built:
        """The result of ``recipe`` at ``canonical`` as ``fmt``: stored, shared, encoded
        from the stored model, or built (charged to ``client``).

        Raises `RejectedParamsError` as `Builder.build` does.
        """
        self.index.remember(key, recipe.name, canonical)
        name = f"{key}:{fmt.name}"
        task = self._inflight.get(name)
        if task is None:
            task = asyncio.ensure_future(self._fetch(recipe, canonical, key, fmt, client))
            self._inflight[name] = task
            task.add_done_callback(lambda _: self._inflight.pop(name, None))
        return await asyncio.shield(task)

    async def _fetch(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        key: str,
        fmt: export.Format,
        client: str | None,
    ) -> Built:
        name = f"{key}:{fmt.name}"
        built = await self._stored(name)
        if built is not None:
            return built
        frozen, fresh = await self._model(recipe, canonical, key, fmt, client)
        if fresh is not None and fresh[0] == fmt.name:
            return fresh[1]  # the build encoded this format, and kept it
        built = await self.builder.export(frozen, key, fmt, client)
        await self._keep([(name, built)], Record(recipe.name, canonical))
        return built

    async def _stored(self, name: str) -> Built | None:
        """``<key>:<format>`` from the local folder, else Redis (then kept locally)."""
        if self.local is not None:
            built = await asyncio.to_thread(self.local.get, name)
            _count("disk", built)
            if built is not None:
                return built
        if self.shared is None:
            return None
        built = await self.shared.get(name)
        _count("redis", built)
        if built is not None and self.local is not None:
            await asyncio.to_thread(self.local.put, name, built)
        return built

    async def _model(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        key: str,
        fmt: export.Format,
        client: str | None,
    ) -> tuple[Built, tuple[str, Built] | None]:
        """The frozen model of ``key`` (one build per key at a time, here and across
        replicas), and the format this call's build encoded with it, if it built."""
        task = self._models.get(key)
        if task is not None:
            return await asyncio.shield(task)
        task = asyncio.ensure_future(self._make_model(recipe, canonical, key, fmt, client))
        self._models[key] = task
        task.add_done_callback(lambda _: self._models.pop(key, None))
        return await asyncio.shield(task)

    async def _make_model(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        key: str,
        fmt: export.Format,
        client: str | None,
    ) -> tuple[Built, tuple[str, Built] | None]:
        model_name = f"{key}:{MODEL}"
        frozen = await self._stored(model_name)
        if frozen is not None:
            return frozen, None
        record = Record(recipe.name, canonical)
        made: list[tuple[str, Built]] = []

        async def build() -> Built:
            frozen, built = await self.builder.build(recipe, canonical, key, fmt, client)
            made.append((fmt.name, built))
            await self._keep([(f"{key}:{fmt.name}", built), (model_name, frozen)], record)
            return frozen

        if self.flight is None:
            frozen = await build()
        else:
            frozen = await self.flight.run(key, build, lambda: self._shared(model_name, key))
            if not made:
                await self._keep_local([(model_name, frozen)], record)
        return frozen, (made[0] if made else None)

    async def _shared(self, name: str, lock: str) -> Built | None:
        """The shared result, or None; raises the failure another replica shared."""
        built = await self.shared.get(name)
        if built is None:
            error = await self.shared.get_error(lock)
            if error is not None:
                raise error
        return built

    async def _keep(self, results: list[tuple[str, Built]], record: Record) -> None:
        """Keep results (``(<key>:<format>, built)``) here and share them (under Redis's
        size policy)."""
        await self._keep_local(results, record)
        if self.shared is not None:
            for name, built in results:
                await self.shared.put(name, built, record)

    async def _keep_local(self, results: list[tuple[str, Built]], record: Record) -> None:
        if self.local is not None:
            key = results[0][0].partition(":")[0]
            await asyncio.to_thread(self.local.keep, results, key, record)

    async def find(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and canonical parameters behind ``key``: from memory, the local
        folder or Redis; None for a key no tier knows."""
        found = self.index.lookup(key)
        if found is not None:
            return found
        record = None
        if self.local is not None:
            record = await asyncio.to_thread(self.local.get_record, key)
        if record is None and self.shared is not None:
            record = await self.shared.get_record(key)
            if record is not None and self.local is not None:
                await asyncio.to_thread(self.local.put_record, key, record)
        found = None if record is None else record.resolve(key)
        if found is not None:
            self.index.remember(key, found[0].name, found[1])
        return found

    async def close(self) -> None:
        if self.flight is not None:
            await self.flight.close()
        if self.shared is not None:
            await self.shared.close()


def _count(tier: str, found: object) -> None:
    (metrics.CACHE_HITS if found is not None else metrics.CACHE_MISSES).labels(tier).inc()
