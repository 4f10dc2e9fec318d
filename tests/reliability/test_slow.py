"""Slow clients hold no connection: headers and bodies have a deadline (PROCMOD_READ_TIMEOUT).

A real service process at the default read timeout (5 s): a client that sends a
part of its body and stops gets a 408 and its connection closed within 10 s; one
that stops inside its headers, or sends nothing, is closed within 10 s; 200 such
clients at once leave ``/healthz`` answering. A cache hit's body that arrives whole
with its headers (read at once) and one that comes later (read under the deadline)
get the same answer.
"""

import socket
import time

import httpx

HEAD = (
    b"POST /api/recipes/table/model HTTP/1.1\r\nHost: x\r\n"
    b"Content-Type: application/json\r\nContent-Length: 100\r\n\r\n"
)


def until_closed(port: int, data: bytes, limit: float = 15.0) -> tuple[float, bytes]:
    """Send ``data``, then read until the server closes; (seconds, what it sent)."""
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.settimeout(limit)
        start = time.monotonic()
        s.sendall(data)
        got = b""
        try:
            while chunk := s.recv(4096):
                got += chunk
        except (TimeoutError, ConnectionResetError):
            pass
        return time.monotonic() - start, got


def test_a_slow_body_is_408_and_closed_within_10_s(service):
    seconds, got = until_closed(service.port, HEAD + b'{"hei')
    assert got.startswith(b"HTTP/1.1 408"), got[:80]
    assert seconds < 10
    print(f"slow body closed after {seconds:.2f} s")


def test_slow_headers_and_idle_connections_are_closed_within_10_s(service):
    for data in (b"POST /api/recipes/table/model HTTP/1.1\r\nHost: x\r\nContent-Ty", b""):
        seconds, got = until_closed(service.port, data)
        assert got == b"" and seconds < 10


def test_many_slow_clients_leave_healthz_answering(service):
    held = []
    try:
        for _ in range(200):
            s = socket.create_connection(("127.0.0.1", service.port))
            s.sendall(HEAD + b"{")
            held.append(s)
        start = time.perf_counter()
        assert httpx.get(f"{service.base}/healthz", timeout=5).status_code == 200
        assert time.perf_counter() - start < 1.0
        time.sleep(7)  # past the read timeout: the server has closed them all
        for s in held:
            s.settimeout(5)
            data = s.recv(4096)
            assert data == b"" or data.startswith(b"HTTP/1.1 408")
    finally:
        for s in held:
            s.close()


def test_a_hits_body_whole_or_late_gets_the_same_answer(service):
    url = f"{service.base}/api/recipes/table/model"
    first = httpx.post(url, json={}, timeout=60)

    def late():
        time.sleep(0.3)
        yield b"{}"

    headers = {"Content-Type": "application/json", "Content-Length": "2"}
    answers = [
        httpx.post(url, content=b"{}", headers=headers, timeout=10),
        httpx.post(url, content=late(), headers=headers, timeout=10),
    ]
    for answer in answers:
        assert answer.status_code == 200 and answer.headers["x-cache"] == "hit"
        assert answer.content == first.content
        del answer.headers["date"]
    assert answers[0].headers == answers[1].headers
