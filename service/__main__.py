"""``python -m service``: ``procmod serve`` on its own (the Docker CMD and HEALTHCHECK),
or ``python -m service worker``: ``procmod worker``, a Celery batch worker."""

import argparse
import sys

from .probe import address, check, serve_arguments


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` as ``procmod serve`` does; serve, or probe with ``--check``
    (``worker ...`` runs ``procmod worker ...``)."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(
        prog="python -m service", description="Run the procmod web service, or probe one."
    )
    serve_arguments(parser)
    if argv[:1] != ["worker"]:
        args = parser.parse_args(argv)
        if args.check:  # answered here: the probe never loads the library
            return 0 if check(*address(args)) else 1
    from . import cli  # the app and the library, with their compiled kernels

    return cli.main(argv) if argv[:1] == ["worker"] else cli.serve(args)


if __name__ == "__main__":
    raise SystemExit(main())
