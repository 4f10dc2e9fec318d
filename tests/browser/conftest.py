"""Browser test fixtures: one service and one headless Chromium per session, a fresh
page per test whose console is checked when the test ends.

The only console lines a test may leave are SwiftShader's "GPU stall due to
ReadPixels" performance warnings and, where the test says it provokes them
(`Console.allow_failed_loads`), Chrome's "Failed to load resource" lines for
deliberate 4xx answers. Anything else, and any uncaught page error, fails.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from harness import canvas_pixels, foreground, launch, serve
from playwright.sync_api import Browser, ConsoleMessage, Page, sync_playwright

VIEWPORT = {"width": 1280, "height": 800}
ALWAYS_ALLOWED = re.compile(r"GPU stall due to ReadPixels")
FAILED_LOAD = re.compile(r"^Failed to load resource: the server responded with a status of 4\d\d")


@dataclass
class Console:
    """Console messages (errors and warnings) and uncaught errors of one page."""

    messages: list[str] = field(default_factory=list)
    failed_loads_allowed: bool = False

    def record(self, message: ConsoleMessage) -> None:
        if message.type in ("error", "warning"):
            self.messages.append(f"console.{message.type}: {message.text}")

    def allow_failed_loads(self) -> None:
        """The test provokes 4xx answers on purpose; Chrome logs each one."""
        self.failed_loads_allowed = True

    def unexpected(self) -> list[str]:
        def allowed(line: str) -> bool:
            text = line.split(": ", 1)[1]
            return bool(
                ALWAYS_ALLOWED.search(text)
                or (self.failed_loads_allowed and FAILED_LOAD.match(text))
            )

        return [line for line in self.messages if not allowed(line)]


@pytest.fixture(scope="session")
def server() -> Iterator[str]:
    """Base URL of a ``python -m service`` on a free 127.0.0.1 port."""
    with serve() as base:
        yield base


@pytest.fixture(scope="session")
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
    page.on("console", console.record)
    page.on("pageerror", lambda error: console.messages.append(f"pageerror: {error}"))
    yield page
    context.close()
    assert console.unexpected() == []


@pytest.fixture
def screenshot(tmp_path: Path):
    """``screenshot(page, name)``: capture the 3D view, check that it shows a model,
    and return the (h, w, 3) pixels. The PNG is kept in the test's tmp_path."""

    def take(page: Page, name: str = "view") -> np.ndarray:
        pixels = canvas_pixels(page, tmp_path / f"{name}.png")
        assert_shows_a_model(pixels)
        return pixels

    return take


def assert_shows_a_model(pixels: np.ndarray) -> None:
    """Not blank: at least 2 % of the view is shaded model (coloured, not the grey
    background or grid) in at least 64 distinct colours. An empty scene with only
    the grid measures about 0.5 %; the default table about 12 %."""
    mask = foreground(pixels)
    assert mask.mean() >= 0.02, f"only {mask.mean():.2%} of the view shows a model"
    colours = np.unique(pixels[mask], axis=0)
    assert len(colours) >= 64, f"the model is drawn in only {len(colours)} colours"
