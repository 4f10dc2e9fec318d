"""Render the paper's figures into ``docs/gallery/`` through the viewer in headless Chromium.

Starts ``python -m service`` and Debian's Chromium exactly as the browser tests do
(``tests/browser/harness.py``). Recipe figures are opened as shared links
(``?recipe=human&belly=0.3``) and framed with the page's own view buttons; the
figures that show several models in one scene, or models made directly with
`modellib` (the stages of Fig. 4, the subdivision levels of Fig. 2, the torsos of
Fig. 8), are parsed by the page's viewer from GLB bytes and shown with
``window.procmod.viewer.setContent``. Where part colours would be mistaken for
shape (the zig-zag borders √2 subdivision leaves between parts at odd levels), a
scene is drawn in one colour. Panels are laid out and captioned on a 2D canvas in
the page, so no imaging library is needed.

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
from modellib.export import export  # noqa: E402
from modellib.recipes.blocks import extrude_segment, stand  # noqa: E402
from modellib.recipes.human import SIDES, Footprints, HumanParams, Plan  # noqa: E402
from modellib.recipes.torso import create_torso, torso_curves  # noqa: E402

#: Hide the page's chrome so the 3D view fills the viewport (the panel size), also
#: below the page's narrow-screen breakpoint.
VIEW_ONLY_CSS = """
header, #sidebar, #panel { display: none !important; }
main { display: block !important; }
#stage { height: 100vh !important; }
"""
FILL = 0.92  # the model's box spans this fraction of the view's half-width or half-height
LOW_CAMERA = 8.0  # degrees above the horizon: low enough to see under the Luggage
VIEW_BUTTONS = {"front": "#view-front", "side": "#view-side", "threeQuarter": "#view-three-quarter"}

# In-page helpers, run with page.evaluate.
SHOW_SCENE_JS = """
async ({ items, lines, view, flat, grid, mono }) => {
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
    viewer.setMonochrome(mono);  // one colour for every part
    viewer.grid.visible = grid;
    viewer.setView(view);
}
"""

FIT_JS = """
async ({ fill, frame }) => {
    // Aim at the centre of `frame` ({min, max}; default: the model's box), then dolly
    // the camera along its view line until that box spans `fill` of the view
    // (perspective scales ~1/distance, so a few steps converge).
    const THREE = await import('three');
    const { viewer } = window.procmod;
    const { camera, controls } = viewer;
    const box = frame ? new THREE.Box3(new THREE.Vector3(...frame.min),
        new THREE.Vector3(...frame.max)) : viewer.bounds();
    if (frame) {
        const shift = box.getCenter(new THREE.Vector3()).sub(controls.target);
        camera.position.add(shift);
        controls.target.add(shift);
        camera.lookAt(controls.target);
    }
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

ORBIT_JS = """
async ({ elevation, azimuth }) => {
    // Swing the camera about its target to `elevation` degrees above the horizon (and
    // `azimuth` degrees about y from +z, if given), keeping its distance.
    const THREE = await import('three');
    const { camera, controls } = window.procmod.viewer;
    const sphere = new THREE.Spherical().setFromVector3(
        camera.position.clone().sub(controls.target));
    sphere.phi = Math.PI / 2 - THREE.MathUtils.degToRad(elevation);
    if (azimuth !== null) sphere.theta = THREE.MathUtils.degToRad(azimuth);
    camera.position.copy(controls.target).add(new THREE.Vector3().setFromSpherical(sphere));
    camera.lookAt(controls.target);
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
        mono: bool = False,
        elevation: float | None = None,
        frame: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Show several models in one scene. Each item is ``{"recipe", "params"}`` (built
        by the service) or ``{"model"}`` (a `Model`; ``"edges": True`` draws its
        polygon edges), with optional ``position`` (3,) and ``turn`` (radians about
        y); ``lines`` are (n, 3) polylines drawn on top of everything. The camera
        frames the scene from ``view`` (swung to ``elevation`` degrees above the
        horizon, if given) and moves until it spans ``fill`` of the view (the box
        ``frame``, ``(min (3,), max (3,))``, instead of the scene's, so that several
        panels share one camera); ``mono`` draws every part in one colour (the viewer's
        one-colour mode)."""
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
                "mono": mono,
            },
        )
        if elevation is not None:
            self.orbit(elevation)
        box = None if frame is None else {"min": list(frame[0]), "max": list(frame[1])}
        self.page.evaluate(FIT_JS, {"fill": fill, "frame": box})

    def view(self, name: str, elevation: float | None = None) -> None:
        """Frame the shown model from ``name`` with the page's toolbar button (then swing
        the camera to ``elevation`` degrees above the horizon, if given) and move
        closer until it fills the view."""
        self.page.locator(VIEW_BUTTONS[name]).click()
        if elevation is not None:
            self.orbit(elevation)
        self.page.evaluate(FIT_JS, {"fill": FILL, "frame": None})

    def orbit(self, elevation: float, azimuth: float | None = None) -> None:
        """Swing the camera about its target to ``elevation`` (and ``azimuth``) degrees."""
        self.page.evaluate(ORBIT_JS, {"elevation": elevation, "azimuth": azimuth})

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
    """The quadruped (the paper's donkey) after 0, 1 and 3 levels of smooth √2
    subdivision (its ``smooth_levels``), flat-shaded so the facets show and in one
    colour: at odd levels the parts' borders zig-zag, which colours would show as shape."""
    size = (360, 340)
    panels = []
    for levels in (0, 1, 3):
        model = recipes.build("quadruped", smooth_levels=levels)
        g.scene(size, [{"model": model}], view="threeQuarter", flat=True, mono=True)
        panels.append(g.capture(f"{levels} level{'s' * (levels != 1)} · {faces(model.num_faces)}"))
    g.save("fig2_subdivision", "Fig. 2 · √2 subdivision of the donkey: 0, 1 and 3 levels", panels)


def front_and_side(g: Gallery, recipe: str, name: str, title: str) -> None:
    """One recipe at its defaults, from the front and the side."""
    stats = g.open(recipe, (360, 520))
    panels = []
    for view in ("front", "side"):
        g.view(view)
        panels.append(g.capture(f"{view} · {faces(stats['faces'])}"))
    g.save(name, title, panels)


def human_stages(p: HumanParams) -> list[tuple[str, Model]]:
    """The stages of the human modeling process (paper Fig. 4), each a `Model`.

    1. "block": Algorithm 2's torso (`create_torso`), before any shaping, at the height
       the finished figure carries it.
    2. "limbs extruded": the neck and head, the arms and the legs extruded from the
       recipe's own footprints (`Footprints.on` the bare block), each segment in rings
       of about one torso cell, with the recipe's `Plan` sizes, and nothing shaped.
    3. "shaped": the recipe with every curve applied and no smoothing.
    4. "smoothed": the recipe as built (its √2 levels).
    """
    plan = Plan.of(p)
    size = (p.torso_width * plan.h, plan.torso_height, p.torso_depth * plan.h)
    block, _, _ = create_torso(*size, p.torso_cells, bottom=plan.crotch)  # where it will be
    model, torso, _ = create_torso(*size, p.torso_cells, bottom=plan.crotch)
    feet = Footprints.on(torso, plan)

    def grow(footprint, axis, segments) -> None:
        cap, parent = footprint, None
        for name, length in segments:
            region = cap if parent is None else model.selection(parent) & cap
            rings = max(1, round(length / plan.step))
            cap = extrude_segment(model, region, np.multiply(axis, length), rings, name)
            parent = name

    grow(feet.head, (0, 1, 0), [("neck", plan.head.neck_length), ("head", plan.head.head_height)])
    for side, out in zip(SIDES, (1, -1), strict=True):
        arm = plan.arm
        parts = [("arm", arm.upper), ("forearm", arm.fore), ("hand", arm.hand)]
        grow(feet.arms[side], (out, 0, 0), [(f"{side}_{n}", v) for n, v in parts])
        leg = plan.leg
        parts = [("leg", leg.thigh), ("shin", leg.shin), ("foot", leg.ankle)]
        grow(feet.legs[side], (0, -1, 0), [(f"{side}_{n}", v) for n, v in parts])
    stand(model)
    shaped = recipes.build("human", p.model_copy(update={"smooth_levels": 0}))
    return [
        ("block", block),
        ("limbs extruded", model),
        ("shaped", shaped),
        ("smoothed", recipes.build("human", p)),
    ]


def fig4_human(g: Gallery) -> None:
    """The stages of the human modeling process at the default parameters, from the
    front: the torso block, the limbs extruded from it, the curves applied, and the
    √2 smoothing; polygon edges drawn on the first three."""
    size = (300, 460)
    stages = human_stages(recipes.get("human").params())
    final = stages[-1][1].vertices
    frame = (final.min(axis=0).tolist(), final.max(axis=0).tolist())  # one camera for all
    panels = []
    for caption, model in stages:
        item = {"model": model, "edges": caption != "smoothed"}
        g.scene(size, [item], view="front", fill=0.86, frame=frame, grid=False)
        panels.append(g.capture(f"{caption} · {faces(model.num_faces)}"))
    g.save("fig4_human_stages", "Fig. 4 · the stages of the human model", panels)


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
    """The Luggage with 4 and 8 legs, seen from just above the floor so that its legs
    (the human's, scaled) show under the trunk."""
    size = (400, 360)
    panels = []
    for legs in (4, 8):
        stats = g.open("luggage", size, num_legs=legs)
        g.view("threeQuarter", elevation=LOW_CAMERA)
        panels.append(g.capture(f"{legs} legs · {faces(stats['faces'])}"))
    g.save("fig7_luggage", "Fig. 7 · the Luggage with 4 and 8 legs", panels)


def shaped_torso(cells: int) -> Model:
    """The human's torso (`create_torso`, `torso_curves`) at the default sizes with
    ``cells`` rows of cells: the same curves on a block of more or fewer vertices."""
    p = recipes.get("human").params(torso_cells=cells)
    plan = Plan.of(p)
    model, torso, _ = create_torso(
        p.torso_width * plan.h, plan.torso_height, p.torso_depth * plan.h, cells
    )
    torso_curves(model, torso, plan.shape)
    return model


def fig8_curve_lod(g: Gallery) -> None:
    """The human's torso shaped to its curves (Algorithm 3: waist, hips, chest, belly,
    buttocks, round section, sloping shoulders) on blocks of 2, 4, 8 and 16 rows of
    cells, from the front and the side, polygon edges drawn: the more vertices, the
    closer the surface follows the curves."""
    size = (210, 300)
    panels = []
    for view in ("front", "side"):
        for cells in (2, 4, 8, 16):
            model = shaped_torso(cells)
            item = {"model": model, "edges": True}
            g.scene(size, [item], view=view, fill=0.8, grid=False, mono=True)
            panels.append(g.capture(f"{cells} rows · {faces(model.num_faces)} · {view}"))
    g.save("fig8_curve_lod", "Fig. 8 · the torso's curves at 4 levels of detail", panels, 4)


def human_views(g: Gallery) -> None:
    """The default human from the front, the side and three-quarters, then close-ups of
    its left hand (from above) and left foot (from three-quarters): the camera frames
    the part's own box."""
    model = recipes.build("human")
    size = (320, 520)
    panels = []
    for view in ("front", "side", "threeQuarter"):
        g.scene(size, [{"model": model}], view=view, grid=False)
        panels.append(g.capture(f"{view} · {faces(model.num_faces)}"))
    close_ups = (("left_hand", "front", 80.0), ("left_foot", "threeQuarter", 25.0))
    for part, view, elevation in close_ups:
        box = model.selection(part).bounding_box()
        item = {"model": model}
        g.scene(size, [item], view=view, grid=False, elevation=elevation, frame=box, fill=0.7)
        panels.append(g.capture(f"{part.replace('_', ' ')} · {view}"))
    g.save("human_views", "The default human: front, side, ¾, a hand and a foot", panels, 5)


#: figure name -> (the recipes it needs, renderer)
FIGURES: dict[str, tuple[tuple[str, ...], Callable[[Gallery], None]]] = {
    "fig1": (("table", "chair", "luggage"), fig1_arrangement),
    "fig2": (("quadruped",), fig2_subdivision),
    "fig4": (("human",), fig4_human),
    "fig5": (("human",), fig5_human_variants),
    "fig6": (("egg_human",), fig6_egg_human),
    "fig7": (("luggage",), fig7_luggage),
    "fig8": (("human",), fig8_curve_lod),
    "human": (("human",), human_views),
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
