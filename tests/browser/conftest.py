"""Browser test fixtures: one service and one headless Chromium for the browser tests
(module scope, so Playwright's event loop is gone before other modules' async
tests run), a fresh page per test whose console is checked when the test ends.

A test fails if its page leaves any console error or warning, or an uncaught
error, beyond those `harness.Console` allows.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from harness import Console, canvas_pixels, canvas_png, foreground, launch, serve
from playwright.sync_api import Browser, Page, sync_playwright

VIEWPORT = {"width": 1280, "height": 800}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Base URL of a ``python -m service`` on a free 127.0.0.1 port, with a persistent
    store of its own (not ~/.cache/procmod, whose files earlier runs wrote)."""
    with serve({"PROCMOD_DATA_DIR": str(tmp_path_factory.mktemp("data"))}) as base:
        yield base


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as playwright:
        browser = launch(playwright)
        yield browser
        browser.close()


@pytest.fixture
def console() -> Console:
    return Console()


@pytest.fixture
def page(browser: Browser, console: Console) -> Iterator[Page]:
    """A page in a fresh context; its console must stay clean (see the module doc)."""
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    console.watch(page)
    yield page
    context.close()
    assert console.unexpected() == []


@pytest.fixture
def screenshot(tmp_path: Path):
    """``screenshot(page, name)``: capture the 3D view, check that it shows a model,
    and return the (h, w, 3) pixels. The PNG is kept in the test's tmp_path."""

    def take(page: Page, name: str = "view") -> np.ndarray:
        canvas_png(page, tmp_path / f"{name}.png")
        pixels = canvas_pixels(page)
        assert_shows_a_model(pixels)
        return pixels

    return take


def assert_shows_a_model(pixels: np.ndarray) -> None:
    """Not blank: at least 2 % of the view is shaded model (coloured, not the grey
    background or grid) in at least 64 distinct colours. A scene with only the
    grid measures 0.2 % in 6 colours; the default chair 19 % in about 450."""
    mask = foreground(pixels)
    assert mask.mean() >= 0.02, f"only {mask.mean():.2%} of the view shows a model"
    colours = np.unique(pixels[mask], axis=0)
    assert len(colours) >= 64, f"the model is drawn in only {len(colours)} colours"
