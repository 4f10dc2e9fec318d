"""A worker pool that heals without blocking, recycles its workers and bounds their CPU time.

`BuildPool` owns one executor at a time, stamped with a generation (``wave2.md`` §7).
When a worker dies abruptly, a `ProcessPoolExecutor` fails every running build
with `BrokenProcessPool` and can never be used again; the first failure seen in a
generation replaces the executor at once, on the event loop but without waiting:
the old one is shut down in a thread (``wait=False``, ``cancel_futures=True``),
and the new one spawns its workers on demand. Each failed build is retried once
on the new generation (builds are pure); a key whose build broke two generations
is poison, refused for `POISON_SECONDS` with `BuildCrashedError` (a 503).

Recycling: every task reports its worker's pid, the tasks that worker has run and
its resident memory; past ``max_tasks`` or ``max_rss`` the whole generation is
retired the same way (its running builds finish in the old workers). This is done
here rather than with ``max_tasks_per_child``, which hangs on Python 3.11-3.13
(CPython gh-115634) and strands work after ``shutdown(wait=False)``.

CPU time: each task runs under ``setitimer(ITIMER_PROF, cpu_seconds)`` (process CPU
time, reset per task), whose SIGPROF raises `BuildTimeout` in the worker between
bytecodes; ``RLIMIT_CPU`` is set once to a lifetime bound as the backstop for a
long C call (the kernel kills the worker, which shows as a broken pool). After
each task the worker collects garbage and hands freed heap back to the system
(``malloc_trim``), so its resident size follows its current model, not its peak;
the imports are frozen out of the collector (``gc.freeze``), so that costs microseconds.

Only process pools are bounded and healed; a thread pool (tests, and recipes
registered at run time) runs the same tasks without the limits.
"""

import asyncio
import ctypes
import gc
import logging
import math
import multiprocessing
import os
import resource
import signal
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import partial
from typing import Any

from . import metrics
from .errors import BuildCrashedError

log = logging.getLogger(__name__)

POISON_SECONDS = 300.0  # a key that broke two generations is refused this long
_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096
_LIFETIME_SLACK = 120  # CPU seconds a worker may spend beyond its tasks' budgets


class BuildTimeout(Exception):
    """A build used more CPU seconds than its budget (raised in the worker)."""

    def __init__(self, seconds: float):
        super().__init__(seconds)
        self.seconds = seconds


@dataclass(frozen=True, slots=True)
class Outcome:
    """What a worker sends back with a result: who ran it and what it holds now."""

    result: Any
    pid: int
    tasks: int
    rss: int  # resident bytes after the task


_state: dict[str, Any] = {"tasks": 0, "budget": 0.0, "worker": False}
_libc: Any = None


def _on_sigprof(signum: int, frame: Any) -> None:
    raise BuildTimeout(_state["budget"])


def init_worker(lifetime_cpu: int | None) -> None:
    """Pool initializer: the SIGPROF handler, and ``RLIMIT_CPU`` at ``lifetime_cpu``."""
    global _libc
    signal.signal(signal.SIGPROF, _on_sigprof)
    if lifetime_cpu:
        used = resource.getrusage(resource.RUSAGE_SELF)
        limit = int(used.ru_utime + used.ru_stime) + lifetime_cpu
        _soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
        if hard == resource.RLIM_INFINITY or hard > limit:
            resource.setrlimit(resource.RLIMIT_CPU, (limit, limit))
    try:
        _libc = ctypes.CDLL("libc.so.6")
    except OSError:  # not glibc: no trim
        _libc = None
    _state["worker"] = True
    gc.collect()
    gc.freeze()  # the imports are for life: each task's collection scans only its own objects


def resident_bytes() -> int:
    """This process's resident set size, from ``/proc/self/statm`` (0 where absent)."""
    try:
        with open("/proc/self/statm", "rb") as statm:
            return int(statm.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        return 0


def run_task(fn: Callable[..., Any], args: tuple[Any, ...], cpu_seconds: float) -> Outcome:
    """Run ``fn(*args)`` in a worker under a CPU budget (no budget when 0)."""
    _state["tasks"] += 1
    _state["budget"] = cpu_seconds
    if cpu_seconds > 0:
        signal.setitimer(signal.ITIMER_PROF, cpu_seconds)
    try:
        result = fn(*args)
    finally:
        if cpu_seconds > 0:
            signal.setitimer(signal.ITIMER_PROF, 0)
        if _state["worker"]:  # a process worker: give the model's memory back now
            gc.collect()
            if _libc is not None:
                _libc.malloc_trim(0)
    return Outcome(result, os.getpid(), _state["tasks"], resident_bytes())


class BuildPool:
    """One executor at a time; `run` submits, heals, retries once and recycles.

    Parameters
    ----------
    kind : "process" or "thread"
    workers : tasks at once (the caller submits no more than this: see `service.admission`)
    cpu_seconds : CPU budget of one task in a process worker (0: none)
    max_tasks : tasks one process worker runs before its generation is retired (0: no limit)
    max_rss : resident bytes past which a process worker's generation is retired (0: none)
    preload : modules the forkserver imports once, so that workers start warm
    """

    def __init__(
        self,
        kind: str,
        workers: int,
        *,
        cpu_seconds: float = 0.0,
        max_tasks: int = 0,
        max_rss: int = 0,
        preload: Sequence[str] = (),
    ):
        self.kind = kind
        self.workers = workers
        self.cpu_seconds = cpu_seconds if kind == "process" else 0.0
        self.max_tasks = max_tasks
        self.max_rss = max_rss
        self.preload = list(preload)
        self.generation = 0
        self.executor: Executor | None = None
        self.replaced = 0  # generations replaced after a failure
        self.retired = 0  # generations retired by age or memory
        self._poison: dict[str, float] = {}
        self._lock = threading.Lock()

    def _new_executor(self) -> Executor:
        if self.kind != "process":
            return ThreadPoolExecutor(self.workers, thread_name_prefix="procmod-build")
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload([__name__, *self.preload])
        lifetime = None
        if self.cpu_seconds > 0:
            tasks = self.max_tasks or 1000
            lifetime = math.ceil(tasks * (self.cpu_seconds + 1)) + _LIFETIME_SLACK
        return ProcessPoolExecutor(
            self.workers, mp_context=context, initializer=init_worker, initargs=(lifetime,)
        )

    def _current(self) -> tuple[int, Executor]:
        with self._lock:  # `warm` runs in a thread
            if self.executor is None:
                self.executor = self._new_executor()
            return self.generation, self.executor

    def replace(self, generation: int, retire: bool = False) -> None:
        """Start generation ``generation + 1`` unless it has started (never blocks).

        The old executor is shut down in a thread, without waiting for its builds:
        a broken one has failed them all already, a retired one lets them finish.
        """
        if generation != self.generation:
            return
        old, self.executor = self.executor, None
        self.generation += 1
        if retire:
            self.retired += 1
        else:
            self.replaced += 1
        metrics.POOL_GENERATIONS.labels("retired" if retire else "broken").inc()
        if old is not None:
            shutdown = partial(old.shutdown, wait=False, cancel_futures=not retire)
            try:
                asyncio.get_running_loop().run_in_executor(None, shutdown)
            except RuntimeError:  # no loop (closing): shut down here, still without waiting
                shutdown()

    def poisoned(self, key: str) -> float:
        """Seconds ``key`` is still refused (0 when it is not poison)."""
        until = self._poison.get(key)
        if until is None:
            return 0.0
        left = until - time.monotonic()
        if left <= 0:
            del self._poison[key]
            return 0.0
        return left

    async def run(self, key: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` in a worker, for the result named ``key``.

        Raises `BuildCrashedError` when the build broke two generations (or is
        poison), and whatever ``fn`` raises (`BuildTimeout` over the CPU budget).
        """
        left = self.poisoned(key)
        if left:
            raise BuildCrashedError(max(1, math.ceil(left)))
        for _attempt in range(2):
            generation, executor = self._current()
            try:
                future = await self._submit(executor, fn, args)
                outcome: Outcome = await asyncio.wrap_future(future)
            except RuntimeError as error:  # BrokenProcessPool, or submitted after a shutdown
                if not isinstance(error, BrokenProcessPool) and "shutdown" not in str(error):
                    raise
                log.warning("build pool generation %d broke; replacing it", generation)
                self.replace(generation)
                continue
            self._account(generation, outcome)
            return outcome.result
        self._poison[key] = time.monotonic() + POISON_SECONDS
        raise BuildCrashedError(math.ceil(POISON_SECONDS))

    async def _submit(self, executor: Executor, fn: Callable[..., Any], args: tuple) -> Any:
        """``executor.submit`` in a thread for a process pool: a submit may spawn a worker
        (and, the first time, the forkserver with its imports), which must not block
        the event loop."""
        if self.kind != "process":
            return executor.submit(run_task, fn, args, self.cpu_seconds)
        return await asyncio.to_thread(executor.submit, run_task, fn, args, self.cpu_seconds)

    def warm(self) -> None:
        """Start the forkserver and a worker now (blocking: call it in a thread)."""
        if self.kind == "process":
            _generation, executor = self._current()
            try:
                executor.submit(run_task, os.getpid, (), 0.0).result(timeout=120)
            except Exception as error:  # a later build will try again
                log.warning("the build pool did not warm up: %s", error)

    def _account(self, generation: int, outcome: Outcome) -> None:
        """Retire the generation whose worker ran too many tasks or holds too much."""
        if self.kind != "process":
            return
        old = self.max_tasks and outcome.tasks >= self.max_tasks
        big = self.max_rss and outcome.rss > self.max_rss
        if old or big:
            why = f"{outcome.tasks} tasks" if old else f"{outcome.rss / 2**20:.0f} MiB resident"
            log.info("retiring pool generation %d (worker %d: %s)", generation, outcome.pid, why)
            self.replace(generation, retire=True)

    def pids(self) -> list[int]:
        """The current generation's worker processes (for tests and metrics)."""
        processes = getattr(self.executor, "_processes", None) or {}
        return list(processes)

    def close(self, wait: bool = True) -> None:
        """Stop the executor (queued tasks are cancelled); a later `run` starts a new one."""
        if self.executor is not None:
            executor, self.executor = self.executor, None
            self.generation += 1
            executor.shutdown(wait=wait, cancel_futures=True)
