"""The ``procmod`` console script: the library's commands plus ``serve``.

`COMMANDS` mounts `modellib.cli.COMMANDS` (``recipes``, ``schema``, ``build``)
beside the service's own: ``procmod serve`` runs the app under uvicorn, and
``procmod serve --check`` (also ``python -m service --check``, the Docker
HEALTHCHECK) exits 0 when ``/healthz`` answers 200 at that host and port, else 1.
Flags override the ``PROCMOD_HOST``, ``PROCMOD_PORT`` and ``PROCMOD_WORKERS``
settings; every other setting is read from the environment by each worker.
Another service command (a build worker, say) is one more entry of `COMMANDS`.
"""

import argparse
import urllib.request
from collections.abc import Sequence

import uvicorn

from modellib import cli as library

from .config import Settings, get_settings

_WILDCARDS = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}


def check(host: str, port: int, timeout: float = 3.0) -> bool:
    """Whether ``GET /healthz`` answers 200 (a wildcard host is probed on loopback)."""
    host = _WILDCARDS.get(host, host)
    url = f"http://[{host}]:{port}/healthz" if ":" in host else f"http://{host}:{port}/healthz"
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response:
            return response.status == 200
    except OSError:
        return False


def serve_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``--host``, ``--port``, ``--workers`` and ``--check`` on ``parser``."""
    defaults = {name: Settings.model_fields[name].default for name in ("host", "port", "workers")}
    parser.add_argument("--host", help=f"interface to bind (PROCMOD_HOST, {defaults['host']})")
    parser.add_argument("--port", type=int, help=f"TCP port (PROCMOD_PORT, {defaults['port']})")
    parser.add_argument(
        "--workers", type=int, help=f"uvicorn workers (PROCMOD_WORKERS, {defaults['workers']})"
    )
    parser.add_argument("--check", action="store_true", help="probe /healthz and exit 0 or 1")


def serve(args: argparse.Namespace) -> int:
    """Serve until interrupted, or probe a running service with ``--check``."""
    settings = get_settings()
    host = settings.host if args.host is None else args.host
    port = settings.port if args.port is None else args.port
    if args.check:
        return library.EXIT_OK if check(host, port) else library.EXIT_FAILED
    uvicorn.run(
        "service.app:create_app",
        factory=True,
        host=host,
        port=port,
        workers=settings.workers if args.workers is None else args.workers,
        access_log=False,
    )
    return library.EXIT_OK


COMMANDS: dict[str, library.Command] = {
    **library.COMMANDS,
    "serve": library.Command("run the web service (python -m service)", serve_arguments, serve),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``procmod`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    return library.main(argv, COMMANDS)
