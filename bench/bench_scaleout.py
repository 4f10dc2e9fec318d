"""Past one machine: batch throughput on Celery workers, and hits served through Redis.

A redis-server, two service replicas (A, B) and Celery workers run as real
processes on loopback, each replica with its own persistent store (as on two
machines). Figures:

- cold distinct builds per second of a batch of humans, with 1 and with 2
  workers (one build at a time each): submitted on A, timed until B reports it
  done, so it includes queueing, the build, sharing in Redis and the record;
- the p50 and p99 latency of a content-address GET on B for models the worker
  built: B has never seen them, so each answer is found in Redis (record and
  bytes), then written to B's memory and folder. One GET per key, sequential.

``python -m bench --only bench_scaleout`` runs it alone.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

from .timing import print_rows, row

ROOT = Path(__file__).resolve().parents[1]
REDIS = shutil.which("redis-server") or "/usr/bin/redis-server"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(check, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while True:
        try:
            if check():
                return
        except (OSError, httpx.HTTPError):
            pass
        if time.monotonic() > deadline:
            raise RuntimeError("a benchmark process did not start")
        time.sleep(0.05)


@contextmanager
def _cluster(folder: Path, workers: int) -> Iterator[tuple[str, str]]:
    """Redis, replicas A and B, and ``workers`` Celery workers; yields (A, B) base URLs."""
    port = _free_port()
    url = f"redis://127.0.0.1:{port}/0"
    procs: list[subprocess.Popen] = []
    env = {k: v for k, v in os.environ.items() if not k.startswith("PROCMOD_")}
    env |= {"PROCMOD_REDIS_URL": url, "PROCMOD_BUILD_POOL": "process", "PYTHONPATH": str(ROOT)}
    try:
        procs.append(
            subprocess.Popen(
                [REDIS, "--port", str(port), "--bind", "127.0.0.1", "--save", "", "--dir", folder],
                stdout=subprocess.DEVNULL,
            )
        )
        _wait(lambda: socket.create_connection(("127.0.0.1", port), 0.5).close() or True, 10)
        bases = []
        for name in ("a", "b"):
            web = _free_port()
            mine = env | {"PROCMOD_DATA_DIR": str(folder / name)}
            cmd = [sys.executable, "-m", "service", "--host", "127.0.0.1", "--port", str(web)]
            procs.append(subprocess.Popen(cmd, env=mine, stderr=subprocess.DEVNULL))
            base = f"http://127.0.0.1:{web}"
            _wait(lambda b=base: httpx.get(f"{b}/healthz", timeout=1).status_code == 200, 60)
            bases.append(base)
        for index in range(workers):
            log = folder / f"worker-{index}.log"
            mine = env | {"PROCMOD_DATA_DIR": str(folder / f"w{index}")}
            cmd = [sys.executable, "-m", "service", "worker", "--concurrency", "1"]
            with open(log, "wb") as out:
                procs.append(
                    subprocess.Popen(
                        cmd, env=mine, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
                    )
                )
            _wait(lambda path=log: " ready." in path.read_text(errors="replace"), 60)
        yield bases[0], bases[1]
    finally:
        for proc in reversed(procs):
            try:
                if "worker" in proc.args:
                    os.killpg(proc.pid, signal.SIGKILL)  # with its pool children
                else:
                    proc.kill()
            except ProcessLookupError:
                pass
            proc.wait(timeout=30)


def _batch(a: str, b: str, count: int, low: float) -> tuple[float, list[str]]:
    """Seconds from submitting ``count`` distinct humans on A until B says done; the URLs."""
    body = {"recipe": "human", "vary": {"height": [low, low + 0.1]}, "count": count, "seed": 1}
    started = time.perf_counter()
    reply = httpx.post(f"{a}/api/batches", json=body, timeout=30)
    reply.raise_for_status()
    location = reply.headers["location"]
    while True:
        status = httpx.get(f"{b}{location}", timeout=10).json()
        if status["state"] in ("done", "failed", "cancelled"):
            break
        time.sleep(0.02)
    elapsed = time.perf_counter() - started
    if status["state"] != "done" or any(item["error"] for item in status["results"]):
        raise RuntimeError(f"the batch did not finish cleanly: {status['state']}")
    return elapsed, [item["url"] for item in status["results"]]


def _percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def run(quick: bool = False) -> list[dict]:
    count = 16 if quick else 48
    rows: list[dict] = []
    rates: dict[int, float] = {}
    latencies: list[float] = []
    for workers in (1, 2):
        with (
            tempfile.TemporaryDirectory(prefix="procmod-bench-") as tmp,
            _cluster(Path(tmp), workers) as (a, b),
        ):
            _batch(a, b, 2 * workers, 1.2)  # warm-up: imports in every worker process
            seconds, urls = _batch(a, b, count, 1.5 + 0.1 * workers)
            rates[workers] = count / seconds
            if workers == 2:
                with httpx.Client(timeout=30) as client:
                    for url in urls:
                        started = time.perf_counter()
                        client.get(f"{b}{url}").raise_for_status()
                        latencies.append((time.perf_counter() - started) * 1e3)
    for workers, rate in rates.items():
        rows.append(
            row(
                f"batch of {count} distinct default-size humans, {workers} worker(s)",
                rate,
                "builds/s",
                peer="1 worker" if workers == 2 else "",
                peer_figure=rates[1] if workers == 2 else None,
            )
        )
    spread = f"p50 {_percentile(latencies, 0.5):.1f} ms over {len(latencies)} GETs"
    rows.append(
        row(
            "GET on B of a model built by the worker (served from Redis): p99",
            _percentile(latencies, 0.99),
            "ms",
            spread=spread,
        )
    )
    return rows


if __name__ == "__main__":
    print_rows(run(quick="--quick" in sys.argv))
