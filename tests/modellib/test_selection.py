"""Bounding-box selections: ratios, hierarchy, set operations and bad input (spec §3)."""

import gc

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from modellib import Model
from modellib.errors import (
    DuplicateSelectionNameError,
    EmptySelectionError,
    InvalidRatioError,
    SelectionError,
    UnknownSelectionError,
)

ratio_pair = st.tuples(st.floats(0, 1), st.floats(0, 1)).map(sorted).map(tuple)
even = st.integers(1, 4).map(lambda k: 2 * k)


@given(even, st.integers(1, 5), st.integers(1, 5))
def test_half_box_selection_matches_closed_form(nx, ny, nz):
    m = Model.box(size=(2.0, 1.0, 3.0), cells=(nx, ny, nz))
    left = m.select(x=(0, 0.5))
    # the x = min side, plus half of the columns of the four sides along x
    assert left.num_faces == ny * nz + (nx // 2) * 2 * (ny + nz)
    right = m.select(x=(0.5, 1))
    assert (left & right).num_faces == 0
    assert (left | right).num_faces == m.num_faces


@given(st.integers(1, 5), st.integers(1, 5), st.integers(1, 5))
def test_slab_selections_pick_exactly_one_side(nx, ny, nz):
    m = Model.box(cells=(nx, ny, nz))
    assert m.select(y=(0.99, 1.0)).num_faces == nx * nz
    assert m.select(x=(1.0, 1.0)).num_faces == ny * nz
    assert m.select(z=(0.0, 0.0)).num_faces == nx * ny
    full = m.select(x=(0, 1), y=(0, 1), z=(0, 1))
    assert full.num_faces == m.num_faces


@given(ratio_pair, ratio_pair, ratio_pair, ratio_pair)
def test_selection_is_monotone_and_a_subset(x, y, x2, y2):
    m = Model.box(cells=(4, 3, 5))
    parent = m.select(z=(0.2, 1.0))
    outer = parent.select(x=x, y=y)
    inner_x = (x[0] + (x[1] - x[0]) * x2[0], x[0] + (x[1] - x[0]) * x2[1])
    inner_y = (y[0] + (y[1] - y[0]) * y2[0], y[0] + (y[1] - y[0]) * y2[1])
    inner = parent.select(x=inner_x, y=inner_y)
    o, i, p = outer.face_mask(), inner.face_mask(), parent.face_mask()
    assert not np.any(i & ~o)
    assert not np.any(o & ~p)


# ratios on the cell lines of a 3 × 4 × 2 box (multiples of 1/12) or midway between them,
# never within the tolerance of a line, where rounding may legitimately decide
robust_ratio = st.integers(0, 24).map(lambda k: k / 24)
robust_pair = st.tuples(robust_ratio, robust_ratio).map(sorted).map(tuple)


@given(
    st.tuples(*[st.floats(-50, 50)] * 3),
    st.tuples(*[st.floats(0.05, 20)] * 3),
    robust_pair,
    robust_pair,
)
def test_selection_is_invariant_under_translation_and_axis_scaling(t, s, x, z):
    m = Model.box(cells=(3, 4, 2))
    expected = m.select(x=x, z=z).face_indices()
    m.transform(np.diag(s))
    m.translate(t)
    np.testing.assert_array_equal(m.select(x=x, z=z).face_indices(), expected)


def test_selection_is_deterministic_and_empty_results_are_allowed():
    a = Model.box(cells=(5, 5, 5))
    b = Model.box(cells=(5, 5, 5))
    np.testing.assert_array_equal(
        a.select(x=(0.1, 0.7), y=(0.3, 1)).face_indices(),
        b.select(x=(0.1, 0.7), y=(0.3, 1)).face_indices(),
    )
    empty = a.select(x=(0.41, 0.59), y=(0.41, 0.59), z=(0.41, 0.59))
    assert empty.num_faces == 0
    with pytest.raises(EmptySelectionError):
        empty.select(x=(0, 1))
    with pytest.raises(EmptySelectionError):
        empty.bounding_box()


def test_hierarchy_names_and_nearest_named_ancestor():
    m = Model.box(cells=(4, 4, 4))
    torso = m.select(name="torso")
    anon = torso.select(y=(0, 0.5))
    leg = anon.select(x=(0, 0.5), name="leg")
    foot = leg.select(y=(0, 0.1), name="foot")
    assert leg.parent is anon and anon.parent is torso and torso.parent is m.root
    assert m.hierarchy() == {"torso": {"leg": {"foot": {}}}}
    assert list(m.selections) == ["torso", "leg", "foot"]
    assert m.selection("foot") is foot
    assert foot in leg.children and anon in torso.children
    assert m.named_parent(leg) is torso
    lo, hi = foot.bounding_box()
    assert lo.shape == (3,) and np.all(lo <= hi)


def test_anonymous_selections_release_their_labels():
    m = Model.box(cells=(2, 2, 2))
    m.select(name="kept")
    before = m.labels.bits.copy()
    tmp = m.select(x=(0, 0.5))
    assert tmp.num_faces > 0
    del tmp
    gc.collect()
    np.testing.assert_array_equal(m.labels.bits, before)
    again = m.select(x=(0, 0.5))
    again.release()
    with pytest.raises(SelectionError, match="released"):
        again.num_faces  # noqa: B018
    for _ in range(200):  # bits are reused, so the bitset does not grow
        m.select(x=(0, 0.5))
    assert m.labels.bits.shape[1] == 1


def test_set_operations_are_anonymous_and_correct():
    m = Model.box(cells=(4, 4, 4))
    a = m.select(x=(0, 0.5), name="a")
    b = m.select(y=(0, 0.5), name="b")
    fa, fb = a.face_mask(), b.face_mask()
    np.testing.assert_array_equal((a | b).face_mask(), fa | fb)
    np.testing.assert_array_equal((a & b).face_mask(), fa & fb)
    np.testing.assert_array_equal((a - b).face_mask(), fa & ~fb)
    assert (a | b).name is None and (a | b).parent is m.root
    assert (a - b).parent is a
    assert list(m.selections) == ["a", "b"]


def test_facing_keeps_only_faces_towards_the_direction():
    m = Model.box(cells=(2, 2, 2))
    front = m.select(z=(0.5, 1), facing=((0, 0, 1), 0.7))
    assert front.num_faces == 4
    assert np.all(m.face_normals()[front.face_indices()] @ (0, 0, 1) > 0.99)


@pytest.mark.parametrize(
    ("kwargs", "axis"),
    [
        ({"x": (np.nan, 1)}, "x"),
        ({"y": (-0.1, 1)}, "y"),
        ({"z": (0, 1.5)}, "z"),
        ({"x": (0.6, 0.4)}, "x"),
        ({"y": (0.5,)}, "y"),
        ({"z": "ab"}, "z"),
    ],
)
def test_bad_ratios_name_the_axis(kwargs, axis):
    m = Model.box()
    with pytest.raises(InvalidRatioError, match=f"^{axis}:"):
        m.select(**kwargs)
    assert issubclass(InvalidRatioError, ValueError)


def test_names_other_models_and_unknown_lookups():
    m = Model.box(cells=(2, 2, 2))
    m.select(name="head")
    with pytest.raises(DuplicateSelectionNameError):
        m.select(name="head")
    with pytest.raises(ValueError, match="name"):
        m.select(name="9lives")
    with pytest.raises(ValueError, match="name"):
        m.select(name="all")
    with pytest.raises(UnknownSelectionError) as err:
        m.selection("tail")
    assert isinstance(err.value, KeyError) and "tail" in str(err.value)
    other = Model.box()
    with pytest.raises(SelectionError, match="different models"):
        m.select(x=(0, 1)) | other.select(x=(0, 1))
    with pytest.raises(ValueError, match="tol"):
        m.select(tol=-1.0)


def test_where_selects_by_mask_within_the_parent():
    m = Model.box(cells=(2, 2, 2))
    left = m.select(x=(0, 0.5))
    up = m.face_normals()[:, 1] > 0.5
    top_left = left.where(up, name="top_left")
    np.testing.assert_array_equal(top_left.face_mask(), up & left.face_mask())
    assert top_left.parent is left and top_left.num_faces == 2
    with pytest.raises(ValueError, match="mask"):
        left.where(np.ones(3, dtype=bool))
