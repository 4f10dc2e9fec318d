"""Blender bmesh peer for `bench_extrude`, run as a subprocess (it needs ``bpy``).

``python bench/bmesh_extrude_peer.py torso RUNS`` times Algorithm 2's torso
build (28 x 40 x 20 cells, a fresh bounding-box selection of the cap side before
each of the 85 extrusions); ``... region MESH_FILE RUNS`` times one extrusion
of the given region of a mesh written by `bench_extrude.write_mesh`. Both print
JSON ``{"median": s, "low": s, "high": s, "faces": n}``. The script imports
nothing but bpy and the standard library: bpy wheels may be built against
another numpy.
"""

# ruff: noqa: I001  (bpy must be imported before bmesh and mathutils)
from __future__ import annotations

import json
import statistics
import struct
import sys
import time
from array import array

import bpy  # noqa: F401
import bmesh
from mathutils import Vector

TORSO_CELLS = (28, 40, 20)
TORSO_SIZE = (0.398, 0.611, 0.288)


def extrude(bm: bmesh.types.BMesh, faces: list, vec: Vector) -> None:
    """Extrude the region, move the new geometry, drop the old faces (Blender's E key)."""
    result = bmesh.ops.extrude_face_region(bm, geom=faces)
    verts = [g for g in result["geom"] if isinstance(g, bmesh.types.BMVert)]
    bmesh.ops.translate(bm, vec=vec, verts=verts)
    bmesh.ops.delete(bm, geom=faces, context="FACES")


def side(bm: bmesh.types.BMesh, axis: int, high: bool, tol: float = 1e-6) -> list:
    """Faces whose vertices all lie on the bbox side (``select`` with ratios 1-1 or 0-0)."""
    cos = [v.co for v in bm.verts]
    lo = [min(c[i] for c in cos) for i in range(3)]
    hi = [max(c[i] for c in cos) for i in range(3)]
    eps = tol * max(h - low for h, low in zip(hi, lo, strict=True))
    target = hi[axis] if high else lo[axis]
    inside = {v for v in bm.verts if abs(v.co[axis] - target) <= eps}
    return [f for f in bm.faces if all(v in inside for v in f.verts)]


def torso() -> bmesh.types.BMesh:
    nx, ny, nz = TORSO_CELLS
    sx, sy, sz = (s / n for s, n in zip(TORSO_SIZE, TORSO_CELLS, strict=True))
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=Vector((sx, sy, sz)), verts=bm.verts)
    for _ in range(nz - 1):
        extrude(bm, side(bm, 2, True), Vector((0, 0, sz)))
    for _ in range(nx - 1):
        extrude(bm, side(bm, 0, True), Vector((sx, 0, 0)))
    for _ in range(ny - 1):
        extrude(bm, side(bm, 1, False), Vector((0, -sy, 0)))
    return bm


def read_mesh(path: str) -> tuple[list, list, list[int], tuple[float, float, float]]:
    """Vertices, quads, region face indices and the vector, as written by write_mesh."""
    with open(path, "rb") as fh:
        nv, nf, nr = struct.unpack("<qqq", fh.read(24))
        vector = struct.unpack("<ddd", fh.read(24))
        coords = array("d")
        coords.frombytes(fh.read(24 * nv))
        quads = array("q")
        quads.frombytes(fh.read(32 * nf))
        region = array("q")
        region.frombytes(fh.read(8 * nr))
    verts = [tuple(coords[3 * i : 3 * i + 3]) for i in range(nv)]
    faces = [tuple(quads[4 * i : 4 * i + 4]) for i in range(nf)]
    return verts, faces, list(region), vector


def main() -> None:
    mode, *rest = sys.argv[1:]
    samples = []
    if mode == "torso":
        runs = int(rest[0])
        torso()
        for _ in range(runs):
            start = time.perf_counter()
            bm = torso()
            samples.append(time.perf_counter() - start)
        faces = len(bm.faces)
    else:
        path, runs = rest[0], int(rest[1])
        verts, quads, region, vector = read_mesh(path)
        for run in range(runs + 1):
            bm = bmesh.new()
            vs = [bm.verts.new(co) for co in verts]
            for q in quads:
                bm.faces.new([vs[i] for i in q])
            bm.faces.ensure_lookup_table()
            selected = [bm.faces[i] for i in region]
            start = time.perf_counter()
            extrude(bm, selected, Vector(vector))
            if run:
                samples.append(time.perf_counter() - start)
            faces = len(bm.faces)
            bm.free()
    print(
        json.dumps(
            {
                "median": statistics.median(samples),
                "low": min(samples),
                "high": max(samples),
                "faces": faces,
            }
        )
    )


if __name__ == "__main__":
    main()
