"""Render a picture of the viewer page itself into ``docs/gallery/``: the human opened
from a preset through the panel's menu, every parameter folder open, the measures in
the stats line.

Starts ``python -m service`` (with a persistent store of its own) and Debian's
Chromium exactly as the browser tests do (``tests/browser/harness.py``).

    python scripts/render_page.py [--out DIR] [--recipe human] [--preset "average woman"]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "browser")]

from harness import Console, launch, open_viewer, serve, settled, viewer_url  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

VIEWPORT = {"width": 1400, "height": 1100}  # tall enough for the human's folders, all open


def render_page(out: Path, recipe: str, preset: str) -> tuple[Path, list[str]]:
    """Screenshot the page at ``recipe`` after choosing ``preset`` in its menu and opening
    every folder; returns the PNG's path and the page's unexpected console lines."""
    console = Console()
    with (
        tempfile.TemporaryDirectory() as data,
        serve({"PROCMOD_DATA_DIR": data}) as base,
        sync_playwright() as playwright,
    ):
        browser = launch(playwright)
        page = browser.new_page(viewport=VIEWPORT)
        console.watch(page)
        if open_viewer(page, viewer_url(base, recipe)) != "ready":
            raise RuntimeError(f"the viewer did not show {recipe}")
        page.locator("#preset select").select_option(preset)
        if settled(page) != "ready":
            raise RuntimeError(f"the preset {preset!r} did not build")
        for title in page.locator("#param-panel .lil-closed > .lil-title").all():
            title.click()
        page.wait_for_function("() => !document.querySelector('#param-panel .lil-transition')")
        page.locator("#view-three-quarter").click()
        path = out / f"page_{recipe}_preset.png"
        page.screenshot(path=path)
        browser.close()
    return path, console.unexpected()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "gallery")
    parser.add_argument("--recipe", default="human")
    parser.add_argument("--preset", default="average woman")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path, problems = render_page(args.out.resolve(), args.recipe, args.preset)
    print(path)
    for line in problems:
        print("page console:", line, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
