"""Shared test settings: hypothesis profiles sized for a 2-core CI machine.

``ci`` (loaded by default) draws the same examples on every run; ``HYPOTHESIS_PROFILE=explore``
draws fresh ones each time, to look for new failures."""

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,  # the same examples on every run: CI answers for this code, not a seed
)
settings.register_profile("explore", parent=settings.get_profile("ci"), derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True)
def _own_data_dir(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch):
    """Each test's service gets its own persistent store (``PROCMOD_DATA_DIR``), so no
    build is answered from a file an earlier test (or run) left in ~/.cache."""
    monkeypatch.setenv("PROCMOD_DATA_DIR", str(tmp_path_factory.mktemp("data")))
