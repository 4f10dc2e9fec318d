"""Record or check the identity of every recipe's output at its defaults.

``python scripts/golden.py``        prints the model key and the SHA-256 of the GLB
``python scripts/golden.py --write`` rewrites tests/golden/defaults.json

The JSON file is what `tests/modellib/test_golden.py` asserts: a refactor must
leave it unchanged; a change of output rewrites it in the same commit as the
recipe version bump that explains it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

from modellib import export, recipes

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "golden" / "defaults.json"


def identities() -> dict[str, dict[str, str]]:
    """Per recipe: ``{"key": model key, "glb_sha256": hash of the default GLB}``."""
    out = {}
    for name in recipes.names():
        recipe = recipes.get(name)
        params = recipe.params()
        key = recipes.model_key(recipe, recipes.canonical_params(params))
        glb = export.to_glb(recipe.build(params))
        out[name] = {"key": key, "glb_sha256": hashlib.sha256(glb).hexdigest()}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="rewrite the golden file")
    args = parser.parse_args()
    text = json.dumps(identities(), indent=2, sort_keys=True) + "\n"
    if args.write:
        GOLDEN.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
