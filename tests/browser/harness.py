"""Drive the viewer in headless Chromium: serve the app, launch the browser, read the canvas.

Shared by the browser tests (``conftest.py``) and ``scripts/render_gallery.py``.
`serve` runs ``python -m service`` on a free 127.0.0.1 port until the block ends;
`launch` starts Debian's ``/usr/bin/chromium`` through Playwright (never a
downloaded browser); `Console` collects what a page logs; `open_viewer` loads the
page with its canvas kept readable and waits until it has settled; `canvas_png`
and `canvas_pixels` capture the 3D view (no imaging library needed: pixels come
from WebGL's ``readPixels``); `reveal` opens the folded folder of a parameter and
`type_value` types into its number box.
"""

from __future__ import annotations

import base64
import contextlib
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlencode

import httpx
import numpy as np
from playwright.sync_api import Browser, ConsoleMessage, Page, Playwright

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
]
START_TIMEOUT_S = 30.0
SETTLE_TIMEOUT_MS = 60_000
#: SwiftShader's performance note whenever the canvas is read back; harmless.
READ_PIXELS_STALL = re.compile(r"GPU stall due to ReadPixels")
#: The URL hash that turns on the viewer's preserveDrawingBuffer (service/static/app.js).
PRESERVE_DRAWING_BUFFER = "#preserve-drawing-buffer"
#: Chrome logs every 4xx answer, also the ones a test or figure provokes on purpose.
FAILED_LOAD = re.compile(r"^Failed to load resource: the server responded with a status of 4\d\d")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def serve(env: dict[str, str] | None = None) -> Iterator[str]:
    """Run ``python -m service`` on a free local port; yields its base URL.

    Waits for ``/healthz`` (raising with the server's log if it never answers)
    and terminates the server when the block exits.
    """
    port = free_port()
    log = tempfile.TemporaryFile()
    process = subprocess.Popen(
        [sys.executable, "-m", "service", "--host", "127.0.0.1", "--port", str(port)],
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    base = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if process.poll() is not None or time.monotonic() > deadline:
                log.seek(0)
                raise RuntimeError(
                    f"the service did not answer /healthz on port {port}:\n"
                    + log.read().decode(errors="replace")
                )
            try:
                if httpx.get(base + "healthz", timeout=1.0).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        yield base
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()


def launch(playwright: Playwright) -> Browser:
    """Headless Debian Chromium with the software renderer (SwiftShader)."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)


@dataclass
class Console:
    """The console errors and warnings, and the uncaught errors, of the pages it watches."""

    messages: list[str] = field(default_factory=list)
    failed_loads_allowed: bool = False

    def watch(self, page: Page) -> None:
        page.on("console", self._record)
        page.on("pageerror", lambda error: self.messages.append(f"pageerror: {error}"))

    def _record(self, message: ConsoleMessage) -> None:
        if message.type in ("error", "warning"):
            self.messages.append(f"console.{message.type}: {message.text}")

    def allow_failed_loads(self) -> None:
        """4xx answers are provoked on purpose: Chrome's "Failed to load resource" is expected."""
        self.failed_loads_allowed = True

    def unexpected(self) -> list[str]:
        """Every message but ReadPixels stalls (and allowed failed loads)."""

        def allowed(line: str) -> bool:
            text = line.split(": ", 1)[1]
            return bool(
                READ_PIXELS_STALL.search(text)
                or (self.failed_loads_allowed and FAILED_LOAD.match(text))
            )

        return [line for line in self.messages if not allowed(line)]


def viewer_url(base: str, recipe: str | None = None, **params: object) -> str:
    """The viewer's address for ``recipe`` with ``params`` in the query (a shared link)."""
    query = {"recipe": recipe, **params} if recipe else params
    values = {k: str(v).lower() if isinstance(v, bool) else v for k, v in query.items()}
    return base + ("?" + urlencode(values) if values else "")


def readable_canvas(url: str) -> str:
    """``url`` with the hash that asks the viewer to keep its last frame readable
    (WebGL's ``preserveDrawingBuffer``), so `canvas_png` and `canvas_pixels` see it;
    the viewer keeps the hash in the links it writes."""
    return (
        url
        if url.endswith(PRESERVE_DRAWING_BUFFER)
        else url.split("#")[0] + PRESERVE_DRAWING_BUFFER
    )


def settled(page: Page) -> str:
    """Wait until no request is out or pending; returns "ready" or "error"."""
    page.wait_for_function(
        "() => window.procmod && ['ready', 'error'].includes(document.body.dataset.status)",
        timeout=SETTLE_TIMEOUT_MS,
    )
    return page.evaluate("() => window.procmod.ready ?? document.body.dataset.status")


def open_viewer(page: Page, url: str) -> str:
    """Load the viewer at ``url`` (its canvas readable) and wait for it to settle;
    returns "ready" or "error"."""
    page.goto(readable_canvas(url))
    return settled(page)


def reveal(page: Page, field: str) -> None:
    """Open the panel folder that holds ``field``'s control if it is folded (the "Detail"
    group starts so), by clicking its title as a user would, and wait until it shows."""
    page.evaluate(
        """(name) => {
            const control = document.querySelector(`[data-param="${name}"]`);
            const folder = control.closest('[data-group]');
            if (folder.classList.contains('lil-closed')) {
                folder.querySelector(':scope > .lil-title').click();
            }
        }""",
        field,
    )
    page.locator(f"[data-param={field}] .lil-widget").wait_for(state="visible")
    page.wait_for_function(
        """(name) => !document.querySelector(`[data-param="${name}"]`)
            .closest('[data-group]').classList.contains('lil-transition')""",
        arg=field,
    )


def type_value(page: Page, field: str, value: object) -> None:
    """Type ``value`` into a parameter's number box and press Enter (a final change)."""
    reveal(page, field)
    box = page.locator(f"[data-param={field}] input")
    box.fill(str(value))
    box.press("Enter")


def canvas_png(page: Page, path: Path | str | None = None) -> bytes:
    """A PNG of the 3D view's last frame, read from the WebGL canvas itself (so
    without the toolbar and stats drawn over it); written to ``path`` too, if given."""
    url = page.evaluate("() => window.procmod.viewer.renderer.domElement.toDataURL('image/png')")
    png = base64.b64decode(url.removeprefix("data:image/png;base64,"))
    if path is not None:
        Path(path).write_bytes(png)
    return png


def canvas_pixels(page: Page) -> np.ndarray:
    """The 3D view's last frame as an (h, w, 3) uint8 RGB array, top row first."""
    width, height, data = page.evaluate(
        """() => {
            const gl = window.procmod.viewer.renderer.getContext();
            const [w, h] = [gl.drawingBufferWidth, gl.drawingBufferHeight];
            const rgba = new Uint8Array(w * h * 4);
            gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, rgba);
            let text = '';
            for (let i = 0; i < rgba.length; i += 0x8000) {
                text += String.fromCharCode(...rgba.subarray(i, i + 0x8000));
            }
            return [w, h, btoa(text)];
        }"""
    )
    rgba = np.frombuffer(base64.b64decode(data), np.uint8).reshape(height, width, 4)
    return rgba[::-1, :, :3]


def foreground(pixels: np.ndarray, tolerance: int = 12) -> np.ndarray:
    """(h, w) bool: the coloured pixels of (h, w, 3) ``pixels``, whose channels spread
    by more than ``tolerance``. The background and the ground grid are neutral
    greys; the model's parts are coloured and shaded."""
    rgb = pixels.astype(np.int16)
    spread = rgb.max(axis=2) - rgb.min(axis=2)
    return spread > tolerance
