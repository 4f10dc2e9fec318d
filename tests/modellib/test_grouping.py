"""`modellib.grouping`'s graph helpers against SciPy's, and its allocation policy."""

import itertools
import platform

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components

from modellib.grouping import (
    connected_labels,
    keep_freed_pages,
    reversed_segments,
    sizes_to_offsets,
)


@st.composite
def graphs(draw):
    n = draw(st.integers(0, 40))
    node = st.integers(0, n - 1)
    edges = draw(st.lists(st.tuples(node, node), max_size=60)) if n else []
    ends = np.array(edges, dtype=np.int64).reshape(-1, 2)
    return n, ends[:, 0], ends[:, 1]


@settings(max_examples=200, deadline=None)
@given(graphs())
def test_components_are_scipys_numbered_by_their_smallest_node(graph):
    n, a, b = graph
    labels = connected_labels(n, a, b)
    if n == 0:
        assert len(labels) == 0
        return
    count, theirs = connected_components(
        coo_array((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False
    )
    # the same partition: one of our labels per SciPy label and back
    pairs = np.unique(np.stack([labels, theirs]), axis=1)
    assert pairs.shape[1] == count == len(np.unique(labels))
    # numbered in the order the components are met
    first = np.array([np.flatnonzero(labels == k)[0] for k in range(count)])
    assert np.all(np.diff(first) > 0)


def test_edge_ends_outside_the_nodes_are_refused():
    with pytest.raises(ValueError, match="outside the 3 nodes"):
        connected_labels(3, np.array([0]), np.array([3]))
    with pytest.raises(ValueError, match="outside"):
        connected_labels(3, np.array([-1]), np.array([0]))
    with pytest.raises(ValueError, match="edge ends"):
        connected_labels(3, np.array([0, 1]), np.array([0]))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=12))
def test_reversed_segments_reverse_each_segment_keeping_its_first_element(sizes):
    offsets = sizes_to_offsets(np.array(sizes, dtype=np.int64))
    values = np.arange(offsets[-1]) * 10
    order = reversed_segments(offsets)
    expected = [np.roll(values[a:b][::-1], 1) for a, b in itertools.pairwise(offsets)]
    assert np.array_equal(values[order], np.concatenate([[], *expected]).astype(np.int64))
    assert np.array_equal(order[order], np.arange(offsets[-1]))  # an involution


def test_keep_freed_pages_tunes_glibc_and_only_glibc():
    assert keep_freed_pages() is (platform.libc_ver()[0] == "glibc")
