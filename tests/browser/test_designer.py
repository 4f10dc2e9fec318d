"""The viewer's designer tools in real headless Chromium: grouped folders, presets,
seeded variations, undo and redo, PNG snapshots and measurements.

Expected values come from the library in this process (schemas, presets, bounding
boxes) and from `vary`, a Python copy of service/static/vary.js (mulberry32 and the
per-field draw), so the page is checked against an independent implementation.
"""

from __future__ import annotations

import base64
import math
import re
import struct
from typing import Any

import numpy as np
import pytest
from harness import open_viewer, settled, type_value, viewer_url
from playwright.sync_api import Page, expect

from modellib import recipes
from modellib.recipes import canonical_params, model_key

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
VARY_FRACTION = 0.15  # vary.js


def mulberry32(seed: int):
    """vary.js's PRNG: floats in [0, 1) from a 32-bit seed."""
    state = seed & 0xFFFFFFFF

    def imul(a: int, b: int) -> int:
        return (a * b) & 0xFFFFFFFF

    def draw() -> float:
        nonlocal state
        state = (state + 0x6D2B79F5) & 0xFFFFFFFF
        t = imul(state ^ (state >> 15), state | 1)
        t ^= (t + imul(t ^ (t >> 7), t | 61)) & 0xFFFFFFFF
        return ((t ^ (t >> 14)) & 0xFFFFFFFF) / 4294967296

    return draw


def vary(name: str, params: dict[str, Any], rng) -> dict[str, Any]:
    """vary.js's `varyParams` over recipe ``name``'s schema."""
    out = dict(params)
    for field, prop in recipes.get(name).Params.model_json_schema()["properties"].items():
        lo, hi = prop.get("minimum"), prop.get("maximum")
        if prop.get("type") not in ("number", "integer") or prop["group"] == "Detail":
            continue
        if lo is None or hi is None or hi <= lo:
            continue
        value = min(hi, max(lo, params[field] + (2 * rng() - 1) * VARY_FRACTION * (hi - lo)))
        if prop["type"] == "integer":
            step = prop.get("multipleOf", 1)
            low, high = -(-lo // step) * step, hi // step * step
            value = int(min(high, max(low, math.floor(value / step + 0.5) * step)))  # Math.round
        else:
            value = float(f"{value:.6g}")
        out[field] = value
    return out


def state(page: Page) -> dict[str, Any]:
    return page.evaluate(
        "() => JSON.parse(JSON.stringify({params: window.procmod.state.params,"
        " key: window.procmod.stats.key, seed: window.procmod.state.seed,"
        " size: window.procmod.stats.size, measures: window.procmod.stats.measures}))"
    )


def press_vary(page: Page, seed: int | None = None) -> None:
    if seed is not None:
        page.locator("#seed input").fill(str(seed))
    page.locator("#vary button").click()


def key_of(name: str, params: dict[str, Any]) -> str:
    recipe = recipes.get(name)
    return model_key(recipe, canonical_params(recipe.params(params)))


@pytest.mark.parametrize("name", recipes.names())
def test_the_folders_match_the_schema_s_groups(page, server, name):
    assert open_viewer(page, viewer_url(server, name)) == "ready"
    schema = recipes.get(name).Params.model_json_schema()
    folders = page.locator("#param-panel [data-group]")
    assert folders.evaluate_all("(fs) => fs.map((f) => f.dataset.group)") == schema["groups"]
    titles = page.locator("#param-panel [data-group] > .lil-title").all_text_contents()
    assert titles == schema["groups"]
    for field, prop in schema["properties"].items():
        folder = page.locator(f"[data-param={field}]").evaluate(
            "(c) => c.closest('[data-group]').dataset.group"
        )
        assert folder == prop["group"], field
    for group in schema["groups"]:
        closed = page.locator(f'[data-group="{group}"]').evaluate(
            "(f) => f.classList.contains('lil-closed')"
        )
        assert closed == (group == "Detail"), group


def test_choosing_a_preset_changes_the_model_and_the_url(page, server):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    before = state(page)
    expect(page.locator("#preset select")).to_have_value("(custom)")
    coffee = canonical_params(recipes.get("table").presets()["coffee"])
    page.locator("#preset select").select_option("coffee")
    assert settled(page) == "ready"
    now = state(page)
    assert now["params"] == coffee
    assert now["key"] == key_of("table", coffee) != before["key"]
    assert "height=0.5&" in page.url and "length=1.1&" in page.url
    expect(page.locator("[data-param=height] input")).to_have_value("0.5")
    # the preset is only parameters: the same link opens it, and the menu names it
    assert open_viewer(page, page.url) == "ready"
    assert state(page)["key"] == now["key"]
    expect(page.locator("#preset select")).to_have_value("coffee")
    type_value(page, "length", 1.2)
    assert settled(page) == "ready"
    expect(page.locator("#preset select")).to_have_value("(custom)")


def test_vary_with_a_fixed_seed_gives_the_same_parameters_twice(page, server):
    url = viewer_url(server, "human")
    assert open_viewer(page, url) == "ready"
    start = state(page)
    press_vary(page, 1234)
    assert settled(page) == "ready"
    first = state(page)
    assert first["seed"] == 1234 and "&seed=1234" in page.url
    assert first["params"] == vary("human", start["params"], mulberry32(1234))
    assert first["key"] == key_of("human", first["params"]) != start["key"]
    recipes.get("human").params(first["params"])  # inside every bound and rule

    assert open_viewer(page, url) == "ready"  # from the start again
    press_vary(page, 1234)
    assert settled(page) == "ready"
    assert state(page)["params"] == first["params"]
    assert state(page)["key"] == first["key"]

    press_vary(page)  # pressed again: a new seed, another variation of the current one
    assert settled(page) == "ready"
    again = state(page)
    assert again["seed"] != 1234 and again["params"] != first["params"]
    assert page.locator("#seed input").input_value() == str(again["seed"])
    assert open_viewer(page, page.url) == "ready"  # the link keeps the variation and its seed
    assert state(page)["params"] == again["params"]
    assert page.locator("#seed input").input_value() == str(again["seed"])


def _refused_first_draw(base: dict[str, Any]) -> tuple[int, dict[str, Any]]:
    """A seed whose first draw from ``base`` breaks the table's legs-fit rule and whose
    second keeps it, and that second draw."""
    table = recipes.get("table")
    for seed in range(1, 500):
        rng = mulberry32(seed)
        first, second = vary("table", base, rng), vary("table", base, rng)
        try:
            table.params(first)
        except ValueError:
            try:
                table.params(second)
            except ValueError:
                continue
            return seed, second
    raise AssertionError("no such seed in 1..499")


def test_a_refused_draw_is_replaced_by_the_seed_s_next(page, server, console):
    console.allow_failed_loads()  # the refused draw's 422
    base = {**recipes.get("table").Params().model_dump(), "width": 0.5, "leg_inset": 0.16}
    base["leg_thickness"] = 0.08
    seed, expected = _refused_first_draw(base)
    assert open_viewer(page, viewer_url(server, "table", **base)) == "ready"
    start_key = state(page)["key"]
    press_vary(page, seed)
    page.wait_for_function(f"() => window.procmod.stats.key === '{key_of('table', expected)}'")
    assert settled(page) == "ready"
    assert state(page)["params"] == expected
    expect(page.locator("#param-errors")).to_be_hidden()
    page.keyboard.press("Control+z")  # the refused draw left no entry of its own
    page.wait_for_function(f"() => window.procmod.stats.key === '{start_key}'")


def test_undo_and_redo_step_through_the_changes(page, server):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    k0 = state(page)["key"]
    type_value(page, "length", 2.0)
    assert settled(page) == "ready"
    k1 = state(page)["key"]
    type_value(page, "width", 1.2)
    assert settled(page) == "ready"
    k2 = state(page)["key"]
    assert len({k0, k1, k2}) == 3

    page.keyboard.press("Control+z")
    page.wait_for_function(f"() => window.procmod.stats.key === '{k1}'")
    assert settled(page) == "ready"
    assert state(page)["params"]["width"] == 0.9 and "width=0.9&" in page.url
    expect(page.locator("[data-param=width] input")).to_have_value("0.9")
    page.keyboard.press("Control+z")
    page.wait_for_function(f"() => window.procmod.stats.key === '{k0}'")
    assert state(page)["params"] == recipes.get("table").Params().model_dump()
    page.keyboard.press("Control+z")  # the first entry: undo stays on the page
    page.wait_for_timeout(300)
    assert page.url.startswith(server) and state(page)["key"] == k0

    page.keyboard.press("Control+Shift+z")
    page.wait_for_function(f"() => window.procmod.stats.key === '{k1}'")
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function(f"() => window.procmod.stats.key === '{k2}'")
    assert settled(page) == "ready"
    assert state(page)["params"]["width"] == 1.2


def png_alpha(page: Page, png: bytes) -> dict[str, float]:
    """The alpha of a PNG's corners and its opaque fraction, decoded by the browser."""
    return page.evaluate(
        """async (b64) => {
            const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
            const image = await createImageBitmap(new Blob([bytes], {type: 'image/png'}),
                {premultiplyAlpha: 'none', colorSpaceConversion: 'none'});
            const canvas = new OffscreenCanvas(image.width, image.height);
            const context = canvas.getContext('2d');
            context.drawImage(image, 0, 0);
            const data = context.getImageData(0, 0, image.width, image.height).data;
            let opaque = 0;
            for (let i = 3; i < data.length; i += 4) opaque += data[i] === 255;
            const last = data[data.length - 1];
            return {first: data[3], last, opaque: opaque / (data.length / 4)};
        }""",
        base64.b64encode(png).decode(),
    )


def test_the_png_download_is_twice_the_canvas_on_a_transparent_background(page, server):
    page.goto(viewer_url(server, "chair"))  # no #preserve-drawing-buffer
    assert settled(page) == "ready"
    canvas = page.evaluate(
        "() => { const c = window.procmod.viewer.renderer.domElement; return [c.width, c.height]; }"
    )
    with page.expect_download() as info:
        page.locator("#download-png").click()
    download = info.value
    assert re.fullmatch(r"chair-[0-9a-f]{12}\.png", download.suggested_filename)
    png = open(download.path(), "rb").read()
    assert png[:8] == PNG_SIGNATURE
    assert png[12:16] == b"IHDR"
    assert struct.unpack(">II", png[16:24]) == (2 * canvas[0], 2 * canvas[1])
    assert png[25] == 6  # colour type: RGBA
    alpha = png_alpha(page, png)
    assert alpha["first"] == alpha["last"] == 0  # no background, no grid
    assert 0.01 < alpha["opaque"] < 0.9  # the model, opaque
    attributes = "() => window.procmod.viewer.renderer.getContext().getContextAttributes()"
    assert page.evaluate(attributes)["preserveDrawingBuffer"] is False
    assert (
        page.evaluate(
            "() => { const c = window.procmod.viewer.renderer.domElement;"
            " return [c.width, c.height]; }"
        )
        == canvas
    )  # the view is back at its size


MEASURED = ["human", "table", "chair", "luggage"]


@pytest.mark.parametrize("name", MEASURED)
def test_the_measurements_equal_the_library_s_bounding_box(page, server, name):
    assert open_viewer(page, viewer_url(server, name)) == "ready"
    recipe = recipes.get(name)
    params = recipe.params()
    model = recipe.build(params)
    extent = model.vertices.max(axis=0) - model.vertices.min(axis=0)
    text = page.locator("#stats").text_content()
    found = re.search(r"([\d.]+) × ([\d.]+) × ([\d.]+) m \(w × h × d\)", text)
    assert found, text
    np.testing.assert_allclose([float(v) for v in found.groups()], extent, atol=5e-4)
    for measure, value in recipe.measure(params, model)["measures"].items():
        shown = re.search(rf"{measure.replace('_', ' ')} ([\d.]+) m", text)
        assert shown, (measure, text)
        assert abs(float(shown.group(1)) - value) <= 5e-4
    if name == "human":
        assert "height 1.79" in text and "arm span" in text
    if name == "table":
        assert "top height 0.750 m" in text
