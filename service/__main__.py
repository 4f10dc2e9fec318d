"""``python -m service``: ``procmod serve`` on its own (the Docker CMD and HEALTHCHECK)."""

import argparse

from .cli import serve, serve_arguments


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` as ``procmod serve`` does; serve, or probe with ``--check``."""
    parser = argparse.ArgumentParser(
        prog="python -m service", description="Run the procmod web service, or probe one."
    )
    serve_arguments(parser)
    return serve(parser.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
