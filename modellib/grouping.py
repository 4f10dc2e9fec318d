"""Vectorised sort, segment and CSR helpers shared by every kernel.

A polygon mesh is stored as CSR arrays: ``corners`` (C,) int64 holds the vertex
of every face corner, face after face, and ``offsets`` (F + 1,) int64 marks
where each face starts, so face ``f`` is ``corners[offsets[f]:offsets[f + 1]]``.
The helpers here turn per-corner data into per-face data and back without a
Python loop, and group integer keys by sorting. Where numpy's passes are the
limit (a full sort where a counting sort does, many passes where one does), the
work is one numba kernel over the same flat arrays (style rule 6): kernels take
int64 and C-contiguous float64 arrays, are compiled for those signatures when
this module is imported, and cache their machine code on disk.
"""

from __future__ import annotations

import ctypes
import math
import os
import threading
from collections.abc import Callable

import numpy as np
from numba import njit, types

from .errors import InvalidMeshError

INDEX = types.Array(types.int64, 1, "C", readonly=True)
"""numba type of a read-only (n,) int64 kernel argument (writable arrays pass too)."""
FLAGS = types.Array(types.boolean, 1, "C", readonly=True)
"""numba type of a read-only (n,) bool kernel argument."""
POINTS = types.Array(types.float64, 2, "C", readonly=True)
"""numba type of read-only (n, 3) float64 positions."""
OUT_INDEX = types.int64[::1]
"""numba type of an (n,) int64 array a kernel returns."""


HUGE_PAGE_BYTES = 4 << 20  # numpy's threshold for madvise(MADV_HUGEPAGE)


def kernel(signature):
    """``numba.njit`` for one eager ``signature`` (or a list), cached on disk, never fast-math.

    Compiling (or loading from the cache) happens here, at import, so no call
    pays for it; IEEE semantics are kept, so results match numpy's bit for bit.
    Large outputs are allocated by `empty` and passed in.
    """
    return njit(signature, cache=True, nogil=True)


def empty(shape: int | tuple[int, ...], dtype: type = np.int64) -> np.ndarray:
    """An uninitialised C-contiguous array for a kernel's large output, on 4 KiB pages.

    numpy advises the kernel to back arrays of `HUGE_PAGE_BYTES` and more with
    transparent huge pages; on the shared 2-core VM faulting those in cost up to 1.3 s
    of system time per √2 step at 1M faces (five times the step's own work), where
    4 KiB pages (as numba's allocator, and the peers' C++ ``new``, get) cost a steady
    0.2 ms per MB. Smaller arrays come from numpy itself (a recipe allocates over a
    thousand, where numba's call would cost 14 µs each).
    """
    shape = (shape,) if isinstance(shape, (int, np.integer)) else tuple(shape)
    dtype = np.dtype(dtype)
    size = math.prod(shape) * dtype.itemsize
    if size < HUGE_PAGE_BYTES:
        return np.empty(shape, dtype)
    return _bytes(size).view(dtype).reshape(shape)


@kernel(types.uint8[::1](types.int64))
def _bytes(size):  # pragma: no cover - compiled
    return np.empty(size, np.uint8)


RETAINED_BYTES = 1 << 30
"""What glibc's malloc keeps of freed memory for reuse (see `keep_freed_pages`)."""


def keep_freed_pages() -> bool:
    """Have glibc's malloc serve arrays up to `RETAINED_BYTES` from its heap and keep up to
    that much freed memory there, instead of mapping every large array afresh.

    A kernel's large outputs replace arrays of the same sizes freed one operation or one
    model before; reusing their pages saves faulting every page in anew, about 0.4 ms
    per MB of system time on the shared VM (a third of an extrusion's time at 100k
    region faces). The price: freed memory goes back to the system only past that much
    at the heap's top, so a process's footprint stays near its peak. Done once at
    import, for the whole process; returns False where the C library is not glibc or
    refuses a value (the default allocation stays).
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # <malloc.h>
    return all(mallopt(option, RETAINED_BYTES) for option in (m_mmap_threshold, m_trim_threshold))


keep_freed_pages()


THREADS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
"""Threads `in_threads` shares a kernel's work among: the CPUs this process may run on."""
THREAD_MIN_WORK = 1 << 17
"""Work items (corners, faces) a thread gets at least (`thread_ranges`)."""


def thread_ranges(offsets: np.ndarray) -> list[int]:
    """Bounds ``[0, .., S]`` cutting the S segments of ``offsets`` into up to `THREADS`
    consecutive ranges of about equal ``offsets[hi] - offsets[lo]`` (one range below
    `THREAD_MIN_WORK` in all), for `in_threads`."""
    total = int(offsets[-1] - offsets[0])
    ranges = min(THREADS, max(1, total // THREAD_MIN_WORK))
    cuts = np.searchsorted(offsets, offsets[0] + total * np.arange(1, ranges) // ranges)
    return [0, *(int(c) for c in cuts), len(offsets) - 1]


def in_threads(work: Callable[[int, int, int], object], bounds: list[int]) -> list:
    """``[work(i, bounds[i], bounds[i + 1]) for i ...]``, each range in a thread of its own
    (the first in this one).

    ``work`` calls ``nogil`` kernels on its range of segments (`thread_ranges`), writing
    only that range's share of the outputs, so the results do not depend on the cut.
    """
    results: list = [None] * (len(bounds) - 1)
    errors: list[BaseException] = []

    def run(i: int) -> None:
        try:
            results[i] = work(i, bounds[i], bounds[i + 1])
        except BaseException as error:  # raised again in the calling thread
            errors.append(error)

    others = [threading.Thread(target=run, args=(i,)) for i in range(1, len(results))]
    for thread in others:
        thread.start()
    run(0)
    for thread in others:
        thread.join()
    if errors:
        raise errors[0]
    return results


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


def reversed_segments(offsets: np.ndarray) -> np.ndarray:
    """Return (C,) int64: the element order that reverses every segment in place but keeps
    its first element first (a face's corners: its orientation flips, and its fan
    triangulation from corner 0 keeps its diagonals)."""
    ids = segment_ids(offsets)
    start = offsets[ids]
    size = offsets[ids + 1] - start
    return start + (size - (np.arange(offsets[-1], dtype=np.int64) - start)) % size


def segment_sum(values: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Sum ``values`` (C, ...) over each non-empty segment: (n, ...)."""
    return np.add.reduceat(values, offsets[:-1], axis=0)


def segment_all(mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Return (n,) bool: True where every element of a non-empty segment is True."""
    return np.logical_and.reduceat(mask, offsets[:-1])


def segment_any(mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Return (n,) bool: True where some element of a non-empty segment is True."""
    return np.logical_or.reduceat(mask, offsets[:-1])


@kernel(types.float64(types.Array(types.float64, 1, "C", readonly=True), types.int64, types.int64))
def pairwise_sum(values, start, num):  # pragma: no cover - compiled
    """Sum of ``values[start:start + num]`` added in exactly numpy's pairwise order.

    For kernels that must reproduce numpy's sums bit for bit: ``np.add.reduce`` (and
    so `segment_sum`, whose segment ``[s, e)`` is ``values[s] + pairwise_sum(values,
    s + 1, e - s - 1)``) adds short runs one by one from -0.0, runs up to 128 with
    eight interleaved accumulators, and splits longer runs in two.
    """
    if num < 8:
        res = -0.0
        for i in range(start, start + num):
            res += values[i]
        return res
    if num <= 128:
        r = values[start : start + 8].copy()
        i = 8
        while i < num - num % 8:
            for j in range(8):
                r[j] += values[start + i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        for rest in range(i, num):
            res += values[start + rest]
        return res
    half = num // 2
    half -= half % 8
    return pairwise_sum(values, start, half) + pairwise_sum(values, start + half, num - half)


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


def edge_groups(
    corners: np.ndarray, offsets: np.ndarray, num_vertices: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Group the half-edges of CSR faces by undirected edge.

    Half-edge ``c`` runs from ``corners[c]`` to the next corner of its face. The
    result is exactly the stable sort of the keys ``min * V + max``, found by a
    counting sort on ``min`` and an insertion sort of each bucket (about a
    vertex's valence long) on ``max``: O(C), where a full sort is O(C log C).

    Parameters
    ----------
    corners : (C,) int64 vertex of each corner, in ``[0, num_vertices)``
    offsets : (F + 1,) int64 CSR face offsets
    num_vertices : int

    Returns
    -------
    order : (C,) int64 half-edges sorted by edge key, ties by index
    first : (E,) int64 position in ``order`` of each edge's first half-edge
    counts : (E,) int64 half-edges per edge; ``order[first[e]:first[e] + counts[e]]``
        are edge ``e``'s, and edges are numbered in key order
    """
    if num_vertices >= 1 << 31 or len(corners) >= 1 << 32:  # the packed sort keys overflow
        raise InvalidMeshError(
            f"corners: {len(corners)} corners on {num_vertices} vertices, over 2**32 or 2**31"
        )
    order = empty(len(corners))
    start = empty(num_vertices + 2)
    start[:] = 0
    # E <= C: the runs go to C-long buffers, of which only the first E entries are
    # ever touched (so resident); the results are views of that part
    first = empty(len(corners))
    counts = empty(len(corners))
    num_edges = _sort_edges(corners, offsets, order, start, first, counts)
    return order, first[:num_edges], counts[:num_edges]


@kernel(types.int64(INDEX, INDEX, OUT_INDEX, OUT_INDEX, OUT_INDEX, OUT_INDEX))
def _sort_edges(corners, offsets, order, start, first, counts):  # pragma: no cover - compiled
    """Fill ``order`` (C,) sorted by (min, max) vertex, then half-edge, and the edges'
    ``first`` and ``counts``; return the number of edges E. ``start`` (V + 2,) zeros is
    scratch: bucket v (of min vertex v) ends at ``[start[v], start[v + 1])``.

    The scatter writes ``max << 32 | c`` into ``order`` (one write per half-edge, and
    sorting the packed values orders ties by c); the fields are split at the end."""
    for f in range(len(offsets) - 1):
        lo, hi = offsets[f], offsets[f + 1]
        for c in range(lo, hi):
            start[min(corners[c], corners[c + 1 if c + 1 < hi else lo]) + 2] += 1
    for v in range(2, len(start)):
        start[v] += start[v - 1]
    for f in range(len(offsets) - 1):  # stable scatter by min vertex
        lo, hi = offsets[f], offsets[f + 1]
        for c in range(lo, hi):
            a, b = corners[c], corners[c + 1 if c + 1 < hi else lo]
            i = start[min(a, b) + 1]
            start[min(a, b) + 1] += 1
            order[i] = (max(a, b) << 32) | c
    e = -1
    for v in range(len(start) - 2):  # sort each bucket by (max vertex, half-edge)
        lo, hi = start[v], start[v + 1]
        if hi - lo > 32:  # a pole: a library sort instead of a quadratic insertion sort
            order[lo:hi] = np.sort(order[lo:hi])
        else:
            for i in range(lo + 1, hi):
                key = order[i]
                j = i - 1
                while j >= lo and order[j] > key:
                    order[j + 1] = order[j]
                    j -= 1
                order[j + 1] = key
        high = -1
        for i in range(lo, hi):  # runs of equal max vertex are the edges
            if order[i] >> 32 != high:
                high = order[i] >> 32
                e += 1
                first[e], counts[e] = i, 0
            counts[e] += 1
            order[i] &= 0xFFFFFFFF
    return e + 1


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
    a, b : (m,) int64 edge endpoints in [0, num_nodes)

    Returns
    -------
    (num_nodes,) int64 component id per node, numbered by each component's smallest node.
    """
    a = np.ascontiguousarray(a, dtype=np.int64)
    b = np.ascontiguousarray(b, dtype=np.int64)
    if len(a) != len(b):
        raise ValueError(f"a, b: {len(a)} and {len(b)} edge ends")
    if len(a) and (min(a.min(), b.min()) < 0 or max(a.max(), b.max()) >= num_nodes):
        raise ValueError(f"a, b: an edge end lies outside the {num_nodes} nodes")
    return _component_labels(num_nodes, a, b)


@kernel(types.void(types.int64[::1], types.int64, types.int64))
def union(parent, a, b):  # pragma: no cover - compiled
    """Join the sets of ``a`` and ``b`` in the union-find forest ``parent`` (n,), under
    the smaller root, so that every root is its set's smallest node (path halving)."""
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    while parent[b] != b:
        parent[b] = parent[parent[b]]
        b = parent[b]
    parent[max(a, b)] = min(a, b)


@kernel(OUT_INDEX(types.int64, INDEX, INDEX))
def _component_labels(num_nodes, a, b):  # pragma: no cover - compiled
    """`connected_labels` by union-find: a node's root is its component's smallest node,
    met first in node order, so the components are numbered as they are met."""
    parent = np.arange(num_nodes)
    for i in range(len(a)):
        union(parent, a[i], b[i])
    labels = np.empty(num_nodes, np.int64)
    count = 0
    for v in range(num_nodes):
        root = v
        while parent[root] != root:
            root = parent[root]
        if root == v:
            labels[v] = count
            count += 1
        else:
            labels[v] = labels[root]
    return labels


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
