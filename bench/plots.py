"""Log–log plots of time per face against faces, procmod beside its peers, from one run.

    python -m bench.plots [--json bench/peers-results.json] [--out bench/plots]

Reads the results `../shared/bench/run-peers.sh` writes (``bench/peers-results.json``:
``{"machine": {...}, "results": [row, ...]}``, a row holding ``step``, ``peer``,
``op``, ``status``, ``t_median`` seconds and ``out`` output faces, triangles or
region faces) and draws one PNG per kernel group into ``bench/plots/``: one line
per (peer, op), median seconds per output face against output faces. A flat line
is a cost per face that does not grow with the mesh. matplotlib is a bench-only
dependency (``pip install -e .[bench]``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: (step in the results, file name, title, what the x axis counts)
GROUPS = (
    ("1-subdivision", "subdivision.png", "One subdivision step on cube grids", "output faces"),
    ("2-extrusion", "extrusion.png", "Select + extrude the top k faces", "region faces k"),
    ("3-torso", "torso.png", "Algorithm 2 torso from a unit cube", "faces of the torso"),
    ("4-gltf", "gltf.png", "GLB with normals, written to a file", "triangles"),
)


def series(rows: list[dict], step: str) -> dict[str, tuple[list[int], list[float]]]:
    """``{"peer: op": (faces, seconds per face)}`` of the timed rows of ``step``, by size."""
    out: dict[str, tuple[list[int], list[float]]] = {}
    for row in sorted(rows, key=lambda r: r.get("out") or 0):
        if row["step"] != step or row.get("status") != "ok" or not row.get("out"):
            continue
        faces, per_face = out.setdefault(f"{row['peer']}: {row['op']}", ([], []))
        faces.append(int(row["out"]))
        per_face.append(row["t_median"] / row["out"])
    return out


def plot(results: dict, out_dir: Path) -> list[Path]:
    """Write one PNG per group of `GROUPS` that has rows; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    machine = results.get("machine", {})
    stamp = f"{machine.get('date', '?')}, {machine.get('nproc', '?')} cores, one run"
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for step, name, title, x_label in GROUPS:
        lines = series(results["results"], step)
        if not lines:
            continue
        fig, ax = plt.subplots(figsize=(8, 5.5), layout="constrained")
        for label, (faces, per_face) in sorted(lines.items()):
            ours = label.startswith("procmod")
            ax.plot(
                faces,
                [1e9 * t for t in per_face],
                marker="o",
                linewidth=2.8 if ours else 1.4,
                color="black" if ours else None,
                label=label if len(label) <= 70 else label[:67] + "...",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(x_label)
        ax.set_ylabel("median time per face (ns)")
        ax.set_title(f"{title}\n{stamp}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        path = out_dir / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, default=HERE / "peers-results.json")
    parser.add_argument("--out", type=Path, default=HERE / "plots")
    args = parser.parse_args()
    for path in plot(json.loads(args.json.read_text()), args.out):
        print(path)


if __name__ == "__main__":
    main()
