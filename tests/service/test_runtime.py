"""The embedded default needs nothing else: migrations applied, a first key printed, the stand-in started."""

from __future__ import annotations

from sqlalchemy import inspect

from devtools.procs import admin_key
from service.runtime import start
from service.security import caller_of, key_count
from worker.storage.session import make_engine
from worker.storage.settings import Settings


def test_first_start_migrates_prints_a_key_and_starts_the_standin(tmp_path, capsys) -> None:
    settings = Settings(data_dir=tmp_path, local_workers=1, _env_file=None)
    rt = start(settings)
    try:
        err = capsys.readouterr().err
        assert "no LLM endpoint configured (MECO_LLM_BASE_URL): started the offline stand-in" in err
        key = admin_key(err)
        assert caller_of(rt.sessions, key).role == "admin"
        assert {"jobs", "plans", "cache_entries", "api_keys", "alembic_version"} <= set(
            inspect(make_engine(settings.sql_url)).get_table_names())
    finally:
        rt.close()
    again = start(settings)
    try:
        assert "created an admin API key" not in capsys.readouterr().err and key_count(again.sessions) == 1
    finally:
        again.close()
