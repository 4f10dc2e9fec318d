"""The Luggage (Experiment 4): trunk, arched lid and the human's own legs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from modellib import Model, recipes
from modellib.curves import Bezier
from modellib.recipes import luggage
from modellib.recipes.human import HumanParams
from modellib.recipes.parts import LegSpec, create_leg


def leg_names(model):
    return [n for n in model.hierarchy()["trunk"] if n.startswith("leg_")]


@settings(max_examples=6, deadline=None)
@given(num_legs=st.integers(1, 12).map(lambda k: 2 * k), toes=st.integers(1, 4))
def test_luggage_has_exactly_num_legs_disjoint_legs(num_legs, toes):
    model = recipes.build("luggage", num_legs=num_legs, num_toes=toes)
    names = leg_names(model)
    assert names == [f"leg_{i}" for i in range(1, num_legs + 1)]
    masks = np.array([model.selection(n).face_mask() for n in names])
    assert masks.sum(axis=0).max() == 1, "legs overlap"
    for n in names:
        toes_of_leg = [t for t in model.selections if t.startswith(f"{n}_toe_")]
        assert len(toes_of_leg) == toes
    # the trunk with its legs, and the lid: two closed components of genus 0
    assert model.num_components() == 2 and model.euler_characteristic() == 4
    assert model.is_closed() and model.is_manifold() and model.is_consistently_oriented()


def part_vertices(model, name):
    """The vertices of a part, moved so that its bounding box starts at the origin."""
    v = model.vertices[model.selection(name).vertex_indices()]
    return v - v.min(axis=0)


def human_leg(leg_length: float, num_toes: int, thickness: float) -> LegSpec:
    """The default human's leg in proportion, scaled to ``leg_length`` from hip to floor."""
    h = HumanParams()
    crotch = h.heads_tall * h.leg_ratio  # heads from the floor to the crotch
    knee = crotch * h.knee_ratio
    head = leg_length / crotch
    return LegSpec(
        thigh=(crotch - knee) * head,
        shin=(knee - h.foot_height) * head,
        ankle=h.foot_height * head,
        foot_length=h.foot_length * head,
        toe_length=h.toe_length * head,
        num_toes=num_toes,
        toe_threshold=luggage.TOE_THRESHOLD,
        thickness=thickness,
    )


@pytest.mark.parametrize("values", [{}, {"leg_length": 0.6, "num_toes": 2, "num_legs": 4}])
def test_every_leg_is_the_humans_leg_grown_by_create_leg(values):
    p = recipes.get("luggage").params(values)
    model = recipes.build("luggage", p)
    # the same call on a bare block whose bottom is one footprint of the trunk's size
    side = luggage.leg_footprint(p)
    block = Model.box((side, 0.1, side), center=(0.0, 1.0, 0.0))
    spec = human_leg(p.leg_length, p.num_toes, min(side, 0.3 * p.leg_length))
    create_leg(block, block.select(y=(0.0, 0.01)), spec, name="leg")
    expected = part_vertices(block, "leg")
    assert block.selection("leg").bounding_box()[1][1] - block.vertices[:, 1].min() == (
        pytest.approx(p.leg_length)
    )
    for i in range(1, p.num_legs + 1):
        got = part_vertices(model, f"leg_{i}")
        assert got.shape == expected.shape
        distance, _ = cKDTree(expected).query(got)
        assert distance.max() < 1e-9, f"leg_{i} is not the human's leg"
        assert model.selection(f"leg_{i}").num_faces == block.selection("leg").num_faces


def test_lid_top_lies_on_the_arch():
    p = recipes.get("luggage").params()
    model = recipes.build("luggage")
    lid = model.selection("lid")
    v = model.vertices[lid.vertex_indices()]
    lo, hi = v.min(axis=0), v.max(axis=0)
    top = lo[1] + p.lid_height
    arch = Bezier(
        [(lo[0], top, 0), ((lo[0] + hi[0]) / 2, top + 2 * p.lid_arch, 0), (hi[0], top, 0)]
    )
    # the top ring of vertices: those above the lid's straight edges
    tops = v[v[:, 1] > top - 1e-12]
    u = (tops[:, 0] - lo[0]) / (hi[0] - lo[0])  # x is linear in u for this control polygon
    np.testing.assert_allclose(tops[:, 1], arch(u)[:, 1], atol=1e-9)
    assert hi[1] == pytest.approx(top + p.lid_arch)


def test_hollow_trunk_holds_its_interior_volume():
    p = recipes.get("luggage").params()
    model = recipes.build("luggage", lid_arch=0.0)
    w = p.wall_thickness
    inner = (p.length - 2 * w) * (p.depth - 2 * w) * (p.height - w)
    trunk = p.length * p.depth * p.height
    lid = p.length * p.depth * p.lid_height
    legs = model.signed_volume() - (trunk - inner) - lid
    assert 0 < legs < 0.1 * trunk  # the rest is the legs
