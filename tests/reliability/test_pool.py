"""A build worker killed (as the OOM killer would) never freezes the server.

Real service processes with a process pool: while builds run, ``kill -9`` of a
worker must leave ``/healthz`` answering within 200 ms throughout, and every
waiter must get its model (the build is retried on the new pool) or a 503 with
Retry-After by its timeout: never a 500, never an exception's name. A build
whose worker is killed twice is refused with 503 + Retry-After. The CPU budget
is enforced inside a worker by the pool itself.
"""

import os
import signal
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from processes import metric, wait_until

from service.pool import BuildPool, BuildTimeout

TIMEOUT = 20.0  # the service's request timeout in these tests
#: distinct builds of about a second each (the Luggage's legs, each a leg's work)
BODIES = [{"num_legs": 48 + 2 * i, "leg_length": 0.9, "num_toes": 8} for i in range(3)]
NAMES = ("BrokenProcessPool", "Traceback", "Error:", "Exception")


class Probe:
    """``/healthz`` every 20 ms in a thread, keeping the slowest answer."""

    def __init__(self, base: str):
        self.base = base
        self.slowest = 0.0
        self.failures: list[str] = []
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> "Probe":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=10)

    def _run(self) -> None:
        with httpx.Client(base_url=self.base, timeout=5) as http:
            while not self._stop.wait(0.02):
                start = time.perf_counter()
                try:
                    status = http.get("/healthz").status_code
                except httpx.HTTPError as error:
                    self.failures.append(repr(error))
                    continue
                self.slowest = max(self.slowest, time.perf_counter() - start)
                self.count += 1
                if status != 200:
                    self.failures.append(str(status))


def post(base: str, body: dict) -> tuple[float, httpx.Response]:
    start = time.perf_counter()
    reply = httpx.post(f"{base}/api/recipes/luggage/model", json=body, timeout=TIMEOUT + 30)
    return time.perf_counter() - start, reply


def assert_clean(reply: httpx.Response) -> None:
    assert reply.status_code in (200, 503), (reply.status_code, reply.text)
    if reply.status_code == 503:
        assert int(reply.headers["retry-after"]) >= 1
        assert not any(name in reply.text for name in NAMES), reply.text


def test_a_killed_worker_never_freezes_the_server(server):
    service = server(build_pool="process", build_workers=2, request_timeout=TIMEOUT)
    with Probe(service.base) as probe, ThreadPoolExecutor(len(BODIES)) as clients:
        answers = [clients.submit(post, service.base, body) for body in BODIES]
        workers = wait_until(service.workers, 30, "the build workers start")
        time.sleep(0.5)  # the first builds are running
        os.kill(workers[0], signal.SIGKILL)
        replies = [answer.result() for answer in answers]
        time.sleep(0.3)
    assert probe.failures == [] and probe.count > 20
    assert probe.slowest < 0.2, f"/healthz took {probe.slowest * 1e3:.0f} ms"
    for seconds, reply in replies:
        assert_clean(reply)
        assert seconds < TIMEOUT + 2
    assert sum(reply.status_code == 200 for _, reply in replies) >= 2  # retried on the new pool
    text = service.metrics()
    assert metric(text, "procmod_pool_generations_total") >= 1
    print(f"healthz slowest {probe.slowest * 1e3:.1f} ms over {probe.count} probes")


def test_a_build_that_kills_its_worker_twice_is_503_with_retry_after(server):
    service = server(build_pool="process", build_workers=1, request_timeout=TIMEOUT)
    body = {"num_legs": 64, "leg_length": 1.0, "num_toes": 10, "length": 2.0}
    with ThreadPoolExecutor(1) as client:
        answer = client.submit(post, service.base, body)
        killed: list[int] = []
        for _ in range(2):
            fresh = wait_until(
                lambda: [w for w in service.workers() if w not in killed],
                30,
                "a build worker runs",
            )
            time.sleep(0.3)
            os.kill(fresh[0], signal.SIGKILL)
            killed.append(fresh[0])
        seconds, reply = answer.result()
    assert reply.status_code == 503 and int(reply.headers["retry-after"]) >= 60
    assert_clean(reply)
    assert seconds < TIMEOUT + 2
    again = post(service.base, body)[1]  # poison for a while: refused at once
    assert again.status_code == 503 and "retry-after" in again.headers
    assert httpx.post(f"{service.base}/api/recipes/table/model", json={}).status_code == 200


def _spin(seconds: float) -> int:
    """Burn CPU in Python bytecode for ``seconds`` of process time."""
    end = time.process_time() + seconds
    turns = 0
    while time.process_time() < end:
        turns += 1
    return turns


@pytest.mark.anyio
async def test_the_cpu_budget_stops_a_build_inside_its_worker():
    pool = BuildPool("process", 1, cpu_seconds=0.5, preload=[__name__])
    try:
        assert await pool.run("warm", _spin, 0.05) > 0
        start = time.perf_counter()
        with pytest.raises(BuildTimeout):
            await pool.run("long", _spin, 30.0)
        assert time.perf_counter() - start < 5
        assert await pool.run("after", _spin, 0.05) > 0  # the same worker goes on
        assert pool.replaced == 0
    finally:
        pool.close()


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"
