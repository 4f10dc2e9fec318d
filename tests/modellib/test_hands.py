"""Hands with five fingers (issue 14 item 4; `modellib.recipes.hand`).

Measured on the model's own parts: the part tree, each finger's rings (the slabs
its vertices form along the finger), their taper, the thumb's root and direction,
the loops a section across the fingers cuts, separate footprints, and the whole
figure as a solid.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree
from solids import check_parts, check_solid

from modellib import Model, grouping, recipes
from modellib.errors import ThresholdNotReachedError
from modellib.recipes import hand
from modellib.recipes.egg import egg_and_footprints
from modellib.recipes.hand import FINGER_RINGS, FINGER_SHARE, HandSpec, create_hands
from modellib.selection import Selection

SIDES = {"left": 1.0, "right": -1.0}
HAND_PARTS = ("hand", "finger")


@pytest.fixture(scope="module")
def coarse() -> Model:
    """The default human before its √2 smoothing: the extrusion rings as built."""
    return recipes.build("human", smooth_levels=0)


@pytest.fixture(scope="module")
def default() -> Model:
    return recipes.build("human")


def finger_length() -> float:
    p = recipes.get("human").params()
    return p.hand * p.height / p.heads_tall * FINGER_SHARE


def vertices_of(model: Model, name: str) -> np.ndarray:
    return model.vertices[model.selection(name).vertex_indices()]


def slabs(along: np.ndarray, gap: float) -> list[np.ndarray]:
    """Indices of ``along`` (n,) split where sorted neighbours lie more than ``gap`` apart."""
    order = np.argsort(along)
    cuts = np.flatnonzero(np.diff(along[order]) > gap) + 1
    return np.split(order, cuts)


def root_ring(model: Model, name: str) -> np.ndarray:
    """(k,) vertices where part ``name`` meets the rest of the model."""
    inside = model.selection(name).face_mask()
    sizes = model.face_sizes
    here = np.zeros(model.num_vertices, dtype=bool)
    here[model.corners[np.repeat(inside, sizes)]] = True
    there = np.zeros(model.num_vertices, dtype=bool)
    there[model.corners[np.repeat(~inside, sizes)]] = True
    return np.flatnonzero(here & there)


def section_loops(model: Model, axis: int, value: float, faces: np.ndarray | None = None) -> int:
    """Closed loops the plane ``x[axis] = value`` cuts from the surface (of ``faces`` (F,)
    bool when given): the triangles crossing the plane, joined across the edges it cuts."""
    tri, tri_face = model.triangles()
    if faces is not None:
        tri = tri[faces[tri_face]]
    side = model.vertices[:, axis] > value
    s = side[tri]
    crossing = s.any(axis=1) & ~s.all(axis=1)
    tri = tri[crossing]
    a = tri.ravel()
    b = np.roll(tri, -1, axis=1).ravel()
    cut = side[a] != side[b]
    key = np.minimum(a, b)[cut] * model.num_vertices + np.maximum(a, b)[cut]
    owner = np.repeat(np.arange(len(tri)), 3)[cut]
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    same = key[1:] == key[:-1]
    labels = grouping.connected_labels(len(tri), owner[:-1][same], owner[1:][same])
    return len(np.unique(labels)) if len(tri) else 0


def boundary_cycles(model: Model, name: str) -> tuple[int, int]:
    """(largest vertex degree, cycles) of the edges between part ``name`` and the rest."""
    inside = model.selection(name).face_mask()
    topo = model.topology
    a, b = topo.twin_pairs
    fa, fb = topo.face_of_corner[a], topo.face_of_corner[b]
    border = inside[fa] != inside[fb]
    edges = topo.edges[topo.edge_of_corner[a[border]]]
    degree = np.bincount(edges.ravel(), minlength=model.num_vertices)
    used = np.flatnonzero(degree)
    index = np.full(model.num_vertices, -1)
    index[used] = np.arange(len(used))
    labels = grouping.connected_labels(len(used), index[edges[:, 0]], index[edges[:, 1]])
    return int(degree.max()), len(np.unique(labels))


# ---- the part tree -------------------------------------------------------------------------


@pytest.mark.parametrize("recipe", ["human", "egg_human"])
def test_each_hand_holds_five_named_fingers(recipe):
    model = recipes.build(recipe, smooth_levels=0)
    tree = model.hierarchy()
    for side in SIDES:
        arm = next(iter(t for t in tree.values() if f"{side}_arm" in t))[f"{side}_arm"]
        fingers = arm[f"{side}_forearm"][f"{side}_hand"]
        assert set(fingers) == {f"{side}_finger_{i}" for i in range(1, 6)}
    check_parts(model)


# ---- rings and taper -----------------------------------------------------------------------


def finger_rings(model: Model, side: str, i: int) -> list[np.ndarray]:
    """The vertex slabs of finger ``i``, the root ring first.

    Fingers 2 to 5 along the arm (their rings lie about a third of the finger apart).
    The thumb's ring k is its root ring moved k extrusion steps (the thumb's taper moves
    y only): its vertices whose x and z lie k steps from a root vertex's.
    """
    name = f"{side}_finger_{i}"
    v = vertices_of(model, name)
    if i > 1:
        along = SIDES[side] * v[:, 0]
        return [v[s] for s in slabs(along, 0.25 * finger_length() * 0.75 / FINGER_RINGS)]
    root = cKDTree(model.vertices[root_ring(model, name)][:, [0, 2]])
    step = hand.thumb_direction(SIDES[side]) * hand.THUMB_LENGTH * finger_length() / FINGER_RINGS
    rings = []
    for k in range(FINGER_RINGS + 2):
        distance, _ = root.query((v - k * step)[:, [0, 2]])
        if np.any(distance < 1e-9):
            rings.append(v[distance < 1e-9])
    return rings


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize("i", range(1, 6))
def test_every_finger_grows_in_three_rings_that_taper(coarse, side, i):
    rings = finger_rings(coarse, side, i)
    assert len(rings) >= FINGER_RINGS + 1, "a root ring and three extruded rings"
    across = 1 if i == 1 else 2  # the thumb thins in y; the fingers narrow in z
    widths = np.array([np.ptp(r[:, across]) for r in rings[1:]])
    thick = np.array([np.ptp(r[:, 1]) for r in rings[1:]])
    assert np.all(np.diff(widths) <= 1e-9), widths
    assert widths[-1] <= 0.85 * widths[0], widths
    assert np.all(np.diff(thick) <= 1e-9), thick


def test_fingers_are_longest_in_the_middle(coarse):
    root = coarse.selection("left_finger_3").bounding_box()[0][0]
    tips = [coarse.selection(f"left_finger_{i}").bounding_box()[1][0] - root for i in (2, 3, 4, 5)]
    assert np.argmax(tips) == 1 and tips[3] == min(tips), tips
    assert tips[1] == pytest.approx(finger_length(), rel=0.05)


# ---- the thumb -----------------------------------------------------------------------------


@pytest.mark.parametrize("model_name", ["coarse", "default"])
@pytest.mark.parametrize("side", SIDES)
def test_the_thumb_leaves_the_palm_near_the_wrist_forward_and_out(request, model_name, side):
    model = request.getfixturevalue(model_name)
    out = SIDES[side]
    v = model.vertices
    wrist = out * v[root_ring(model, f"{side}_hand"), 0].mean()
    knuckles = out * v[root_ring(model, f"{side}_finger_3"), 0].mean()
    root = v[root_ring(model, f"{side}_finger_1")].mean(axis=0)
    assert (out * root[0] - wrist) / (knuckles - wrist) <= 0.5, "the thumb leaves near the wrist"
    thumb = vertices_of(model, f"{side}_finger_1")
    tip = thumb[np.argmax(thumb @ hand.thumb_direction(out))]
    axis = tip - root
    assert axis[2] > 0.02, "forward"
    assert out * axis[0] > 0.01, "out"
    angle = np.degrees(np.arctan2(out * axis[0], axis[2]))
    assert 10 <= angle <= 60, angle


# ---- separate fingers ----------------------------------------------------------------------


@pytest.mark.parametrize("model_name", ["coarse", "default"])
def test_a_section_across_the_fingers_cuts_four_loops(request, model_name):
    model = request.getfixturevalue(model_name)
    length = finger_length() * min(hand.FINGER_LENGTHS)
    for side, out in SIDES.items():
        root = out * model.vertices[root_ring(model, f"{side}_finger_3"), 0].mean()
        for t in (0.35, 0.6):
            assert section_loops(model, 0, out * (root + t * length)) >= 4, (side, t)


def test_the_section_counts_one_loop_for_a_paddle():
    box = Model.box((0.1, 0.02, 0.09), cells=(3, 1, 4))
    assert section_loops(box, 0, 0.0) == 1
    assert section_loops(box, 0, 0.2) == 0


@pytest.mark.parametrize("cells", [2, 6, 24])
def test_finger_footprints_are_apart_and_edge_connected(cells):
    model = recipes.build("human", torso_cells=cells, smooth_levels=0)
    for side in SIDES:
        ids = [model.selection(f"{side}_finger_{i}").vertex_indices() for i in range(1, 6)]
        for i in range(5):
            for j in range(i + 1, 5):
                assert not np.intersect1d(ids[i], ids[j]).size, (side, i + 1, j + 1)
            degree, cycles = boundary_cycles(model, f"{side}_finger_{i + 1}")
            assert (degree, cycles) == (2, 1), "one root loop, no faces meeting at a vertex"


def test_the_hands_are_mirror_images(coarse):
    left, right = vertices_of(coarse, "left_hand"), vertices_of(coarse, "right_hand")
    distance, _ = cKDTree(right).query(left * (-1.0, 1.0, 1.0))
    assert distance.max() < 1e-9


# ---- the whole figure ----------------------------------------------------------------------


def _hand_faces(model: Model) -> np.ndarray:
    mask = np.zeros(model.num_faces, dtype=bool)
    for name, sel in model.selections.items():
        if any(part in name for part in HAND_PARTS):
            mask |= sel.face_mask()
    return mask


@pytest.mark.parametrize(
    "recipe, values",
    [("human", {}), ("human", {"smooth_levels": 0}), ("human", {"torso_cells": 2}),
     ("human", {"torso_cells": 24, "smooth_levels": 1}), ("egg_human", {})],
)  # fmt: skip
def test_the_hands_are_a_valid_part_of_one_solid(recipe, values):
    model = recipes.build(recipe, **values)
    check_solid(model)
    assert model.num_components() == 1
    mask = _hand_faces(model)
    pairs = model.self_intersections()
    assert not mask[pairs].any(), "a hand's faces intersect"
    groups = model.coincident_vertices()
    hand_vertices = np.unique(model.corners[np.repeat(mask, model.face_sizes)])
    assert not np.isin(groups.vertices, hand_vertices).any(), "coincident vertices in a hand"


#: drawn parameter sets whose arms intersected (issue 13), the other fields at defaults
ARM_DRAWS = [
    # the hand's fingers back at the shoulder: the legs' patch wrote the arms' footprint
    # inside back where it was (`blocks.graft`)
    ("human", {"height": 2.204, "heads_tall": 6.134, "leg_ratio": 0.564, "knee_ratio": 0.421,
               "torso_width": 2.241, "torso_depth": 1.442, "neck_length": 0.581,
               "neck_width": 0.5, "head_width": 0.725, "head_depth": 1.155, "upper_arm": 0.957,
               "forearm": 0.909, "hand": 0.986, "arm_thickness": 0.578, "foot_length": 0.817,
               "foot_height": 0.491, "num_toes": 10, "toe_threshold": 17, "toe_length": 0.362,
               "waist": 0.952, "hips": 0.609, "belly": -0.095, "buttocks": 0.131,
               "shoulder_slope": 0.372, "torso_cells": 18, "smoothness": 0.387, "chest": 1.172,
               "smooth_levels": 0}),
    # a footprint strip along a deep egg, pleated as the arm narrowed
    ("egg_human", {"egg_width": 0.5, "egg_height": 0.453, "egg_depth": 0.753, "taper": 0.089,
                   "min_faces": 9, "arm_length": 0.205, "arm_thickness": 0.0746,
                   "smooth_levels": 0}),
    # a palm of two rings, its thumb beside the index finger
    ("egg_human", {"egg_width": 0.774, "egg_height": 0.421, "egg_depth": 0.307,
                   "taper": 0.023, "levels": 9, "min_faces": 3, "arm_length": 0.353,
                   "arm_thickness": 0.121}),
    # footprints of diagonal cells (odd levels), pleated: the arm's rings copied the
    # pleats, which the outline narrowed into teeth that folded (`shaping.convex_rings`);
    # the thumb grew from one tooth's flank
    ("egg_human", {"egg_width": 0.972, "egg_height": 0.5213, "egg_depth": 0.4362,
                   "taper": 0.4235, "levels": 11, "min_faces": 2, "arm_length": 0.7869,
                   "arm_thickness": 0.0619, "leg_length": 0.5925, "smooth_levels": 0}),
    ("egg_human", {"egg_width": 0.9551286131416696, "egg_height": 0.3957280765541068,
                   "egg_depth": 0.7126254876015448, "taper": 0.180048766383043, "levels": 9,
                   "min_faces": 12, "arm_length": 0.26953288011820276,
                   "arm_thickness": 0.10989419963509259, "smooth_levels": 2}),
    # a steeply tapered egg facing 35-45° up at the band's middle: the shoulder's underside
    # flared from the footprint into the egg bulging out below it (46 and 54 pairs;
    # `egg.arm_band` moves the arms down the side)
    ("egg_human", {"egg_width": 0.9703, "egg_height": 0.4112, "egg_depth": 0.7713,
                   "taper": 0.4821, "levels": 9, "min_faces": 2, "arm_length": 0.7675,
                   "arm_thickness": 0.1529, "leg_length": 1.0052, "smooth_levels": 0}),
    ("egg_human", {"egg_width": 0.6365, "egg_height": 0.3835, "egg_depth": 0.3497,
                   "taper": 0.4968, "levels": 10, "min_faces": 1, "arm_length": 0.7527,
                   "arm_thickness": 0.1797, "leg_length": 0.4314, "smooth_levels": 0}),
    # a thin, slanted palm end refined into slivers: fingers 2 and 5 grew from faces on its
    # rim and folded into the palm's sides once smoothed (`hand.finger_footprints`)
    ("egg_human", {"egg_width": 0.4001757869343681, "egg_height": 0.2803778318005491,
                   "egg_depth": 0.5812932694631316, "taper": 0.3197359682598167, "levels": 10,
                   "min_faces": 10, "arm_length": 0.9899514741730298,
                   "arm_thickness": 0.09901809126531269, "smooth_levels": 1}),
    # a short upper arm (its deltoid before the root band) at level 11: the shoulder's
    # flare to the deltoid came in rings of a step, the first taking most of it, flat
    # along the egg's side, into the side bulging out below the footprint (72 pairs)
    ("egg_human", {"egg_width": 0.3062, "egg_height": 0.3809, "egg_depth": 0.5016,
                   "taper": 0.3117, "levels": 11, "min_faces": 9, "arm_length": 0.2629,
                   "arm_thickness": 0.1883, "smooth_levels": 1}),
    # a thick arm's shoulder leaving its footprint at 13°, on an egg side rising 16° below
    # it (8 pairs; `egg.shoulder_rise` moves the band down)
    ("egg_human", {"egg_width": 0.8352, "egg_height": 0.7285, "egg_depth": 0.902,
                   "taper": 0.4107, "levels": 11, "min_faces": 5, "arm_length": 0.3155,
                   "arm_thickness": 0.17, "smooth_levels": 1}),
    # palm ends refined many levels alone: their rims thinned into fans of slivers, beside
    # which finger 2 or 5 folded once smoothed (`hand.split_rims`); a one-face end (a
    # 3-cell torso), five levels
    ("human", {"torso_cells": 3, "smooth_levels": 1}),
    ("human", {"height": 1.0, "heads_tall": 6.0, "leg_ratio": 0.4375, "torso_width": 2.0,
               "torso_depth": 1.0, "neck_length": 0.25, "head_width": 1.0, "head_depth": 1.0,
               "upper_arm": 1.0, "forearm": 1.0, "hand": 1.0, "arm_thickness": 0.5,
               "foot_length": 1.0, "foot_height": 0.5, "num_toes": 1, "toe_threshold": 1,
               "toe_length": 0.25, "waist": 1.0, "hips": 1.0, "buttocks": 0.0,
               "shoulder_slope": 0.0, "torso_cells": 3, "smooth_levels": 1, "smoothness": 0.5,
               "chest": 1.25}),
    # an egg's palm end of a flat diamond (acute tips) and four corner faces: seven levels
    # before the outer fingers' slabs held a face
    ("egg_human", {"egg_width": 0.735, "egg_height": 0.9227, "egg_depth": 0.8936,
                   "taper": 0.3969, "levels": 9, "min_faces": 5, "arm_length": 0.9813,
                   "arm_thickness": 0.1345, "smooth_levels": 1}),
]  # fmt: skip


@pytest.mark.parametrize("recipe, values", ARM_DRAWS)
def test_drawn_arms_do_not_intersect(recipe, values):
    model = recipes.build(recipe, **values)
    mask = np.zeros(model.num_faces, dtype=bool)
    for name, sel in model.selections.items():
        if any(part in name for part in ("arm", *HAND_PARTS)):
            mask |= sel.face_mask()
    assert not mask[model.self_intersections()].any(), "an arm's faces intersect"


# a footprint's side leaning a little (the egg's at its defaults; diagonal cells at level
# 11): the line through the section's end crossed it at one point, was stretched fivefold to
# the box, and the corner beside it went out with it into an ear (a ridge of them along the
# default arm; 4 pairs at the shoulder: `shaping._stretch`)
LEANING_FOOTPRINTS = [
    {"smooth_levels": 0},
    {"egg_width": 0.2883, "egg_height": 0.246, "egg_depth": 0.9855, "taper": 0.2229,
     "levels": 11, "min_faces": 5, "arm_length": 0.2392, "arm_thickness": 0.0962,
     "leg_length": 0.566, "leg_thickness": 0.1342, "foot_length": 0.112, "num_toes": 4,
     "toe_threshold": 56, "toe_length": 0.0289, "smooth_levels": 0},
]  # fmt: skip


@pytest.mark.parametrize("values", LEANING_FOOTPRINTS)
def test_an_egg_shoulder_ring_is_convex(values):
    model = recipes.build("egg_human", **values)
    arm = model.selection("left_arm").face_mask()
    sizes = model.face_sizes
    inside, outside = (np.zeros(model.num_vertices, dtype=bool) for _ in range(2))
    inside[model.corners[np.repeat(arm, sizes)]] = True
    outside[model.corners[np.repeat(~arm, sizes)]] = True
    x = model.vertices[:, 0]
    first = inside & ~outside & np.isclose(x, x[inside & ~outside].min(), rtol=0, atol=1e-9)
    section = model.vertices[first][:, 1:]
    hull = ConvexHull(section)
    depth = -(section @ hull.equations[:, :2].T + hull.equations[:, 2]).max(axis=1)
    assert depth.max() < 0.01 * np.ptp(section, axis=0).max(), "the shoulder ring folds in"


def test_an_egg_arm_footprint_of_diagonal_cells_is_one_piece():
    # a thin slab of diagonal cells held a row of faces touching only at their corners,
    # which grew into prisms meeting along their edges (4274 pairs, 330 coincident groups)
    params = recipes.get("egg_human").params(
        {"egg_width": 0.9699555050799602, "egg_height": 0.30854208514376613,
         "egg_depth": 0.2923020101552092, "taper": 0.44701092830360706, "levels": 11,
         "min_faces": 2, "leg_length": 0.8595038920092088}
    )  # fmt: skip
    model, arms, _, _ = egg_and_footprints(params)
    for footprint in arms.values():
        piece = hand.largest_pieces(model, [footprint])[0]
        assert footprint.num_faces >= 2 and np.array_equal(piece, footprint.face_mask())


def test_the_default_hands_stay_lean(default):
    for side in SIDES:
        assert default.selection(f"{side}_hand").num_faces < 1000
    assert default.num_faces < 15_000


# ---- create_hands alone --------------------------------------------------------------------


def palm_model() -> tuple[Model, Selection]:
    model = Model.box((0.1, 0.025, 0.09), cells=(3, 1, 1), center=(0.05, 0.0, 0.0))
    return model, model.select(name="left_hand")


def test_create_hands_grows_five_fingers_on_a_box_palm():
    model, palm = palm_model()
    create_hands(model, {"left": palm}, HandSpec(0.07))
    check_parts(model)
    assert model.is_closed() and model.is_manifold() and model.is_consistently_oriented()
    assert model.hierarchy() == {"left_hand": {f"left_finger_{i}": {} for i in range(1, 6)}}
    assert section_loops(model, 0, 0.1 + 0.03) >= 4
    assert len(model.self_intersections()) == 0


def test_create_hands_raises_when_the_knuckles_cannot_be_refined_enough():
    model, palm = palm_model()
    with pytest.raises(ThresholdNotReachedError, match="finger slab"):
        create_hands(model, {"left": palm}, HandSpec(0.07), max_refinements=2)


def test_hand_spec_rejects_a_fingerless_hand():
    with pytest.raises(ValueError, match="positive"):
        HandSpec(0.0)
