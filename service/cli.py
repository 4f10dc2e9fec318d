"""The ``procmod`` console script: the library's commands plus ``serve``, ``worker``, ``batch``.

`COMMANDS` mounts `modellib.cli.COMMANDS` (``recipes``, ``schema``, ``build``)
beside the service's own: ``procmod worker`` runs a Celery batch worker
(`service.worker`), ``procmod batch`` submits a batch to a running service,
shows its progress on stderr and saves every model; ``procmod serve`` runs the
app under uvicorn, and
``procmod serve --check`` (also ``python -m service --check``, the Docker
HEALTHCHECK) exits 0 when ``/healthz`` answers 200 at that host and port, else 1.
Flags override the ``PROCMOD_HOST``, ``PROCMOD_PORT`` and ``PROCMOD_WORKERS``
settings; every other setting is read from the environment by each worker.
With several processes (``--workers`` above 1, a prefork worker) metrics use
prometheus-client's multiprocess mode, in a fresh folder set before any fork.
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
import urllib.error
import urllib.request
from collections.abc import Sequence
from pathlib import Path

import uvicorn

from modellib import cli as library

from .config import get_settings
from .probe import address, check, serve_arguments
from .server import raise_open_files_limit, serve_options


def serve(args: argparse.Namespace) -> int:
    """Serve until interrupted, or probe a running service with ``--check``."""
    settings = get_settings()
    host, port = address(args)
    if args.check:
        return library.EXIT_OK if check(host, port) else library.EXIT_FAILED
    workers = settings.workers if args.workers is None else args.workers
    if workers > 1:
        multiprocess_metrics()
    raise_open_files_limit()  # each slow client is closed, but many may arrive at once
    uvicorn.run(
        "service.app:create_app",
        factory=True,
        host=host,
        port=port,
        workers=workers,
        access_log=False,
        **serve_options(settings.read_timeout),
    )
    return library.EXIT_OK


def multiprocess_metrics() -> None:
    """Point prometheus-client at a fresh folder for the processes about to start
    (unless ``PROMETHEUS_MULTIPROC_DIR`` is set already); removed at exit."""
    if os.environ.get("PROMETHEUS_MULTIPROC_DIR"):
        return
    folder = tempfile.mkdtemp(prefix="procmod-metrics-")
    os.environ["PROMETHEUS_MULTIPROC_DIR"] = folder
    import atexit

    atexit.register(shutil.rmtree, folder, True)


def worker_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``--concurrency``, ``--loglevel`` and ``--metrics-port`` on ``parser``."""
    parser.add_argument(
        "--concurrency", type=int, help="builds at once (default PROCMOD_BUILD_WORKERS)"
    )
    parser.add_argument("--loglevel", default="INFO", help="Celery log level (INFO)")
    parser.add_argument("--metrics-port", type=int, help="serve /metrics on this port")


def worker(args: argparse.Namespace) -> int:
    """Run a Celery batch worker until interrupted (needs ``PROCMOD_REDIS_URL``)."""
    if not get_settings().redis_url:
        raise library.UsageError("set PROCMOD_REDIS_URL: Redis is the batch queue")
    multiprocess_metrics()  # before prometheus-client is imported: the pool forks
    from . import worker as celery_worker

    if args.metrics_port is not None:
        from prometheus_client import CollectorRegistry, multiprocess, start_http_server

        registry = CollectorRegistry()
        multiprocess.MultiProcessCollector(registry)
        start_http_server(args.metrics_port, "127.0.0.1", registry)
    celery_worker.main(args.concurrency, args.loglevel)
    return library.EXIT_OK


def batch_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the recipe, ``--vary``/``--param``/``--count``/``--seed``, server and output."""
    parser.add_argument("recipe", help="recipe name")
    parser.add_argument(
        "--vary", action="append", default=[], metavar="NAME=LOW:HIGH", help="range to draw in"
    )
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE", help="fixed parameter"
    )
    parser.add_argument("--count", type=int, default=10, help="models to draw (10)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws (0)")
    parser.add_argument("--format", default="glb", help="encoding of the models (glb)")
    parser.add_argument("--server", default="http://127.0.0.1:8000", help="service base URL")
    parser.add_argument("-o", "--output", type=Path, default=Path("."), help="folder to save in")
    parser.add_argument("--poll", type=float, default=0.5, help="seconds between progress checks")


def _pair(text: str, flag: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise library.UsageError(f"{flag} {text!r}: expected NAME=VALUE")
    return name, value


def _number(text: str, flag: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise library.UsageError(f"{flag}: {text!r} is not a number") from None


def _call(method: str, url: str, body: object = None) -> tuple[int, dict, bytes]:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data, method=method)
    request.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(request, timeout=60) as response:
            return response.status, dict(response.headers), response.read()
    except urllib.error.HTTPError as error:
        return error.code, dict(error.headers), error.read()


def _batch_request(args: argparse.Namespace) -> dict:
    vary = {}
    for text in args.vary:
        name, span = _pair(text, "--vary")
        low, sep, high = span.partition(":")
        if not sep:
            raise library.UsageError(f"--vary {text!r}: expected NAME=LOW:HIGH")
        vary[name] = [_number(low, "--vary"), _number(high, "--vary")]
    params = {}
    for text in args.param:
        name, value = _pair(text, "--param")
        try:
            params[name] = json.loads(value)
        except ValueError:
            params[name] = value
    body = {"recipe": args.recipe, "format": args.format, "params": params}
    if vary:
        return {**body, "vary": vary, "count": args.count, "seed": args.seed}
    return {**body, "items": [params] * args.count}


def _progress(done: int, total: int, state: str) -> None:
    width = 30
    filled = width * done // max(total, 1)
    bar = "#" * filled + "." * (width - filled)
    print(f"\r[{bar}] {done}/{total} {state:<9}", end="", file=sys.stderr, flush=True)


def batch(args: argparse.Namespace) -> int:
    """Submit a batch, show its progress, save every model in ``--output``."""
    server = args.server.rstrip("/")
    status, headers, body = _call("POST", f"{server}/api/batches", _batch_request(args))
    if status != 202:
        raise library.UsageError(f"the service answered {status}: {body.decode(errors='replace')}")
    location = headers.get("Location") or headers.get("location")
    while True:
        status, _, body = _call("GET", f"{server}{location}")
        if status != 200:
            print(file=sys.stderr)
            print(f"procmod batch: {location}: {status}", file=sys.stderr)
            return library.EXIT_FAILED
        progress = json.loads(body)
        _progress(progress["done"], progress["total"], progress["state"])
        if progress["state"] in ("done", "failed", "cancelled"):
            break
        time.sleep(args.poll)
    print(file=sys.stderr)
    args.output.mkdir(parents=True, exist_ok=True)
    failed = 0
    for item in progress["results"]:
        if item.get("error"):
            failed += 1
            print(f"item {item['index']}: {item['error']}", file=sys.stderr)
            continue
        status, _, data = _call("GET", f"{server}{item['url']}")
        if status != 200:
            failed += 1
            print(f"item {item['index']}: GET {item['url']}: {status}", file=sys.stderr)
            continue
        name = f"{item['index']:05d}-{item['url'].rsplit('/', 1)[1]}"
        (args.output / name).write_bytes(data)
    saved = len(progress["results"]) - failed
    print(f"saved {saved} of {progress['total']} models in {args.output}", file=sys.stderr)
    return library.EXIT_OK if saved == progress["total"] else library.EXIT_FAILED


COMMANDS: dict[str, library.Command] = {
    **library.COMMANDS,
    "serve": library.Command("run the web service (python -m service)", serve_arguments, serve),
    "worker": library.Command(
        "run a Celery batch worker (python -m service worker)", worker_arguments, worker
    ),
    "batch": library.Command(
        "build many models on a running service and save them", batch_arguments, batch
    ),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``procmod`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    return library.main(argv, COMMANDS)
