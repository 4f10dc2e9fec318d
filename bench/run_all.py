"""Run every benchmark and write `bench/REPORT.md` (``python -m bench [--quick]``).

Each area module exposes ``run(quick) -> rows``; a row holds the figure, its
min–max spread, the peer measured in the same run, their ratio and the target.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import os
import platform
import time
from datetime import UTC, datetime
from pathlib import Path

AREAS = [
    ("Selection and connectivity", "bench.bench_select"),
    ("√2 subdivision", "bench.bench_subdivide"),
    ("Extrusion", "bench.bench_extrude"),
    ("Curve shaping", "bench.bench_shape"),
    ("Recipes", "bench.bench_recipes"),
    ("Self-intersection check", "bench.bench_intersect"),
    ("glTF export", "bench.bench_export"),
    ("Rig", "bench.bench_rig"),
    ("Service", "bench.bench_service"),
    ("Scale-out", "bench.bench_scaleout"),
]
PACKAGES = [
    "numpy",
    "numba",
    "scipy",
    "trimesh",
    "pygltflib",
    "fastapi",
    "uvicorn",
    "pydantic",
    "redis",
    "celery",
]
REPORT = Path(__file__).with_name("REPORT.md")
#: Heading of the report's hand-written tail (one-off measurements behind design
#: choices); a new run keeps it as it stands.
BY_HAND = "## Measured by hand"


def by_hand(report: Path) -> list[str]:
    """The hand-written tail of an existing report, from `BY_HAND` on (or nothing)."""
    text = report.read_text() if report.exists() else ""
    at = text.find(BY_HAND)
    return [] if at < 0 else ["", text[at:].rstrip("\n")]


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = ", ".join(f"{p} {importlib.metadata.version(p)}" for p in PACKAGES)
    date = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}; {versions}; {date}"


def _cell(value: object, digits: int = 4) -> str:
    if value is None or value == "":
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def table(rows: list[dict]) -> list[str]:
    out = [
        "| measurement | figure | spread | peer | peer figure | ratio | target | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        met = r.get("met")
        out.append(
            "| "
            + " | ".join(
                [
                    r["name"],
                    f"{_cell(r['figure'])} {r.get('unit', '')}",
                    _cell(r.get("spread")),
                    _cell(r.get("peer")),
                    _cell(r.get("peer_figure")),
                    _cell(r.get("ratio"), 3),
                    _cell(r.get("target")),
                    "–" if met is None else ("yes" if met else "**no**"),
                ]
            )
            + " |"
        )
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="small sizes, under 2 minutes")
    parser.add_argument("--only", nargs="*", help="run only these modules (e.g. bench_export)")
    parser.add_argument("--output", type=Path, default=REPORT)
    args = parser.parse_args(argv)
    lines = [
        "# procmod benchmark report",
        "",
        f"Machine: {machine_line()}",
        "",
        f"Mode: {'quick' if args.quick else 'full'}. Each figure is the median of several runs "
        "after a warm-up; the spread is min–max. Peers run in the same process and run.",
        "",
    ]
    started = time.perf_counter()
    for title, module_name in AREAS:
        if args.only and module_name.split(".")[-1] not in args.only:
            continue
        module = importlib.import_module(module_name)
        print(f"== {title}", flush=True)
        rows = module.run(quick=args.quick)
        for r in rows:
            print(f"   {r['name']}: {_cell(r['figure'])} {r.get('unit', '')}", flush=True)
        lines += [f"## {title}", "", *table(rows), ""]
    lines.append(f"Total benchmark time: {time.perf_counter() - started:.0f} s.")
    lines += by_hand(args.output)
    args.output.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
