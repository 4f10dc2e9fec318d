"""The README's recipe walkthrough runs, registers, and builds a valid solid."""

import re
from pathlib import Path

import numpy as np
import pytest

from modellib import recipes

README = Path(__file__).resolve().parents[1] / "README.md"


def recipe_example() -> str:
    section = README.read_text().split("## Writing a recipe", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_recipe_example_builds_a_closed_stool():
    namespace: dict = {}
    exec(compile(recipe_example(), str(README), "exec"), namespace)
    try:
        stool = recipes.build("stool", height=0.6, dome=0.05)
        assert stool.is_closed() and stool.is_manifold() and stool.is_consistently_oriented()
        assert stool.euler_characteristic() == 2 and stool.signed_volume() > 0
        assert stool.hierarchy() == {
            "seat": {"cushion": {}, "leg_1": {}, "leg_2": {}, "leg_3": {}, "leg_4": {}}
        }
        assert stool.vertices[:, 1].min() == pytest.approx(0.0, abs=1e-12)
        assert stool.vertices[:, 1].max() == pytest.approx(0.6 + 0.05, abs=1e-3)
        cushion = stool.selection("cushion")
        assert cushion.num_faces > 9 * 8  # refined: each level doubles the top's faces
        assert np.all(np.isfinite(stool.vertices))
    finally:
        recipes.unregister("stool")


def test_readme_library_examples_run():
    section = README.read_text().split("## The library and the command line", 1)[1]
    section = section.split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 2
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})


def test_readme_settings_table_matches_the_settings():
    from service.config import Settings

    rows = re.findall(r"^\| `PROCMOD_(\w+)` \| (.+?) \|", README.read_text(), re.M)
    assert rows, "the README lists the settings"
    fields = Settings.model_fields
    for name, default in rows:
        field = fields[name.lower()]
        expected = field.default if field.default_factory is None else field.default_factory()
        shown = default.strip("`")
        if expected in ([], ""):
            assert shown == "(none)"
        elif isinstance(expected, (int, float)):
            assert type(expected)(shown) == expected, name
        else:
            assert shown == str(expected), name
    listed = {name.lower() for name, _ in rows}
    assert listed == set(fields) - {"static_dir"}, "every setting but the viewer path is listed"
