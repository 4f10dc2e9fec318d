"""procmod's web service: FastAPI routes that build, cache and serve recipe models.

Start it with ``procmod serve`` or ``python -m service``; the app comes from
`service.app.create_app`. Modules import only downwards, in this order:

- ``cli``, ``__main__``: the ``procmod`` console script (the library's commands plus ``serve``)
- ``app``: the application factory (routers, middleware, handlers, static mount);
  ``server``: uvicorn's side of slow clients (a deadline on request headers);
  ``probe``: the health probe and the serving flags (no library import, so a probe is cheap)
- ``routes``, ``fastpath``, ``methods``: parse requests (typed routes; cache-hit
  middleware; HEAD, OPTIONS and 405 with Allow on the API's paths)
- ``deps``: what routes take from a request (the service, the format)
- ``responses``: the HTTP side, `ModelService` (the one hit path, 304s, cached entries)
- ``batches``: batch jobs, API side (plans, Celery or the local pool, status)
- ``worker``: the Celery app and its task, and the batch record it writes
- ``flight``: `Tiers` (what a memory miss goes through) and the cross-replica `Flight`
- ``store``: the local folder and Redis tiers, their records, the circuit breaker
- ``builds``: the build side, `Builder` (estimates, admission, worker pool), `build_model`
  and `export_model` (one build per key, frozen, encoded per format)
- ``admission``, ``pool``: the bounded build queue (429s, per-client share, abandoned
  builds dropped) and the healing, recycled, CPU-bounded worker pool
- ``cache``, ``config``, ``errors``, ``limits``: the byte LRU, settings, exceptions and
  their answers, request-size and media-type limits
- ``metrics``: the Prometheus figures every layer counts into
"""
