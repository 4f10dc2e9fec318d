"""Recipes: build time of every registered recipe at its defaults, and the human
across its level-of-detail range. Targets: issue 19's build times at the defaults
(human <= 20 ms, egg human and Luggage <= 40 ms; issue 14's bound on the human is
< 60 ms), and issue 5's linear cost: the time per face at the highest detail
within 2x of the default's.

Peers, measured in the same run: for each recipe, the time to copy the built
model (a floor for handing out that many faces); for the human's torso, the same
grid made directly by `Model.block` next to Algorithm 2's repeated extrusion;
for the detail sweep, the default human's time per face.
"""

from __future__ import annotations

import numpy as np

from modellib import Model, recipes
from modellib.recipes.human import Plan
from modellib.recipes.torso import create_torso

from .timing import measure, print_rows, row

#: issue 19's build-time targets at the defaults, in ms; issue 14 bounds the human's at 60
DEFAULT_MS = {"human": 20.0, "egg_human": 40.0, "luggage": 40.0}
HUMAN_BOUND_MS = 60.0
PER_FACE_RATIO = 2.0
SWEEP = [  # (torso_cells, smooth_levels), coarse to the highest detail
    (2, 0),
    (6, 0),
    (6, 2),
    (12, 2),
    (24, 2),
    (48, 0),
    (48, 2),
    (48, 4),
]
QUICK_SWEEP = [(2, 0), (6, 2), (24, 2), (48, 4)]


def _defaults(runs: int) -> list[dict]:
    rows = []
    for name in recipes.names():
        recipe = recipes.get(name)
        model = recipe.build()
        build = measure(recipe.build, runs=runs)
        copy = measure(model.copy, runs=runs)
        ms = build.median * 1e3
        target = DEFAULT_MS.get(name)
        rows.append(
            row(
                f"{name} at defaults ({model.num_faces} faces)",
                ms,
                "ms",
                spread=build.spread,
                peer="Model.copy of the result",
                peer_figure=copy.median * 1e3,
                target="" if target is None else f"<= {target:.0f} ms",
                met=None if target is None else ms <= target,
            )
        )
        if name == "human":
            rows.append(
                row(
                    "human at defaults, issue 14's bound",
                    ms,
                    "ms",
                    spread=build.spread,
                    target=f"< {HUMAN_BOUND_MS:.0f} ms",
                    met=ms < HUMAN_BOUND_MS,
                )
            )
    return rows


def _torso(runs: int) -> dict:
    plan = Plan.of(recipes.get("human").params())
    g, h = plan.grid, plan.h
    p = recipes.get("human").params()
    width, depth = p.torso_width * h, p.torso_depth * h

    def grown() -> Model:
        return create_torso(width, plan.torso_height, depth, g.ny)[0]

    def block() -> Model:
        return Model.block(
            np.linspace(-width / 2, width / 2, g.nx + 1),
            np.linspace(0.0, plan.torso_height, g.ny + 1),
            np.linspace(-depth / 2, depth / 2, g.nz + 1),
        )

    assert grown().num_faces == block().num_faces == g.num_faces
    a, b = measure(grown, runs=runs), measure(block, runs=runs)
    return row(
        f"human torso by extrusion, Algorithm 2 ({g.nx}×{g.ny}×{g.nz} cells, "
        f"{g.num_faces} faces, {g.nx + g.ny + g.nz - 3} extrusions)",
        a.median * 1e3,
        "ms",
        spread=a.spread,
        peer="Model.block, same grid",
        peer_figure=b.median * 1e3,
    )


def _sweep(points: list[tuple[int, int]], runs: int) -> list[dict]:
    human = recipes.get("human")
    default = human.params()
    base = measure(lambda: human.build(default), runs=runs)
    base_faces = human.build(default).num_faces
    base_us = base.median / base_faces * 1e6
    rows = []
    for cells, levels in points:
        params = human.params(torso_cells=cells, smooth_levels=levels)
        faces = human.build(params).num_faces
        n = runs if faces < 50_000 else max(1, runs // 3)
        t = measure(lambda p=params: human.build(p), runs=n, warmup=1 if n > 1 else 0)
        per_face = t.median / faces * 1e6
        highest = (cells, levels) == points[-1]
        rows.append(
            row(
                f"human, torso_cells={cells}, smooth_levels={levels}: {faces} faces "
                f"(estimate {human.estimate_faces(params)}), build {t.median * 1e3:.0f} ms",
                per_face,
                "µs/face",
                spread=t.spread,
                peer="default human, µs/face",
                peer_figure=base_us,
                target=f"<= {PER_FACE_RATIO:.0f}x the default" if highest else "",
                met=per_face <= PER_FACE_RATIO * base_us if highest else None,
            )
        )
    return rows


def run(quick: bool = False) -> list[dict]:
    runs = 3 if quick else 9
    return [
        *_defaults(runs),
        _torso(runs),
        *_sweep(QUICK_SWEEP if quick else SWEEP, runs),
    ]


if __name__ == "__main__":
    import sys

    print_rows(run(quick="--quick" in sys.argv))
