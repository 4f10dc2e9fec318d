"""√2 subdivision throughput against trimesh's 1-to-4 triangle split (issue 3 target).

One uniform step at s = 1 on a closed quad box (F quads -> 2F quads) is timed
twice: with the `Topology` already built (the model caches it; the target
applies here) and with the topology built inside the call (the fair match for
the peer, which derives its own edges). The peer is `trimesh.remesh.subdivide`
on a triangulated box with about the same number of output faces (T triangles
-> 4T). Figures are output faces per second, the median of several runs after a
warm-up; the three timings are interleaved run by run so that a busy machine
slows all of them alike.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
from trimesh.remesh import subdivide as trimesh_subdivide

from modellib import Model
from modellib.ops.subdivide import sqrt2_step
from modellib.topology import Topology

from .timing import Timing, print_rows, row

TARGET = 4e6  # output faces per second for the warm step at about 1M input faces
MEMORY_TARGET = 2.0  # peak memory of a step at 1M faces over its output arrays (issue 19)


def _quad_box(faces: int) -> Model:
    n = max(1, round((faces / 6) ** 0.5))
    return Model.box(cells=(n, n, n))


def _triangle_box(output_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangulated box with about ``output_faces / 4`` triangles."""
    n = max(1, round((output_faces / 4 / 12) ** 0.5))
    model = Model.box(cells=(n, n, n))
    tris, _ = model.triangles()
    return model.vertices.copy(), tris


def _interleaved(fns: list, runs: int) -> list[Timing]:
    """Time each of ``fns`` ``runs`` times, round-robin, after one warm-up round."""
    samples: list[list[float]] = [[] for _ in fns]
    for round_ in range(runs + 1):
        for fn, out in zip(fns, samples, strict=True):
            start = time.perf_counter()
            fn()
            if round_:
                out.append(time.perf_counter() - start)
    return [Timing(float(np.median(s)), min(s), max(s), runs) for s in samples]


def run(quick: bool = False) -> list[dict]:
    sizes = (10_000, 100_000) if quick else (10_000, 100_000, 1_000_000)
    rows = []
    for size in sizes:
        runs = {10_000: 41, 100_000: 15}.get(size, 9) // (2 if quick else 1)
        model = _quad_box(size)
        v, c, o, d = model.vertices, model.corners, model.offsets, model.diagonal
        topo = Topology(model.num_vertices, c, o)
        out_faces = sqrt2_step(v, c, o, d, topology=topo).offsets.size - 1
        tv, tf = _triangle_box(out_faces)
        peer_out = 4 * len(tf)
        warm, cold, peer = _interleaved(
            [
                lambda v=v, c=c, o=o, d=d, t=topo: sqrt2_step(v, c, o, d, topology=t),
                lambda v=v, c=c, o=o, d=d: sqrt2_step(v, c, o, d),
                lambda tv=tv, tf=tf: trimesh_subdivide(tv, tf),
            ],
            runs,
        )
        peer_rate = peer_out / peer.median / 1e6
        peer_name = f"trimesh.remesh.subdivide {len(tf) / 1e3:.0f}k -> {peer_out / 1e3:.0f}k tris"
        label = f"{model.num_faces / 1e3:.0f}k -> {out_faces / 1e3:.0f}k quads"
        at_target = size >= 1_000_000
        rows += [
            row(
                f"sqrt2 step s=1, topology cached, {label}",
                out_faces / warm.median / 1e6,
                "M faces/s",
                spread=warm.spread,
                peer=peer_name,
                peer_figure=peer_rate,
                target=">= 4 M faces/s and faster than the peer at 1M" if at_target else "",
                met=(
                    out_faces / warm.median >= TARGET and out_faces / warm.median / 1e6 > peer_rate
                )
                if at_target
                else None,
            ),
            row(
                f"sqrt2 step s=1, topology built in the call, {label}",
                out_faces / cold.median / 1e6,
                "M faces/s",
                spread=cold.spread,
                peer=peer_name,
                peer_figure=peer_rate,
            ),
        ]
    return rows + run_memory(quick)


def _peak_memory(faces: int) -> dict:
    """Peak memory of one `sqrt2_step` (topology built in the call) over its outputs.

    Runs in a fresh interpreter (the kernels are compiled at import, so the first step
    is a warm one): the heap that building the input freed is handed back
    (``malloc_trim``: `grouping.keep_freed_pages` keeps it, and the step would reuse it
    unseen), the peak resident set is reset (``/proc/self/clear_refs``), and the step's
    peak above the resident set before it is compared with the bytes of the
    `Sqrt2Result` arrays. numba's allocations are invisible to tracemalloc, so the
    resident set is the measure.
    """
    code = f"""
import ctypes, json, re
from bench.bench_subdivide import _quad_box
from modellib.ops.subdivide import sqrt2_step
def status(key):
    text = open("/proc/self/status").read()
    return int(re.search(key + r":\\s+(\\d+) kB", text).group(1)) * 1024
m = _quad_box({faces})
args = (m.vertices, m.corners, m.offsets, m.diagonal)
ctypes.CDLL(None).malloc_trim(0)
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS")
r = sqrt2_step(*args)
peak = status("VmHWM") - base
out = sum(a.nbytes for a in (r.vertices, r.corners, r.offsets, r.parents, r.diagonal))
print(json.dumps({{"peak": peak, "out": out, "faces": m.num_faces}}))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    got = json.loads(done.stdout.strip().splitlines()[-1])
    ratio = got["peak"] / got["out"]
    return row(
        f"peak memory of a sqrt2 step, topology built in the call, {got['faces'] / 1e3:.0f}k quads"
        f" (peak above the resident set before it; outputs {got['out'] / 2**20:.0f} MiB)",
        ratio,
        "x its output arrays",
        spread=f"{got['peak'] / 2**20:.0f} MiB",
        target=f"<= {MEMORY_TARGET:g}x its output arrays at 1M",
        met=ratio <= MEMORY_TARGET,
    )


def run_memory(quick: bool = False) -> list[dict]:
    """The issue-19 memory row (1M faces; 100k in quick mode)."""
    return [_peak_memory(100_000 if quick else 1_000_000)]


if __name__ == "__main__":
    print_rows(run() + run_memory())
