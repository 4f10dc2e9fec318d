"""Every recipe's output at its defaults is the recorded one (tests/golden/defaults.json).

Refactors must leave these bytes alone; a deliberate change of output rewrites
the file with ``python scripts/golden.py --write`` beside a recipe version bump.
"""

import importlib.util
import json
from pathlib import Path

import pytest

from modellib import recipes

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = json.loads((ROOT / "tests" / "golden" / "defaults.json").read_text())


@pytest.fixture(scope="module")
def current():
    spec = importlib.util.spec_from_file_location("golden", ROOT / "scripts" / "golden.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.identities()


def test_every_recipe_is_recorded():
    assert sorted(GOLDEN) == sorted(recipes.names())


@pytest.mark.parametrize("field", ["key", "glb_sha256"])
def test_defaults_are_unchanged(current, field):
    assert {n: v[field] for n, v in current.items()} == {n: v[field] for n, v in GOLDEN.items()}
