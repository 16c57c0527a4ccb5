#!/usr/bin/env bash
# The test command: set up, lint, run the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
.venv/bin/ruff check .
.venv/bin/mypy  # sim/, worker/, service/, clients/ and cli/ (pyproject.toml [tool.mypy])
# One worker per core, a test file per worker: files share session fixtures (cells, servers) within a process.
workers=${MECO_TEST_WORKERS:-$(nproc)}
.venv/bin/python -m pytest -n "$workers" --dist loadfile "$@"
