"""compose.yaml: Redis (volatile-lru), two replicas, a worker and nginx caching the models."""

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


def test_compose_runs_redis_two_replicas_a_worker_and_nginx():
    services = yaml.safe_load((ROOT / "compose.yaml").read_text())["services"]
    assert set(services) == {"redis", "api", "worker", "nginx"}
    redis = " ".join(services["redis"]["command"])
    assert "--maxmemory-policy volatile-lru" in redis and "--maxmemory" in redis
    assert services["api"]["deploy"]["replicas"] == 2
    for name in ("api", "worker"):
        assert services[name]["environment"]["PROCMOD_REDIS_URL"] == "redis://redis:6379/0"
    assert services["worker"]["command"] == ["python", "-m", "service", "worker"]
    assert any("deploy/nginx.conf" in volume for volume in services["nginx"]["volumes"])


def test_nginx_balances_the_replicas_and_caches_only_content_addresses(tmp_path):
    text = (ROOT / "deploy" / "nginx.conf").read_text()
    models = text.split("location /api/models/", 1)[1].split("location /", 1)[0]
    assert "proxy_cache models" in models and "proxy_cache" not in text.split("location / {")[1]
    nginx = shutil.which("nginx") or shutil.which("nginx", path="/usr/sbin")
    if nginx is None:
        pytest.skip("nginx is not installed: the syntax check needs it")
    config = tmp_path / "nginx.conf"
    config.write_text(text.replace("/var/cache/nginx/models", str(tmp_path / "cache")))
    (tmp_path / "logs").mkdir()
    run = subprocess.run(
        [nginx, "-t", "-c", str(config), "-p", str(tmp_path), "-e", str(tmp_path / "logs/e.log")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert run.returncode == 0, run.stderr
