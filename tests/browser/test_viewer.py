"""The viewer in real headless Chromium against a live service: loading, rendering
every recipe, sliders, shared links, part selection and validation errors.

Expected counts come from building the same parameters with `modellib` in this
process: the page must show exactly the model the library makes.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from harness import PRESERVE_DRAWING_BUFFER, open_viewer, reveal, settled, type_value, viewer_url
from playwright.sync_api import Page, expect

from modellib import recipes

HIGHLIGHT = 0x2F7DFF  # viewer.js: emissive colour of the selected part


def expected_counts(recipe: str, params: dict[str, Any] | None = None) -> tuple[int, int]:
    """(faces, triangles) of the model `modellib` builds; polygons fan into n - 2 triangles."""
    model = recipes.build(recipe, params)
    return model.num_faces, int((model.face_sizes - 2).sum())


def stats(page: Page) -> dict[str, Any]:
    """The page's stats plus the triangles three.js drew in its last frame."""
    return page.evaluate(
        "() => ({...window.procmod.stats,"
        " drawn: window.procmod.viewer.renderer.info.render.triangles})"
    )


def state(page: Page) -> dict[str, Any]:
    return page.evaluate(
        "() => JSON.parse(JSON.stringify({"
        " recipe: window.procmod.state.recipe, params: window.procmod.state.params,"
        " shown: window.procmod.state.shown && window.procmod.state.shown.params,"
        " selected: window.procmod.state.selectedPart}))"
    )


def screen_box(page: Page, part: str) -> tuple[float, float, float, float]:
    """(left, top, right, bottom) canvas pixels of the projected bounding box of
    ``part``'s own meshes."""
    return tuple(
        page.evaluate(
            """async (name) => {
                const THREE = await import('three');
                const { viewer, tree } = window.procmod;
                const part = tree.find(name), box = new THREE.Box3();
                viewer.content.traverse((n) => {
                    if (!n.isMesh || tree.partOf(n) !== part) return;  // not its sub-parts
                    n.geometry.computeBoundingBox();
                    box.union(n.geometry.boundingBox.clone().applyMatrix4(n.matrixWorld));
                });
                const canvas = viewer.renderer.domElement;
                const xs = [], ys = [];
                for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y])
                    for (const z of [box.min.z, box.max.z]) {
                        const p = new THREE.Vector3(x, y, z).project(viewer.camera);
                        xs.push((p.x + 1) / 2 * canvas.clientWidth);
                        ys.push((1 - p.y) / 2 * canvas.clientHeight);
                    }
                return [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
            }""",
            part,
        )
    )


def test_page_loads_without_console_errors(page, server, console, screenshot):
    assert open_viewer(page, server) == "ready"
    options = page.locator("#recipe option").evaluate_all("(os) => os.map((o) => o.value)")
    assert options == recipes.names()
    first = recipes.get(recipes.names()[0])
    assert state(page)["recipe"] == first.name
    fields = page.locator("[data-param]").evaluate_all("(cs) => cs.map((c) => c.dataset.param)")
    assert fields == list(first.Params.model_fields)
    expect(page.locator("#banner")).to_be_hidden()
    expect(page.locator("#param-errors")).to_be_hidden()
    screenshot(page)
    assert console.unexpected() == []


def test_the_canvas_is_kept_readable_only_when_a_test_asks(page, server):
    preserved = (
        "() => window.procmod.viewer.renderer.getContext()"
        ".getContextAttributes().preserveDrawingBuffer"
    )
    page.goto(server)
    assert settled(page) == "ready"
    assert page.evaluate(preserved) is False
    assert open_viewer(page, server) == "ready"
    assert page.evaluate(preserved) is True
    assert page.url.endswith(PRESERVE_DRAWING_BUFFER)  # kept in the links the page writes


@pytest.mark.parametrize("recipe", recipes.names())
def test_every_recipe_renders_its_model(page, server, screenshot, recipe):
    assert open_viewer(page, viewer_url(server, recipe)) == "ready"
    faces, triangles = expected_counts(recipe)
    got = stats(page)
    assert got["faces"] == faces
    assert got["triangles"] == triangles  # counted over the scene's meshes
    assert got["drawn"] == triangles  # what WebGL was asked to draw
    assert got["meshes"] >= 1
    assert state(page)["shown"] == recipes.get(recipe).Params().model_dump(mode="json")
    screenshot(page)


def test_moving_a_slider_changes_the_model(page, server, screenshot):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    before = stats(page)
    start = state(page)["params"]["leg_segments"]

    reveal(page, "leg_segments")  # the Detail folder starts folded
    slider = page.locator("[data-param=leg_segments] .lil-slider").bounding_box()
    y = slider["y"] + slider["height"] / 2
    page.mouse.move(slider["x"] + 0.1 * slider["width"], y)
    page.mouse.down()
    page.mouse.move(slider["x"] + 0.7 * slider["width"], y, steps=8)
    page.mouse.up()
    assert settled(page) == "ready"

    now = state(page)
    segments = now["params"]["leg_segments"]
    assert segments > start
    assert now["shown"] == now["params"]
    expect(page.locator("[data-param=leg_segments] input")).to_have_value(str(segments))
    assert f"leg_segments={segments}" in page.url
    faces, triangles = expected_counts("table", {"leg_segments": segments})
    after = stats(page)
    assert (after["faces"], after["drawn"]) == (faces, triangles)
    assert after["faces"] != before["faces"]
    assert after["etag"] != before["etag"]
    screenshot(page)


def test_a_shared_url_restores_the_parameters(page, browser, server, console, screenshot):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    for field, value in [("length", 2.2), ("width", 1.1), ("leg_segments", 5)]:
        type_value(page, field, value)
        assert settled(page) == "ready"
    shared = state(page)
    assert shared["params"] | {"length": 2.2, "width": 1.1, "leg_segments": 5} == shared["params"]
    link, key = page.url, stats(page)["key"]
    screenshot(page, "sender")

    other = browser.new_context(viewport=page.viewport_size)
    try:
        opened = other.new_page()
        console.watch(opened)
        assert open_viewer(opened, link) == "ready"
        restored = state(opened)
        assert restored["params"] == shared["params"]
        assert restored["shown"] == shared["params"]
        for field, value in shared["params"].items():
            expect(opened.locator(f"[data-param={field}] input")).to_have_value(str(value))
        assert stats(opened)["key"] == key
        screenshot(opened, "receiver")
    finally:
        other.close()


def test_a_key_link_reopens_the_model_with_its_sliders(page, browser, server, screenshot):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    type_value(page, "leg_segments", 5)
    assert settled(page) == "ready"
    shared, key = state(page)["params"], stats(page)["key"]
    assert shared["leg_segments"] == 5

    other = browser.new_context(viewport=page.viewport_size)
    try:
        opened = other.new_page()
        assert open_viewer(opened, f"{server}?key={key}") == "ready"
        assert state(opened)["recipe"] == "table"
        assert state(opened)["params"] == state(opened)["shown"] == shared
        expect(opened.locator("[data-param=leg_segments] input")).to_have_value("5")
        assert stats(opened)["key"] == key
        assert "leg_segments=5" in opened.url and "key=" not in opened.url
        screenshot(opened)
    finally:
        other.close()


def test_an_unknown_key_link_is_reported_and_opens_the_defaults(page, server, console):
    console.allow_failed_loads()  # the 404 of the key's source
    assert open_viewer(page, f"{server}?key={'0' * 32}") == "ready"
    expect(page.locator("#param-errors")).to_contain_text("does not know the linked model")


def test_the_download_links_point_at_every_offered_format(page, server):
    assert open_viewer(page, viewer_url(server, "chair")) == "ready"
    key = stats(page)["key"]
    for ext in ("glb", "obj", "stl", "usdz"):
        link = page.locator(f"#download-{ext}")
        expect(link).not_to_have_attribute("aria-disabled", "true")
        assert link.get_attribute("href").endswith(f"/api/models/{key}.{ext}")
        with page.expect_download() as download:
            link.click()
        assert download.value.suggested_filename == f"chair-{key[:12]}.{ext}"
        if ext == "usdz":
            assert Path(download.value.path()).read_bytes()[:2] == b"PK"  # a zip package


def test_clicking_a_part_in_the_tree_highlights_it(page, server, screenshot):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    before = screenshot(page, "before")

    page.locator("[data-part=leg_1]").click()
    assert state(page)["selected"] == "leg_1"
    expect(page.locator("[data-part=leg_1]")).to_have_attribute("aria-pressed", "true")
    expect(page.locator("[data-part=leg_1]")).to_have_class("part selected")
    expect(page.locator("[data-part=top]")).to_have_attribute("aria-pressed", "false")
    expect(page.locator("#selection")).to_contain_text("leg_1")
    emissive = page.evaluate(
        """() => { const out = {};
            const { viewer, tree } = window.procmod;
            viewer.content.traverse((n) => {
                const part = n.isMesh && tree.partOf(n);
                if (part) out[part.userData.name ?? part.name] = n.material.emissive.getHex();
            });
            return out; }"""
    )
    assert emissive.pop("leg_1") == HIGHLIGHT
    assert HIGHLIGHT not in emissive.values()

    after = screenshot(page, "selected")
    changed = np.abs(after.astype(int) - before.astype(int)).max(axis=2) > 8
    assert changed.sum() > 100
    left, top, right, bottom = screen_box(page, "leg_1")
    rows, cols = np.nonzero(changed)
    inside = (cols >= left - 2) & (cols <= right + 2) & (rows >= top - 2) & (rows <= bottom + 2)
    assert inside.all(), "pixels outside leg_1 changed"

    page.locator("[data-part=leg_1]").click()  # a second click clears the selection
    assert state(page)["selected"] is None
    expect(page.locator(".part.selected")).to_have_count(0)
    cleared = screenshot(page, "cleared")
    assert np.abs(cleared.astype(int) - before.astype(int)).max() <= 2


def test_clicking_the_model_picks_the_part_under_the_pointer(page, server, screenshot):
    assert open_viewer(page, viewer_url(server, "table")) == "ready"
    left, top, right, bottom = screen_box(page, "top")
    canvas = page.locator("#view canvas")
    canvas.click(position={"x": (left + right) / 2, "y": (top + bottom) / 2})
    assert state(page)["selected"] == "top"
    expect(page.locator("[data-part=top]")).to_have_attribute("aria-pressed", "true")
    screenshot(page)
    canvas.click(position={"x": 3, "y": 3})  # empty space
    assert state(page)["selected"] is None


def test_an_invalid_combination_shows_the_error_at_its_control(page, server, console, screenshot):
    console.allow_failed_loads()
    assert open_viewer(page, viewer_url(server, "table", width=0.5)) == "ready"
    good = state(page)["shown"]

    type_value(page, "leg_inset", 0.2)  # 2 × (0.2 + 0.06) m ≥ the 0.5 m width
    assert settled(page) == "error"
    error = page.locator("[data-error-for=leg_inset]")
    expect(error).to_be_visible()
    expect(error).to_contain_text("must be less than the top's smaller side")
    expect(page.locator("#param-leg_inset")).to_have_class(re.compile(r"\binvalid\b"))
    assert state(page)["shown"] == good  # the last good model stays in view
    screenshot(page, "invalid")

    page.locator("#reset-params button").click()
    assert settled(page) == "ready"
    expect(page.locator("[data-error-for]")).to_have_count(0)
    screenshot(page, "reset")


def test_an_out_of_range_link_shows_the_error_until_fixed(page, server, console, screenshot):
    console.allow_failed_loads()
    assert open_viewer(page, viewer_url(server, "table", length=9)) == "error"
    error = page.locator("[data-error-for=length]")
    expect(error).to_contain_text("less than or equal to 3")
    expect(page.locator("#placeholder")).to_be_visible()  # nothing to show yet

    type_value(page, "length", 2.5)
    assert settled(page) == "ready"
    expect(page.locator("[data-error-for=length]")).to_have_count(0)
    assert state(page)["shown"]["length"] == 2.5
    screenshot(page)


def test_an_unreadable_link_value_is_reported_and_ignored(page, server, screenshot):
    assert open_viewer(page, viewer_url(server, "table", length="abc", width=1.2)) == "ready"
    expect(page.locator("#param-errors")).to_contain_text("length=abc")
    shown = state(page)["shown"]
    assert (shown["length"], shown["width"]) == (recipes.get("table").Params().length, 1.2)
    screenshot(page)
