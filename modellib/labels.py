"""`LabelSet`: the per-face label store a `Model` owns (paper §3.1: selections as face labels).

One packed bitset row per face, one bit per live selection. Bits are allocated
and released as selections come and go; when a kernel replaces the faces, the
store takes the new faces' labels from their parents, so selections (which only
remember their bit) never go stale.
"""

from __future__ import annotations

import numpy as np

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
            self.bits[faces, bit // WORD] |= _BIT[bit % WORD]
        return bit

    def release(self, bit: int) -> None:
        """Clear ``bit`` on every face and make it available again."""
        self.bits[:, bit // WORD] &= ~_BIT[bit % WORD]
        self._free.append(bit)

    def mask(self, bit: int | None) -> np.ndarray:
        """(F,) bool faces carrying ``bit``; every face for None (the root)."""
        if bit is None:
            return np.ones(self.num_faces, dtype=bool)
        return (self.bits[:, bit // WORD] & _BIT[bit % WORD]) != 0

    def carry(self, parents: np.ndarray, policy: str = "union") -> None:
        """Relabel for new faces made from old ones.

        ``parents`` (F',) gives each new face its one source face, or (F', 2) two
        sources whose labels combine by ``policy``: ``"union"`` or ``"intersection"``.
        """
        if parents.ndim == 1:
            self.bits = self.bits[parents]
        elif policy == "union":
            self.bits = self.bits[parents[:, 0]] | self.bits[parents[:, 1]]
        else:
            self.bits = self.bits[parents[:, 0]] & self.bits[parents[:, 1]]

    def extend(self, count: int) -> None:
        """Append ``count`` faces carrying no label."""
        self.bits = np.concatenate([self.bits, np.zeros((count, self.bits.shape[1]), np.uint64)])
