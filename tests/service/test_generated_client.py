"""A client generated from the service's own OpenAPI document works with no configuration.

openapi-python-client (the test extra) generates a typed client from the
``/openapi.json`` of a live server on a loopback port, into a temporary folder;
the test imports it from there and builds every recipe through its typed
``build_<recipe>`` methods and body classes: the 200 must be bytes (a GLB), and
a parameter the schema refuses must come back as the typed validation error
naming the field. openapi-typescript (npm, from the lockfile) turns the same
document into TypeScript types, and a strict ``tsc`` compiles a use of them.
"""

import importlib
import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import httpx
import pytest
import uvicorn

from modellib import recipes
from modellib.export import PLAIN_FORMATS
from service.app import create_app
from service.config import Settings
from service.routes.recipes import body_model

ROOT = Path(__file__).resolve().parents[2]
NODE_BIN = ROOT / "node_modules" / ".bin"
PACKAGE = "procmod_client"
START_SECONDS = 30
GENERATE_SECONDS = 300


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def live_server() -> Iterator[str]:
    """Base URL of the app under uvicorn in a thread, on a free 127.0.0.1 port."""
    app = create_app(Settings(build_pool="thread"))
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=free_port(), log_level="warning")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + START_SECONDS
    while not server.started:
        assert thread.is_alive(), "uvicorn stopped before it started"
        assert time.monotonic() < deadline, f"uvicorn did not start within {START_SECONDS} s"
        time.sleep(0.05)
    yield f"http://127.0.0.1:{server.config.port}"
    server.should_exit = True
    thread.join(timeout=15)
    app.state.service.close()


@pytest.fixture(scope="module")
def client_package(live_server: str, tmp_path_factory) -> Iterator[ModuleType]:
    """The generated package, imported from the folder it was generated into."""
    folder = tmp_path_factory.mktemp("client")
    document = folder / "openapi.json"
    document.write_text(json.dumps(httpx.get(f"{live_server}/openapi.json").json()))
    out = folder / "procmod-client"
    generate = [sys.executable, "-m", "openapi_python_client", "generate"]
    done = subprocess.run(
        [*generate, "--path", str(document), "--output-path", str(out)],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=GENERATE_SECONDS,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Warning" not in done.stdout + done.stderr, done.stdout + done.stderr
    sys.path.insert(0, str(out))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(out))
        for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
            del sys.modules[name]


def typed(package: ModuleType, name: str) -> tuple[ModuleType, type]:
    """The generated ``build_<name>`` module and body class of recipe ``name``."""
    api = importlib.import_module(f"{package.__name__}.api.recipes.build_{name}")
    body = getattr(
        importlib.import_module(f"{package.__name__}.models"),
        body_model(recipes.get(name)).__name__,
    )
    return api, body


@pytest.mark.parametrize("name", recipes.names())
def test_every_recipe_builds_through_the_generated_client(client_package, live_server, name):
    api, Body = typed(client_package, name)
    defaults = recipes.get(name).Params().model_dump(mode="json")
    with client_package.Client(base_url=live_server, timeout=120.0) as client:
        reply = api.sync_detailed(client=client, body=Body.from_dict(defaults))
        assert reply.status_code == 200, reply.content[:300]
        assert isinstance(reply.parsed, client_package.types.File)
        data = reply.parsed.payload.read()
        assert isinstance(data, bytes) and data[:4] == b"glTF" and data == reply.content
        assert reply.headers["content-type"] == "model/gltf-binary"
        models = importlib.import_module(f"{client_package.__name__}.models")
        usdz = api.sync(client=client, body=Body(), format_=models.ModelFormat.USDZ)
        assert usdz.payload.read()[:2] == b"PK"  # a zip package
        key = reply.headers["content-location"].rsplit("/", 1)[1].removesuffix(".glb")
        get_model = importlib.import_module(f"{client_package.__name__}.api.models.get_model")
        stored = get_model.sync(key=key, ext="glb", client=client)
        assert stored.payload.read() == data


def test_one_format_enum_is_shared_by_every_build_method(client_package):
    models = importlib.import_module(f"{client_package.__name__}.models")
    assert sorted(f.value for f in models.ModelFormat) == sorted(PLAIN_FORMATS)
    copies = [name for name in dir(models) if name.startswith("Build") and name.endswith("Format")]
    assert copies == []


def test_a_refused_parameter_is_the_typed_validation_error(client_package, live_server):
    api, Body = typed(client_package, "luggage")
    models = importlib.import_module(f"{client_package.__name__}.models")
    with client_package.Client(base_url=live_server, timeout=60.0) as client:
        error = api.sync(client=client, body=Body(num_legs=5))
    assert isinstance(error, models.HTTPValidationError)
    (item,) = error.detail
    assert item.loc == ["body", "num_legs"]
    assert item.msg


#: A use of the generated TypeScript types: typed bodies, the shared format enum, a
#: model response typed as binary (string under openapi-typescript), the 422 item.
TS_USE = """
import type { components, operations, paths } from "./api";

type Schemas = components["schemas"];
const format: Schemas["ModelFormat"] = "usdz";
const body: Schemas["LuggageParams"] = { num_legs: 8 };
type Build = operations["build_luggage"];
type Glb = Build["responses"][200]["content"]["model/gltf-binary"];
const bytes: Glb = "binary body";
type Invalid = Build["responses"][422]["content"]["application/json"];
const invalid: Invalid = { detail: [{ loc: ["body", "num_legs"], msg: "odd", type: "x" }] };
type Source = paths["/api/models/{key}.json"]["get"]["responses"][200]["content"];
const source: Source["application/json"] = { key: "k", recipe: "luggage", version: 1, params: {} };
export const used = [format, body, bytes, invalid, source];
"""


def test_openapi_typescript_output_compiles(tmp_path: Path):
    tools = [NODE_BIN / "openapi-typescript", NODE_BIN / "tsc"]
    missing = [str(tool) for tool in tools if not tool.exists()]
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"{missing} required under CI (npm ci installs them)")
        pytest.skip(f"{missing} not found; run `npm ci`")
    app = create_app(Settings(build_pool="thread"))
    (tmp_path / "openapi.json").write_text(json.dumps(app.openapi()))
    app.state.service.close()
    (tmp_path / "use.ts").write_text(TS_USE)
    steps = [
        # without the flag, openapi-typescript 7 types a field with a default as required
        # even in a request body (upstream issue 2489), so a partial body would not compile
        [str(tools[0]), "openapi.json", "--output", "api.ts", "--default-non-nullable", "false"],
        [str(tools[1]), "--strict", "--noEmit", "--target", "es2022", "use.ts", "api.ts"],
    ]
    for step in steps:
        done = subprocess.run(step, cwd=tmp_path, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stdout + done.stderr
