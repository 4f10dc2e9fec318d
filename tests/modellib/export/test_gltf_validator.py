"""The Khronos glTF-Validator finds no error and no warning in our files.

Runs ``scripts/validate_gltf.mjs`` (node, npm package ``gltf-validator`` from the
lockfile) once over every file. Without node or the package the test is skipped
on a workstation and fails under CI (``CI`` set), where ``npm ci`` provides them.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
from pathlib import Path

import pytest
from pydantic import ValidationError

from modellib import Model, recipes
from modellib.errors import ParameterError
from modellib.export import to_glb, to_gltf

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / "scripts" / "validate_gltf.mjs"
PACKAGE = ROOT / "node_modules" / "gltf-validator"
DRAWS = 3
MAX_FACES = 20_000  # keep drawn models small enough for a quick suite


def drawn_params(recipe: recipes.Recipe, seed: int) -> dict:
    """Valid parameters drawn within the schema bounds.

    Integers (counts of parts, cells and levels, which drive the face count) are
    drawn up to their default, to keep the suite quick; parameters are redrawn
    when cross-field checks reject them or the recipe's face estimate is over
    `MAX_FACES`.
    """
    rng = random.Random(f"{recipe.name}-{seed}")
    props = recipe.Params.model_json_schema()["properties"]
    for _ in range(50):
        values = {}
        for name, prop in props.items():
            if prop.get("type") == "integer":
                values[name] = rng.randint(prop["minimum"], prop["default"])
            elif prop.get("type") == "number":
                values[name] = rng.uniform(prop["minimum"], prop["maximum"])
            elif prop.get("type") == "boolean":
                values[name] = rng.random() < 0.5
        try:
            params = recipe.params(values)
        except ValidationError:
            continue
        if recipe.estimate_faces is None or recipe.estimate_faces(params) <= MAX_FACES:
            return params.model_dump(mode="json")
    raise AssertionError(f"{recipe.name}: no valid small parameters drawn in 50 tries")


def validate(paths: list[Path]) -> dict:
    node = shutil.which("node")
    if node is None or not PACKAGE.is_dir():
        missing = "node" if node is None else str(PACKAGE)
        if os.environ.get("CI"):
            pytest.fail(f"{missing} is required under CI (npm ci installs gltf-validator)")
        pytest.skip(f"{missing} not found; run `npm ci`")
    run = subprocess.run(
        [node, str(SCRIPT), *map(str, paths)], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert run.returncode in (0, 1), run.stderr
    return json.loads(run.stdout)


def test_every_file_validates_clean(tmp_path, make_figure):
    files: dict[str, bytes] = {}
    figure = make_figure()
    files["figure.glb"] = to_glb(figure, metadata={"recipe": "figure", "params": {}})
    files["figure.gltf"] = to_gltf(figure)
    files["figure.rig.gltf"] = to_gltf(figure, rig=True)
    files["figure.walk.gltf"] = to_gltf(figure, animation="walk")
    big = Model.box(cells=(185, 185, 1))  # one part over 65 535 vertices: 32-bit indices
    files["big.glb"] = to_glb(big)
    smooth = Model.box(cells=(2, 2, 2))
    smooth.select(name="body").select(y=(0.5, 1), name="top")
    smooth.subdivide(levels=4)
    files["smooth.glb"] = to_glb(smooth)
    for name in recipes.names():
        recipe = recipes.get(name)
        for i in range(DRAWS + 1):
            params = recipe.params() if i == 0 else recipe.params(drawn_params(recipe, i))
            try:
                model = recipe.build(params)
            except ParameterError:
                continue  # a combination the recipe itself rejects
            meta = {
                "recipe": name,
                "recipe_version": recipe.version,
                "params": params.model_dump(mode="json"),
                "key": f"{i:032x}",
            }
            files[f"{name}-{i}.glb"] = to_glb(model, metadata=meta)
            files[f"{name}-{i}.rig.glb"] = to_glb(model, metadata=meta, rig=True)
            files[f"{name}-{i}.walk.glb"] = to_glb(model, metadata=meta, animation="walk")
    paths = []
    for fname, data in files.items():
        (tmp_path / fname).write_bytes(data)
        paths.append(tmp_path / fname)

    report = validate(paths)
    assert report["validator"].startswith("2.")
    assert len(report["files"]) == len(paths)
    dirty = {
        Path(f["file"]).name: f.get("messages", f.get("failure"))
        for f in report["files"]
        if "failure" in f or f["errors"] or f["warnings"]
    }
    assert not dirty, json.dumps(dirty, indent=1)[:4000]
    assert report["ok"]
    assert all(f"{name}-0.rig.glb" in files for name in recipes.names())


def test_validator_script_reports_a_broken_file(tmp_path, make_figure):
    data = bytearray(to_glb(make_figure()))
    data[8:12] = (len(data) + 4).to_bytes(4, "little")  # a wrong total length
    bad = tmp_path / "bad.glb"
    bad.write_bytes(bytes(data))
    report = validate([bad])
    assert not report["ok"]
    (entry,) = report["files"]
    assert "failure" in entry or entry["errors"] > 0
