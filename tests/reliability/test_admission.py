"""Bounded work: a full queue answers 429 fast, per client too; abandoned builds never run.

Real service processes, one build worker, builds of about a second (Luggage legs):
queued plus running builds past the limit, or past a client's share (clients are
told apart by address: 127.0.0.1 and 127.0.0.2), answer 429 with Retry-After
within 100 ms; a flood of distinct builds whose clients hang up leaves the queue
(never built), so a cheap build right after is served within 2 s of the build
that was running when they came.
"""

import time
from concurrent.futures import ThreadPoolExecutor

import httpx
from processes import metric, wait_until

URL = "/api/recipes/luggage/model"


def slow(i: int) -> dict:
    """A distinct Luggage of about a second."""
    return {"num_legs": 40, "leg_length": 0.5 + 0.01 * i, "num_toes": 6}


def client(base: str, address: str = "127.0.0.1", timeout: float = 60) -> httpx.Client:
    transport = httpx.HTTPTransport(local_address=address)
    return httpx.Client(base_url=base, transport=transport, timeout=timeout)


def post(base: str, body: dict, address: str = "127.0.0.1", timeout: float = 60):
    with client(base, address, timeout) as http:
        start = time.perf_counter()
        try:
            reply = http.post(URL, json=body)
        except httpx.TimeoutException:
            return time.perf_counter() - start, None
        return time.perf_counter() - start, reply


def test_a_full_queue_answers_429_with_retry_after_within_100_ms(server):
    service = server(build_pool="process", build_workers=1, max_queued_builds=2)
    with ThreadPoolExecutor(3) as pool:
        running = [pool.submit(post, service.base, slow(i)) for i in range(3)]
        time.sleep(1.0)  # one runs, two wait in line
        latencies = []
        for i in range(5):
            seconds, reply = post(service.base, slow(10 + i))
            assert reply.status_code == 429, reply.text
            assert int(reply.headers["retry-after"]) >= 1
            latencies.append(seconds)
        other = post(service.base, slow(20), address="127.0.0.2")[1]
        assert other.status_code == 429  # the queue is full for everyone
        replies = [answer.result()[1] for answer in running]
    assert [r.status_code for r in replies] == [200, 200, 200]
    assert max(latencies) < 0.1, latencies
    assert metric(service.metrics(), "procmod_builds_refused_total") >= 6
    print(f"429 latency: max {max(latencies) * 1e3:.1f} ms over {len(latencies)}")


def test_one_client_gets_its_share_and_another_is_served(server):
    service = server(
        build_pool="process", build_workers=1, max_queued_builds=16, max_client_builds=2
    )
    with ThreadPoolExecutor(2) as pool:
        mine = [pool.submit(post, service.base, slow(i)) for i in range(2)]
        time.sleep(0.5)
        seconds, third = post(service.base, slow(5))
        assert third.status_code == 429 and "this client" in third.json()["detail"]
        assert seconds < 0.1 and int(third.headers["retry-after"]) >= 1
        theirs = post(service.base, {"height": 0.8}, address="127.0.0.2")[1]
        assert [answer.result()[1].status_code for answer in mine] == [200, 200]
    assert theirs.status_code == 200


def test_builds_whose_clients_left_are_dropped_before_they_start(server):
    service = server(
        build_pool="process", build_workers=1, max_queued_builds=64, max_client_builds=64
    )

    def flood(i: int):  # the smallest Luggage, each distinct
        return post(service.base, {**slow(i), "num_legs": 2}, timeout=0.5)

    def block():  # the build running while the flood queues: when it ended
        reply = post(service.base, {"num_legs": 24, "leg_length": 0.3})[1]
        return time.perf_counter(), reply

    with ThreadPoolExecutor(31) as pool:
        blocker = pool.submit(block)
        time.sleep(0.2)  # it runs: the flood waits in line behind it
        gone = list(pool.map(flood, range(30)))
        assert sum(reply is None for _, reply in gone) >= 25  # their clients gave up
        wait_until(
            lambda: metric(service.metrics(), "procmod_builds_abandoned_total") >= 20,
            10,
            "the abandoned builds leave the queue",
        )
        asked = time.perf_counter()
        cheap = httpx.post(f"{service.base}/api/recipes/table/model", json={}, timeout=10)
        served = time.perf_counter()
        blocker_ended, blocker_reply = blocker.result()
        assert blocker_reply.status_code == 200
    # the cheap build waits for the blocker (its one worker), never for the flood
    seconds = served - max(asked, blocker_ended)
    assert (cheap.status_code == 200 and seconds < 2.0) or (
        cheap.status_code == 429 and served - asked < 0.1
    ), (cheap.status_code, seconds)
    built = metric(service.metrics(), "procmod_builds_total")
    assert built <= 8  # the blocker, the few flood builds that started, the cheap one
    print(f"after the flood: {cheap.status_code} in {seconds * 1e3:.0f} ms, {built:.0f} builds")
