"""Benchmarks: each module has ``run(quick) -> rows``; `bench.run_all` gathers them."""
