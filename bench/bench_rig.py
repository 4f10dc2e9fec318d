"""Rig: `build_rig` (joints and bone-heat skin weights) for every registered recipe
at its defaults (issue 16 target: the default human in at most 30 ms).

Each timed call gets a fresh copy of the built model, so its topology is computed
inside the call, as for a newly built recipe. The peer, measured in the same run,
is the unbanded solve the band restriction replaces: one factorisation of the
whole mesh's ``L + M H`` and a solve of all J columns (Blender's and Pinocchio's
bone heat with the parts known).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import splu

from modellib import recipes
from modellib.rig import area_vectors, build_rig, cotangent_laplacian

from .timing import measure_interleaved, print_rows, row

DEFAULT_HUMAN_MS = 30.0


def full_solve(model) -> np.ndarray:
    """Whole-mesh bone heat: factor ``L + M`` once and solve J indicator columns."""
    tri, _ = model.triangles()
    area = np.linalg.norm(area_vectors(model.vertices, tri), axis=1)
    mass = np.bincount(tri.ravel(), np.repeat(area / 3.0, 3), model.num_vertices)
    system = cotangent_laplacian(model.vertices, tri, area, mass / 0.05**2)
    num = len(model.selections) + 1
    rhs = np.zeros((model.num_vertices, num))
    rhs[np.arange(model.num_vertices), np.arange(model.num_vertices) % num] = 1.0
    return splu(system.tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs)


def run(quick: bool = False) -> list[dict]:
    runs = 5 if quick else 15
    rows = []
    for name in recipes.names():
        model = recipes.get(name).build()
        ours, peer = measure_interleaved(
            [(build_rig, model.copy), (full_solve, model.copy)], runs=runs
        )
        rig = build_rig(model)
        is_human = name == "human"
        rows.append(
            row(
                f"build_rig, {name} at defaults ({model.num_vertices} vertices, "
                f"{rig.num_joints} joints)",
                ours.median * 1e3,
                "ms",
                spread=ours.spread,
                peer="whole-mesh factorisation and J-column solve",
                peer_figure=peer.median * 1e3,
                target=f"<= {DEFAULT_HUMAN_MS:.0f} ms" if is_human else "",
                met=ours.median * 1e3 <= DEFAULT_HUMAN_MS if is_human else None,
            )
        )
    return rows


if __name__ == "__main__":
    import sys

    print_rows(run(quick="--quick" in sys.argv))
