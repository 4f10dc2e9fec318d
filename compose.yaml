# procmod past one machine: Redis, two service replicas, a Celery batch worker, and nginx
# in front as load balancer, caching the immutable /api/models/ URLs.
#
#   docker compose up --build                                  # http://localhost:8080
#   docker compose up --build --scale api=4 --scale worker=2   # more replicas and workers
#
# Every replica and worker reads the same PROCMOD_* settings (README, "Settings").
x-procmod: &procmod
  build: .
  environment:
    PROCMOD_REDIS_URL: redis://redis:6379/0
    PROCMOD_BUILD_WORKERS: "2"
  depends_on:
    redis:
      condition: service_healthy
  restart: unless-stopped

services:
  redis:
    image: redis:7-alpine
    # volatile-lru: only keys with a TTL (model bytes, locks) are evicted; key records and
    # the Celery queue have none, so they survive memory pressure (allkeys-lru would not)
    command: ["redis-server", "--maxmemory", "512mb", "--maxmemory-policy", "volatile-lru",
              "--save", "", "--appendonly", "no"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 2s
      retries: 10
    restart: unless-stopped

  api:
    <<: *procmod
    deploy:
      replicas: 2
    # no published port: nginx is the way in

  worker:
    <<: *procmod
    command: ["python", "-m", "service", "worker"]
    healthcheck:
      disable: true
    deploy:
      replicas: 1

  nginx:
    image: nginx:1.27-alpine
    volumes:
      - ./deploy/nginx.conf:/etc/nginx/nginx.conf:ro
    ports:
      - "8080:80"
    depends_on:
      - api
    restart: unless-stopped
