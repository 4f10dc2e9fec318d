"""``python -m service``: run the app under uvicorn; ``--check`` probes a running one.

Command-line flags override the ``PROCMOD_HOST``, ``PROCMOD_PORT`` and
``PROCMOD_WORKERS`` settings; every other setting is read from the environment
by each worker. ``--check`` (the Docker HEALTHCHECK) exits 0 when ``/healthz``
answers 200 at that host and port, else 1.
"""

import argparse
import sys
import urllib.request
from collections.abc import Sequence

import uvicorn

from .config import get_settings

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


def main(argv: Sequence[str] | None = None) -> None:
    """Parse ``argv``; serve until interrupted, or probe with ``--check``."""
    settings = get_settings()
    parser = argparse.ArgumentParser(prog="python -m service", description=__doc__)
    parser.add_argument("--host", default=settings.host, help=f"default {settings.host}")
    parser.add_argument("--port", type=int, default=settings.port, help=f"default {settings.port}")
    parser.add_argument(
        "--workers", type=int, default=settings.workers, help=f"default {settings.workers}"
    )
    parser.add_argument("--check", action="store_true", help="probe /healthz and exit 0 or 1")
    args = parser.parse_args(argv)
    if args.check:
        sys.exit(0 if check(args.host, args.port) else 1)
    uvicorn.run(
        "service.app:create_app",
        factory=True,
        host=args.host,
        port=args.port,
        workers=args.workers,
        access_log=False,
    )


if __name__ == "__main__":
    main()
