"""An exact, brute-force self-intersection oracle for small meshes (tests only).

Every coordinate is a float, hence a dyadic rational: scaled by one power of two
they become Python integers, and every predicate here is evaluated exactly, with
triangles as closed sets. It shares no code and no method with
`modellib.ops.intersect` beyond the rules for shared vertex *indices*:

- two closed convex sets are disjoint iff some axis separates them strictly;
  for two triangles (or a segment and a triangle) the candidate axes are the
  normals, the edge-edge cross products and the in-plane edge normals, which is
  complete for non-degenerate triangles, coplanar and parallel ones included;
- sharing one vertex ``v``: they meet elsewhere iff the edge opposite ``v`` in
  one meets the other triangle;
- sharing an edge ``ab``: iff the opposite vertices ``c`` and ``d`` are coplanar
  with it and on one side of it;
- sharing all three vertices: always.
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def _scaled(vertices: np.ndarray) -> list[tuple[int, int, int]]:
    """Vertices as exact integers: each coordinate times one common power of two."""
    exps = [math.frexp(float(x))[1] for x in vertices.ravel() if x != 0]
    shift = 53 - min(exps, default=0)  # 2**shift * x is an integer for every float x
    return [tuple(int(math.ldexp(float(x), shift)) for x in row) for row in vertices]


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _separated(p: list, q: list, axes: list) -> bool:
    """Some axis separates point sets ``p`` and ``q`` strictly."""
    for u in axes:
        pu = [_dot(x, u) for x in p]
        qu = [_dot(x, u) for x in q]
        if max(pu) < min(qu) or max(qu) < min(pu):
            return True
    return False


def _edges(p: list) -> list:
    return [_sub(p[(i + 1) % len(p)], p[i]) for i in range(len(p))]


def triangles_meet(p: list, q: list) -> bool:
    """Closed triangles ``p`` and ``q`` (3 integer points each) intersect."""
    n1, n2 = _cross(*_edges(p)[:2]), _cross(*_edges(q)[:2])
    e, f = _edges(p), _edges(q)
    axes = [n1, n2, *(_cross(a, b) for a in e for b in f)]
    axes += [_cross(n1, a) for a in e] + [_cross(n2, b) for b in f]
    return not _separated(p, q, axes)


def segment_meets(s: list, q: list) -> bool:
    """Closed segment ``s`` (2 points) and closed triangle ``q`` (3 points) intersect."""
    n = _cross(*_edges(q)[:2])
    d = _sub(s[1], s[0])
    f = _edges(q)
    axes = [n, _cross(n, d), *(_cross(d, b) for b in f), *(_cross(n, b) for b in f)]
    return not _separated(s, q, axes)


def pair_meets(p: list, q: list, ip: tuple, iq: tuple) -> bool:
    """Triangles ``p``, ``q`` with vertex ids ``ip``, ``iq`` meet beyond what they share."""
    shared = set(ip) & set(iq)
    if len(shared) == 3:
        return True
    if len(shared) == 2:
        c = p[next(k for k in range(3) if ip[k] not in shared)]
        d = q[next(k for k in range(3) if iq[k] not in shared)]
        a, b = (p[k] for k in range(3) if ip[k] in shared)
        ab = _sub(b, a)
        coplanar = _dot(_cross(ab, _sub(c, a)), _sub(d, a)) == 0
        return coplanar and _dot(_cross(ab, _sub(c, a)), _cross(ab, _sub(d, a))) > 0
    if len(shared) == 1:
        (v,) = shared
        far_p = [p[k] for k in range(3) if ip[k] != v]
        far_q = [q[k] for k in range(3) if iq[k] != v]
        return segment_meets(far_p, q) or segment_meets(far_q, p)
    return triangles_meet(p, q)


def exact_self_intersections(
    vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray
) -> set[tuple[int, int]]:
    """Face pairs ``(f, g)``, ``f < g``, whose fan triangles meet beyond shared vertices."""
    points = _scaled(np.asarray(vertices, dtype=np.float64))
    tris = []  # (face, vertex ids, points, box)
    for f in range(len(offsets) - 1):
        face = [int(c) for c in corners[offsets[f] : offsets[f + 1]]]
        for k in range(1, len(face) - 1):
            ids = (face[0], face[k], face[k + 1])
            pts = [points[i] for i in ids]
            box = [(min(x[a] for x in pts), max(x[a] for x in pts)) for a in range(3)]
            tris.append((f, ids, pts, box))
    found = set()
    for (f, ia, pa, ba), (g, ib, pb, bb) in itertools.combinations(tris, 2):
        if f == g or (min(f, g), max(f, g)) in found:
            continue
        if any(ba[a][1] < bb[a][0] or bb[a][1] < ba[a][0] for a in range(3)):
            continue
        if pair_meets(pa, pb, ia, ib):
            found.add((min(f, g), max(f, g)))
    return found
