"""The library's command line (``python -m modellib``): recipes, schema, build, errors.

The ``procmod`` console script mounts these commands beside ``serve``; it is
tested in ``tests/service/test_console_script.py``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from modellib import cli, recipes
from modellib.export import FORMATS

ROOT = Path(__file__).resolve().parents[2]
NAMES = recipes.names()


def glb_json(data: bytes) -> dict:
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20 : 20 + length])


def numeric_field(recipe: recipes.Recipe) -> tuple[str, float | int]:
    """A numeric parameter and a valid non-default value for it."""
    for name, prop in recipe.Params.model_json_schema()["properties"].items():
        if prop.get("type") in ("number", "integer") and prop["maximum"] > prop["default"]:
            return name, prop["maximum"]
    raise AssertionError(f"{recipe.name} has no numeric parameter below its maximum")


def test_recipes_lists_names_and_titles(capsys):
    assert cli.main(["recipes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == NAMES
    for line, name in zip(lines, NAMES, strict=True):
        assert line.endswith(recipes.get(name).title)
    assert cli.main(["recipes", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["name"], r["title"], r["version"]) for r in rows] == [
        (n, recipes.get(n).title, recipes.get(n).version) for n in NAMES
    ]


@pytest.mark.parametrize("name", NAMES)
def test_schema_prints_the_params_schema(capsys, name):
    assert cli.main(["schema", name]) == 0
    assert json.loads(capsys.readouterr().out) == recipes.get(name).Params.model_json_schema()


@pytest.mark.parametrize("name", NAMES)
def test_build_writes_a_glb_with_the_set_values(tmp_path, capsys, name):
    recipe = recipes.get(name)
    field, value = numeric_field(recipe)
    out = tmp_path / "model.glb"
    assert cli.main(["build", name, "--set", f"{field}={value}", "-o", str(out)]) == 0
    doc = glb_json(out.read_bytes())
    extras = doc["asset"]["extras"]
    assert extras["recipe"] == name and extras["recipe_version"] == recipe.version
    canonical = recipes.canonical_params(recipe.params({field: value}))
    assert extras["params"] == canonical
    # the key the service would give the same build
    assert extras["key"] == recipes.model_key(recipe, canonical)
    assert doc["nodes"][0]["name"] == (name if name not in recipe.build().selections else "all")
    assert str(out) in capsys.readouterr().err


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_format_flag_and_extension(tmp_path, monkeypatch, fmt):
    name = NAMES[0]
    monkeypatch.chdir(tmp_path)
    form = FORMATS[fmt]
    flags = ["-f", fmt] if form.rig_of is None else ["-f", form.rig_of, "--rig"]
    flags += ["--animation", form.animation] if form.animation else []
    assert cli.main(["build", name, *flags]) == 0  # default name from the recipe
    written = tmp_path / f"{name}{FORMATS[fmt].extension}"
    model = recipes.build(name)
    recipe = recipes.get(name)
    canonical = recipes.canonical_params(recipe.params())
    meta = {
        "recipe": name,
        "recipe_version": recipe.version,
        "params": canonical,
        "key": recipes.model_key(recipe, canonical),
        **recipe.measure(recipe.params(), model),  # size and measures, as the service writes
    }
    assert written.read_bytes() == FORMATS[fmt].writer(model, metadata=meta)
    # without -f the output's extension picks the format
    target = tmp_path / f"other{FORMATS[fmt].extension}"
    assert cli.main(["build", name, "-o", str(target)]) == 0
    assert target.read_bytes() == written.read_bytes()


def test_build_to_stdout(capsysbinary):
    assert cli.main(["build", NAMES[0], "-o", "-"]) == 0
    assert capsysbinary.readouterr().out[:4] == b"glTF"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "no_such_parameter=1"], "no_such_parameter"),
        (["--set", "{field}=1e9"], "{field}"),
        (["--set", "{field}=tall"], "{field}"),
        (["--set", "oops"], "NAME=VALUE"),
    ],
)
def test_bad_parameters_print_the_error_and_fail(tmp_path, capsys, args, needle):
    field, _ = numeric_field(recipes.get(NAMES[0]))
    args = [a.format(field=field) for a in args]
    out = tmp_path / "x.glb"
    assert cli.main(["build", NAMES[0], *args, "-o", str(out)]) == cli.EXIT_USAGE
    assert needle.format(field=field) in capsys.readouterr().err
    assert not out.exists()


def test_unknown_recipe_fails(capsys):
    assert cli.main(["schema", "no_such_recipe"]) == cli.EXIT_USAGE
    assert "no_such_recipe" in capsys.readouterr().err


def test_unknown_command_and_format_are_usage_errors():
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["fly"])
    assert exit_info.value.code == 2
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["build", NAMES[0], "-f", "fbx"])
    assert exit_info.value.code == 2


def test_python_dash_m_runs_the_cli():
    run = subprocess.run(
        [sys.executable, "-m", "modellib", "recipes"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert [line.split()[0] for line in run.stdout.splitlines()] == NAMES


def test_the_library_cli_has_no_web_command_and_imports_no_web_package():
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["serve"])
    assert exit_info.value.code == 2  # not one of the library's commands
    code = "import json, sys, modellib.cli; print(json.dumps(sorted(sys.modules)))"
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert run.returncode == 0, run.stderr
    loaded = {name.partition(".")[0] for name in json.loads(run.stdout)}
    assert {"modellib", "numpy"} <= loaded
    assert loaded.isdisjoint({"service", "fastapi", "starlette", "uvicorn"})
