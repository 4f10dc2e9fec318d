"""`LabelSet`: the per-face label store a `Model` owns (paper §3.1: selections as face labels).

One packed bitset row per face, one bit per live selection. Bits are allocated
and released as selections come and go; when a kernel replaces the faces, the
store takes the new faces' labels from their parents, so selections (which only
remember their bit) never go stale.
"""

from __future__ import annotations

import numpy as np
from numba import types

from . import grouping

WORD = 64
"""Bits per word of a label row."""
_BIT = tuple(np.uint64(1 << b) for b in range(WORD))  # each bit's word value, made once


class LabelSet:
    """Packed per-face label bits.

    Attributes
    ----------
    bits : (F, W) uint64, bit ``b`` of face ``f`` in word ``b // 64``
    """

    def __init__(self, num_faces: int):
        self.bits = np.zeros((num_faces, 1), dtype=np.uint64)
        self._free: list[int] = []
        self._next = 0

    @property
    def num_faces(self) -> int:
        return len(self.bits)

    def allocate(self, faces: np.ndarray) -> int:
        """A fresh bit, set on ``faces`` ((F,) bool mask or (k,) int indices)."""
        if self._free:
            bit = self._free.pop()
        else:
            bit, self._next = self._next, self._next + 1
            if bit // WORD >= self.bits.shape[1]:
                self.bits = np.concatenate(
                    [self.bits, np.zeros((self.num_faces, 1), dtype=np.uint64)], axis=1
                )
        if faces.dtype == bool:  # one masked pass over the column, no index array
            column = self.bits[:, bit // WORD]
            np.bitwise_or(column, _BIT[bit % WORD], out=column, where=faces)
        else:
            indices = np.ascontiguousarray(faces, dtype=np.int64)
            _set(self.bits, indices, bit // WORD, _BIT[bit % WORD])
        return bit

    def release(self, bit: int) -> None:
        """Clear ``bit`` on every face and make it available again."""
        self.bits[:, bit // WORD] &= ~_BIT[bit % WORD]
        self._free.append(bit)

    def mask(self, bit: int | None) -> np.ndarray:
        """(F,) bool faces carrying ``bit``; every face for None (the root)."""
        if bit is None:
            return np.ones(self.num_faces, dtype=bool)
        return _has(self.bits, bit // WORD, _BIT[bit % WORD])

    def carry(self, parents: np.ndarray, policy: str = "union") -> None:
        """Relabel for new faces made from old ones.

        ``parents`` (F',) gives each new face its one source face, or (F', 2) two
        sources whose labels combine by ``policy``: ``"union"`` or ``"intersection"``.
        """
        rows = self.bits.take  # take(axis=0) gathers rows twice as fast as fancy indexing
        if parents.ndim == 1:
            self.bits = rows(parents, axis=0)
        elif policy == "union":
            self.bits = rows(parents[:, 0], axis=0) | rows(parents[:, 1], axis=0)
        else:
            self.bits = rows(parents[:, 0], axis=0) & rows(parents[:, 1], axis=0)

    def extend(self, count: int) -> None:
        """Append ``count`` faces carrying no label."""
        self.bits = np.concatenate([self.bits, np.zeros((count, self.bits.shape[1]), np.uint64)])


_WORDS = types.Array(types.uint64, 2, "C", readonly=True)


@grouping.kernel(types.void(types.uint64[:, ::1], grouping.INDEX, types.int64, types.uint64))
def _set(bits, faces, word, value):  # pragma: no cover - compiled
    """Or ``value`` into ``bits[faces, word]`` (bits (F, W), faces (k,) indices)."""
    for i in range(len(faces)):
        bits[faces[i], word] |= value


@grouping.kernel(types.boolean[::1](_WORDS, types.int64, types.uint64))
def _has(bits, word, value):  # pragma: no cover - compiled
    """(F,) bool the faces whose ``bits[:, word]`` (bits (F, W)) shares a bit with ``value``."""
    out = np.empty(len(bits), np.bool_)
    for f in range(len(bits)):
        out[f] = (bits[f, word] & value) != 0
    return out
