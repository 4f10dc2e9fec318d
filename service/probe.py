"""The health probe and the serving flags, importing neither the app nor the library, so
that ``python -m service --check`` (the Docker HEALTHCHECK, every 30 s) costs a
request, not the loading of the library's compiled kernels."""

import argparse
import urllib.request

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


def address(args: argparse.Namespace) -> tuple[str, int]:
    """``(host, port)``: the flags where given, else the settings."""
    settings = get_settings()
    host = settings.host if args.host is None else args.host
    return host, settings.port if args.port is None else args.port
