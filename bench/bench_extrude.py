"""Extrusion: a 100k-face region, and Algorithm 2's torso built by 85 extrusions (issue 3).

(b) ``select`` of the front side of a 316 x 316 x 1-cell box (99,856 quads of
200k) followed by ``Model.extrude`` of it, timed with the model's topology
already cached and with it built inside the call (the case after any previous
extrusion). The figure is region faces per second. (c) The torso of Algorithm 2
grown cell by cell to 28 x 40 x 20 cells: 85 extrusions, each after a fresh
bounding-box selection of the cap side (front z 100-100 %, right x 100-100 %,
bottom y 0-0 %).

The peer is Blender's bmesh (``extrude_face_region``, then translate the new
vertices and delete the old faces, as Blender's extrude-region does), run in a
subprocess by `bench/bmesh_extrude_peer.py` when ``bpy`` imports (from the
environment, or from the folder named by ``PROCMOD_BPY_PATH``). For (b) it is
handed the region and times the operators only; for (c) it runs the same build,
selecting in Python. Figures are medians of several runs after a warm-up, the three cases
timed in turn.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from modellib import Model

from .timing import Timing, measure_interleaved, print_rows, row

REGION_TARGET = 2e6  # region faces per second for select + extrude at 100k
TORSO_TARGET = 0.1  # seconds for the 85-extrusion torso
TORSO_CELLS = (28, 40, 20)  # x (width), y (height), z (depth): 27 + 39 + 19 = 85 extrusions
TORSO_SIZE = (0.398, 0.611, 0.288)
PEER = Path(__file__).with_name("bmesh_extrude_peer.py")


def torso() -> Model:
    """Algorithm 2: one cell, then extrude the front, right and bottom faces cell by cell."""
    step = np.asarray(TORSO_SIZE) / TORSO_CELLS
    model = Model.box(size=step)
    nx, ny, nz = TORSO_CELLS
    for _ in range(nz - 1):
        model.extrude(model.select(z=(1, 1)), (0, 0, step[2]))
    for _ in range(nx - 1):
        model.extrude(model.select(x=(1, 1)), (step[0], 0, 0))
    for _ in range(ny - 1):
        model.extrude(model.select(y=(0, 0)), (0, -step[1], 0))
    return model


def write_mesh(path: Path, model: Model, region: np.ndarray, vector: np.ndarray) -> None:
    """An all-quad mesh, region face indices and a vector, in the peer's binary layout."""
    with open(path, "wb") as fh:
        fh.write(np.array([model.num_vertices, model.num_faces, len(region)], "<i8").tobytes())
        fh.write(np.asarray(vector, "<f8").tobytes())
        fh.write(np.ascontiguousarray(model.vertices, "<f8").tobytes())
        fh.write(np.ascontiguousarray(model.corners, "<i8").tobytes())
        fh.write(np.asarray(region, "<i8").tobytes())


def bmesh_peer(*args: str) -> Timing | None:
    """Run the bmesh peer; None when bpy is not importable."""
    env = dict(os.environ)
    if extra := os.environ.get("PROCMOD_BPY_PATH"):
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [extra, env.get("PYTHONPATH")]))
    try:
        out = subprocess.run(
            [sys.executable, str(PEER), *args],
            capture_output=True,
            text=True,
            env=env,
            check=True,
            timeout=1800,
        ).stdout
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired):
        return None
    result = json.loads(out.strip().splitlines()[-1])
    return Timing(result["median"], result["low"], result["high"], 0)


def run(quick: bool = False) -> list[dict]:
    runs = 5 if quick else 15
    n = 100 if quick else 316
    base = Model.box(cells=(n, n, 1))
    v, c, o = base.vertices, base.corners, base.offsets
    region = base.select(z=(1, 1)).face_indices()
    vector = np.array([0.0, 0.0, 0.1])

    def fresh(cached: bool):
        def setup() -> Model:
            model = Model(v, c, o)
            if cached:
                _ = model.topology.twin
            return model

        return setup

    def select_extrude(model: Model) -> None:
        model.extrude(model.select(z=(1, 1)), vector)

    warm, cold, build = measure_interleaved(
        [(select_extrude, fresh(True)), (select_extrude, fresh(False)), (torso, None)], runs=runs
    )
    with tempfile.TemporaryDirectory() as tmp:
        mesh = Path(tmp) / "region.bin"
        write_mesh(mesh, base, region, vector)
        peer_region = bmesh_peer("region", str(mesh), str(3 if quick else 5))
    peer_torso = bmesh_peer("torso", str(5 if quick else 9))

    faces = len(region)
    label = f"{faces / 1e3:.0f}k of {base.num_faces / 1e3:.0f}k faces"
    bmesh_name = "bmesh extrude_face_region + translate + delete, region given"
    peer_rate = faces / peer_region.median / 1e6 if peer_region else None
    at_target = not quick
    return [
        row(
            f"select + extrude, topology cached, {label}",
            faces / warm.median / 1e6,
            "M region faces/s",
            spread=warm.spread,
            peer=bmesh_name if peer_region else "bmesh (bpy not importable)",
            peer_figure=peer_rate,
            target=">= 2 M region faces/s at 100k" if at_target else "",
            met=(faces / warm.median >= REGION_TARGET) if at_target else None,
        ),
        row(
            f"select + extrude, topology built in the call, {label}",
            faces / cold.median / 1e6,
            "M region faces/s",
            spread=cold.spread,
            peer=bmesh_name if peer_region else "bmesh (bpy not importable)",
            peer_figure=peer_rate,
            target=">= 2 M region faces/s at 100k" if at_target else "",
            met=(faces / cold.median >= REGION_TARGET) if at_target else None,
        ),
        row(
            "torso by 85 select + extrude steps, 28 x 40 x 20 cells (4960 quads)",
            build.median * 1e3,
            "ms",
            spread=build.spread,
            peer="bmesh, same build" if peer_torso else "bmesh (bpy not importable)",
            peer_figure=peer_torso.median * 1e3 if peer_torso else None,
            target="< 100 ms",
            met=build.median < TORSO_TARGET,
        ),
    ]


if __name__ == "__main__":
    print_rows(run("--quick" in sys.argv))
