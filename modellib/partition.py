"""The part tree of a model: every face given to its most specific named selection.

Part 0 is the root, standing for the whole model; the others are the named
selections under their nearest named ancestors (`Model.hierarchy`). The
exporters write one node per part and the rig puts one joint on each.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import ExportError

if TYPE_CHECKING:
    from .model import Model

#: Name of the root part when no recipe name is given.
ROOT_NAME = "model"


@dataclass(frozen=True)
class Parts:
    """The part tree of a model and the part of every face.

    Part 0 is the root; the others are the named selections in depth-first order
    of `Model.hierarchy` (siblings in creation order), so a parent always comes
    before its children.

    Attributes
    ----------
    names : (P,) part names; ``names[0]`` is the root's
    parents : (P,) int64 parent part, -1 for the root
    face_part : (F,) int64 part of each face
    face_counts : (P,) int64 faces per part
    labels : (P,) tuples of the named selections holding at least one face of the
        part, in creation order (empty for the root)
    """

    names: tuple[str, ...]
    parents: np.ndarray
    face_part: np.ndarray
    face_counts: np.ndarray
    labels: tuple[tuple[str, ...], ...]

    @property
    def num_parts(self) -> int:
        return len(self.names)

    def children(self, part: int) -> list[int]:
        """The child parts of ``part``, in order."""
        return [int(i) for i in np.flatnonzero(self.parents == part)]


def assign_parts(model: Model, root: str = ROOT_NAME) -> Parts:
    """Give each face to its most specific named selection.

    Most specific means deepest in the named hierarchy (`Model.named_parent`);
    among selections of equal depth the one created last wins, a rule that does
    not depend on parameter values. Faces in no named selection belong to the
    root part, named ``root`` (see `root_name`).

    Parameters
    ----------
    model : Model
    root : name of the root part; must not be a selection name

    Returns
    -------
    Parts
    """
    if root in model.selections:
        raise ExportError(f"root: {root!r} is already a selection name")
    order: list[str] = []
    parent_of: dict[str, str | None] = {}

    def walk(tree: dict[str, dict], parent: str | None) -> None:
        for name, subtree in tree.items():
            order.append(name)
            parent_of[name] = parent
            walk(subtree, name)

    walk(model.hierarchy(), None)
    part_of = {name: i + 1 for i, name in enumerate(order)}
    parents = np.array(
        [-1] + [0 if parent_of[n] is None else part_of[parent_of[n]] for n in order],
        dtype=np.int64,
    )
    depth = [0] * (len(order) + 1)
    for i in range(1, len(order) + 1):
        depth[i] = depth[parents[i]] + 1

    selections = model.selections  # creation order
    created = {name: i for i, name in enumerate(selections)}
    masks = {name: sel.face_mask() for name, sel in selections.items()}
    face_part = np.zeros(model.num_faces, dtype=np.int64)
    # lowest priority first, so that later writes (deeper, then newer) win
    for name in sorted(created, key=lambda n: (depth[part_of[n]], created[n])):
        face_part[masks[name]] = part_of[name]

    num_parts = len(order) + 1
    touched = {
        name: np.bincount(face_part[mask], minlength=num_parts) > 0 for name, mask in masks.items()
    }
    labels = tuple(tuple(name for name in created if touched[name][p]) for p in range(num_parts))
    return Parts(
        names=(root, *order),
        parents=parents,
        face_part=face_part,
        face_counts=np.bincount(face_part, minlength=num_parts),
        labels=labels,
    )
