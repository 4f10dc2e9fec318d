"""`blocks.patch_of`, `graft` and `grow_parts`: parts grown on patches, copied, grafted back."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modellib import Model
from modellib.recipes.blocks import (
    CONTEXT,
    FOOTPRINT_Y,
    copy_graft,
    graft,
    grow_parts,
    patch_of,
)


def block_with_feet(xs, zs, cells):
    """A grid block and its bottom's footprints: ``cells`` ((x ratios, z ratios), ...)."""
    model = Model.block(xs, [0.0, 1.0], zs)
    body = model.select(name="body")
    return model, [body.select(x=x, y=FOOTPRINT_Y, z=z) for x, z in cells]


def leaning_leg(lean):
    """A grow function: a leg of two rings leaning ``lean`` · (1, 0, 0.5) per ring,
    outwards (away from x = 0), its rings named ``leg`` and ``foot``."""

    def grow(patch, root, prefix):
        out = 1.0 if root.bounding_box()[0][0] > 0 else -1.0
        step = (out * lean, -0.4, 0.5 * lean)
        caps = patch.extrude(root, step, label=prefix + "leg")
        patch.extrude(caps, step, label=prefix + "foot")

    return grow


def grown_each(model, feet, prefixes, grow):
    """The grafts of ``grow`` run on every footprint's own patch (no copies)."""
    grafts = []
    for prefix, foot in zip(prefixes, feet, strict=True):
        patch, root, used = patch_of(model, foot)
        grow(patch, root, prefix)
        grafts.append((foot, patch, used))
    return graft(model, grafts)


def faces_of(model, name=None):
    """The faces (of the named part) as a set of vertex-position tuples, rotated to
    start at the smallest position, so two meshes compare whatever their numbering."""
    sel = model.root if name is None else model.selection(name)
    out = set()
    for f in sel.face_indices():
        ring = [tuple(np.round(p, 9)) for p in model.vertices[model.faces[f]]]
        k = ring.index(min(ring))
        out.add(tuple(ring[k:] + ring[:k]))
    return out


def triangles_of(model, name, mirrored=False):
    """The fan triangles of a part, as a set of sorted vertex-position triples."""
    tris, owner = model.triangles()
    points = model.vertices * ((-1.0, 1.0, 1.0) if mirrored else 1.0)
    mask = model.selection(name).face_mask()[owner]
    return {tuple(sorted(tuple(np.round(p, 9)) for p in points[t])) for t in tris[mask]}


def assert_same_model(a, b):
    assert a.num_faces == b.num_faces and a.num_vertices == b.num_vertices
    assert list(a.selections) == list(b.selections) and a.hierarchy() == b.hierarchy()
    for name in a.selections:
        assert faces_of(a, name) == faces_of(b, name), name
    assert faces_of(a) == faces_of(b)  # the same faces, each the same way round
    assert a.is_closed() and a.is_manifold() and a.is_consistently_oriented()
    assert a.signed_volume() > 0


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 0.3), st.integers(1, 3))
def test_mirrored_copies_are_the_parts_grown_on_the_mirrored_footprints(lean, cells):
    xs = np.linspace(-1.0, 1.0, 2 * cells + 5)
    zs = np.linspace(0.0, 1.0, cells + 2)
    n = len(xs) - 1  # a cell from each end, then ``cells`` cells under each leg
    left = (((n - 1 - cells) / n, (n - 1) / n), (0.0, 1.0))
    right = ((1 / n, (1 + cells) / n), (0.0, 1.0))
    model, feet = block_with_feet(xs, zs, [left, right])
    grow = leaning_leg(lean)
    copied = graft(model, grow_parts(model, [("left_", feet[0], False),
                                            ("right_", feet[1], True)], grow))  # fmt: skip
    assert_same_model(copied, grown_each(model, feet, ["left_", "right_"], grow))
    names = {"left_leg": {}, "left_foot": {}, "right_leg": {}, "right_foot": {}}
    assert copied.hierarchy()["body"] == names
    # the copy triangulates as the mirror image too: its quads keep their diagonals
    assert triangles_of(copied, "right_leg") == triangles_of(copied, "left_leg", mirrored=True)


def test_translated_copies_are_the_parts_grown_on_each_footprint():
    xs = np.linspace(0.0, 3.0, 7)
    model, feet = block_with_feet(xs, [0, 1], [((k / 6, (k + 1) / 6), (0, 1)) for k in (1, 3, 5)])
    grow = leaning_leg(0.2)
    parts = [(f"leg_{i}_", foot, False) for i, foot in enumerate(feet, start=1)]
    copied = graft(model, grow_parts(model, parts, grow))
    assert_same_model(copied, grown_each(model, feet, [p for p, _, _ in parts], grow))


def test_a_footprint_of_another_size_grows_its_own_part():
    xs = [0.0, 0.5, 1.0, 1.5, 2.0, 2.8, 3.0]  # the second footprint is 0.3 wider
    cells = [((1 / 6, 1 / 3), (0, 1)), ((2 / 3, 2.8 / 3), (0, 1))]
    model, feet = block_with_feet(xs, [0, 1], cells)
    grow = leaning_leg(0.1)
    grown = grow_parts(model, [("a_", feet[0], False), ("b_", feet[1], False)], grow)
    assert copy_graft(model, grown[0], feet[1], np.eye(4), ("a_", "b_")) is None
    assert grown[1][1].selection(CONTEXT).num_faces > 0  # grown on its own patch
    assert_same_model(graft(model, grown), grown_each(model, feet, ["a_", "b_"], grow))


def test_a_copys_names_must_start_with_the_first_parts_prefix():
    cells = [((2 / 3, 1), (0, 1)), ((0, 1 / 3), (0, 1))]
    model, feet = block_with_feet([-1, -0.5, 0.5, 1], [0, 1], cells)

    def unprefixed(patch, root, prefix):
        patch.extrude(root, (0.0, -0.5, 0.0), label="leg")

    with pytest.raises(ValueError, match="rename: 'leg' does not start with 'left_'"):
        grow_parts(model, [("left_", feet[0], False), ("right_", feet[1], True)], unprefixed)
