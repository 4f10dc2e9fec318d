"""Reliability fixtures (the processes are in ``processes.py``)."""

from collections.abc import Iterator
from pathlib import Path

import pytest
from processes import Server


@pytest.fixture
def server(tmp_path: Path) -> Iterator:
    """``server(**settings)``: a started `Server` (stopped at the end of the test)."""
    started: list[Server] = []

    def start(**settings: object) -> Server:
        folder = tmp_path / f"server-{len(started)}"
        folder.mkdir()
        one = Server(folder, settings)
        started.append(one)
        return one.start()

    yield start
    for one in started:
        one.stop()


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One started `Server` (process pool, defaults) for a whole module."""
    one = Server(tmp_path_factory.mktemp("service"), {"build_pool": "process"})
    try:
        yield one.start()
    finally:
        one.stop()
