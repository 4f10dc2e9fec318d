"""GLB export speed against trimesh's `export_glb` with normals (issue 19 target: 3x).

The model is a cube-sphere of about 1M triangles (quads projected onto the unit
sphere, so the crease split keeps it smooth) with 12 named parts, 4 quadrants
each split front and back. Every timed `to_glb` call gets a fresh copy of the
model, so the topology, the crease normals and the part split are all computed
inside the call, as they are for a newly built recipe. The peer is
`trimesh.exchange.gltf.export_glb(include_normals=True)` on a fresh `Trimesh`
of the same fan triangles, which computes smooth vertex normals in the call.
A second row times `to_glb` with the model's topology already cached, and a
third the bare write of precomputed arrays with pygltflib (`save_to_bytes`),
the floor an exporter can approach. The four take turns run after run, so a
shared machine's changing load falls on all of them alike. Each figure is the
median of several runs after a warm-up, in million triangles per second (so the ratio column is the
speedup over the peer); the spread is in milliseconds per file.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pygltflib as gl
import trimesh
from trimesh.exchange.gltf import export_glb

from modellib import Faces, Model
from modellib.export import to_glb

from .timing import Timing, print_rows, row

TARGET_SPEEDUP = 3.0  # to_glb at least 3x faster than trimesh export_glb with normals


def sphere_model(triangles: int) -> Model:
    """A cube-sphere with about ``triangles`` fan triangles and 12 named parts."""
    n = max(2, round((triangles / 12) ** 0.5))
    box = Model.box(cells=(n, n, n))
    v = box.vertices / np.linalg.norm(box.vertices, axis=1, keepdims=True)
    model = Model.from_arrays(v, Faces(box.corners, box.offsets))
    quadrants = [
        ((0, 0.5), (0, 0.5)),
        ((0.5, 1), (0, 0.5)),
        ((0, 0.5), (0.5, 1)),
        ((0.5, 1), (0.5, 1)),
    ]
    for i, (x, y) in enumerate(quadrants):
        quadrant = model.select(x=x, y=y, name=f"quadrant_{i}")
        quadrant.select(z=(0, 0.5), name=f"quadrant_{i}_back")
        quadrant.select(z=(0.5, 1), name=f"quadrant_{i}_front")
    return model


def handmade_glb(positions: np.ndarray, normals: np.ndarray, indices: np.ndarray) -> bytes:
    """One mesh of precomputed float32 positions, normals and uint32 indices, by pygltflib."""
    pos, nor, idx = positions.tobytes(), normals.tobytes(), indices.tobytes()
    gltf = gl.GLTF2(
        scene=0,
        scenes=[gl.Scene(nodes=[0])],
        nodes=[gl.Node(mesh=0)],
        meshes=[
            gl.Mesh(
                primitives=[gl.Primitive(attributes=gl.Attributes(POSITION=0, NORMAL=1), indices=2)]
            )
        ],
        accessors=[
            gl.Accessor(
                bufferView=0,
                componentType=gl.FLOAT,
                count=len(positions),
                type=gl.VEC3,
                min=positions.min(axis=0).tolist(),
                max=positions.max(axis=0).tolist(),
            ),
            gl.Accessor(bufferView=1, componentType=gl.FLOAT, count=len(normals), type=gl.VEC3),
            gl.Accessor(
                bufferView=2, componentType=gl.UNSIGNED_INT, count=indices.size, type=gl.SCALAR
            ),
        ],
        bufferViews=[
            gl.BufferView(buffer=0, byteOffset=0, byteLength=len(pos)),
            gl.BufferView(buffer=0, byteOffset=len(pos), byteLength=len(nor)),
            gl.BufferView(buffer=0, byteOffset=len(pos) + len(nor), byteLength=len(idx)),
        ],
        buffers=[gl.Buffer(byteLength=len(pos) + len(nor) + len(idx))],
    )
    gltf.set_binary_blob(pos + nor + idx)
    return b"".join(gltf.save_to_bytes())


def run(quick: bool = False) -> list[dict]:
    sizes = (100_000,) if quick else (100_000, 1_000_000)
    return [r for size in sizes for r in _rows(size, runs=5 if quick else 7)]


def interleaved(cases: dict[str, tuple[Callable, Callable]], runs: int) -> dict[str, Timing]:
    """Time ``fn(setup())`` for each case, the cases taking turns run after run.

    Taking turns spreads the load of a shared machine evenly over the cases, so
    their ratio holds even when the absolute figures drift. One untimed warm-up.
    """
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for i in range(runs + 1):
        for name, (fn, setup) in cases.items():
            arg = setup()
            start = time.perf_counter()
            fn(arg)
            if i:
                samples[name].append(time.perf_counter() - start)
            del arg
    return {name: _timing(sorted(s)) for name, s in samples.items()}


def _timing(s: list[float]) -> Timing:
    mid = len(s) // 2
    median = s[mid] if len(s) % 2 else (s[mid - 1] + s[mid]) / 2
    return Timing(median, s[0], s[-1], len(s))


def _rows(size: int, runs: int) -> list[dict]:
    model = sphere_model(size)
    tris, _ = model.triangles()
    label = f"{len(tris) / 1e6:.2f}M triangles, {len(model.selections)} parts"
    megabytes = len(to_glb(model.copy())) / 1e6
    warm_model = model.copy()
    warm_model.topology.twin  # noqa: B018  (cache the topology)
    smooth = trimesh.Trimesh(model.vertices.copy(), tris.copy(), process=False)
    arrays = (
        smooth.vertices.astype(np.float32),
        smooth.vertex_normals.astype(np.float32),
        tris.astype(np.uint32),
    )
    floor_mb = len(handmade_glb(*arrays)) / 1e6
    timings = interleaved(
        {
            "cold": (to_glb, model.copy),
            "peer": (
                lambda mesh: export_glb(mesh, include_normals=True),
                lambda: trimesh.Trimesh(model.vertices.copy(), tris.copy(), process=False),
            ),
            "warm": (to_glb, lambda: warm_model),
            "floor": (lambda a: handmade_glb(*a), lambda: arrays),
        },
        runs,
    )
    cold, peer, warm, floor = (timings[k] for k in ("cold", "peer", "warm", "floor"))

    peer_name = "trimesh export_glb(include_normals=True)"
    at_target = size >= 1_000_000
    speedup = peer.median / cold.median
    mtris = len(tris) / 1e6
    return [
        row(
            f"to_glb, fresh model (topology, crease normals, parts), {label}, {megabytes:.1f} MB",
            mtris / cold.median,
            "M tris/s",
            spread=cold.spread,
            peer=peer_name,
            peer_figure=mtris / peer.median,
            target=f">= {TARGET_SPEEDUP:g}x faster than the peer" if at_target else "",
            met=(speedup >= TARGET_SPEEDUP) if at_target else None,
        ),
        row(
            f"to_glb, topology cached, {label}",
            mtris / warm.median,
            "M tris/s",
            spread=warm.spread,
            peer=peer_name,
            peer_figure=mtris / peer.median,
        ),
        row(
            f"pygltflib write of precomputed arrays, one mesh, {floor_mb:.1f} MB",
            mtris / floor.median,
            "M tris/s",
            spread=floor.spread,
            target="the floor (about 55 ms for 24 MB)" if at_target else "",
        ),
    ]


if __name__ == "__main__":
    print_rows(run())
