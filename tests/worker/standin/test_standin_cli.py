"""`meco standin-llm` serves the stand-in until stopped, logging one line per request."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import httpx

from worker.process import free_port

MECO = shutil.which("meco") or str(Path(sys.executable).with_name("meco"))


def test_standin_llm_command_serves_models_and_logs_requests() -> None:
    port = free_port()
    proc = subprocess.Popen([MECO, "standin-llm", "--port", str(port), "--seed", "5", "--error-rate", "0"],
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                models = httpx.get(f"http://127.0.0.1:{port}/v1/models", timeout=1)
                break
            except httpx.TransportError:
                assert proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.1)
        assert models.status_code == 200 and models.json()["object"] == "list"
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=10)
    assert f"http://127.0.0.1:{port}/v1" in err
    assert "GET /v1/models 200" in err
