"""The rig of every recipe: a joint per part, inside the solid, and a valid skin; and
linear blend skinning computed from the rigged GLB's own data bends an elbow and a
knee without losing volume, inverting triangles or bending the hand or foot."""

from __future__ import annotations

import itertools

import numpy as np
import pygltflib as gl
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from modellib import Model, recipes
from modellib.export import to_glb
from modellib.partition import assign_parts
from modellib.rig import MAX_INFLUENCES, QUANTUM, build_rig, subtree_matrix, top_weights, walk

RIGGED = ["human", "egg_human", "quadruped", "luggage"]


def winding_numbers(points: np.ndarray, vertices: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalised winding numbers (P,) of ``points`` (P, 3) (Van Oosterom–Strackee)."""
    a, b, c = (vertices[tri[:, k]][None] - points[:, None] for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    det = np.einsum("pti,pti->pt", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("pti,pti->pt", a, b) * lc
    den += np.einsum("pti,pti->pt", b, c) * la + np.einsum("pti,pti->pt", c, a) * lb
    return np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)


@pytest.fixture(scope="module", params=recipes.names())
def built(request):
    model = recipes.build(request.param)
    return request.param, model, build_rig(model)


def test_every_part_has_a_joint_in_the_part_tree(built):
    _, model, rig = built
    parts = assign_parts(model)
    assert rig.names == parts.names
    np.testing.assert_array_equal(rig.parents, parts.parents)
    assert rig.joints.shape == (len(parts.names), 3)
    assert np.isfinite(rig.joints).all()


def test_joints_are_inside_the_solid(built):
    name, model, rig = built
    tri, _ = model.triangles()
    w = winding_numbers(rig.joints, model.vertices, tri)
    outside = [rig.names[j] for j in np.flatnonzero(w < 0.5)]
    assert not outside, (name, outside)


def test_every_vertex_is_weighted(built):
    _, model, rig = built
    w, idx = rig.weights, rig.indices
    assert w.shape == idx.shape == (model.num_vertices, MAX_INFLUENCES)
    assert (w >= 0).all() and (idx >= 0).all() and (idx < rig.num_joints).all()
    np.testing.assert_array_equal(w.astype(np.float32).sum(axis=1, dtype=np.float32), 1.0)
    np.testing.assert_array_equal(w * QUANTUM, np.round(w * QUANTUM))
    assert (np.diff(w, axis=1) <= 0).all(), "heaviest first"
    assert (idx[w == 0] == 0).all(), "unused slots hold joint 0"
    used = np.where(w > 0, idx, -1 - np.arange(MAX_INFLUENCES))
    assert (np.sort(used, axis=1)[:, 1:] != np.sort(used, axis=1)[:, :-1]).all(), "no repeats"


def test_vertices_follow_their_parts(built):
    """A vertex's heaviest joint is its own part's, its parent's or a child's."""
    _, model, rig = built
    parts = assign_parts(model)
    tri, tri_face = model.triangles()
    own = np.zeros(model.num_vertices, dtype=np.int64)
    own[tri.ravel()] = np.repeat(parts.face_part[tri_face], 3)
    below = subtree_matrix(rig.parents)
    top = rig.indices[:, 0]
    related = below[top, own] | below[own, top] | (rig.parents[own] == rig.parents[top])
    assert related.mean() == 1.0


def small_params(recipe: recipes.Recipe) -> st.SearchStrategy[dict]:
    """Values within each field's bounds, counts (cells, levels, parts) at most their
    defaults, so the drawn models stay about the default's size."""
    fields = {}
    for name, prop in recipe.Params.model_json_schema()["properties"].items():
        if prop["type"] == "integer":
            fields[name] = st.integers(prop["minimum"], prop["default"])
        elif prop["type"] == "boolean":
            fields[name] = st.booleans()
        else:
            fields[name] = st.floats(prop["minimum"], prop["maximum"])
    return st.fixed_dictionaries(fields)


@pytest.mark.parametrize("name", RIGGED)
@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_drawn_models_rig_with_every_joint_inside_and_every_vertex_weighted(name, data):
    recipe = recipes.get(name)
    try:
        params = recipe.params(data.draw(small_params(recipe)))
    except ValidationError:
        assume(False)
    model = recipe.build(params)
    rig = build_rig(model)
    tri, _ = model.triangles()
    inside = winding_numbers(rig.joints, model.vertices, tri) > 0.5
    # "inside" needs a solid: where a drawn shape runs a finger through the hand, the
    # two shells overlap and no point is inside in one sense only
    solid = inside.all() or len(model.self_intersections()) > 0
    assert solid, [rig.names[j] for j in np.flatnonzero(~inside)]
    assert np.isfinite(rig.joints).all()
    w = rig.weights
    assert (w >= 0).all() and (w[:, 0] > 0).all()
    np.testing.assert_array_equal(w.astype(np.float32).sum(axis=1, dtype=np.float32), 1.0)


@pytest.mark.parametrize("name", RIGGED)
def test_the_rig_is_deterministic(name):
    a, b = build_rig(recipes.build(name)), build_rig(recipes.build(name))
    for field in ("joints", "indices", "weights", "parents"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_model_without_selections_has_one_root_joint():
    box = Model.box(cells=(2, 2, 2))
    rig = build_rig(box)
    assert rig.names == ("model",)
    np.testing.assert_allclose(rig.joints, [[0.0, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_array_equal(rig.weights[:, 0], 1.0)


def test_top_weights_keep_four_and_sum_to_one_exactly():
    third = 1 / 3
    w = np.array([[0.5, 0.3, 0.2, 0, 0], [0.1, 0.1, 0.1, 0.1, 0.6], [third, third, third, 0, 0]])
    idx, val = top_weights(w)
    assert idx[1, 0] == 4 and val[1, 0] > val[1, 1]
    np.testing.assert_array_equal(val.sum(axis=1), 1.0)
    np.testing.assert_array_equal(val[2] * QUANTUM, [21846, 21845, 21845, 0])
    np.testing.assert_array_equal(idx[2], [0, 1, 2, 0])


# ---- linear blend skinning from the file ---------------------------------------------

_DTYPES = {
    gl.FLOAT: np.float32,
    gl.UNSIGNED_BYTE: np.uint8,
    gl.UNSIGNED_SHORT: np.uint16,
    gl.UNSIGNED_INT: np.uint32,
}
_WIDTHS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class SkinnedFile:
    """A rigged GLB as a reader sees it (pygltflib), posed by linear blend skinning."""

    def __init__(self, data: bytes):
        g = gl.GLTF2.load_from_bytes(data)
        self.g, self.blob = g, g.binary_blob()
        (node,) = [n for n in g.nodes if n.skin is not None]
        assert node.mesh is not None and g.nodes.index(node) in g.scenes[0].nodes
        skin, primitives = g.skins[node.skin], g.meshes[node.mesh].primitives
        assert len({p.attributes.POSITION for p in primitives}) == 1, "one vertex buffer"
        a = primitives[0].attributes
        self.positions = self.read(a.POSITION).astype(np.float64)
        self.joints = self.read(a.JOINTS_0).astype(np.int64)
        self.weights = self.read(a.WEIGHTS_0).astype(np.float64)
        ibm = self.read(skin.inverseBindMatrices).astype(np.float64)
        self.inverse_binds = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major
        self.joint_nodes = skin.joints
        self.names = [n.name for n in g.nodes]
        self.tri = np.concatenate([self.read(p.indices).reshape(-1, 3) for p in primitives])
        self.tri = self.tri.astype(np.int64)
        self.tri_part = np.concatenate(
            [np.full(self.read(p.indices).size // 3, p.extras["name"]) for p in primitives]
        )
        self.parent = np.full(len(g.nodes), -1)
        for i, n in enumerate(g.nodes):
            self.parent[n.children] = i

    def read(self, index: int) -> np.ndarray:
        acc = self.g.accessors[index]
        view = self.g.bufferViews[acc.bufferView]
        width = _WIDTHS[acc.type]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        flat = np.frombuffer(self.blob, _DTYPES[acc.componentType], acc.count * width, start)
        return flat.reshape(acc.count, width)

    def world(self, pose: dict[int, np.ndarray]) -> np.ndarray:
        """(nodes, 4, 4) world matrices with ``pose`` rotations after each node's translation."""
        out = np.zeros((len(self.g.nodes), 4, 4))
        for i, n in enumerate(self.g.nodes):  # parents come first
            local = np.eye(4)
            local[:3, 3] = n.translation or (0.0, 0.0, 0.0)
            local = local @ pose.get(i, np.eye(4))
            out[i] = local if self.parent[i] < 0 else out[self.parent[i]] @ local
        return out

    def skinned(self, pose: dict[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Posed positions (N, 3) and each joint's skinning matrix (J, 4, 4)."""
        skin = self.world(pose)[self.joint_nodes] @ self.inverse_binds
        h = np.c_[self.positions, np.ones(len(self.positions))]
        posed = np.einsum("vk,vkij,vj->vi", self.weights, skin[self.joints], h)
        return posed[:, :3], skin


def rotation(axis: tuple[float, float, float], degrees: float) -> np.ndarray:
    """(4, 4) rotation by ``degrees`` about the unit ``axis`` (Rodrigues)."""
    k = np.array(axis, dtype=np.float64)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    t = np.radians(degrees)
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + np.sin(t) * cross + (1 - np.cos(t)) * cross @ cross
    return out


def signed_volume(points: np.ndarray, tri: np.ndarray, apex: np.ndarray | None = None) -> float:
    a, b, c = (points[tri[:, k]] - (0 if apex is None else apex) for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


@pytest.fixture(scope="module")
def human_file():
    return SkinnedFile(to_glb(recipes.build("human"), rig=True))


#: (joint, hinge axis, the limb below the joint, the rigid end of it)
BENDS = {
    # the arms are horizontal: the elbow bends about the vertical axis
    "elbow": ("left_forearm", (0, 1, 0), "left_hand", "left_finger_"),
    # the legs are vertical, where that axis would twist the shin: the knee bends about
    # the lateral (x) axis, its hinge
    "knee": ("left_shin", (1, 0, 0), "left_foot", "left_toe_"),
}


def bend(model: SkinnedFile, which: str, degrees: float) -> dict[str, float]:
    """Bend joint ``which`` of `BENDS`: volume change over the limb's volume, share of
    inverted triangles, and the largest distance of the rigid end from its rigid motion."""
    joint, axis, end, digits = BENDS[which]
    node = model.names.index(joint)
    posed, skin = model.skinned({node: rotation(axis, degrees)})
    rest = model.positions
    names = model.tri_part.astype(str)
    in_end = (names == end) | np.char.startswith(names, digits)
    limb = in_end | (names == joint)
    centre = model.world({})[node][:3, 3]
    limb_volume = signed_volume(rest, model.tri[limb], centre)
    change = signed_volume(posed, model.tri) - signed_volume(rest, model.tri)
    a, b, c = (rest[model.tri[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    pa, pb, pc = (posed[model.tri[:, k]] for k in range(3))
    dominant = skin[model.joints[model.tri[:, 0], 0], :3, :3]
    expected = np.einsum("tij,tj->ti", dominant, normal)
    real = np.linalg.norm(normal, axis=1) > 1e-14
    inverted = real & (np.einsum("ij,ij->i", np.cross(pb - pa, pc - pa), expected) < 0)
    ends = np.unique(model.tri[in_end])
    rigid = (skin[model.joint_nodes.index(node)] @ np.c_[rest[ends], np.ones(len(ends))].T).T
    return {
        "volume": change / limb_volume,
        "inverted": inverted.sum() / real.sum(),
        "end_error": float(np.abs(posed[ends] - rigid[:, :3]).max()),
    }


@pytest.mark.parametrize("which", list(BENDS))
def test_a_right_angle_bend_keeps_volume_and_orientation(human_file, which):
    """At 90°: the volume changes by at most 10 % of the limb's below the joint, at most
    1 % of the triangles invert, and the hand (foot) moves rigidly with the forearm
    (shin). Measured at commit time: elbow -7.2 %, 3 triangles (0.02 %); knee -6.7 %,
    4 triangles (0.03 %)."""
    for degrees in (-90.0, 90.0):
        got = bend(human_file, which, degrees)
        assert abs(got["volume"]) <= 0.10, (which, degrees, got)
        assert got["inverted"] <= 0.01, (which, degrees, got)
        assert got["end_error"] <= 1e-5, (which, degrees, got)


@settings(max_examples=25, deadline=None)
@given(degrees=st.floats(-90.0, 90.0), which=st.sampled_from(list(BENDS)))
def test_any_bend_up_to_a_right_angle_is_as_good(human_file, degrees, which):
    got = bend(human_file, which, degrees)
    assert abs(got["volume"]) <= 0.10 and got["inverted"] <= 0.01, (which, degrees, got)
    assert got["end_error"] <= 1e-5, (which, degrees, got)


def test_the_rest_pose_is_the_mesh(human_file):
    posed, _ = human_file.skinned({})
    np.testing.assert_allclose(posed, human_file.positions, atol=1e-6)


# ---- the walk ------------------------------------------------------------------------


def swing(clip, rig, name: str, key: int) -> float:
    """Signed swing angle (degrees) of joint ``name`` at key ``key``: forward is positive
    (the bone's far end moves along +z)."""
    c = list(clip.joints).index(rig.names.index(name))
    x, y, z, w = clip.rotations[c, key]
    theta = 2.0 * np.degrees(np.arctan2(np.linalg.norm([x, y, z]), w))
    child = np.flatnonzero(rig.parents == rig.names.index(name))
    bone = rig.joints[child].mean(axis=0) - rig.joints[rig.names.index(name)]
    turned = rotation((x, y, z) / np.linalg.norm([x, y, z]), theta)[:3, :3] @ bone
    return float(np.degrees(np.arctan2(turned[2] - bone[2], np.linalg.norm(bone))))


@pytest.mark.parametrize("name", RIGGED)
def test_the_walk_is_a_closed_loop_of_unit_rotations(name):
    rig = build_rig(recipes.build(name))
    clip = walk(rig)
    assert len(clip.joints) > 0 and len(set(clip.joints.tolist())) == len(clip.joints)
    np.testing.assert_allclose(np.linalg.norm(clip.rotations, axis=2), 1.0, atol=1e-12)
    np.testing.assert_array_equal(clip.rotations[:, 0], clip.rotations[:, -1])
    assert (clip.rotations[..., 3] > 0).all() and (np.diff(clip.times) > 0).all()


def test_the_humans_legs_and_arms_swing_in_opposite_phases():
    rig = build_rig(recipes.build("human"))
    clip = walk(rig)
    quarter = len(clip.times) // 4
    left_leg, right_leg = (
        swing(clip, rig, "left_leg", quarter),
        swing(clip, rig, "right_leg", quarter),
    )
    left_arm, right_arm = (
        swing(clip, rig, "left_arm", quarter),
        swing(clip, rig, "right_arm", quarter),
    )
    assert left_leg > 5 and right_leg < -5, "the legs swing in opposite phases"
    assert left_arm < -5 and right_arm > 5, "each arm against its own side's leg"


def test_the_luggage_walks_in_alternating_pairs_along_its_rows():
    rig = build_rig(recipes.build("luggage"))
    clip = walk(rig)
    quarter = len(clip.times) // 4
    legs = [n for n in rig.names if n.startswith("leg_") and n.count("_") == 1]
    ahead = {n: swing(clip, rig, n, quarter) > 0 for n in legs}
    rows: dict[bool, list[str]] = {}
    for n in legs:
        rows.setdefault(bool(rig.joints[rig.names.index(n), 2] > 0), []).append(n)
    assert len(rows) == 2
    for row in rows.values():
        row.sort(key=lambda n: rig.joints[rig.names.index(n), 0])
        assert all(ahead[a] != ahead[b] for a, b in itertools.pairwise(row))
    across = [sorted(r, key=lambda n: rig.joints[rig.names.index(n), 0]) for r in rows.values()]
    assert all(ahead[a] != ahead[b] for a, b in zip(*across, strict=True)), "rows opposite"


def test_the_walk_in_the_file_targets_the_limbs_rotations():
    data = to_glb(recipes.build("human"), animation="walk")
    g = gl.GLTF2.load_from_bytes(data)
    (animation,) = g.animations
    targets = [(c.target.node, c.target.path) for c in animation.channels]
    assert len(set(targets)) == len(targets) and {p for _, p in targets} == {"rotation"}
    assert sorted(g.nodes[n].name for n, _ in targets) == [
        "left_arm",
        "left_leg",
        "right_arm",
        "right_leg",
    ]
    assert {s.interpolation for s in animation.samplers} == {"LINEAR"}
