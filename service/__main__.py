"""``python -m service``: ``procmod serve`` on its own (the Docker CMD and HEALTHCHECK),
or ``python -m service worker``: ``procmod worker``, a Celery batch worker."""

import argparse
import sys

from .cli import main as procmod
from .cli import serve, serve_arguments


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` as ``procmod serve`` does; serve, or probe with ``--check``
    (``worker ...`` runs ``procmod worker ...``)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["worker"]:
        return procmod(argv)
    parser = argparse.ArgumentParser(
        prog="python -m service", description="Run the procmod web service, or probe one."
    )
    serve_arguments(parser)
    return serve(parser.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
