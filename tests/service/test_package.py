"""The package as a user installs it: the built wheel, in a fresh venv, serves its viewer.

The wheel is built from a copy of what the Dockerfile copies (so nothing is
written into the source tree), installed without its dependencies into a venv
that sees this interpreter's packages (no downloads), and ``python -m service``
is started from an empty temporary folder: ``/`` must be the viewer, found
through the package, not through the working directory or the source tree.
"""

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from service.app import create_app
from service.config import Settings

ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("pyproject.toml", "README.md", "modellib", "service")  # the Dockerfile's COPYs
VIEWER = ROOT / "service" / "static"
START_SECONDS = 60


def run(*args: str | Path, timeout: float, cwd: Path | None = None) -> str:
    done = subprocess.run(
        [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The procmod wheel, built by pip from a copy of the sources."""
    folder = tmp_path_factory.mktemp("wheel")
    source = folder / "src"
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            source.mkdir(exist_ok=True)
            shutil.copy2(path, source / name)
    out = folder / "dist"
    run(sys.executable, "-m", "pip", "wheel", source, "--no-deps", "-q", "-w", out, timeout=300)
    (built,) = out.glob("procmod-*.whl")
    return built


@pytest.fixture(scope="module")
def venv_python(wheel: Path, tmp_path_factory) -> Path:
    """The python of a fresh venv with only the wheel installed in it (dependencies are
    this interpreter's, seen through --system-site-packages)."""
    venv = tmp_path_factory.mktemp("venv") / "env"
    run(sys.executable, "-m", "venv", "--system-site-packages", venv, timeout=120)
    python = venv / "bin" / "python"
    install = ("-m", "pip", "install", "-q", "--no-deps", "--no-index", "--force-reinstall")
    run(python, *install, wheel, timeout=300)
    return python


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def served(venv_python: Path, tmp_path: Path) -> Iterator[str]:
    """Base URL of ``python -m service`` from the venv, started in an empty folder."""
    port = free_port()
    env = {
        **{k: v for k, v in os.environ.items() if not k.startswith("PROCMOD_")},
        "PROCMOD_HOST": "127.0.0.1",
        "PROCMOD_PORT": str(port),
        "PYTHONPATH": "",
    }
    server = subprocess.Popen(
        [venv_python, "-m", "service"], cwd=tmp_path, env=env, stderr=subprocess.PIPE
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + START_SECONDS
        while True:
            assert server.poll() is None, server.stderr.read().decode()
            try:
                with urllib.request.urlopen(f"{base}/healthz", timeout=2) as reply:
                    if reply.status == 200:
                        break
            except OSError:
                pass
            assert time.monotonic() < deadline, f"no /healthz within {START_SECONDS} s"
            time.sleep(0.2)
        yield base
    finally:
        server.terminate()
        try:
            server.wait(timeout=15)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=5)


def fetch(url: str) -> tuple[int, str, bytes]:
    with urllib.request.urlopen(url, timeout=10) as reply:
        return reply.status, reply.headers["content-type"], reply.read()


def test_the_wheel_carries_every_viewer_file(wheel: Path):
    names = set(zipfile.ZipFile(wheel).namelist())
    viewer = {str(p.relative_to(ROOT)) for p in VIEWER.rglob("*") if p.is_file()}
    assert "service/static/index.html" in viewer
    assert viewer <= names, sorted(viewer - names)


def test_the_venv_imports_the_installed_package_not_the_source(venv_python, tmp_path):
    where = "import service; print(service.__file__)"
    out = run(venv_python, "-c", where, timeout=60, cwd=tmp_path)
    installed = Path(out.strip())
    assert venv_python.parent.parent in installed.parents, installed
    assert ROOT not in installed.parents


def test_an_installed_wheel_serves_the_viewer_from_any_folder(served: str):
    status, kind, page = fetch(f"{served}/")
    assert status == 200 and kind.startswith("text/html")
    assert b"<title>procmod viewer</title>" in page and b'src="app.js"' in page
    for path in ("/app.js", "/vendor/three/three.module.js"):
        status, kind, script = fetch(served + path)
        assert status == 200 and "javascript" in kind and len(script) > 1000, path
    status, _, _ = fetch(f"{served}/api/recipes")
    assert status == 200


def test_an_app_without_its_viewer_fails_at_creation(tmp_path: Path):
    with pytest.raises(RuntimeError, match=r"the viewer is missing: no index\.html in"):
        create_app(Settings(static_dir=tmp_path, build_pool="thread"))
