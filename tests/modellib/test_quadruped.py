"""The quadruped (the donkey of the paper's Fig. 2): a torso on the human's own legs,
a leaning neck, a head with muzzle and ears, and a tail.

The registry-parametrised tests (test_recipes.py, tests/service/) cover it as a
solid, its determinism, schema and face estimate; these check what it is made of.
"""

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from modellib import recipes
from modellib.recipes import quadruped
from modellib.recipes.parts import create_leg

LEGS = ["leg_front_left", "leg_front_right", "leg_back_left", "leg_back_right"]


@pytest.fixture(scope="module")
def donkey():
    return recipes.build("quadruped")


def section_loops(model, height: float) -> int:
    """Connected pieces of the triangles crossing the plane y = ``height`` (sharing a
    vertex joins two): the loops a horizontal section cuts."""
    tri, _ = model.triangles()
    y = model.vertices[:, 1][tri]
    crossing = tri[(y.min(axis=1) < height) & (y.max(axis=1) > height)]
    rows = np.repeat(np.arange(len(crossing)), 3)
    graph = coo_matrix(
        (np.ones(len(rows)), (rows, crossing.ravel())),
        shape=(len(crossing), model.num_vertices),
    ).tocsr()
    shared = graph @ graph.T  # triangles sharing a vertex
    return connected_components(shared, directed=False)[0]


def test_parts_form_the_animal_hierarchy(donkey):
    tree = donkey.hierarchy()
    assert list(tree) == ["torso"]
    torso = tree["torso"]
    assert sorted(torso) == sorted([*LEGS, "neck", "tail"])
    assert list(torso["neck"]) == ["head"]
    assert sorted(torso["neck"]["head"]) == ["ear_left", "ear_right", "muzzle"]
    for leg in LEGS:  # the human's leg: shin, foot and toes under each
        assert torso[leg] == {f"{leg}_shin": {f"{leg}_foot": {f"{leg}_toe_1": {}}}}


def test_legs_are_the_humans_create_leg(monkeypatch):
    """Every leg is grown by `parts.create_leg`, with the recipe's `LegSpec`, or is a
    grown leg's copy (`blocks.grow_parts`): each right leg the left's mirror image."""
    calls = []

    def spy(model, footprint, leg, **options):
        calls.append((options["name"], leg))
        return create_leg(model, footprint, leg, **options)

    monkeypatch.setattr(quadruped, "create_leg", spy)
    p = recipes.get("quadruped").params(num_toes=2)
    model = recipes.build("quadruped", p)
    grown = [name for name, _ in calls]
    assert grown[0] == LEGS[0] and set(grown) < set(LEGS)  # at least one leg copied
    assert all(leg == quadruped.leg_spec(p) for _, leg in calls)
    for end in ("front", "back"):
        left, right = (model.selection(f"leg_{end}_{side}") for side in ("left", "right"))
        mirrored = model.vertices[left.vertex_indices()] * (-1.0, 1.0, 1.0)
        assert left.num_faces == right.num_faces
        gap, _ = cKDTree(model.vertices[right.vertex_indices()]).query(mirrored)
        assert gap.max() < 1e-12
    assert sum(name.startswith("leg_back_left_toe_") for name in model.selections) == 2


@pytest.mark.parametrize(
    "values", [{}, {"smooth_levels": 0}, {"smooth_levels": 3}, {"leg_length": 0.9}]
)
def test_a_section_at_a_quarter_of_the_height_cuts_four_legs(values):
    model = recipes.build("quadruped", **values)
    height = model.vertices[:, 1].max()
    assert section_loops(model, height / 4) == 4


def test_mirror_symmetric_in_x(donkey):
    v = donkey.vertices
    distance, _ = cKDTree(v).query(v * (-1, 1, 1))
    assert distance.max() < 1e-9


@pytest.mark.parametrize("angle", [30.0, 45.0, 72.0, 90.0])
def test_the_neck_rises_at_its_angle_and_carries_the_head_unsheared(angle):
    """Unsmoothed, the throat ring sits neck_length along the slant from the neck's root
    ring, and the cranium above it only moved (its front stays one vertical plane)."""
    p = recipes.get("quadruped").params(neck_angle=angle, neck_length=0.6, smooth_levels=0)
    model = recipes.build("quadruped", p)
    v = model.vertices
    neck, head = model.selection("neck"), model.selection("head")
    torso = model.selection("torso")

    def shared(a, b) -> np.ndarray:
        return v[np.intersect1d(a.vertex_indices(), b.vertex_indices())]

    root, throat = shared(neck, torso - neck), shared(neck - head, head)
    assert len(root) == len(throat)  # the throat ring is the root ring, extruded
    rise = throat[:, 1].mean() - root[:, 1].mean()
    run = throat[:, 2].mean() - root[:, 2].mean()
    a = math.radians(angle)
    # the muzzle's shear lifts the throat's front row a little (its root's rows behind the
    # cranium's front move up by tan(droop) times their distance behind it)
    assert rise == pytest.approx(0.6 * math.sin(a), abs=1e-3)
    assert run == pytest.approx(0.6 * math.cos(a), abs=0.01)  # the rings are shaped about it
    muzzle = model.selection("muzzle")
    front = shared(head - muzzle, muzzle)  # the muzzle's root: the cranium's front
    # one vertical plane, to the few millimetres the chest's curve left in the footprint
    # (sheared with the neck it would slant by cot(angle) times the cranium's height)
    assert len(front) >= 8 and np.ptp(front[:, 2]) < 0.005


def test_the_muzzle_points_down_and_forward(donkey):
    lo, hi = donkey.selection("muzzle").bounding_box()
    head_lo, head_hi = (donkey.selection("head") - donkey.selection("muzzle")).bounding_box()
    assert hi[2] > head_hi[2] + 0.15  # forward of the cranium
    assert lo[1] < head_lo[1]  # the nose below the throat


def test_ears_splay_out_and_stand_above_the_head():
    p = recipes.get("quadruped").params(smooth_levels=0)  # smoothing spreads the labels
    model = recipes.build("quadruped", p)
    left, right = (model.selection(f"ear_{s}").bounding_box() for s in ("left", "right"))
    assert left[0][0] > 0 > right[1][0]  # the model's left is +x
    np.testing.assert_allclose(left[0] * (-1, 1, 1), right[1] * (1, 0, 0) + right[0] * (0, 1, 1))
    assert left[1][0] - left[0][0] > p.ear_length * quadruped.EAR_WIDTH  # widened, splayed
    head = model.selection("head")
    for ear in ("ear_left", "ear_right"):
        head = head - model.selection(ear)
    top = head.bounding_box()[1][1]  # the head's top follows the back's gentle arch
    assert left[1][1] == pytest.approx(top + p.ear_length, abs=0.005)


def test_the_tail_hangs_behind_and_never_to_the_floor():
    for values in ({}, {"leg_length": 0.25, "tail_length": 0.8}):
        model = recipes.build("quadruped", **values)
        lo, hi = model.selection("tail").bounding_box()
        body = model.selection("torso")
        others = body - model.selection("tail")
        assert hi[2] <= others.bounding_box()[0][2] + 0.3  # at the back
        root_height = hi[1]
        assert lo[1] >= quadruped.TAIL_FLOOR * 0.5 * root_height


def test_dimensions_follow_the_parameters():
    """Unsmoothed: the torso's box, the legs' flat roots and their soles on the floor."""
    p = recipes.get("quadruped").params(smooth_levels=0)
    model = recipes.build("quadruped", p)
    v = model.vertices
    torso = model.selection("torso")
    body = torso
    for part in (*LEGS, "neck", "tail"):
        body = body - model.selection(part)
    lo, hi = body.bounding_box()
    assert hi[0] - lo[0] == pytest.approx(p.body_width, rel=0.01)
    assert hi[2] - lo[2] == pytest.approx(p.body_length, rel=0.01)
    assert hi[1] == pytest.approx(p.leg_length + p.body_height, rel=0.01)
    assert 0.9 * p.leg_length <= lo[1] < p.leg_length  # the belly hangs between the legs
    for leg in LEGS:
        part = model.selection(leg)
        root = np.intersect1d(part.vertex_indices(), (torso - part).vertex_indices())
        np.testing.assert_allclose(v[root, 1], p.leg_length, atol=1e-9)  # a flat footprint
        assert part.bounding_box()[0][1] == pytest.approx(0.0, abs=1e-9)  # on the floor


def test_no_self_intersection_at_defaults(donkey):
    assert len(donkey.self_intersections()) == 0


def slider_ends():
    props = recipes.get("quadruped").Params.model_json_schema()["properties"]
    return [
        {field: prop[end]}
        for field, prop in props.items()
        if prop["type"] in ("number", "integer") and field != "num_toes"
        for end in ("minimum", "maximum")
    ]


@pytest.mark.parametrize("values", slider_ends(), ids=lambda v: "-".join(map(str, *v.items())))
def test_no_self_intersection_outside_the_feet_at_the_slider_ends(values):
    """The feet and toes are `create_leg`'s (foot.py), checked with the human's; every
    other part of the animal must be free of self-intersections at every slider end."""
    model = recipes.build("quadruped", **values)
    pairs = model.self_intersections()
    feet = np.zeros(model.num_faces, dtype=bool)
    for leg in LEGS:
        feet |= model.selection(f"{leg}_foot").face_mask()
    outside = pairs[~(feet[pairs[:, 0]] & feet[pairs[:, 1]])]
    assert len(outside) == 0, f"{len(outside)} intersecting face pairs outside the feet"


def test_faces_at_the_defaults_stay_modest(donkey):
    p = recipes.get("quadruped").params()
    assert donkey.num_faces <= recipes.get("quadruped").estimate_faces(p) <= 10_000


def test_short_legs_under_a_tall_narrow_torso_stay_clear_of_its_belly():
    """The belly hangs a fraction of the torso's height between the legs; under a tall,
    narrow torso that fell so steeply beside short legs that their thighs, rounded wider
    than their footprints, cut into it (`BELLY_SLOPE` caps the fall)."""
    values = dict(body_height=0.87, body_width=0.25, leg_length=0.32, smooth_levels=0)
    assert len(recipes.build("quadruped", **values).self_intersections()) == 0  # 19 before


def test_no_sliver_cells_beside_a_front_leg():
    """The neck's half-way cut fell 1.4 mm behind the front legs' footprints on this long,
    tall torso: that sliver of cells folded into the legs once smoothed (`snap`)."""
    values = dict(body_length=1.088, body_height=0.894, body_width=0.539, leg_length=0.475)
    model = recipes.build("quadruped", smooth_levels=1, **values)
    assert len(model.self_intersections()) == 0  # 6 before
