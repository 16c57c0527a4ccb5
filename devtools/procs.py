"""The service's own processes for the tests: `meco serve`, `meco worker`, the stand-in, each a real
subprocess in its own session (so a test can SIGKILL it with its children), logging to a file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

from devtools.servers import free_port

MECO = str(Path(sys.executable).with_name("meco"))


class Proc:
    def __init__(self, name: str, argv: list[str], env: dict[str, str]) -> None:
        self.name, self.argv = name, argv
        self.env = {**os.environ, "MUJOCO_GL": "egl", **env}
        self.log = Path(tempfile.mkdtemp(prefix=f"meco-{name}-")) / "log.txt"
        self.p: subprocess.Popen | None = None

    def start(self) -> Proc:
        out = self.log.open("ab")
        self.p = subprocess.Popen(self.argv, env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                  start_new_session=True)
        out.close()
        return self

    def tail(self, lines: int = 40) -> str:
        text = self.log.read_text(errors="replace") if self.log.exists() else ""
        return f"--- {self.name} log ---\n" + "\n".join(text.splitlines()[-lines:])

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Signal the whole process group (a Celery worker and its pool children)."""
        if self.p is not None and self.p.poll() is None:
            os.killpg(self.p.pid, sig)
            try:
                self.p.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(10)

    def stop(self) -> None:
        self.kill(signal.SIGTERM)


def wait_http(url: str, proc: Proc, timeout: float = 120, ok=(200,)) -> None:  # noqa: ANN001
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.p is not None and proc.p.poll() is not None:
            raise RuntimeError(f"{proc.name} exited with {proc.p.returncode}\n{proc.tail()}")
        try:
            if httpx.get(url, timeout=3).status_code in ok:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    raise RuntimeError(f"{url} not ready after {timeout} s\n{proc.tail()}")


def standin(error_rate: float | None = None, fix_rate: float | None = None) -> tuple[Proc, str]:
    port = free_port()
    argv = [MECO, "standin-llm", "--port", str(port)]
    if error_rate is not None:
        argv += ["--error-rate", str(error_rate)]
    if fix_rate is not None:
        argv += ["--fix-rate", str(fix_rate)]
    proc = Proc("standin", argv, {}).start()
    wait_http(f"http://127.0.0.1:{port}/v1/models", proc, ok=(200, 404, 405))
    return proc, f"http://127.0.0.1:{port}/v1"


def admin_key(log: str) -> str:
    """The admin key a first start prints once."""
    return log.split("created an admin API key (shown once): ")[1].split()[0]


def service(env: dict[str, str]) -> tuple[Proc, str]:
    port = free_port()
    proc = Proc("serve", [MECO, "serve", "--port", str(port), "--log-level", "warning"], env).start()
    url = f"http://127.0.0.1:{port}"
    wait_http(f"{url}/healthz", proc)
    return proc, url


def worker(env: dict[str, str], name: str, concurrency: int = 1) -> Proc:
    return Proc(name, [MECO, "worker", "--concurrency", str(concurrency), "--name", f"{name}@%h",
                       "--log-level", "info"], env).start()


def wait_status(http: httpx.Client, task_id: str, until: tuple[str, ...] = ("succeeded", "failed"),
                timeout: float = 300) -> dict:
    """Poll GET /v1/tasks/{id} until its status is one of `until`; returns the task."""
    deadline = time.monotonic() + timeout
    while (task := http.get(f"/v1/tasks/{task_id}").json())["status"] not in until:
        assert time.monotonic() < deadline, f"task {task_id} still {task['status']} after {timeout} s"
        time.sleep(0.1)
    return task
