"""Curve shaping: 100k-vertex regions shaped to a cubic B-spline (issue 4 target: < 100 ms).

The main case is a flat 317 × 317 patch facing +x (100,489 vertices, every one
moves), shaped by the default method: the sorted-height polyline crossing plus
bisection on the exact curve. Peers on the same input, in the same run:
the paper's recursive two-chord method (`method="recursive"`); the spec's dense
vertex × segment crossing in numpy, chunked to 4e6 pairs, without refinement
(written here, as it is not in the library); and a per-vertex `scipy.optimize.brentq`
loop, timed on a sample and scaled to the full count. A second case runs the
`Model.shape_to_curve` wrapper on a closed 100k-vertex box.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from modellib import Model
from modellib.curves import BSpline
from modellib.ops.shape import shape_to_curve

from .timing import measure, print_rows, row

TARGET_MS = 100.0
CURVE = BSpline(
    [[0.5, 1.0, 0], [0.35, 0.7, 0], [0.3, 0.3, 0], [0.45, 0.0, 0], [0.6, -0.3, 0],
     [0.4, -0.7, 0], [0.5, -1.0, 0]],
    degree=3,
)  # fmt: skip
PROJECTION, DISPLACEMENT = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
E1, E2 = np.array(DISPLACEMENT), np.array([0.0, 1.0, 0.0])


def patch(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An n × n vertex grid in the plane x = 0.5, y in [-1, 1], z in [-0.5, 0.5], facing +x."""
    y, z = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-0.5, 0.5, n), indexing="ij")
    vertices = np.stack([np.full(n * n, 0.5), y.ravel(), z.ravel()], axis=1)
    ids = np.arange(n * n).reshape(n, n)
    quads = np.stack([ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]], axis=-1)
    corners = quads.reshape(-1).astype(np.int64)
    return vertices, corners, np.arange(0, len(corners) + 1, 4, dtype=np.int64)


def dense_crossing(heights: np.ndarray, query: np.ndarray, samples: int = 512) -> np.ndarray:
    """The spec's brute force: every line against every polyline segment, nearest kept."""
    p = CURVE(np.linspace(0, 1, samples + 1))
    s, h = p @ E1, p @ E2
    s0, ds, h0, dh = s[:-1], np.diff(s), h[:-1], np.diff(h)
    out = np.full(len(heights), np.nan)
    rows = max(1, 4_000_000 // samples)
    for a in range(0, len(heights), rows):
        hh, qq = heights[a : a + rows, None], query[a : a + rows, None]
        tau = (hh - h0) / np.where(dh != 0, dh, np.nan)
        sc = s0 + tau * ds
        dist = np.where((tau >= 0) & (tau <= 1), np.abs(sc - qq), np.inf)
        j = np.argmin(dist, axis=1)
        out[a : a + rows] = sc[np.arange(len(j)), j]
    return out


def brentq_crossing(heights: np.ndarray) -> np.ndarray:
    """Per vertex, a Python loop: root of h(u) = height on [0, 1] (monotone curve)."""

    def h(u: float, target: float) -> float:
        return float(CURVE(u) @ E2) - target

    return np.array(
        [float(CURVE(brentq(h, 0.0, 1.0, args=(y,), xtol=1e-12)) @ E1) for y in heights]
    )


def run(quick: bool = False) -> list[dict]:
    runs = 3 if quick else 7
    n = 317
    v, c, o = patch(n)
    region = np.ones(len(o) - 1, dtype=bool)
    args = (v, c, o, region, CURVE, PROJECTION, DISPLACEMENT)
    result = shape_to_curve(*args)
    assert result.report.moved == len(v) and result.report.missed == 0
    poly = measure(lambda: shape_to_curve(*args), runs=runs)
    rec = measure(lambda: shape_to_curve(*args, method="recursive"), runs=runs)
    dense = measure(lambda: dense_crossing(v[:, 1], v[:, 0]), runs=max(1, runs // 2))
    step = 500 if quick else 100
    sample = v[::step]
    loop = measure(lambda: brentq_crossing(sample[:, 1]), runs=1, warmup=0)
    loop_ms = loop.median * len(v) / len(sample) * 1e3
    agree = np.abs(brentq_crossing(sample[:, 1]) - result.vertices[::step, 0]).max()
    assert agree <= 1e-9, f"kernel and brentq disagree by {agree}"
    label = f"{len(v) / 1e3:.0f}k-vertex patch, all move, cubic B-spline"

    cells = 129  # closed box: 6 * 129^2 quads, 99,848 vertices
    box = Model.box(size=(1.0, 2.0, 1.0), cells=(cells, cells, cells))
    trial = box.copy()
    moved = trial.shape_to_curve(trial.root, CURVE, PROJECTION, DISPLACEMENT).moved

    wrapped = measure(
        lambda m: m.shape_to_curve(m.root, CURVE, PROJECTION, DISPLACEMENT),
        runs=runs,
        setup=box.copy,
    )
    wrapped_rec = measure(
        lambda m: m.shape_to_curve(m.root, CURVE, PROJECTION, DISPLACEMENT, method="recursive"),
        runs=runs,
        setup=box.copy,
    )
    box_label = (
        f"Model.shape_to_curve, {box.num_vertices / 1e3:.0f}k-vertex closed box, "
        f"{moved / 1e3:.0f}k facing vertices move"
    )
    return [
        row(
            f"polyline + exact bisection, {label}",
            poly.median * 1e3,
            "ms",
            spread=poly.spread,
            peer="recursive two-chord (paper), same input",
            peer_figure=rec.median * 1e3,
            target=f"< {TARGET_MS:.0f} ms",
            met=poly.median * 1e3 < TARGET_MS,
        ),
        row(
            f"polyline + exact bisection, {label}",
            poly.median * 1e3,
            "ms",
            spread=poly.spread,
            peer="dense N×M polyline crossing (numpy, 4e6-chunked, no refinement)",
            peer_figure=dense.median * 1e3,
        ),
        row(
            f"polyline + exact bisection, {label}",
            poly.median * 1e3,
            "ms",
            spread=poly.spread,
            peer=f"scipy brentq per vertex (Python loop, {len(sample)} timed, scaled)",
            peer_figure=loop_ms,
        ),
        row(
            box_label,
            wrapped.median * 1e3,
            "ms",
            spread=wrapped.spread,
            peer="recursive two-chord (paper), same model",
            peer_figure=wrapped_rec.median * 1e3,
            target=f"< {TARGET_MS:.0f} ms",
            met=wrapped.median * 1e3 < TARGET_MS,
        ),
    ]


if __name__ == "__main__":
    print_rows(run())
