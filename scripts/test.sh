#!/usr/bin/env bash
# Set up a fresh machine for the test suite and run it: Debian's chromium for the
# browser tests and redis-server for the scale-out tests (tests/scaleout), each
# installed only when missing; the npm packages from the lockfile (glTF-Validator),
# the Python package with its test extra, then pytest. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v redis-server >/dev/null 2>&1 || missing+=(redis-server)  # tests/scaleout
if [ "${#missing[@]}" -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get update
  as_root apt-get install -y --no-install-recommends "${missing[@]}"
fi
npm ci --no-audit --no-fund
python3 -m pip install --quiet -e ".[test]"
python3 -m pytest "$@"
