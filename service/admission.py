"""Bounded work: admission to the build queue, worker slots, and abandoned builds.

`Admission` is our own FIFO in front of the worker pool (``wave2.md`` §7): a build
is submitted to the pool only under a slot, so the pool's own queue stays empty
and "not yet started" means "still in our queue". On the event loop, without
awaiting:

- `Admission.admit` refuses a new build with `BusyError` (a 429 with Retry-After)
  when the running and queued builds reach ``workers + max_queued``, or when the
  client (its address) already has ``max_per_client`` of them; else it returns a
  `Ticket` that holds a slot or waits in line for one.
- `Admission.waiting` counts the requests waiting for a result key. When the last
  one leaves (its timeout, or its client hung up), a build of that key still in
  line is abandoned: it leaves the queue and never runs (`BuildAbandonedError`).
  A build with no client (a batch item) is never abandoned and never refused.

Retry-After is the time the queue ahead would take: queued builds times the mean
build time over the workers, at least one second.
"""

import asyncio
import math
from collections import Counter, deque
from collections.abc import Iterator
from contextlib import contextmanager

from . import metrics
from .errors import BuildAbandonedError, BusyError

_MEAN_WEIGHT = 0.2  # of each new build time in the running mean


class Ticket:
    """One admitted build: a slot, or a place in line for one; `release` when done."""

    def __init__(self, admission: "Admission", key: str, client: str | None):
        self.admission = admission
        self.key = key
        self.client = client
        self.waiter: asyncio.Future[None] | None = None
        self.running = False
        self.released = False

    @property
    def queued(self) -> bool:
        return self.waiter is not None and not self.waiter.done()

    async def start(self) -> None:
        """Wait for the slot; raises `BuildAbandonedError` if abandoned meanwhile."""
        if self.waiter is not None:
            try:
                await self.waiter
            except asyncio.CancelledError:
                self.abandon()
                raise
        self.running = True

    def abandon(self) -> None:
        """Leave the line (nothing happens once the slot is given)."""
        if self.queued:
            self.waiter.set_exception(BuildAbandonedError())
            self.release()

    def release(self) -> None:
        """Give the slot (or the place in line) back; idempotent."""
        if not self.released:
            self.released = True
            self.admission._release(self)


class Admission:
    """Admission limits and slots for ``workers`` builds at once (see the module docstring).

    Attributes
    ----------
    running, queued : builds holding a slot, and builds in line for one
    refused, abandoned : counts of 429s answered and of queued builds dropped
    mean_seconds : running mean of a build's time, for Retry-After
    """

    def __init__(self, workers: int, max_queued: int, max_per_client: int):
        self.workers = workers
        self.max_queued = max_queued
        self.max_per_client = max_per_client
        self.running = 0
        self.refused = 0
        self.abandoned = 0
        self.mean_seconds = 1.0
        self._line: deque[Ticket] = deque()
        self._per_client: Counter[str] = Counter()
        self._waiters: Counter[str] = Counter()
        self._in_line: dict[str, set[Ticket]] = {}

    @property
    def queued(self) -> int:
        return sum(1 for ticket in self._line if ticket.queued)

    def retry_after(self, ahead: int | None = None) -> int:
        """Seconds until the builds ahead are likely done (at least 1)."""
        ahead = len(self._line) + 1 if ahead is None else ahead
        return max(1, math.ceil(ahead * self.mean_seconds / self.workers))

    def admit(self, key: str, client: str | None) -> Ticket:
        """A `Ticket` for a new build of ``key`` asked for by ``client`` (None: internal).

        Raises `BusyError` when the queue or the client's share is full, and
        `BuildAbandonedError` when nobody waits for ``key`` any more.
        """
        if client is not None:
            if not self._waiters[key]:
                self._waiters.pop(key, None)
                raise BuildAbandonedError()
            queued = len(self._line)
            if self.running + queued >= self.workers + self.max_queued:
                self.refused += 1
                metrics.BUILDS_REFUSED.inc()
                raise BusyError(
                    self.retry_after(),
                    f"busy: {self.running} builds running and {queued} queued, the limit; "
                    "retry later",
                )
            if self._per_client[client] >= self.max_per_client:
                self.refused += 1
                metrics.BUILDS_REFUSED.inc()
                raise BusyError(
                    self.retry_after(),
                    f"busy: this client has {self._per_client[client]} builds queued or "
                    f"running, the limit of {self.max_per_client}; retry when they are done",
                )
            self._per_client[client] += 1
        ticket = Ticket(self, key, client)
        if self.running < self.workers and not self._line:
            self.running += 1
            ticket.running = True
        else:
            ticket.waiter = asyncio.get_running_loop().create_future()
            self._line.append(ticket)
            if client is not None:
                self._in_line.setdefault(key, set()).add(ticket)
        return ticket

    def _release(self, ticket: Ticket) -> None:
        if ticket.client is not None:
            self._per_client[ticket.client] -= 1
            if self._per_client[ticket.client] <= 0:
                del self._per_client[ticket.client]
        self._unlist(ticket)
        waiter = ticket.waiter
        if waiter is not None and not waiter.done():
            waiter.cancel()  # released while in line: leave it
        held = ticket.running or (
            waiter is not None and not waiter.cancelled() and waiter.exception() is None
        )
        if held:
            self._hand_on()
            return
        if waiter is not None and isinstance(waiter.exception(), BuildAbandonedError):
            self.abandoned += 1
            metrics.BUILDS_ABANDONED.inc()
        self._line = deque(t for t in self._line if t.queued)

    def _unlist(self, ticket: Ticket) -> None:
        listed = self._in_line.get(ticket.key)
        if listed is not None:
            listed.discard(ticket)
            if not listed:
                del self._in_line[ticket.key]

    def _hand_on(self) -> None:
        """Give the freed slot to the first ticket still in line."""
        while self._line:
            ticket = self._line.popleft()
            if ticket.queued:
                self._unlist(ticket)
                ticket.waiter.set_result(None)
                return
        self.running -= 1

    def took(self, seconds: float) -> None:
        """Note one build's time in the running mean."""
        self.mean_seconds += _MEAN_WEIGHT * (seconds - self.mean_seconds)

    @contextmanager
    def waiting(self, key: str) -> Iterator[None]:
        """Count one request waiting for ``key``; the last to leave abandons a queued build."""
        self._waiters[key] += 1
        try:
            yield
        finally:
            self._waiters[key] -= 1
            if self._waiters[key] <= 0:
                del self._waiters[key]
                for ticket in list(self._in_line.get(key, ())):
                    ticket.abandon()
