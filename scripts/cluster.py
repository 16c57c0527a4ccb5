"""Run a command against the deployment shape on this machine, without Docker: PostgreSQL and Redis from
Debian's packages, the offline stand-in, `meco serve` and two `meco worker`s, all torn down afterwards.
`{url}` and `{key}` in the command are replaced by the service's URL and an admin key.

    .venv/bin/python scripts/cluster.py -- .venv/bin/meco bench --url {url} --key {key} --tasks 10 --warm 5
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from devtools.procs import MECO, service, standin, wait_http, worker  # noqa: E402
from devtools.servers import PostgresServer, RedisServer  # noqa: E402


def main(argv: list[str]) -> int:
    command = argv[argv.index("--") + 1:] if "--" in argv else argv
    with PostgresServer() as pg, RedisServer() as rd:
        llm, llm_url = standin()
        env = {"MECO_DATABASE_URL": pg.url, "MECO_REDIS_URL": rd.url, "MECO_LLM_BASE_URL": llm_url,
               "MECO_LLM_MODEL": "meco-standin", "MECO_DATA_DIR": tempfile.mkdtemp(prefix="meco-cluster-")}
        api, url = service(env)
        workers = [worker(env, f"w{i}", concurrency=1) for i in (1, 2)]
        try:
            key = subprocess.run([MECO, "keys", "create", "--role", "admin"], env=api.env, capture_output=True,
                                 text=True, check=True).stdout.split()[-1]
            wait_http(f"{url}/readyz", api)
            print(f"cluster: service {url}, PostgreSQL {pg.url.split('@')[-1]}, Redis {rd.url}, 2 workers",
                  file=sys.stderr, flush=True)
            return subprocess.run([a.format(url=url, key=key) for a in command], check=False).returncode
        finally:
            for w in workers:
                w.kill()
            api.stop()
            llm.stop()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
