"""GLB / glTF structure: container, alignment, accessors, hierarchy, extras, determinism."""

from __future__ import annotations

import base64
import io
import json
import struct

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import modellib
from modellib import Model, recipes
from modellib.errors import ExportError
from modellib.export import assign_parts, to_glb, to_gltf
from modellib.export.gltf import _index_type

META = {
    "recipe": "figure",
    "recipe_version": 3,
    "params": {"height": 1.9, "toes": 2},
    "key": "ab" * 16,
}
SIZES = {5121: 1, 5123: 2, 5125: 4, 5126: 4}
WIDTH = {"SCALAR": 1, "VEC3": 3}


def parse_glb(data: bytes) -> tuple[dict, bytes, dict]:
    """``(document, bin chunk, layout)``; layout holds the header fields and chunk offsets."""
    magic, version, total = struct.unpack_from("<4sII", data, 0)
    json_len, json_type = struct.unpack_from("<II", data, 12)
    bin_start = 20 + json_len
    bin_len, bin_type = struct.unpack_from("<II", data, bin_start)
    layout = {
        "magic": magic,
        "version": version,
        "total": total,
        "json_length": json_len,
        "json_type": json_type,
        "bin_offset": bin_start + 8,
        "bin_length": bin_len,
        "bin_type": bin_type,
    }
    document = json.loads(data[20:bin_start])
    return document, data[bin_start + 8 : bin_start + 8 + bin_len], layout


_DTYPES = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}


def read_accessor(document: dict, blob: bytes, index: int) -> np.ndarray:
    """The data of accessor ``index``: (count,) or (count, 3)."""
    acc = document["accessors"][index]
    view = document["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(_DTYPES[acc["componentType"]])
    width = WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = np.frombuffer(blob, dtype=dtype, count=acc["count"] * width, offset=start)
    return data.reshape(-1, width) if width > 1 else data


def check_layout(data: bytes) -> None:
    """The GLB container: header, chunk types, lengths and 4-byte alignment."""
    doc, _, layout = parse_glb(data)
    assert layout["magic"] == b"glTF" and layout["version"] == 2
    assert layout["total"] == len(data)
    assert layout["json_type"] == 0x4E4F534A and layout["bin_type"] == 0x004E4942
    assert layout["json_length"] % 4 == 0 and layout["bin_length"] % 4 == 0
    assert layout["bin_offset"] % 4 == 0
    assert layout["bin_offset"] + layout["bin_length"] == len(data)
    assert doc["buffers"] == [{"byteLength": layout["bin_length"]}]


def check_bounds(doc: dict, blob: bytes) -> None:
    """Every view inside the buffer and 4-byte aligned; every accessor inside its view."""
    for view in doc["bufferViews"]:
        assert view["buffer"] == 0
        assert view.get("byteOffset", 0) % 4 == 0
        assert view.get("byteOffset", 0) + view["byteLength"] <= len(blob)
    for acc in doc["accessors"]:
        view = doc["bufferViews"][acc["bufferView"]]
        size = SIZES[acc["componentType"]] * WIDTH[acc["type"]]
        assert acc.get("byteOffset", 0) % SIZES[acc["componentType"]] == 0
        assert acc.get("byteOffset", 0) + acc["count"] * size <= view["byteLength"]


def check_attributes(doc: dict, blob: bytes) -> int:
    """POSITION bounds exact, NORMAL unit, indices in range with the fitting type.

    Returns the total triangle count.
    """
    triangles = 0
    for mesh in doc["meshes"]:
        (prim,) = mesh["primitives"]
        assert prim["mode"] == 4 and set(prim["attributes"]) == {"POSITION", "NORMAL"}
        pos_acc = doc["accessors"][prim["attributes"]["POSITION"]]
        pos = read_accessor(doc, blob, prim["attributes"]["POSITION"])
        assert pos_acc["min"] == pos.min(axis=0).tolist()
        assert pos_acc["max"] == pos.max(axis=0).tolist()
        normals = read_accessor(doc, blob, prim["attributes"]["NORMAL"])
        assert len(normals) == len(pos)
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
        indices = read_accessor(doc, blob, prim["indices"])
        assert len(indices) % 3 == 0
        assert indices.max() < len(pos)
        assert np.array_equal(np.unique(indices), np.arange(len(pos)))  # no unused vertex
        assert doc["accessors"][prim["indices"]]["componentType"] == _index_type(len(pos))[1]
        triangles += len(indices) // 3
    return triangles


def node_tree(doc: dict, i: int = 0) -> dict:
    nodes = doc["nodes"]
    return {nodes[c]["name"]: node_tree(doc, c) for c in nodes[i].get("children", [])}


def test_container_and_chunks_are_aligned(figure):
    check_layout(to_glb(figure, metadata=META))


def test_views_and_accessors_stay_in_bounds(figure):
    check_bounds(*parse_glb(to_glb(figure))[:2])


def test_attributes_bounds_normals_and_indices(figure):
    assert check_attributes(*parse_glb(to_glb(figure))[:2]) == len(figure.triangles()[0])


RATIOS = st.tuples(st.floats(0, 1), st.floats(0, 1)).map(sorted).map(tuple)


@given(
    cells=st.tuples(*[st.integers(1, 3)] * 3),
    specs=st.lists(st.tuples(st.integers(0, 5), RATIOS, RATIOS, RATIOS), min_size=0, max_size=6),
    smooth=st.booleans(),
)
@settings(max_examples=25, deadline=None)
def test_random_hierarchies_export_consistently(cells, specs, smooth):
    model = Model.box(size=(1.0, 2.0, 0.5), cells=cells)
    made = [model.root]
    for i, (parent, x, y, z) in enumerate(specs):
        base = made[parent % len(made)]
        base = base if base.num_faces else model.root  # an empty selection has no box
        made.append(base.select(x=x, y=y, z=z, name=f"s{i}"))
    if smooth:
        model.subdivide(levels=2)
    data = to_glb(model)
    check_layout(data)
    doc, blob, _ = parse_glb(data)
    check_bounds(doc, blob)
    assert check_attributes(doc, blob) == len(model.triangles()[0])
    assert node_tree(doc) == model.hierarchy()
    assert sum(n["extras"]["faces"] for n in doc["nodes"]) == model.num_faces
    assert {n["name"] for n in doc["nodes"]} == {"model", *model.selections}


def test_triangles_and_volume_survive(figure):
    doc, blob, _ = parse_glb(to_glb(figure))
    volume, triangles = 0.0, 0
    for mesh in doc["meshes"]:
        (prim,) = mesh["primitives"]
        pos = read_accessor(doc, blob, prim["attributes"]["POSITION"]).astype(np.float64)
        tri = pos[read_accessor(doc, blob, prim["indices"]).reshape(-1, 3)]
        volume += np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
        triangles += len(tri)
    assert triangles == len(figure.triangles()[0])
    # torso + two legs + four toes + the appended cube, in float32
    assert volume == pytest.approx(
        0.4 * 0.6 * 0.2 + 2 * 0.15 * 0.2 * 0.9 + 4 * 0.05 * 0.1 * 0.08 + 1e-3
    )


@pytest.mark.parametrize(
    ("vertices", "component"),
    [(3, 5121), (255, 5121), (256, 5123), (65535, 5123), (65536, 5125)],
)
def test_smallest_index_type_that_fits(vertices, component):
    # the type's largest value is the primitive-restart value and may not appear
    dtype, comp = _index_type(vertices)
    assert comp == component and np.iinfo(dtype).max > vertices - 1


def test_index_types_in_a_file():
    small = Model.box()  # 24 split vertices
    small.select(name="small")
    mid = Model.box(cells=(30, 30, 30), center=(3, 0, 0))  # 5 766 vertices
    mid.select(name="mid")
    big = Model.box(cells=(185, 185, 1), center=(6, 0, 0))  # > 65 535 vertices
    big.select(name="big")
    small.append(mid)
    small.append(big)
    doc, _, _ = parse_glb(to_glb(small))
    types = {
        m["name"]: doc["accessors"][m["primitives"][0]["indices"]]["componentType"]
        for m in doc["meshes"]
    }
    assert types == {"small": 5121, "mid": 5123, "big": 5125}


def test_node_tree_names_and_extras(figure):
    doc, _, _ = parse_glb(to_glb(figure, metadata=META))
    parts = assign_parts(figure, "figure")
    nodes = doc["nodes"]
    assert doc["scene"] == 0 and doc["scenes"] == [{"nodes": [0]}]
    assert [n["name"] for n in nodes] == list(parts.names)
    assert nodes[0]["name"] == "figure"  # the root is named after the recipe
    assert node_tree(doc) == figure.hierarchy()
    for p, node in enumerate(nodes):
        assert node["extras"] == {
            "name": parts.names[p],
            "labels": list(parts.labels[p]),
            "faces": int(parts.face_counts[p]),
        }
        assert ("mesh" in node) == (parts.face_counts[p] > 0)
        if "mesh" in node:
            mesh = doc["meshes"][node["mesh"]]
            assert mesh["name"] == parts.names[p]
            assert doc["materials"][mesh["primitives"][0]["material"]]["name"] == parts.names[p]
    meshed = [n["mesh"] for n in nodes if "mesh" in n]
    assert sorted(meshed) == list(range(len(doc["meshes"])))  # one mesh per part


def test_asset_metadata(figure):
    doc, _, _ = parse_glb(to_glb(figure, metadata=META))
    assert doc["asset"]["version"] == "2.0"
    assert doc["asset"]["generator"] == f"procmod {modellib.__version__}"
    assert doc["asset"]["extras"] == META
    empty = {"recipe": "x", "recipe_version": 1, "params": {}, "key": ""}
    assert parse_glb(to_glb(figure, metadata=empty))[0]["asset"]["extras"] == empty  # kept verbatim
    assert "extras" not in parse_glb(to_glb(figure))[0]["asset"]


def test_materials_tell_parts_apart(figure):
    doc, _, _ = parse_glb(to_glb(figure))
    colours = [tuple(m["pbrMetallicRoughness"]["baseColorFactor"]) for m in doc["materials"]]
    assert len(set(colours)) == len(colours)
    for c in colours:
        assert all(0 <= x <= 1 for x in c)


@pytest.mark.parametrize("bad", [{"params": float("nan")}, {"key": object()}, [("recipe", "x")]])
def test_bad_metadata(figure, bad):
    with pytest.raises(ExportError, match="metadata"):
        to_glb(figure, metadata=bad)


def test_same_model_same_bytes(make_figure):
    first = to_glb(make_figure(), metadata=META)
    assert to_glb(make_figure(), metadata=META) == first
    model = make_figure()
    assert to_glb(model, metadata=META) == to_glb(model.copy(), metadata=META) == first


def test_gltf_json_embeds_the_same_buffer(figure):
    glb_doc, blob, _ = parse_glb(to_glb(figure, metadata=META))
    doc = json.loads(to_gltf(figure, metadata=META))
    (buffer,) = doc["buffers"]
    prefix = "data:application/octet-stream;base64,"
    assert buffer["uri"].startswith(prefix)
    assert base64.b64decode(buffer["uri"][len(prefix) :]) == blob
    assert buffer["byteLength"] == len(blob)
    del buffer["uri"]
    assert doc == glb_doc


def test_trimesh_reads_parts_triangles_and_a_watertight_union(figure):
    scene = trimesh.load(io.BytesIO(to_glb(figure)), file_type="glb")
    assert check_trimesh_scene(scene, figure, "model").is_watertight


def check_trimesh_scene(scene: trimesh.Scene, model: Model, root: str) -> trimesh.Trimesh:
    """trimesh's view of an exported model: names, triangle count, the welded union.

    The parts, welded by position, must give back the model's own surface welded
    the same way: as many vertices, the same closedness, the same volume.
    """
    parts = assign_parts(model, root)
    nodes = set(scene.graph.nodes) - {scene.graph.base_frame}
    assert nodes == set(parts.names) == {root, *model.selections}
    meshed = {parts.names[p] for p in range(parts.num_parts) if parts.face_counts[p]}
    assert set(scene.graph.nodes_geometry) == meshed
    union = trimesh.util.concatenate(scene.dump())
    assert len(union.faces) == len(model.triangles()[0])
    union.merge_vertices(merge_tex=True, merge_norm=True)
    reference = model.to_trimesh()
    reference.merge_vertices()
    assert len(union.vertices) == len(reference.vertices)
    assert union.is_watertight == reference.is_watertight
    assert union.volume == pytest.approx(model.signed_volume(), rel=1e-5)
    return union


@pytest.mark.parametrize("name", recipes.names())
def test_trimesh_reads_every_recipe(name):
    model = recipes.build(name)
    scene = trimesh.load(io.BytesIO(to_glb(model, metadata={"recipe": name})), file_type="glb")
    check_trimesh_scene(scene, model, name if name not in model.selections else "all")
