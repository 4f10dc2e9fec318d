"""Reliability helpers: real ``python -m service`` processes on loopback ports.

`Server` starts the service with settings given as ``PROCMOD_*`` variables, in
its own process group and data folder, and waits (bounded) for ``/healthz``.
`tree_rss` sums the resident memory of a process and all its descendants (the
forkserver and the build workers) from ``/proc``. Everything started is killed
at the end of its test (the fixtures are in ``conftest.py``).
"""

import os
import re
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[2]
START_SECONDS = 60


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


def children(pid: int) -> list[int]:
    """Every descendant of ``pid`` (from ``/proc/<pid>/task/*/children``)."""
    found, todo = [], [pid]
    while todo:
        parent = todo.pop()
        for task in Path(f"/proc/{parent}/task").glob("*"):
            try:
                kids = [int(k) for k in (task / "children").read_text().split()]
            except OSError:
                continue
            found.extend(kids)
            todo.extend(kids)
    return found


def rss(pid: int) -> int:
    """Resident bytes of one process (0 when it is gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    found = re.search(r"^VmRSS:\s+(\d+) kB", text, re.M)
    return int(found.group(1)) * 1024 if found else 0


def tree_rss(pid: int) -> int:
    """Resident bytes of ``pid`` and its descendants."""
    return sum(rss(p) for p in [pid, *children(pid)])


def metric(text: str, name: str) -> float:
    """The sum of every sample of ``name`` in a Prometheus text exposition."""
    pattern = rf"^{re.escape(name)}(?:\{{[^}}]*\}})? (\S+)$"
    return sum(float(v) for v in re.findall(pattern, text, re.M))


@dataclass
class Server:
    """One ``python -m service`` on a free loopback port, in its own process group."""

    folder: Path
    settings: dict[str, object] = field(default_factory=dict)
    port: int = field(default_factory=free_port)
    proc: subprocess.Popen | None = None

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def env(self) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("PROCMOD_")}
        env.pop("PROMETHEUS_MULTIPROC_DIR", None)
        values = {"data_dir": self.folder / "data", **self.settings}
        env.update({f"PROCMOD_{k.upper()}": str(v) for k, v in values.items()})
        env["PYTHONPATH"] = str(ROOT)
        return env

    def start(self) -> "Server":
        command = [sys.executable, "-m", "service", "--host", "127.0.0.1", "--port", str(self.port)]
        log = open(self.folder / "server.log", "ab")
        self.proc = subprocess.Popen(
            command,
            cwd=self.folder,
            env=self.env(),
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        wait_until(self.healthy, START_SECONDS, "the service answers /healthz")
        return self

    def healthy(self) -> bool:
        if self.proc is not None and self.proc.poll() is not None:
            pytest.fail(f"the service exited: {self.log()[-3000:]}")
        return httpx.get(f"{self.base}/healthz", timeout=2).status_code == 200

    def log(self) -> str:
        return (self.folder / "server.log").read_text(errors="replace")

    def metrics(self) -> str:
        return httpx.get(f"{self.base}/metrics", timeout=10).text

    def workers(self) -> list[int]:
        """The build workers: descendants of the forkserver (the service's other child)."""
        direct = [p for p in children(self.proc.pid) if p in _direct(self.proc.pid)]
        return [w for forkserver in direct for w in _direct(forkserver)]

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=10)
        self.proc = None


def _direct(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(k) for k in (task / "children").read_text().split()]
        except OSError:
            continue
    return kids
