"""Memory stays bounded under mixed load: the process tree under the cache plus a cap per worker.

A real service process (two process workers, a 64 MiB cache, workers retired past
`WORKER_CAP` resident after a build) takes `SECONDS` of mixed load from four
clients: distinct builds of every recipe in random formats (some large: egg
humans with smoothing, many-legged Luggage), GETs and HEADs of the content
addresses, and refused requests. Afterwards the resident memory of the whole
process tree (service, forkserver, workers) must be under its size at startup
plus the cache plus `WORKER_CAP` per worker. (The issue asks for 2 minutes; 60 s
keeps the suite short and already recycles workers.)
"""

import random
import threading
import time

import httpx
from processes import metric, tree_rss

SECONDS = 60
CACHE = 64 * 2**20
WORKER_CAP = 400 * 2**20
WORKERS = 2
FORMATS = ["glb", "obj", "stl", "ply", "usdz", "gltf"]


def body(rng: random.Random) -> tuple[str, dict]:
    pick = rng.random()
    if pick < 0.25:
        return "egg_human", {"levels": rng.choice([8, 9, 10]), "smooth_levels": rng.choice([1, 2])}
    if pick < 0.5:
        legs = rng.choice([8, 16, 32, 48])
        return "luggage", {"num_legs": legs, "leg_length": rng.uniform(0.1, 1)}
    if pick < 0.7:
        return "human", {"height": rng.uniform(1.5, 2.0), "smooth_levels": rng.choice([1, 2, 3])}
    if pick < 0.85:
        return "table", {"height": rng.uniform(0.5, 1.0)}
    return "chair", {"seat_height": rng.uniform(0.35, 0.55)}


def load(base: str, seed: int, until: float, seen: list[str], statuses: list[int]) -> None:
    rng = random.Random(seed)
    with httpx.Client(base_url=base, timeout=60) as http:
        while time.monotonic() < until:
            roll = rng.random()
            try:
                if roll < 0.5 or not seen:
                    name, values = body(rng)
                    reply = http.post(
                        f"/api/recipes/{name}/model", json=values,
                        params={"format": rng.choice(FORMATS)},
                    )  # fmt: skip
                    if reply.status_code == 200:
                        seen.append(reply.headers["content-location"])
                elif roll < 0.8:
                    reply = http.get(rng.choice(seen))
                elif roll < 0.9:
                    reply = http.head(rng.choice(seen))
                else:
                    reply = http.post("/api/recipes/human/model", json={"height": "tall"})
            except httpx.HTTPError:
                continue
            statuses.append(reply.status_code)


def test_the_process_tree_stays_under_cache_plus_worker_caps(server):
    service = server(
        build_pool="process",
        build_workers=WORKERS,
        cache_bytes=CACHE,
        worker_max_rss=WORKER_CAP,
        max_client_builds=16,
    )
    time.sleep(3)  # the pool has warmed up
    base = tree_rss(service.proc.pid)
    seen: list[str] = []
    statuses: list[int] = []
    until = time.monotonic() + SECONDS
    clients = [
        threading.Thread(target=load, args=(service.base, seed, until, seen, statuses))
        for seed in range(4)
    ]
    peak = 0
    for thread in clients:
        thread.start()
    while any(thread.is_alive() for thread in clients):
        peak = max(peak, tree_rss(service.proc.pid))
        time.sleep(1)
    after = tree_rss(service.proc.pid)
    bound = base + CACHE + WORKERS * WORKER_CAP
    text = service.metrics()
    print(
        f"tree RSS: {base / 2**20:.0f} MiB at start, peak {peak / 2**20:.0f} MiB, "
        f"{after / 2**20:.0f} MiB after {SECONDS} s (bound {bound / 2**20:.0f} MiB); "
        f"{len(statuses)} requests, {metric(text, 'procmod_builds_total'):.0f} builds, "
        f"{metric(text, 'procmod_pool_generations_total'):.0f} pools retired"
    )
    assert statuses and all(status < 500 or status == 503 for status in statuses), statuses
    assert statuses.count(200) > 50
    assert after < bound
