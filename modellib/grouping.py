"""Vectorised sort, segment and CSR helpers shared by every kernel.

A polygon mesh is stored as CSR arrays: ``corners`` (C,) int64 holds the vertex
of every face corner, face after face, and ``offsets`` (F + 1,) int64 marks
where each face starts, so face ``f`` is ``corners[offsets[f]:offsets[f + 1]]``.
The helpers here turn per-corner data into per-face data and back without a
Python loop, and group integer keys by sorting.
"""

from __future__ import annotations

import numpy as np


def sizes_to_offsets(sizes: np.ndarray) -> np.ndarray:
    """Return offsets (n + 1,) int64 from segment sizes (n,): ``offsets[0] == 0``."""
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    return offsets


def segment_ids(offsets: np.ndarray) -> np.ndarray:
    """Return (C,) int64: the segment (face) of every element (corner)."""
    sizes = np.diff(offsets)
    return np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)


def next_in_segment(offsets: np.ndarray) -> np.ndarray:
    """Return (C,) int64: the index of the cyclically next element of the same segment."""
    nxt = np.arange(1, offsets[-1] + 1, dtype=np.int64)
    nxt[offsets[1:] - 1] = offsets[:-1]
    return nxt


def segment_sum(values: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Sum ``values`` (C, ...) over each non-empty segment: (n, ...)."""
    return np.add.reduceat(values, offsets[:-1], axis=0)


def segment_all(mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Return (n,) bool: True where every element of a non-empty segment is True."""
    return np.logical_and.reduceat(mask, offsets[:-1])


def segment_any(mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Return (n,) bool: True where some element of a non-empty segment is True."""
    return np.logical_or.reduceat(mask, offsets[:-1])


def stable_argsort(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stable sort of non-negative int64 keys (n,).

    Returns ``(order, keys[order])``. When the keys and the element index fit in
    63 bits together, both are packed into one int64 and sorted by value, which
    is several times faster than ``argsort(kind="stable")``.
    """
    n = len(keys)
    index_bits = max(int(n - 1).bit_length(), 1)
    key_bits = int(keys.max()).bit_length() if n else 0
    if n and keys.min() >= 0 and key_bits + index_bits <= 63:
        packed = keys << index_bits
        packed |= np.arange(n, dtype=np.int64)
        packed.sort()
        order = packed & ((1 << index_bits) - 1)
        packed >>= index_bits
        return order, packed
    order = np.argsort(keys, kind="stable")
    return order, keys[order]


def select_segments(offsets: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pick segments by a (n,) bool mask.

    Returns
    -------
    element_index : (C',) int64 indices of the kept elements, in order
    new_offsets : (n' + 1,) int64 offsets of the kept segments
    """
    sizes = np.diff(offsets)[keep]
    new_offsets = sizes_to_offsets(sizes)
    starts = offsets[:-1][keep]
    element_index = np.repeat(starts - new_offsets[:-1], sizes) + np.arange(
        new_offsets[-1], dtype=np.int64
    )
    return element_index, new_offsets


def connected_labels(num_nodes: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Label the connected components of an undirected graph.

    Parameters
    ----------
    num_nodes : int
    a, b : (m,) int64 edge endpoints

    Returns
    -------
    (num_nodes,) int64 component id per node, numbered by each component's smallest node.
    """
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components

    # float64 data: scipy's graph routines would otherwise convert a copy
    graph = coo_array((np.ones(len(a)), (a, b)), shape=(num_nodes, num_nodes)).tocsr()
    _, labels = connected_components(graph, directed=False)
    # renumber deterministically: by first occurrence
    first = np.full(labels.max() + 1 if num_nodes else 0, num_nodes, dtype=np.int64)
    np.minimum.at(first, labels, np.arange(num_nodes, dtype=np.int64))
    rank = np.empty_like(first)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[labels]


def path_roots(num_nodes: int, a: np.ndarray, b: np.ndarray, longest: int) -> np.ndarray:
    """`successor_roots` of the graph with links ``a[i] -> b[i]`` ((m,) int64 each).

    Returns
    -------
    (num_nodes,) int64 root of each node (see `successor_roots`).
    """
    succ = np.arange(num_nodes, dtype=np.int64)
    succ[a] = b
    return successor_roots(succ, longest)


def successor_roots(succ: np.ndarray, longest: int) -> np.ndarray:
    """One root per component of a graph made of disjoint paths and cycles.

    ``succ`` (n,) int64 gives each node's successor (itself when it has none);
    no two nodes share a successor and no component has more than ``longest``
    nodes. Pointer doubling for ceil(log2 L) rounds carries every node to its
    path's last node while keeping the smallest node seen, which on a cycle is
    the cycle's minimum: O(n log L) work, with no general graph search.

    Returns
    -------
    (n,) int64 root of each node: the last node of its path (itself when
    unlinked), or the smallest node of its cycle.
    """
    nodes = np.arange(len(succ), dtype=np.int64)
    linked = succ != nodes
    low = nodes
    for _ in range(max(longest - 1, 0).bit_length()):
        low = np.minimum(low, low[succ])
        succ = succ[succ]
    return np.where(linked[succ], low, succ)
