"""The service under load: cache hits against nginx on the same bytes, misses, memory.

A uvicorn server (``python -m service``, one worker) runs on 127.0.0.1 in its
own process; wrk, in another, measures throughput and p50/p99 latency of cache
hits on the default model's GLB at 1 and 64 connections, both as the viewer's
``POST /api/recipes/<name>/model`` and as the content-addressed ``GET
/api/models/<key>.glb``. The peer is nginx (one worker, like the service)
serving the same GLB bytes as a static file, in the same run; each figure is
the median of interleaved rounds (nginx, GET, POST), so load from elsewhere on
the machine falls on all of them alike. Also: cold-miss
latency, peak RSS after 100 distinct default-size builds, and hit throughput
while builds run in a thread pool versus a process pool.
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

from modellib import recipes

from .timing import print_rows, row

ROOT = Path(__file__).resolve().parents[1]
WRK = "/usr/bin/wrk"
NGINX = "/usr/sbin/nginx"
CACHE_BYTES = 256 * 2**20
HIT_SHARE_TARGET = 0.6  # of nginx's throughput at 64 connections (issue 19)
P99_TARGET_MS = 30.0
POST_SCRIPT = """wrk.method = "POST"
wrk.body = "{}"
wrk.headers["Content-Type"] = "application/json"
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def service(**settings: object) -> Iterator[tuple[str, int]]:
    """Run ``python -m service`` on a free loopback port; yields (base URL, pid)."""
    port = _free_port()
    env = {**os.environ, **{f"PROCMOD_{k.upper()}": str(v) for k, v in settings.items()}}
    cmd = [sys.executable, "-m", "service", "--host", "127.0.0.1", "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the service did not start")
            time.sleep(0.1)
        yield base, proc.pid
    finally:
        proc.terminate()
        proc.wait(timeout=30)


@contextmanager
def nginx(body: bytes) -> Iterator[str]:
    """nginx (one worker, foreground) serving ``body`` as a static .glb; yields its URL."""
    port = _free_port()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        os.chmod(root, 0o755)
        (root / "www").mkdir(mode=0o755)
        (root / "www" / "model.glb").write_bytes(body)
        (root / "www" / "model.glb").chmod(0o644)
        temp_paths = "\n".join(
            f"    {kind}_temp_path {root}/{kind};"
            for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi")
        )
        (root / "nginx.conf").write_text(
            f"""worker_processes 1;
daemon off;
pid {root}/nginx.pid;
error_log {root}/error.log;
events {{ worker_connections 1024; }}
http {{
    access_log off;
    sendfile on;
    tcp_nopush on;
    types {{ model/gltf-binary glb; }}
{temp_paths}
    server {{
        listen 127.0.0.1:{port};
        root {root}/www;
    }}
}}
"""
        )
        proc = subprocess.Popen([NGINX, "-c", str(root / "nginx.conf"), "-p", str(root)])
        url = f"http://127.0.0.1:{port}/model.glb"
        try:
            deadline = time.monotonic() + 10
            while True:
                try:
                    if httpx.get(url, timeout=1).content == body:
                        break
                except httpx.TransportError:
                    pass
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("nginx did not start")
                time.sleep(0.05)
            yield url
        finally:
            proc.terminate()
            proc.wait(timeout=10)


_UNITS = {"us": 1e-3, "ms": 1.0, "s": 1e3}


def wrk(url: str, connections: int, seconds: float, post: bool = False) -> dict[str, float]:
    """Requests/s and p50/p99 latency (ms) from wrk; raises if any response was not 2xx/3xx."""
    with tempfile.NamedTemporaryFile("w", suffix=".lua") as script:
        script.write(POST_SCRIPT if post else "")
        script.flush()
        cmd = [WRK, f"-t{min(connections, 2)}", f"-c{connections}", f"-d{seconds}s"]
        cmd += ["--latency", "-s", script.name, url]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    if "Non-2xx or 3xx responses" in out or "Socket errors" in out:
        raise RuntimeError(f"wrk saw errors:\n{out}")
    latency = {
        int(p): float(v) * _UNITS[u]
        for p, v, u in re.findall(r"^\s+(\d+)%\s+([\d.]+)(us|ms|s)", out, re.M)
    }
    rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))
    return {"rps": rps, "p50": latency[50], "p99": latency[99]}


def _median(runs: list[dict[str, float]]) -> dict:
    """Per-figure medians over wrk runs, with the throughput's spread."""
    middle = {k: sorted(r[k] for r in runs)[len(runs) // 2] for k in runs[0]}
    rates = sorted(r["rps"] for r in runs)
    return {**middle, "spread": f"{rates[0]:.0f}–{rates[-1]:.0f} req/s" if len(runs) > 1 else ""}


def _varied_bodies(recipe: recipes.Recipe, count: int) -> list[dict]:
    """``count`` distinct parameter sets that nudge one length, so sizes stay the default's."""
    props = recipe.Params.model_json_schema()["properties"]
    name, prop = next(
        (k, p)
        for k, p in props.items()
        if p.get("type") == "number" and p["minimum"] < p["default"] < p["maximum"]
    )
    step = (prop["maximum"] - prop["default"]) / (10 * count)
    return [{name: prop["default"] + (i + 1) * step} for i in range(count)]


def _peak_rss_mib(pid: int) -> tuple[float, float, int]:
    """Peak resident set (VmHWM, MiB) of ``pid``, the sum over it and all its descendants
    (an upper bound: shared pages count once per process), and their number."""
    pids, todo = [], [pid]
    while todo:
        p = todo.pop()
        pids.append(p)
        for children in Path(f"/proc/{p}/task").glob("*/children"):
            todo += [int(c) for c in children.read_text().split()]
    peaks = [
        int(re.search(r"VmHWM:\s+(\d+) kB", Path(f"/proc/{p}/status").read_text()).group(1))
        for p in pids
    ]
    return peaks[0] / 1024, sum(peaks) / 1024, len(pids)


def _hits_during_builds(
    pool: str, recipe: recipes.Recipe, seconds: float
) -> tuple[dict[str, float], int]:
    """wrk on a cached GET at 64 connections while two clients keep builds running."""
    with service(cache_bytes=CACHE_BYTES, build_pool=pool, build_workers=2) as (base, _):
        first = httpx.post(f"{base}/api/recipes/{recipe.name}/model", json={}, timeout=120)
        location = base + first.headers["content-location"]
        bodies = iter(_varied_bodies(recipe, 10_000))
        lock = threading.Lock()
        stop = threading.Event()
        built = 0

        def keep_building() -> None:
            nonlocal built
            with httpx.Client(timeout=120) as client:
                while not stop.is_set():
                    with lock:
                        body = next(bodies)
                    client.post(f"{base}/api/recipes/{recipe.name}/model", json=body)
                    with lock:
                        built += 1

        builders = [threading.Thread(target=keep_building) for _ in range(2)]
        for t in builders:
            t.start()
        try:
            result = wrk(location, 64, seconds)
        finally:
            stop.set()
            for t in builders:
                t.join()
        return result, built


def run(quick: bool = False) -> list[dict]:
    name = "human" if "human" in recipes.names() else recipes.names()[0]
    recipe = recipes.get(name)
    seconds, rounds = (3, 1) if quick else (5, 3)
    rows: list[dict] = []
    with service(cache_bytes=CACHE_BYTES) as (base, pid):
        post_url = f"{base}/api/recipes/{name}/model"
        first = httpx.post(post_url, json={}, timeout=120)
        first.raise_for_status()
        body = first.content
        get_url = base + first.headers["content-location"]
        label = f"default {name} GLB ({len(body) / 1e3:.0f} kB)"
        with nginx(body) as static_url:
            for connections in (1, 64):
                runs: dict[str, list[dict[str, float]]] = {"nginx": [], "GET": [], "POST": []}
                for _ in range(rounds):  # interleaved, so load from elsewhere hits all alike
                    runs["nginx"].append(wrk(static_url, connections, seconds))
                    runs["GET"].append(wrk(get_url, connections, seconds))
                    runs["POST"].append(wrk(post_url, connections, seconds, post=True))
                peer = _median(runs["nginx"])
                peer_name = f"nginx static, {connections} conn"
                for method in ("GET", "POST"):
                    hit = _median(runs[method])
                    what = f"hit {method} {label}, {connections} conn"
                    loaded = connections == 64
                    rows += [
                        row(
                            f"{what}: throughput",
                            hit["rps"],
                            "req/s",
                            spread=hit["spread"],
                            peer=peer_name,
                            peer_figure=peer["rps"],
                            target=f">= {HIT_SHARE_TARGET:.0%} of nginx" if loaded else "",
                            met=hit["rps"] >= HIT_SHARE_TARGET * peer["rps"] if loaded else None,
                        ),
                        row(
                            f"{what}: p50",
                            hit["p50"],
                            "ms",
                            peer=peer_name,
                            peer_figure=peer["p50"],
                        ),
                        row(
                            f"{what}: p99",
                            hit["p99"],
                            "ms",
                            peer=peer_name,
                            peer_figure=peer["p99"],
                            target=f"< {P99_TARGET_MS:.0f} ms" if loaded else "",
                            met=hit["p99"] < P99_TARGET_MS if loaded else None,
                        ),
                    ]

        misses, builds, encodes = [], [], []
        with httpx.Client(timeout=120) as client:
            for body_params in _varied_bodies(recipe, 99):  # with the default: 100 models
                start = time.perf_counter()
                response = client.post(post_url, json=body_params)
                misses.append((time.perf_counter() - start) * 1e3)
                response.raise_for_status()
                assert response.headers["x-cache"] == "miss"
                timing = dict(re.findall(r"(\w+);dur=([\d.]+)", response.headers["server-timing"]))
                builds.append(float(timing["build"]))
                encodes.append(float(timing["encode"]))
                cached = len(response.content)
        misses.sort()
        rows.append(
            row(
                f"cold miss {name} at default size (median of 99)",
                misses[49],
                "ms",
                spread=f"{misses[0]:.0f}–{misses[-1]:.0f} ms",
                peer="server build + encode (Server-Timing)",
                peer_figure=sorted(builds)[49] + sorted(encodes)[49],
            )
        )
        glb_mib = cached * 100 / 2**20
        main, total, processes = _peak_rss_mib(pid)
        rows += [
            row(
                f"peak RSS of the server process after 100 distinct {name} builds "
                f"({glb_mib:.0f} MiB of GLB cached)",
                main,
                "MiB",
                peer="cache_bytes setting",
                peer_figure=CACHE_BYTES / 2**20,
            ),
            row(
                f"summed peak RSS of all {processes} service processes (server, forkserver, "
                "pool workers)",
                total,
                "MiB",
            ),
        ]

    pools = {pool: _hits_during_builds(pool, recipe, seconds) for pool in ("thread", "process")}
    for pool, other in (("thread", "process"), ("process", "thread")):
        (result, built), (peer, _) = pools[pool], pools[other]
        what = f"hit GET 64 conn while 2 clients build ({pool} pool, {built} builds)"
        rows += [
            row(
                f"{what}: throughput",
                result["rps"],
                "req/s",
                peer=f"{other} pool",
                peer_figure=peer["rps"],
            ),
            row(f"{what}: p99", result["p99"], "ms", peer=f"{other} pool", peer_figure=peer["p99"]),
        ]
    return rows


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="one 3 s round instead of three 5 s")
    print_rows(run(parser.parse_args().quick))
