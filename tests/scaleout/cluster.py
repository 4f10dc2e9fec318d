"""Scale-out processes: a real redis-server, two service replicas and a Celery worker.

Every process is real and listens on a free loopback port: ``redis-server``
(Debian's package) in a temporary folder, without persistence, under
``maxmemory`` with ``volatile-lru`` as the README advises; two ``python -m
service`` replicas, each with its own persistent store (as on two machines);
and ``python -m service worker``. Waits are bounded, and everything started
here is killed at the end of the module.
"""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[2]
REDIS = shutil.which("redis-server") or "/usr/bin/redis-server"
START_SECONDS = 30


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(check, seconds: float, what: str, every: float = 0.05):
    """Poll ``check()`` until it is truthy (returned), failing after ``seconds``."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            value = check()
        except (OSError, httpx.HTTPError):
            value = None
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"{what}: not within {seconds} s")
        time.sleep(every)


def _stop(proc: subprocess.Popen, group: bool = False) -> None:
    if proc.poll() is None:
        try:
            if group:
                os.killpg(proc.pid, signal.SIGKILL)
            else:
                proc.kill()
        except ProcessLookupError:
            pass
    proc.wait(timeout=10)


@dataclass
class RedisServer:
    """A redis-server on a loopback port; `stop` and `start` keep the port."""

    folder: Path
    port: int = field(default_factory=free_port)
    proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"redis://127.0.0.1:{self.port}/0"

    def start(self) -> None:
        command = [
            REDIS,
            "--port", str(self.port),
            "--bind", "127.0.0.1",
            "--dir", str(self.folder),
            "--save", "",
            "--appendonly", "no",
            "--maxmemory", "256mb",
            "--maxmemory-policy", "volatile-lru",
        ]  # fmt: skip
        log = open(self.folder / "redis.log", "ab")
        self.proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        wait_until(self.ping, 10, "redis-server answers PING")

    def ping(self) -> bool:
        with socket.create_connection(("127.0.0.1", self.port), timeout=0.5) as s:
            s.sendall(b"PING\r\n")
            return s.recv(16).startswith(b"+PONG")

    def stop(self) -> None:
        if self.proc is not None:
            _stop(self.proc)
            self.proc = None


def _env(redis: RedisServer, folder: Path, **settings: object) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PROCMOD_")}
    env.pop("PROMETHEUS_MULTIPROC_DIR", None)
    values = {
        "redis_url": redis.url,
        "data_dir": folder / "data",
        "build_pool": "thread",
        "build_workers": 2,
        "redis_retry": 1.0,
        "lock_seconds": 5.0,
        "batch_visibility": 10,  # above a build plus the wait of a reserved message
        "batch_time_limit": 30,
        **settings,
    }
    env.update({f"PROCMOD_{k.upper()}": str(v) for k, v in values.items()})
    env["PYTHONPATH"] = str(ROOT)
    return env


@dataclass
class Replica:
    """One ``python -m service`` process on a loopback port."""

    name: str
    folder: Path
    env: dict[str, str]
    port: int = field(default_factory=free_port)
    proc: subprocess.Popen | None = None

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> None:
        command = [sys.executable, "-m", "service", "--host", "127.0.0.1", "--port", str(self.port)]
        log = open(self.folder / f"{self.name}.log", "ab")
        self.proc = subprocess.Popen(
            command, cwd=self.folder, env=self.env, stdout=log, stderr=subprocess.STDOUT
        )
        wait_until(self.healthy, START_SECONDS, f"replica {self.name} answers /healthz")

    def healthy(self) -> bool:
        if self.proc is not None and self.proc.poll() is not None:
            pytest.fail(f"replica {self.name} exited: {self.log()[-2000:]}")
        return httpx.get(f"{self.base}/healthz", timeout=2).status_code == 200

    def log(self) -> str:
        return (self.folder / f"{self.name}.log").read_text(errors="replace")

    def builds(self) -> float:
        """``procmod_builds_total`` summed over recipes, from this replica's /metrics."""
        text = httpx.get(f"{self.base}/metrics", timeout=5).text
        return sum(float(v) for v in re.findall(r"^procmod_builds_total\{.*\} (\S+)$", text, re.M))

    def stop(self) -> None:
        if self.proc is not None:
            _stop(self.proc)
            self.proc = None


@dataclass
class Worker:
    """``python -m service worker`` (Celery, prefork), in its own process group."""

    folder: Path
    env: dict[str, str]
    started: int = 0
    proc: subprocess.Popen | None = None

    def start(self) -> None:
        self.started += 1
        logfile = self.folder / f"worker-{self.started}.log"
        command = [sys.executable, "-m", "service", "worker", "--concurrency", "1"]
        log = open(logfile, "ab")
        self.proc = subprocess.Popen(
            command,
            cwd=self.folder,
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its pool children share the group: one kill takes all
        )

        def ready() -> bool:
            if self.proc.poll() is not None:
                pytest.fail(f"the worker exited: {logfile.read_text(errors='replace')[-2000:]}")
            return " ready." in logfile.read_text(errors="replace")

        wait_until(ready, START_SECONDS, "the Celery worker is ready", every=0.1)

    def kill(self) -> None:
        """SIGKILL the worker and its pool children at once (a machine lost)."""
        if self.proc is not None:
            _stop(self.proc, group=True)
            self.proc = None


@dataclass
class Cluster:
    redis: RedisServer
    a: Replica
    b: Replica
    worker: Worker

    @property
    def replicas(self) -> tuple[Replica, Replica]:
        return self.a, self.b

    def builds(self) -> float:
        return self.a.builds() + self.b.builds()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    """Redis, replicas A and B, and one worker, for the module's tests in order."""
    if not os.path.exists(REDIS):
        pytest.fail("redis-server is not installed (scripts/test.sh installs Debian's package)")
    folder = tmp_path_factory.mktemp("scaleout")
    redis = RedisServer(folder)
    started: list = []
    try:
        redis.start()
        started.append(redis)
        replicas = []
        for name in ("a", "b"):
            home = folder / name
            home.mkdir()
            replica = Replica(name, home, _env(redis, home))
            replica.start()
            started.append(replica)
            replicas.append(replica)
        home = folder / "worker"
        home.mkdir()
        worker = Worker(home, _env(redis, home))
        worker.start()
        started.append(worker)
        yield Cluster(redis, *replicas, worker)
    finally:
        for each in reversed(started):
            if isinstance(each, Worker):
                each.kill()
            else:
                each.stop()
