"""Real server processes for tests, started from Debian's binaries (see scripts/setup.sh).

Each server listens on a free TCP port on 127.0.0.1, keeps its data and logs in its own temporary
directory and removes both on ``stop()`` (which is safe to call twice). Nothing writes to the test's
stdout: every process logs to a file in its temporary directory, and startup errors quote its tail.

    with RedisServer() as redis_server, PostgresServer() as pg:
        use(redis_server.url, pg.url)
"""

from __future__ import annotations

import atexit
import glob
import os
import pwd
import shlex
import shutil
import signal
import stat
import subprocess
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Self

from worker.process import free_port

if TYPE_CHECKING:
    import psycopg

REDIS_SERVER = "/usr/bin/redis-server"
POSTGRES_GLOB = "/usr/lib/postgresql/*/bin"
POSTGRES_OS_USER = "postgres"


class ServerError(RuntimeError):
    """A test server (or Chromium) failed to start, answer or finish in time."""




def _tail(*paths: Path, lines: int = 30) -> str:
    """The last lines of each existing log file, labelled, for error messages."""
    parts = []
    for path in paths:
        try:
            text = path.read_text(errors="replace")
        except OSError:
            continue
        last = "\n".join(text.splitlines()[-lines:])
        parts.append(f"--- {path} (last {lines} lines) ---\n{last}")
    return "\n".join(parts) if parts else "(no log output)"


def _clean_env() -> dict[str, str]:
    """The current environment without PG* variables, so a CI's PGHOST/PGPORT cannot leak into our servers."""
    return {k: v for k, v in os.environ.items() if not k.startswith("PG")}


class _Server:
    """Shared context-manager and at-exit plumbing; subclasses implement start() and stop()."""

    def start(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()


class RedisServer(_Server):
    """A throwaway redis-server without persistence (``--save "" --appendonly no``)."""

    def __init__(self, port: int | None = None, timeout: float = 10.0) -> None:
        self.port = port
        self.timeout = timeout
        self.tmpdir: Path | None = None
        self._proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        """``redis://127.0.0.1:PORT/0``."""
        if self.port is None:
            raise ServerError("RedisServer has no port yet: call start() first")
        return f"redis://127.0.0.1:{self.port}/0"

    @property
    def log_path(self) -> Path:
        """The server's log file (appended to across restarts)."""
        assert self.tmpdir is not None, "not started"
        return self.tmpdir / "redis.log"

    def start(self) -> None:
        """Start the server (a new temp dir and, unless one was given, a new free port) and wait for PING."""
        if self._proc is not None:
            return
        if not os.access(REDIS_SERVER, os.X_OK):
            raise ServerError(f"{REDIS_SERVER} not found: install the Debian package redis-server (scripts/setup.sh)")
        if self.tmpdir is None:
            self.tmpdir = Path(tempfile.mkdtemp(prefix="meco-redis-"))
        if self.port is None:
            self.port = free_port()
        atexit.register(self.stop)
        try:
            self._spawn()
        except BaseException:
            self.stop()
            raise

    def _spawn(self) -> None:
        """Run redis-server in self.tmpdir on self.port and wait until it answers PING."""
        assert self.tmpdir is not None and self.port is not None
        args = [
            REDIS_SERVER,
            "--bind", "127.0.0.1",
            "--port", str(self.port),
            "--dir", str(self.tmpdir),
            "--save", "",
            "--appendonly", "no",
            "--daemonize", "no",
            "--logfile", "",  # stdout, which is the log file below
        ]  # fmt: skip
        with open(self.log_path, "ab") as log:
            self._proc = subprocess.Popen(
                args, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
        self._wait_ready()

    def _wait_ready(self) -> None:
        """Poll PING until it answers, the process dies or the timeout passes."""
        import redis

        assert self._proc is not None
        client = redis.Redis.from_url(self.url, socket_connect_timeout=0.5, socket_timeout=0.5)
        deadline = time.monotonic() + self.timeout
        try:
            while True:
                if self._proc.poll() is not None:
                    raise ServerError(
                        f"redis-server exited with code {self._proc.returncode} on port {self.port}\n"
                        + _tail(self.log_path)
                    )
                try:
                    if client.ping():
                        return
                except redis.exceptions.ConnectionError:  # also covers BusyLoadingError
                    pass
                if time.monotonic() > deadline:
                    self._kill()
                    raise ServerError(
                        f"redis-server did not answer PING on port {self.port} within {self.timeout:g} s\n"
                        + _tail(self.log_path)
                    )
                time.sleep(0.05)
        finally:
            client.close()

    def _kill(self) -> None:
        """Terminate the process (SIGTERM, then SIGKILL after 5 s) and forget it."""
        proc, self._proc = self._proc, None
        if proc is None or proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

    def restart(self, empty: bool = True) -> None:
        """Stop the process and start a new one on the same port and URL.

        ``empty=True`` (the default) brings it back with no keys, like a crashed cache; ``empty=False``
        SAVEs a snapshot first, which the new process loads, like a graceful restart with persistence.
        """
        if self._proc is None:
            raise ServerError("RedisServer.restart() before start()")
        assert self.tmpdir is not None
        if not empty:
            import redis

            with redis.Redis.from_url(self.url, socket_timeout=self.timeout) as client:
                client.save()
        self._kill()
        if empty:
            (self.tmpdir / "dump.rdb").unlink(missing_ok=True)
        self._spawn()

    def stop(self) -> None:
        """Stop the process and delete the temp dir (a no-op when already stopped)."""
        self._kill()
        atexit.unregister(self.stop)
        if self.tmpdir is not None:
            shutil.rmtree(self.tmpdir, ignore_errors=True)
            self.tmpdir = None


def _postgres_bindir() -> Path:
    """The bin directory of the highest PostgreSQL version under /usr/lib/postgresql."""

    def version(bindir: str) -> tuple[int, ...]:
        name = Path(bindir).parent.name
        return tuple(int(p) for p in name.split(".") if p.isdigit())

    found = [d for d in glob.glob(POSTGRES_GLOB) if os.access(os.path.join(d, "initdb"), os.X_OK)]
    if not found:
        raise ServerError(
            f"no PostgreSQL binaries under {POSTGRES_GLOB}: install the Debian package postgresql (scripts/setup.sh)"
        )
    return Path(max(found, key=version))


def _traversable_by_others(path: Path) -> bool:
    """Whether every directory from / down to path can be entered by any user (o+x)."""
    path = path.resolve()
    return all(os.stat(p).st_mode & stat.S_IXOTH for p in [path, *path.parents])


class PostgresServer(_Server):
    """A throwaway PostgreSQL cluster with role ``meco`` (password ``meco``) owning database ``meco``.

    initdb and pg_ctl refuse to run as root, so under uid 0 they run as the ``postgres`` system user
    (``runuser -u postgres --``) on a temp dir chowned to it; otherwise they run as the current user.
    """

    def __init__(
        self,
        port: int | None = None,
        timeout: float = 30.0,
        user: str = "meco",
        password: str = "meco",
        database: str = "meco",
    ) -> None:
        self.port = port
        self.timeout = timeout
        self.user = user
        self.password = password
        self.database = database
        self.tmpdir: Path | None = None
        self._running = False
        self._bindir: Path | None = None
        self._as_root = os.geteuid() == 0
        self._runuser = shutil.which("runuser") or next(
            (p for p in ("/usr/sbin/runuser", "/sbin/runuser") if os.access(p, os.X_OK)), None
        )

    @property
    def url(self) -> str:
        """SQLAlchemy URL ``postgresql+psycopg://meco:meco@127.0.0.1:PORT/meco``."""
        if self.port is None:
            raise ServerError("PostgresServer has no port yet: call start() first")
        return f"postgresql+psycopg://{self.user}:{self.password}@127.0.0.1:{self.port}/{self.database}"

    @property
    def data_dir(self) -> Path:
        """The cluster's data directory."""
        assert self.tmpdir is not None, "not started"
        return self.tmpdir / "data"

    @property
    def log_path(self) -> Path:
        """The postmaster's log file."""
        assert self.tmpdir is not None, "not started"
        return self.tmpdir / "postgres.log"

    def _tool_log(self, name: str) -> Path:
        """The log file of one PostgreSQL tool (initdb.log, pg_ctl.log), appended to per run."""
        assert self.tmpdir is not None
        return self.tmpdir / f"{name}.log"

    def _run_tool(self, name: str, *args: str, timeout: float) -> subprocess.CompletedProcess[bytes]:
        """Run a PostgreSQL binary (as the postgres user when we are root), logging to NAME.log."""
        assert self._bindir is not None and self.tmpdir is not None
        prefix = [str(self._runuser), "-u", POSTGRES_OS_USER, "--"] if self._as_root else []
        with open(self._tool_log(name), "ab") as log:
            log.write(f"$ {name} {shlex.join(args)}\n".encode())
            log.flush()
            return subprocess.run(
                [*prefix, str(self._bindir / name), *args],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                cwd=self.tmpdir,
                env=_clean_env(),
                timeout=timeout,
                check=False,
            )

    def _make_tmpdir(self) -> Path:
        """A private temp dir that, under root, belongs to the postgres user and is reachable by it."""
        base = Path(tempfile.gettempdir())
        if self._as_root and not _traversable_by_others(base):
            base = Path("/tmp")  # e.g. TMPDIR=/root/tmp: the postgres user could not get in
        tmp = Path(tempfile.mkdtemp(prefix="meco-pg-", dir=base))
        (tmp / "sock").mkdir()
        if self._as_root:
            if self._runuser is None:
                shutil.rmtree(tmp, ignore_errors=True)
                raise ServerError("runuser (util-linux) is needed to run initdb/pg_ctl as the postgres user")
            try:
                pw = pwd.getpwnam(POSTGRES_OS_USER)
            except KeyError:
                shutil.rmtree(tmp, ignore_errors=True)
                raise ServerError(
                    f"no '{POSTGRES_OS_USER}' system user (created by the Debian package postgresql)"
                ) from None
            for p in (tmp, tmp / "sock"):
                os.chown(p, pw.pw_uid, pw.pw_gid)
                os.chmod(p, 0o700)
        return tmp

    def start(self) -> None:
        """initdb a fresh cluster, start it with pg_ctl, wait until it accepts connections, create role and db."""
        if self._running:
            return
        self._bindir = _postgres_bindir()
        self.tmpdir = self._make_tmpdir()
        if self.port is None:
            self.port = free_port()
        atexit.register(self.stop)
        try:
            self._initdb()
            self._pg_ctl_start()
            self._running = True
            self._create_role_and_database()
        except BaseException:
            self.stop()
            raise

    def _fail(self, what: str, *tools: str) -> ServerError:
        """An error quoting the tails of the given tools' logs and of the server log."""
        logs = [*(self._tool_log(t) for t in tools), self.log_path]
        return ServerError(f"PostgreSQL {what} (port {self.port})\n" + _tail(*logs, lines=15))

    def _initdb(self) -> None:
        """Create the cluster in data_dir with trust auth and superuser postgres."""
        args = ["-D", str(self.data_dir), "-A", "trust", "-U", "postgres", "--no-sync", "-E", "UTF8", "--locale=C"]
        try:
            result = self._run_tool("initdb", *args, timeout=self.timeout + 30)
        except subprocess.TimeoutExpired:
            raise self._fail("initdb timed out", "initdb") from None
        if result.returncode != 0:
            raise self._fail(f"initdb failed with code {result.returncode}", "initdb")

    def _pg_ctl_start(self) -> None:
        """Start the postmaster on 127.0.0.1:port (socket in the temp dir) and wait for it (pg_ctl -w)."""
        assert self.tmpdir is not None
        options = shlex.join(
            [
                "-c", "fsync=off",
                "-c", "synchronous_commit=off",
                "-c", "full_page_writes=off",
                "-c", "listen_addresses=127.0.0.1",
                "-p", str(self.port),
                "-k", str(self.tmpdir / "sock"),
            ]
        )  # fmt: skip
        args = ["-D", str(self.data_dir), "-l", str(self.log_path), "-o", options, "-w", "-t", f"{self.timeout:.0f}"]
        try:
            result = self._run_tool("pg_ctl", *args, "start", timeout=self.timeout + 10)
        except subprocess.TimeoutExpired:
            raise self._fail("pg_ctl start timed out", "pg_ctl") from None
        if result.returncode != 0:
            raise self._fail(f"pg_ctl start failed with code {result.returncode}", "pg_ctl")

    def _connect_admin(self) -> psycopg.Connection:
        """An autocommit connection as the postgres superuser, retried until the timeout."""
        import psycopg

        deadline = time.monotonic() + self.timeout
        while True:
            try:
                return psycopg.connect(
                    host="127.0.0.1", port=self.port, user="postgres", dbname="postgres", autocommit=True,
                    connect_timeout=2,
                )  # fmt: skip
            except psycopg.OperationalError as e:
                if time.monotonic() > deadline:
                    raise self._fail(f"did not accept connections within {self.timeout:g} s: {e}") from None
                time.sleep(0.1)

    def fresh_database_url(self) -> str:
        """A new empty database owned by the role, for a test that needs its own; its SQLAlchemy URL."""
        from psycopg import sql

        self._databases = getattr(self, "_databases", 0) + 1
        name = f"{self.database}_{self._databases}"
        with self._connect_admin() as conn:
            conn.execute(sql.SQL("CREATE DATABASE {} OWNER {}").format(sql.Identifier(name),
                                                                      sql.Identifier(self.user)))
        return self.url.rsplit("/", 1)[0] + f"/{name}"

    def _create_role_and_database(self) -> None:
        """CREATE ROLE user LOGIN PASSWORD password; CREATE DATABASE database OWNER user."""
        from psycopg import sql

        role, database = sql.Identifier(self.user), sql.Identifier(self.database)
        with self._connect_admin() as conn:
            conn.execute(sql.SQL("CREATE ROLE {} LOGIN PASSWORD {}").format(role, sql.Literal(self.password)))
            conn.execute(sql.SQL("CREATE DATABASE {} OWNER {}").format(database, role))

    def stop(self) -> None:
        """Stop the cluster (pg_ctl -m fast, SIGQUIT as a fallback) and delete the temp dir; idempotent."""
        if self._running:
            self._running = False
            try:
                result = self._run_tool("pg_ctl", "-D", str(self.data_dir), "-m", "fast", "-w", "stop", timeout=30)
                stopped = result.returncode == 0
            except subprocess.TimeoutExpired:
                stopped = False
            if not stopped:
                self._kill_postmaster()
        atexit.unregister(self.stop)
        if self.tmpdir is not None:
            shutil.rmtree(self.tmpdir, ignore_errors=True)
            self.tmpdir = None

    def _kill_postmaster(self) -> None:
        """Last resort: SIGQUIT (immediate shutdown) to the pid in postmaster.pid."""
        try:
            pid = int((self.data_dir / "postmaster.pid").read_text().split()[0])
            os.kill(pid, signal.SIGQUIT)
        except (OSError, ValueError, IndexError):
            return
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                os.kill(pid, 0)
            except OSError:
                return
            time.sleep(0.1)
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def _chromium_binary() -> str:
    """The path of chromium (or chromium-browser) on PATH."""
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    raise ServerError("chromium not found on PATH: install the Debian package chromium (scripts/setup.sh)")


def _run_chromium(extra: list[str], url: str, timeout: float, workdir: Path) -> bytes:
    """Run headless Chromium on url with a throwaway profile in workdir; return its stdout.

    Chromium forks helper processes, so it runs in its own session and the whole group is killed on timeout.
    """
    args = [
        _chromium_binary(),
        "--headless=new",
        "--no-sandbox",  # required as root, harmless otherwise
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-extensions",
        "--disable-background-networking",
        "--disable-sync",
        "--mute-audio",
        "--hide-scrollbars",
        f"--user-data-dir={workdir / 'profile'}",
        *extra,
        url,
    ]
    stdout_path, log_path = workdir / "stdout", workdir / "chromium.log"
    env = {**os.environ, "HOME": str(workdir)}  # crash reports and caches stay in the temp dir
    with open(stdout_path, "wb") as out, open(log_path, "wb") as log:
        proc = subprocess.Popen(
            args, stdin=subprocess.DEVNULL, stdout=out, stderr=log, cwd=workdir, env=env, start_new_session=True
        )
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # helpers that outlived the browser process
            except OSError:
                pass
            proc.wait()
    if code is None:
        raise ServerError(f"chromium did not finish on {url} within {timeout:g} s\n" + _tail(log_path))
    if code != 0:
        raise ServerError(f"chromium exited with code {code} on {url}\n" + _tail(log_path))
    return stdout_path.read_bytes()


def chromium_dump_dom(url: str, timeout: float = 60, offline: bool = False) -> str:
    """The DOM of url after its scripts ran (``--dump-dom`` with a 3 s virtual time budget), as HTML text.
    `offline`: every request but to 127.0.0.1 goes to a proxy that is not there (a CDN would not load), the
    page's own server still answers."""
    cut = ["--proxy-server=127.0.0.1:9", "--proxy-bypass-list=127.0.0.1"] if offline else []
    with tempfile.TemporaryDirectory(prefix="meco-chromium-") as tmp:
        out = _run_chromium(["--dump-dom", "--virtual-time-budget=3000", *cut], url, timeout, Path(tmp))
    return out.decode("utf-8", errors="replace")


def chromium_screenshot(url: str, path: str, size: tuple[int, int] = (1280, 900), timeout: float = 60) -> None:
    """Save a PNG screenshot of url, rendered in a window of size (width, height), to path."""
    target = Path(path).resolve()
    target.unlink(missing_ok=True)
    width, height = size
    with tempfile.TemporaryDirectory(prefix="meco-chromium-") as tmp:
        extra = [f"--screenshot={target}", f"--window-size={width},{height}", "--virtual-time-budget=3000"]
        _run_chromium(extra, url, timeout, Path(tmp))
        if not target.is_file() or target.stat().st_size == 0:
            raise ServerError(f"chromium wrote no screenshot to {target}\n" + _tail(Path(tmp) / "chromium.log"))
