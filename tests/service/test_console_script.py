"""The ``procmod`` console script: the library's commands plus a ``serve`` that serves.

The script is the one ``pyproject.toml`` declares, resolved from that file (the
installed wrapper may predate it). ``serve`` is run for real: as a subprocess on
a free loopback port, probed over HTTP, then stopped.
"""

import importlib
import json
import signal
import socket
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable
from pathlib import Path

import httpx

from modellib import cli as library
from modellib import recipes

ROOT = Path(__file__).resolve().parents[2]
START_TIMEOUT_S = 60.0


def declared() -> tuple[str, str]:
    """(module, function) of the ``procmod`` script in ``pyproject.toml``."""
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, _, attr = scripts["procmod"].partition(":")
    return module, attr


def procmod() -> Callable[[list[str]], int]:
    module, attr = declared()
    return getattr(importlib.import_module(module), attr)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_the_script_runs_the_library_commands(capsys):
    assert procmod()(["recipes", "--json"]) == library.EXIT_OK
    listed = [row["name"] for row in json.loads(capsys.readouterr().out)]
    assert listed == recipes.names()
    name = recipes.names()[0]
    assert procmod()(["schema", name]) == library.EXIT_OK
    assert json.loads(capsys.readouterr().out) == recipes.get(name).Params.model_json_schema()
    assert procmod()(["schema", "no_such_recipe"]) == library.EXIT_USAGE


def test_the_script_serves_and_its_check_tells_up_from_down():
    port = free_port()
    module, attr = declared()
    launch = f"import sys; from {module} import {attr}; sys.exit({attr}())"
    command = [sys.executable, "-c", launch, "serve", "--host", "127.0.0.1", "--port", str(port)]
    check = ["serve", "--check", "--host", "127.0.0.1", "--port", str(port)]
    assert procmod()(check) == library.EXIT_FAILED  # nothing listens yet
    server = subprocess.Popen(command, cwd=ROOT, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            assert server.poll() is None, server.stderr.read().decode()
            assert time.monotonic() < deadline, f"no /healthz within {START_TIMEOUT_S} s"
            try:
                health = httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1.0)
                break
            except httpx.TransportError:
                time.sleep(0.2)
        assert health.status_code == 200 and health.json()["status"] == "ok"
        assert procmod()(check) == library.EXIT_OK
    finally:
        server.terminate()
        try:
            returncode = server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
            raise
        finally:
            server.stderr.close()
    # uvicorn shuts down, then re-raises the SIGTERM it caught (a crash would exit with 1)
    assert returncode in (0, -signal.SIGTERM)
    assert procmod()(check) == library.EXIT_FAILED
