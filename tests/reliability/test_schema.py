"""Schemathesis against a real service: ST201, ST202 and ST205 clean.

The ``schemathesis`` command runs its coverage phase (every boundary, missing and
mistyped value, and unlisted method of each operation) against the
live ``/openapi.json`` with three checks: negative data is rejected (ST201),
positive data is accepted (ST202) and ``OPTIONS`` answers ``Allow`` with the
methods the schema declares (ST205). A schema-valid body may still be a 422
when a cross-field rule or a budget refuses it, which JSON Schema cannot state
(the 422 says which field), so 422 is allowed for positive data beside the
defaults; budgets are tight so that random parameters stay cheap.
"""

import shutil
import subprocess
import sys

import pytest

CONFIG = """
[checks.positive_data_acceptance]
expected-statuses = ["2xx", "3xx", "404", "422", "429", "503"]
"""
CHECKS = "negative_data_rejection,positive_data_acceptance,allow_header_conformance"


@pytest.mark.skipif(shutil.which("schemathesis") is None, reason="no schemathesis command")
def test_schemathesis_finds_no_st201_st202_st205(server, tmp_path):
    service = server(
        face_budget=20_000, build_cpu_seconds=1, request_timeout=5, max_client_builds=64
    )
    config = tmp_path / "schemathesis.toml"
    config.write_text(CONFIG)
    command = [
        shutil.which("schemathesis"),
        "--config-file", str(config),
        "run", f"{service.base}/openapi.json",
        "--checks", CHECKS,
        "--phases", "coverage",
        "--max-examples", "5",
        "--generation-deterministic",
        "--no-color",
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=240, check=False)
    report = done.stdout[-6000:] + done.stderr[-2000:]
    sys.stdout.write(report[-1500:])
    for code in ("ST201", "ST202", "ST205"):
        assert code not in report, report
    assert done.returncode == 0, report
