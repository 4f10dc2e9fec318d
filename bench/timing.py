"""Repeatable timing: the median of several runs after a warm-up, with the spread."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Timing:
    """Seconds per call: median and the min–max spread over ``runs`` runs."""

    median: float
    low: float
    high: float
    runs: int

    @property
    def spread(self) -> str:
        return f"{self.low * 1e3:.1f}–{self.high * 1e3:.1f} ms"


def measure(
    fn: Callable[[], Any], *, runs: int = 5, warmup: int = 1, setup: Callable[[], Any] | None = None
) -> Timing:
    """Time ``fn()`` ``runs`` times after ``warmup`` untimed calls.

    ``setup``, when given, runs untimed before every call and its result is passed to ``fn``.
    """

    def once() -> float:
        arg = setup() if setup is not None else None
        start = time.perf_counter()
        fn(arg) if setup is not None else fn()  # type: ignore[call-arg]
        return time.perf_counter() - start

    for _ in range(warmup):
        once()
    samples = sorted(once() for _ in range(runs))
    mid = len(samples) // 2
    median = samples[mid] if len(samples) % 2 else (samples[mid - 1] + samples[mid]) / 2
    return Timing(median, samples[0], samples[-1], runs)


def measure_interleaved(
    cases: list[tuple[Callable[..., Any], Callable[[], Any] | None]], *, runs: int = 5
) -> list[Timing]:
    """`measure` several ``(fn, setup)`` cases round-robin, after one warm-up round.

    Interleaving spreads a busy machine's slow spells over every case alike.
    """
    samples: list[list[float]] = [[] for _ in cases]
    for round_ in range(runs + 1):
        for (fn, setup), out in zip(cases, samples, strict=True):
            arg = setup() if setup is not None else None
            start = time.perf_counter()
            fn(arg) if setup is not None else fn()
            if round_:
                out.append(time.perf_counter() - start)
    timings = []
    for s in samples:
        s.sort()
        mid = len(s) // 2
        median = s[mid] if len(s) % 2 else (s[mid - 1] + s[mid]) / 2
        timings.append(Timing(median, s[0], s[-1], runs))
    return timings


def row(
    name: str,
    figure: float,
    unit: str,
    *,
    target: str = "",
    met: bool | None = None,
    peer: str = "",
    peer_figure: float | None = None,
    spread: str = "",
) -> dict:
    """One report row; ``ratio`` is figure / peer_figure when a peer was measured."""
    return {
        "name": name,
        "figure": figure,
        "unit": unit,
        "spread": spread,
        "peer": peer,
        "peer_figure": peer_figure,
        "ratio": (figure / peer_figure) if peer_figure else None,
        "target": target,
        "met": met,
    }


def print_rows(rows: list[dict]) -> None:
    """Print rows as a plain table."""
    for r in rows:
        peer = f" | {r['peer']}: {r['peer_figure']:.4g}" if r["peer_figure"] is not None else ""
        ratio = f" (x{r['ratio']:.2f})" if r["ratio"] is not None else ""
        status = "" if r["met"] is None else (" MET" if r["met"] else " NOT MET")
        print(
            f"{r['name']}: {r['figure']:.4g} {r['unit']} [{r['spread']}]{peer}{ratio} "
            f"target {r['target'] or '-'}{status}"
        )
