"""The human and egg-human recipes and the limb procedures they share (paper
Algorithms 1–4, Experiments 1, 3, 5; spec §5.1–5.5).

The generic registry tests (closed solid, named parts, schema, drawn parameters)
live in test_recipes.py; these are the checks particular to the figures.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from scipy.spatial import cKDTree
from solids import check_no_self_intersection, check_parts

from modellib import Model, recipes
from modellib.errors import EmptySelectionError, ParameterError
from modellib.recipes import egg
from modellib.recipes.blocks import ring_faces
from modellib.recipes.outlines import LEG
from modellib.recipes.parts import LegSpec, create_leg, grow_limb, select_at_least
from modellib.recipes.shaping import profile, round_sections, square_diamond
from modellib.recipes.torso import create_torso, torso_grid

FAST = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SIDES = ("left", "right")


def human(**overrides) -> Model:
    return recipes.build("human", **overrides)


def mirror_error(model: Model) -> float:
    """Largest distance from a vertex reflected in x to the nearest vertex."""
    v = model.vertices
    distance, _ = cKDTree(v).query(v * (-1.0, 1.0, 1.0))
    return float(distance.max())


def assert_one_closed_solid(model: Model) -> None:
    assert model.is_closed() and model.is_manifold() and model.is_consistently_oriented()
    assert model.num_components() == 1
    assert model.euler_characteristic() == 2
    assert model.signed_volume() > 0


def human_hierarchy(num_toes: int) -> dict:
    def leg(side: str) -> dict:
        toes = {f"{side}_toe_{i}": {} for i in range(1, num_toes + 1)}
        return {f"{side}_shin": {f"{side}_foot": toes}}

    def hand(side: str) -> dict:
        return {f"{side}_finger_{i}": {} for i in range(1, 6)}

    arms = {f"{s}_arm": {f"{s}_forearm": {f"{s}_hand": hand(s)}} for s in SIDES}
    legs = {f"{s}_leg": leg(s) for s in SIDES}
    face = {"face": {"nose": {}, "chin": {}}, "left_ear": {}, "right_ear": {}}
    return {"torso": {"neck": {"head": face}, **arms, **legs}}


# ---- the human -------------------------------------------------------------------------


human_params = st.fixed_dictionaries(
    {
        "height": st.floats(1.0, 2.3),
        "heads_tall": st.floats(6.0, 9.0),
        "leg_ratio": st.floats(0.45, 0.55),
        "num_toes": st.integers(1, 6),
        "toe_threshold": st.integers(1, 8),
        "torso_cells": st.integers(2, 10),
        "smooth_levels": st.integers(0, 2),
        "smoothness": st.floats(0.0, 1.0),
        "belly": st.floats(-0.1, 0.4),
        "buttocks": st.floats(0.0, 0.4),
    }
)


def test_default_human_has_the_named_tree_and_is_one_solid():
    model = human()
    assert model.hierarchy() == human_hierarchy(5)
    assert_one_closed_solid(model)
    check_parts(model)
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    assert lo[1] == 0.0 and lo[0] == pytest.approx(-hi[0], abs=1e-12)


@FAST
@given(values=human_params)
def test_drawn_humans_are_symmetric_solids_of_the_asked_height(values):
    model = human(**values)
    assert_one_closed_solid(model)
    check_parts(model)
    assert model.hierarchy() == human_hierarchy(values["num_toes"])
    assert mirror_error(model) < 1e-9
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    assert abs(hi[1] - lo[1] - values["height"]) <= 0.02 * values["height"]


@pytest.mark.parametrize("knob", ["torso_cells", "smooth_levels"])
def test_more_detail_means_more_faces(knob):
    values = {"torso_cells": [2, 4, 6, 9, 14], "smooth_levels": [0, 1, 2, 3]}[knob]
    faces = [human(**{knob: v}).num_faces for v in values]
    assert all(a < b for a, b in itertools.pairwise(faces)), faces


def test_detail_range_spans_1k_to_200k_faces():
    assert human(torso_cells=2, smooth_levels=0).num_faces < 1500
    high = human(torso_cells=48, smooth_levels=4)
    assert high.num_faces > 200_000
    assert high.is_closed() and high.euler_characteristic() == 2


def extent_at(model: Model, axis: int, y: float, band: float, sign: float) -> float:
    """Outermost coordinate along ``axis`` on side ``sign`` of the torso near height y
    (the arms' vertices counted up to their roots on the torso's sides)."""
    v = model.vertices
    ids = model.selection("torso").vertex_indices()
    near = ids[np.abs(v[ids, 1] - y) < band]
    limbs = np.zeros(model.num_vertices, dtype=bool)
    for part in ("left_leg", "right_leg", "neck"):
        limbs[model.selection(part).vertex_indices()] = True
    arms = np.zeros(model.num_vertices, dtype=bool)
    for part in ("left_arm", "right_arm"):
        arms[model.selection(part).vertex_indices()] = True
    torso = model.selection("torso") - model.selection("left_arm") - model.selection("right_arm")
    side = np.abs(v[torso.vertex_indices(), 0]).max()  # the arms' roots lie on the sides
    limbs |= arms & (np.abs(v[:, 0]) > side + 1e-9)
    near = near[~limbs[near]]
    return float(np.max(sign * v[near, axis]))


def test_figure_5_knobs_move_the_torso_outline():
    p = recipes.get("human").params()
    h = p.height / p.heads_tall
    waist, hips = p.height * p.leg_ratio + 1.0 * h, p.height * p.leg_ratio + 0.3 * h
    base = human(smooth_levels=0)
    belly = human(smooth_levels=0, belly=0.3)
    assert extent_at(belly, 2, waist, 0.3 * h, 1) > extent_at(base, 2, waist, 0.3 * h, 1) + 0.02
    seat = human(smooth_levels=0, buttocks=0.35)
    assert extent_at(seat, 2, hips, 0.3 * h, -1) > extent_at(base, 2, hips, 0.3 * h, -1) + 0.02
    slim = human(smooth_levels=0, waist=0.55)
    assert extent_at(slim, 0, waist, 0.3 * h, 1) < extent_at(base, 0, waist, 0.3 * h, 1) - 0.01
    wide = human(smooth_levels=0, hips=1.0)
    assert extent_at(wide, 0, hips, 0.3 * h, 1) > extent_at(base, 0, hips, 0.3 * h, 1) + 0.005
    # the default figure has a waist: narrower there than at the chest (below the arms'
    # roots, which take the torso's side from the armpits up) and the hips
    chest = p.height * p.leg_ratio + 1.7 * h
    assert extent_at(base, 0, waist, 0.3 * h, 1) < extent_at(base, 0, hips, 0.3 * h, 1)
    assert extent_at(base, 0, waist, 0.3 * h, 1) < extent_at(base, 0, chest, 0.3 * h, 1)


def test_parts_sit_where_a_human_has_them():
    model = human(smooth_levels=0)
    p = recipes.get("human").params()
    h = p.height / p.heads_tall
    head_lo, head_hi = model.selection("head").bounding_box()
    assert head_hi[1] == pytest.approx(p.height)
    # one head tall, plus the drop of the sloping shoulders under the neck's rim
    assert h <= head_hi[1] - head_lo[1] <= h + p.shoulder_slope * h / 4 + 1e-9
    for side, sign in (("left", 1), ("right", -1)):
        arm_lo, arm_hi = model.selection(f"{side}_arm").bounding_box()
        assert sign * (arm_hi[0] if sign > 0 else arm_lo[0]) > 3.0 * h, "T-pose arms"
        assert arm_hi[1] - arm_lo[1] <= 2 * p.arm_thickness * h + 1e-9  # shoulder to armpit
        leg_lo, leg_hi = model.selection(f"{side}_leg").bounding_box()
        assert leg_lo[1] == 0.0 and leg_hi[1] == pytest.approx(p.height * p.leg_ratio)
        assert sign * (leg_lo[0] + leg_hi[0]) > 0
        foot_lo, foot_hi = model.selection(f"{side}_foot").bounding_box()
        # heel to toe tips; the toe slabs stop a gap short of the foot's rounded corner
        assert foot_hi[2] - foot_lo[2] == pytest.approx(p.foot_length * h, rel=0.01)
        assert foot_hi[2] - foot_lo[2] <= p.foot_length * h + 1e-12


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"heads_tall": 6.0, "leg_ratio": 0.6, "neck_length": 0.7}, "leg_ratio"),
        ({"foot_length": 0.7, "toe_length": 0.4, "torso_width": 2.5}, "foot_length"),
        ({"num_toes": 0}, "num_toes"),
        ({"torso_cells": 49}, "torso_cells"),
        ({"smooth_levels": 1.5}, "smooth_levels"),
        ({"height": float("nan")}, "height"),
    ],
)
def test_invalid_parameters_raise_errors_naming_the_field(values, field):
    with pytest.raises(ValidationError) as err:
        recipes.get("human").params(values)
    assert field in str(err.value)


# ---- the egg-shaped human ---------------------------------------------------------------


def test_egg_human_has_limbs_but_no_head_and_no_torso_shaping():
    model = recipes.build("egg_human")
    assert_one_closed_solid(model)
    check_parts(model)
    tree = model.hierarchy()
    assert set(tree) == {"egg"}
    assert set(tree["egg"]) == {"left_arm", "right_arm", "left_leg", "right_leg"}
    assert "head" not in model.selections and "neck" not in model.selections
    assert mirror_error(model) < 1e-9
    p = recipes.get("egg_human").params()
    limbs = np.zeros(model.num_faces, dtype=bool)
    for part in tree["egg"]:
        limbs |= model.selection(part).face_mask()
    core = model.vertices[np.unique(model.corners[np.repeat(~limbs, model.face_sizes)])]
    lo, hi = core.min(axis=0), core.max(axis=0)
    # the egg keeps its size: no torso curves narrow it (smoothing shrinks it a little)
    assert hi[1] - lo[1] == pytest.approx(p.egg_height, rel=0.05)
    assert hi[0] - lo[0] == pytest.approx(p.egg_width, rel=0.05)


@settings(max_examples=5, deadline=None)
@given(
    taper=st.floats(0.0, 0.5),
    levels=st.integers(8, 10),
    num_toes=st.integers(1, 5),
    smooth_levels=st.integers(0, 1),
)
def test_drawn_egg_humans_are_symmetric_solids(taper, levels, num_toes, smooth_levels):
    model = recipes.build(
        "egg_human", taper=taper, levels=levels, num_toes=num_toes, smooth_levels=smooth_levels
    )
    assert_one_closed_solid(model)
    check_parts(model)
    assert mirror_error(model) < 1e-9


@pytest.mark.parametrize("levels", [8, 9, 10, 11])
@pytest.mark.parametrize("thickness", [0.04, 0.09, 0.2])
def test_egg_legs_grow_from_squares_of_grid_cells_clear_of_each_other(levels, thickness):
    """At every level, odd ones (whose grid √2 turned by 45°) included, a leg's footprint
    is a square of 2k × 2k cells, bounded by 8k grid edges (a box of ratios cut the
    diagonal grid into a saw-tooth, whose rings pleated), and the upper thighs clear."""
    p = recipes.get("egg_human").params({"levels": levels, "leg_thickness": thickness})
    _, _, legs, _ = egg.egg_and_footprints(p)
    centres = []
    for footprint in legs.values():
        cells = int(np.sqrt(footprint.num_faces))
        assert cells**2 == footprint.num_faces and cells % 2 == 0
        assert ring_faces(footprint) == 4 * cells
        assert footprint.num_faces >= p.min_faces
        lo, hi = footprint.bounding_box()
        assert hi[0] - lo[0] >= egg.LEG_ROOT * thickness
        centres.append((lo[0] + hi[0]) / 2)
    assert abs(centres[0] - centres[1]) > max(LEG.sides[1:]) * thickness


@pytest.mark.parametrize("levels", [9, 11])
def test_odd_level_egg_humans_do_not_intersect_themselves(levels):
    """Legs from diamonds of cells: rounded turned, so their ankles' fronts are flat."""
    check_no_self_intersection(recipes.build("egg_human", levels=levels))


def test_a_diamond_prism_is_squared_and_a_box_prism_kept():
    box = Model.box((0.2, 1.0, 0.1), cells=(4, 2, 4))
    before = box.vertices.copy()
    square_diamond(box, box.select(), (0.0, -1.0, 0.0))
    assert np.array_equal(box.vertices, before)
    turn = np.eye(4)
    turn[[0, 0, 2, 2], [0, 2, 0, 2]] = 0.5, 1.0, -0.25, 0.5  # the box onto its diamond
    box.transform(turn)
    square_diamond(box, box.select(), (0.0, -1.0, 0.0))
    # back on the box: the grid's positions again (turned a quarter within it)
    assert {tuple(v) for v in np.round(box.vertices, 9)} == {tuple(v) for v in np.round(before, 9)}


def test_a_prism_turned_a_little_off_its_box_is_rounded_within_it():
    # a square footprint turned 2° touches its box's end lines at one corner each: the
    # stretch across those lines, interpolated, carried the corners beside them out to
    # twice the box (an egg's leg, whose shin then folded into the heel: 6 pairs)
    box = Model.box((0.3, 0.3, 0.3), cells=(6, 6, 6))
    a = math.radians(2.0)
    turn = np.eye(4)
    turn[[0, 0, 2, 2], [0, 2, 0, 2]] = math.cos(a), math.sin(a), -math.sin(a), math.cos(a)
    box.transform(turn)
    footprint = box.select(x=(0.2, 0.8), y=(0.0, 0.01), z=(0.2, 0.8))
    lo, hi = footprint.bounding_box()
    limb = grow_limb(box, footprint, (0.0, -1.0, 0.0), ("leg",), [np.full(4, 0.1)])
    round_sections(box, limb, limb, (0.0, -1.0, 0.0), blend=0.05)
    v = box.vertices[limb.vertex_indices()][:, [0, 2]]
    assert np.all(v >= lo[[0, 2]] - 1e-12) and np.all(v <= hi[[0, 2]] + 1e-12)


def test_a_flat_tapered_egg_grows_its_arms_where_its_side_faces_sideways():
    # the band's middle of an egg 1 m wide, 0.2 m high and tapered by 0.5 faces up by more
    # than 45°: no face there faced sideways enough for a footprint (EmptySelectionError)
    values = {"egg_width": 1.0, "egg_height": 0.2, "taper": 0.5, "arm_thickness": 0.1}
    model, arms, _, _ = egg.egg_and_footprints(recipes.get("egg_human").params(values))
    normals = model.face_normals()
    for footprint in arms.values():
        mean = normals[footprint.face_indices()].sum(axis=0)
        assert footprint.num_faces >= 4
        assert mean[1] / np.linalg.norm(mean) <= math.sin(math.radians(25.0))


# ---- the torso (Algorithm 2) --------------------------------------------------------------


@settings(max_examples=10, deadline=None)
@given(cells=st.integers(1, 12), width=st.floats(0.2, 0.6), depth=st.floats(0.1, 0.5))
def test_torso_by_extrusion_equals_the_grid_block(cells, width, depth):
    model, torso, grid = create_torso(width, 0.6, depth, cells, bottom=0.9)
    assert torso.num_faces == model.num_faces == grid.num_faces
    assert model.num_vertices == grid.num_faces + 2
    assert_one_closed_solid(model)
    assert np.all(model.face_sizes == 4)
    block = Model.block(
        np.linspace(-width / 2, width / 2, grid.nx + 1),
        np.linspace(0.9, 1.5, grid.ny + 1),
        np.linspace(-depth / 2, depth / 2, grid.nz + 1),
    )

    def faces(m: Model) -> set:
        v = np.round(m.vertices, 9)
        return {tuple(sorted(map(tuple, v[f]))) for f in m.faces}

    assert faces(model) == faces(block)
    assert model.signed_volume() == pytest.approx(width * 0.6 * depth, rel=1e-12)
    assert grid.nx % 2 == 0 and grid.nx >= 4 and grid.ny == cells


def test_torso_grid_reads_the_seed_unit_as_cells_along_the_height():
    grid = torso_grid(0.398, 0.611, 0.288, 6)  # Algorithm 1: createTorso(0.288, 0.398, 0.611, 6)
    assert (grid.nx, grid.ny, grid.nz) == (4, 6, 3)


# ---- the shared limb procedures -----------------------------------------------------------


def leg_on_a_block(**overrides) -> tuple[Model, object]:
    model = Model.block([-0.2, -0.1, 0.0, 0.1, 0.2], [0.5, 0.8], [-0.1, 0.0, 0.1])
    base = model.select(name="base")
    footprint = base.select(x=(0.25, 0.75), y=(0.0, 0.01))
    values = dict(
        thigh=0.2, shin=0.2, ankle=0.05, foot_length=0.25,
        num_toes=3, toe_threshold=2, toe_length=0.03,
    )  # fmt: skip
    values.update(overrides)
    return model, create_leg(model, footprint, LegSpec(**values), name="leg_1")


def test_create_leg_grows_a_named_leg_from_any_footprint():
    model, leg = leg_on_a_block()
    assert leg.name == "leg_1"
    assert model.hierarchy() == {
        "base": {"leg_1": {"leg_1_shin": {"leg_1_foot": {f"leg_1_toe_{i}": {} for i in (1, 2, 3)}}}}
    }
    assert_one_closed_solid(model)
    check_parts(model)
    lo, hi = leg.bounding_box()
    assert lo[1] == pytest.approx(0.05) and hi[1] == pytest.approx(0.5)
    foot_lo, foot_hi = model.selection("leg_1_foot").bounding_box()
    assert foot_hi[2] - foot_lo[2] == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"thigh": 0.0}, "thigh"),
        ({"foot_length": 0.05}, "foot_length"),
        ({"num_toes": 0}, "num_toes"),
    ],
)
def test_create_leg_rejects_bad_lengths_naming_them(overrides, field):
    with pytest.raises(ParameterError, match=field):
        leg_on_a_block(**overrides)


def test_profile_puts_the_outermost_vertices_on_the_outline():
    model = Model.box((0.2, 1.0, 0.2), cells=(2, 8, 2), center=(0, 0.5, 0))
    limb = model.root
    t = np.array([0.0, 0.5, 1.0])
    half = np.array([0.05, 0.05, 0.05])  # a straight outline: the prism becomes 0.1 wide
    profile(model, limb, (0, -1, 0), t, {0: (half, half), 2: (half, 2 * half)})
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    np.testing.assert_allclose([lo[0], hi[0], lo[2], hi[2]], [-0.05, 0.05, -0.1, 0.05], atol=1e-9)
    assert_one_closed_solid(model)


def test_select_at_least_widens_a_thin_slab_until_it_holds_enough():
    model = Model.box((1.0, 1.0, 1.0), cells=(8, 8, 8))
    side = model.select(x=(0.99, 1.0))  # the +x side: 64 faces
    assert select_at_least(side, 4, y=(0.0, 0.01)).num_faces >= 4
    with pytest.raises(EmptySelectionError, match="min_faces"):
        select_at_least(side, 1000, y=(0.0, 0.01))
