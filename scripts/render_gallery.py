"""Render the paper's figures into ``docs/gallery/`` through the viewer in headless Chromium.

Starts ``python -m service`` and Debian's Chromium exactly as the browser tests do
(``tests/browser/harness.py``). Recipe figures are opened as shared links
(``?recipe=human&belly=0.3``) and framed with the page's own view buttons; the
figures that show several models in one scene, or models made directly with
`modellib` (Figs. 2 and 8), are parsed by the page's viewer from GLB bytes and
shown with ``window.procmod.viewer.setContent``. Panels are laid out and
captioned on a 2D canvas in the page, so no imaging library is needed.

    python scripts/render_gallery.py [--out DIR] [fig1 fig4 ...]

A figure whose recipe is not registered yet is skipped, and the exit status is 1.
"""

from __future__ import annotations

import argparse
import base64
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "browser")]

from harness import Console, launch, open_viewer, serve, viewer_url  # noqa: E402
from playwright.sync_api import Page, sync_playwright  # noqa: E402

from modellib import Model, recipes  # noqa: E402
from modellib.curves import Bezier  # noqa: E402
from modellib.export import export  # noqa: E402

#: Hide the page's chrome so the 3D view fills the viewport (the panel size), also
#: below the page's narrow-screen breakpoint.
VIEW_ONLY_CSS = """
header, #sidebar, #panel { display: none !important; }
main { display: block !important; }
#stage { height: 100vh !important; }
"""
FILL = 0.92  # the model's box spans this fraction of the view's half-width or half-height
VIEW_BUTTONS = {"front": "#view-front", "side": "#view-side", "threeQuarter": "#view-three-quarter"}

# In-page helpers, run with page.evaluate.
SHOW_SCENE_JS = """
async ({ items, lines, view, flat, grid }) => {
    const THREE = await import('three');
    const { viewer } = window.procmod;
    const group = new THREE.Group();
    for (const item of items) {
        let bytes;
        if (item.glb) {
            bytes = Uint8Array.from(atob(item.glb), (c) => c.charCodeAt(0)).buffer;
        } else {
            const response = await fetch(`api/recipes/${item.recipe}/model?format=glb`, {
                method: 'POST',
                headers: { 'Content-Type': 'application/json' },
                body: JSON.stringify(item.params),
            });
            if (!response.ok) throw new Error(`${item.recipe}: HTTP ${response.status}`);
            bytes = await response.arrayBuffer();
        }
        const object = (await viewer.parse(bytes)).scene;
        if (item.edges) {  // polygon edges: float32 (E, 2, 3) segment ends
            const ends = Uint8Array.from(atob(item.edges), (c) => c.charCodeAt(0)).buffer;
            const geometry = new THREE.BufferGeometry();
            geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(ends), 3));
            object.add(new THREE.LineSegments(geometry,
                new THREE.LineBasicMaterial({ color: 0x30343c, transparent: true, opacity: 0.6 })));
        }
        object.position.fromArray(item.position);
        object.rotation.y = item.turn;
        group.add(object);
    }
    for (const points of lines) {
        const geometry = new THREE.BufferGeometry().setFromPoints(
            points.map((p) => new THREE.Vector3(...p)));
        const material = new THREE.LineBasicMaterial({ color: 0xd62728, depthTest: false });
        const line = new THREE.Line(geometry, material);
        line.renderOrder = 1;
        group.add(line);
    }
    viewer.setContent(group, { frame: false });
    group.traverse((node) => {  // keep drawn edges in front of their own faces
        if (node.isMesh) Object.assign(node.material, { polygonOffset: true,
            polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
    });
    viewer.setFlatShading(flat);
    viewer.grid.visible = grid;
    viewer.setView(view);
}
"""

FIT_JS = """
async (fill) => {
    // Dolly the camera along its view line until the model's box spans `fill` of the
    // view (perspective scales ~1/distance, so a few steps converge).
    const THREE = await import('three');
    const { viewer } = window.procmod;
    const { camera, controls } = viewer;
    const box = viewer.bounds();
    for (let step = 0; step < 4; step += 1) {
        camera.updateMatrixWorld();
        let extent = 0;
        for (let i = 0; i < 8; i += 1) {
            const corner = new THREE.Vector3(
                i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y,
                i & 4 ? box.max.z : box.min.z).project(camera);
            extent = Math.max(extent, Math.abs(corner.x), Math.abs(corner.y));
        }
        camera.position.lerp(controls.target, 1 - extent / fill);
    }
    controls.update();
}
"""

COMPOSE_JS = """
async ({ panels, columns, title, width, height }) => {
    const images = await Promise.all(panels.map(({ url }) => new Promise((resolve, reject) => {
        const image = new Image();
        image.onload = () => resolve(image);
        image.onerror = reject;
        image.src = url;
    })));
    const head = 34, foot = 26, rows = Math.ceil(panels.length / columns);
    const canvas = document.createElement('canvas');
    canvas.width = columns * width;
    canvas.height = head + rows * (height + foot);
    const ctx = canvas.getContext('2d');
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = '#1f2430';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.font = 'bold 16px sans-serif';
    ctx.fillText(title, canvas.width / 2, head / 2);
    ctx.font = '13px sans-serif';
    panels.forEach(({ caption }, i) => {
        const x = (i % columns) * width, y = head + Math.floor(i / columns) * (height + foot);
        ctx.drawImage(images[i], x, y, width, height);
        ctx.fillText(caption, x + width / 2, y + height + foot / 2);
    });
    return canvas.toDataURL('image/png');
}
"""


@dataclass
class Panel:
    url: str  # PNG data URL of one rendered view
    caption: str


class Gallery:
    """One page of the viewer, reused for every figure, and the output directory."""

    def __init__(self, page: Page, base: str, out: Path):
        self.page, self.base, self.out = page, base, out

    def open(self, recipe: str, size: tuple[int, int], **params: object) -> dict:
        """Open the shared link of ``recipe`` with ``params`` in a ``size`` view; the stats."""
        self.page.set_viewport_size({"width": size[0], "height": size[1]})
        status = open_viewer(self.page, viewer_url(self.base, recipe, **params))
        if status != "ready":
            shown = self.page.locator("#banner:visible .message, .param-error:visible")
            raise RuntimeError(f"{recipe} {params}: {status}: {shown.all_inner_texts()}")
        self._view_only(size)
        return self.page.evaluate("() => ({...window.procmod.stats})")

    def scene(
        self,
        size: tuple[int, int],
        items: list[dict],
        *,
        lines: list[np.ndarray] = (),
        view: str = "threeQuarter",
        fill: float = FILL,
        flat: bool = False,
        grid: bool = True,
    ) -> None:
        """Show several models in one scene. Each item is ``{"recipe", "params"}`` (built
        by the service) or ``{"model"}`` (a `Model`; ``"edges": True`` draws its
        polygon edges), with optional ``position`` (3,) and ``turn`` (radians about
        y); ``lines`` are (n, 3) polylines drawn on top of everything. The camera
        frames the scene from ``view`` and moves until it spans ``fill`` of the view."""
        self.page.set_viewport_size({"width": size[0], "height": size[1]})
        if not self.page.url.startswith(self.base):
            self.open(recipes.names()[0], size)
        self._view_only(size)
        payload = []
        for item in items:
            entry = {"position": list(item.get("position", (0, 0, 0))), "turn": item.get("turn", 0)}
            if "model" in item:
                model = item["model"]
                entry["glb"] = base64.b64encode(export(model, "glb")).decode()
                if item.get("edges"):
                    ends = model.vertices[model.topology.edges].astype(np.float32)
                    entry["edges"] = base64.b64encode(ends.tobytes()).decode()
            else:
                entry |= {"recipe": item["recipe"], "params": item.get("params", {})}
            payload.append(entry)
        self.page.evaluate(
            SHOW_SCENE_JS,
            {
                "items": payload,
                "lines": [np.asarray(line).tolist() for line in lines],
                "view": view,
                "flat": flat,
                "grid": grid,
            },
        )
        self.page.evaluate(FIT_JS, fill)

    def view(self, name: str) -> None:
        """Frame the shown model from ``name`` with the page's toolbar button, then
        move closer until it fills the view."""
        self.page.locator(VIEW_BUTTONS[name]).click()
        self.page.evaluate(FIT_JS, FILL)

    def capture(self, caption: str) -> Panel:
        url = self.page.evaluate(
            "() => { const v = window.procmod.viewer; v.render();"
            " return v.renderer.domElement.toDataURL('image/png'); }"
        )
        return Panel(url, caption)

    def save(self, name: str, title: str, panels: list[Panel], columns: int | None = None) -> Path:
        """Lay ``panels`` out in a captioned grid and write ``<out>/<name>.png``."""
        width, height = self.page.evaluate(
            "() => { const c = window.procmod.viewer.renderer.domElement;"
            " return [c.width, c.height]; }"
        )
        url = self.page.evaluate(
            COMPOSE_JS,
            {
                "panels": [{"url": p.url, "caption": p.caption} for p in panels],
                "columns": columns or len(panels),
                "title": title,
                "width": width,
                "height": height,
            },
        )
        path = self.out / f"{name}.png"
        path.write_bytes(base64.b64decode(url.removeprefix("data:image/png;base64,")))
        print(f"wrote {path} ({path.stat().st_size // 1024} KB)")
        return path

    def _view_only(self, size: tuple[int, int]) -> None:
        """Hide the page's chrome and wait until the canvas fills the ``size`` viewport."""
        self.page.add_style_tag(content=VIEW_ONLY_CSS)
        self.page.wait_for_function(
            "([w, h]) => { const c = window.procmod.viewer.renderer.domElement;"
            " return c.clientWidth === w && c.clientHeight === h; }",
            arg=list(size),
        )


def faces(n: int) -> str:
    return f"{n:,} faces"


# ---- figures --------------------------------------------------------------------------


def fig1_arrangement(g: Gallery) -> None:
    """Chairs around two tables and the Luggage, varied by their parameters."""
    chair = "chair"
    items = [{"recipe": "table", "params": {}, "position": (0, 0, 0)}]
    for x, z, turn, back in [
        (-0.45, -0.75, 0, 0.40),
        (0.45, -0.75, 0, 0.40),
        (-0.45, 0.75, math.pi, 0.40),
        (0.45, 0.75, math.pi, 0.40),
        (-1.15, 0, math.pi / 2, 0.55),
        (1.15, 0, -math.pi / 2, 0.55),
    ]:
        params = {"back_height": back}
        items.append({"recipe": chair, "params": params, "position": (x, 0, z), "turn": turn})
    small = {"length": 0.8, "width": 0.8, "height": 0.72, "leg_thickness": 0.05}
    items.append({"recipe": "table", "params": small, "position": (2.4, 0, 0)})
    for z, turn, back in [(-0.6, 0, 0.25), (0.6, math.pi, 0.0)]:
        params = {"back_height": back, "seat_width": 0.4}
        items.append({"recipe": chair, "params": params, "position": (2.4, 0, z), "turn": turn})
    items.append({"recipe": "luggage", "params": {}, "position": (-2.2, 0, 1.1), "turn": 0.35})
    g.scene((800, 460), items, view="threeQuarter")
    g.save("fig1_arrangement", "Fig. 1 · chairs, tables and the Luggage", [g.capture("")])


def fig2_subdivision(g: Gallery) -> None:
    """The human after 0, 1 and 3 levels of smooth √2 subdivision (its smooth_levels),
    flat-shaded so the facets show."""
    size = (260, 460)
    panels = []
    for levels in (0, 1, 3):
        stats = g.open("human", size, smooth_levels=levels)
        g.page.locator("#flat").check()
        g.view("threeQuarter")
        panels.append(g.capture(f"{levels} level{'s' * (levels != 1)} · {faces(stats['faces'])}"))
    g.save("fig2_subdivision", "Fig. 2 · √2 subdivision: 0, 1 and 3 levels", panels)


def front_and_side(g: Gallery, recipe: str, name: str, title: str) -> None:
    """One recipe at its defaults, from the front and the side."""
    stats = g.open(recipe, (360, 520))
    panels = []
    for view in ("front", "side"):
        g.view(view)
        panels.append(g.capture(f"{view} · {faces(stats['faces'])}"))
    g.save(name, title, panels)


def fig4_human(g: Gallery) -> None:
    front_and_side(g, "human", "fig4_human", "Fig. 4 · the human model, front and side")


def fig5_human_variants(g: Gallery) -> None:
    """The abdomen (belly) and buttock curve parameters varied, seen from the side."""
    size = (200, 460)
    variants = [
        {"belly": -0.05, "buttocks": 0.0},
        {},
        {"belly": 0.2, "buttocks": 0.2},
        {"belly": 0.4, "buttocks": 0.35},
    ]
    defaults = recipes.get("human").Params()
    panels = []
    for params in variants:
        g.open("human", size, **params)
        g.view("side")
        belly = params.get("belly", defaults.belly)
        buttocks = params.get("buttocks", defaults.buttocks)
        panels.append(g.capture(f"belly {belly:g} · buttocks {buttocks:g}"))
    g.save("fig5_human_variants", "Fig. 5 · abdomen and buttock parameters", panels)


def fig6_egg_human(g: Gallery) -> None:
    front_and_side(
        g,
        "egg_human",
        "fig6_egg_human",
        "Fig. 6 · the human on an egg-shaped torso, front and side",
    )


def fig7_luggage(g: Gallery) -> None:
    size = (400, 420)
    panels = []
    for legs in (4, 8):
        stats = g.open("luggage", size, num_legs=legs)
        g.view("threeQuarter")
        panels.append(g.capture(f"{legs} legs · {faces(stats['faces'])}"))
    g.save("fig7_luggage", "Fig. 7 · the Luggage with 4 and 8 legs", panels)


def fig8_curve_lod(g: Gallery) -> None:
    """A torso box flat-subdivided 0..3 times, its sides shaped to one waist curve.

    The box has the seed's torso size (0.398 × 0.611 × 0.288 m, width × height ×
    depth) and 1 × 2 × 1 cells; each side is shaped to a quadratic Bézier waist
    curve (drawn in red on the front face). More detail follows the curve closer.
    """
    size = (200, 320)
    w, h, d = 0.398, 0.611, 0.288
    right = Bezier([[w / 2, h / 2, 0], [w / 2 - 0.35 * w, 0, 0], [w / 2 - 0.1 * w, -h / 2, 0]])
    left = Bezier(right.points * [-1, 1, 1])
    ts = np.linspace(0, 1, 100)
    front = [c(ts) + [0, 0, d / 2] for c in (right, left)]
    panels = []
    for levels in range(4):
        model = Model.box((w, h, d), cells=(1, 2, 1))
        model.select(name="torso")  # a named part gets a colour of its own
        model.subdivide(smoothness=0.0, levels=levels)
        for curve in (right, left):
            model.shape_to_curve(model.root, curve, (0, 0, 1), (1, 0, 0))
        g.scene(
            size, [{"model": model, "edges": True}], lines=front, view="front", fill=0.8, grid=False
        )
        panels.append(g.capture(f"{levels} level{'s' * (levels != 1)} · {faces(model.num_faces)}"))
    g.save("fig8_curve_lod", "Fig. 8 · curve shaping at 4 levels of detail", panels)


#: figure name -> (the recipes it needs, renderer)
FIGURES: dict[str, tuple[tuple[str, ...], Callable[[Gallery], None]]] = {
    "fig1": (("table", "chair", "luggage"), fig1_arrangement),
    "fig2": (("human",), fig2_subdivision),
    "fig4": (("human",), fig4_human),
    "fig5": (("human",), fig5_human_variants),
    "fig6": (("egg_human",), fig6_egg_human),
    "fig7": (("luggage",), fig7_luggage),
    "fig8": ((), fig8_curve_lod),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("figures", nargs="*", help=f"any of {', '.join(FIGURES)} (default: all)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "gallery")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.figures) - set(FIGURES))
    if unknown:
        parser.error(f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}")
    wanted = args.figures or list(FIGURES)
    args.out.mkdir(parents=True, exist_ok=True)

    known = set(recipes.names())
    skipped = []
    console = Console()
    with serve() as base, sync_playwright() as playwright:
        browser = launch(playwright)
        page = browser.new_page()
        console.watch(page)
        gallery = Gallery(page, base, args.out.resolve())
        for name in wanted:
            needs, render = FIGURES[name]
            missing = [recipe for recipe in needs if recipe not in known]
            if missing:
                skipped.append(f"{name}: recipe(s) not registered: {', '.join(missing)}")
                continue
            render(gallery)
        browser.close()
    for line in skipped:
        print("skipped", line, file=sys.stderr)
    for line in console.unexpected():
        print("page console:", line, file=sys.stderr)
    return 1 if skipped or console.unexpected() else 0


if __name__ == "__main__":
    sys.exit(main())
