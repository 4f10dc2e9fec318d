"""Selection and connectivity on a closed box of about 1M quads (issue 2 targets)."""

from __future__ import annotations

from modellib import Model
from modellib.topology import Topology

from .timing import measure, print_rows, row


def run(quick: bool = False) -> list[dict]:
    n = 200 if quick else 408  # 6 n^2 faces: 240k or 999k
    model = Model.box(cells=(n, n, n))
    faces = model.num_faces
    runs = 3 if quick else 7
    sel = measure(lambda: model.select(x=(0, 0.5), y=(0.2, 0.9)), runs=runs)
    half = model.select(x=(0, 0.5), y=(0.2, 0.9))
    child = measure(lambda: half.select(x=(0, 0.5)), runs=runs)

    def connectivity():
        t = Topology(model.num_vertices, model.corners, model.offsets)
        return t.twin, t.edge_face_count, t.valence, t.boundary_edges

    topo = measure(connectivity, runs=runs)
    size = f"{faces / 1e6:.2f}M faces"
    return [
        row(
            f"select from root, {size}",
            sel.median * 1e3,
            "ms",
            spread=sel.spread,
            target="<= 50 ms at 1M",
            met=sel.median <= 0.05 if not quick else None,
        ),
        row(
            f"select from a {half.num_faces / 1e3:.0f}k-face parent, {size}",
            child.median * 1e3,
            "ms",
            spread=child.spread,
        ),
        row(
            f"connectivity (edges, twins, valence), {size}",
            topo.median * 1e3,
            "ms",
            spread=topo.spread,
            target="<= 300 ms at 1M",
            met=topo.median <= 0.3 if not quick else None,
        ),
    ]


if __name__ == "__main__":
    print_rows(run())
