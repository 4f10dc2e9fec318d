"""Settings from the environment, CORS, and the start steps the README and Dockerfile share.

No Docker engine runs here, so the Dockerfile's steps are checked against the
README and then run as they are: ``python -m service`` with the image's
environment (on loopback), then the HEALTHCHECK command against it. The package
discovery that ``pip install .`` uses must find every subpackage.
"""

import json
import os
import re
import shlex
import socket
import subprocess
import sys
import time
import tomllib
import urllib.request
from pathlib import Path

import httpx
import pytest
import setuptools

from service.app import create_app
from service.config import Settings

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = (ROOT / "Dockerfile").read_text()


def instructions(name: str) -> list[str]:
    """The arguments of every ``name`` instruction (continuation lines joined)."""
    text = re.sub(r"\\\n\s*", " ", DOCKERFILE)
    return [m.group(1).strip() for m in re.finditer(rf"^{name}\s+(.*)$", text, re.M)]


def exec_form(text: str) -> list[str]:
    return json.loads(text)


def image_env() -> dict[str, str]:
    env = {}
    for line in instructions("ENV"):
        env.update(dict(pair.split("=", 1) for pair in shlex.split(line)))
    return env


def test_settings_come_from_procmod_variables(monkeypatch):
    monkeypatch.setenv("PROCMOD_CACHE_BYTES", "1234")
    monkeypatch.setenv("PROCMOD_FACE_BUDGET", "99")
    monkeypatch.setenv("PROCMOD_REQUEST_TIMEOUT", "2.5")
    monkeypatch.setenv("PROCMOD_MAX_BODY_BYTES", "512")
    monkeypatch.setenv("PROCMOD_CORS_ORIGINS", "http://a.example, http://b.example")
    monkeypatch.setenv("PROCMOD_BUILD_POOL", "process")
    s = Settings()
    assert (s.cache_bytes, s.face_budget, s.request_timeout, s.max_body_bytes) == (
        1234,
        99,
        2.5,
        512,
    )
    assert s.cors_origins == ["http://a.example", "http://b.example"]
    assert s.build_pool == "process"
    assert (Settings().host, Settings().port) == ("127.0.0.1", 8000)


@pytest.mark.anyio
async def test_cors_exposes_the_model_headers():
    app = create_app(Settings(cors_origins=["http://viewer.example"]))
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
        name = (await client.get("/api/recipes")).json()[0]["name"]
        origin = {"Origin": "http://viewer.example"}
        response = await client.post(f"/api/recipes/{name}/model", json={}, headers=origin)
        hits = [  # the cache hits' fast path leaves a request with an Origin to CORS
            await client.post(f"/api/recipes/{name}/model", json={}, headers=origin),
            await client.get(response.headers["content-location"], headers=origin),
        ]
    app.state.service.close()
    assert response.headers["access-control-allow-origin"] == "http://viewer.example"
    for hit in hits:
        assert hit.headers["x-cache"] == "hit"
        assert hit.headers["access-control-allow-origin"] == "http://viewer.example"
        assert (
            hit.headers["access-control-expose-headers"]
            == (response.headers["access-control-expose-headers"])
        )
    exposed = {
        h.strip().lower() for h in response.headers["access-control-expose-headers"].split(",")
    }
    assert {
        "etag",
        "content-location",
        "x-cache",
        "x-face-count",
        "x-triangle-count",
        "server-timing",
    } <= exposed


def test_dockerfile_runs_the_readme_commands_as_a_non_root_user():
    (base,) = instructions("FROM")
    assert re.fullmatch(r"python:3\.1\d-slim", base)
    assert "pip install ." in " ".join(instructions("RUN"))
    (user,) = instructions("USER")
    assert user not in ("root", "0")
    assert "pip install -e" not in " ".join(instructions("RUN")), "a plain install, not editable"
    source, *_, runtime = instructions("WORKDIR")
    assert "rm -rf " + source in " ".join(instructions("RUN")), "the source is removed"
    assert runtime != source and not runtime.startswith(source + "/"), "runs outside the source"
    assert instructions("EXPOSE") == ["8000"]
    assert image_env()["PROCMOD_HOST"] == "0.0.0.0"
    (cmd,) = instructions("CMD")
    assert exec_form(cmd) == ["python", "-m", "service"]
    (healthcheck,) = instructions("HEALTHCHECK")
    assert exec_form(healthcheck.split("CMD", 1)[1]) == ["python", "-m", "service", "--check"]
    readme = (ROOT / "README.md").read_text()
    assert "pip install ." in readme and shlex.join(exec_form(cmd)) in readme


def test_pip_install_dot_ships_every_service_and_library_package():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = set(setuptools.find_packages(str(ROOT), **config["packages"]["find"]))
    expected = {
        str(p.parent.relative_to(ROOT)).replace("/", ".")
        for top in ("service", "modellib")
        for p in (ROOT / top).rglob("*.py")
        if "__pycache__" not in p.parts
    }
    assert expected <= found, f"subpackages without __init__.py: {expected - found}"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_image_start_command_serves_and_its_healthcheck_passes(tmp_path):
    """The image's build step fills its numba cache; then the start command answers
    /healthz within 30 s, and the probe (which loads no kernels) passes."""
    port = free_port()
    env = {**os.environ, **image_env(), "PROCMOD_HOST": "127.0.0.1", "PROCMOD_PORT": str(port)}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")  # the image's, fresh
    (warm_up,) = [step for step in instructions("RUN") if "import modellib" in step]
    subprocess.run(shlex.split(warm_up.replace("python", sys.executable, 1)), env=env, check=True)
    cmd = exec_form(instructions("CMD")[0])
    check = exec_form(instructions("HEALTHCHECK")[0].split("CMD", 1)[1])
    run = [sys.executable if c == "python" else c for c in cmd]
    probe = [sys.executable if c == "python" else c for c in check]
    server = subprocess.Popen(run, cwd=tmp_path, env=env, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30
        while subprocess.run(probe, cwd=tmp_path, env=env, timeout=10).returncode != 0:
            assert server.poll() is None, server.stderr.read().decode()
            assert time.monotonic() < deadline, "no /healthz within 30 s"
            time.sleep(0.2)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
    finally:
        server.terminate()
        server.wait(timeout=10)
    assert subprocess.run(probe, cwd=tmp_path, env=env, timeout=10).returncode == 1
