"""Every setting of the service and its workers, read once from `MECO_*` environment variables (or `.env`).
It lives in the worker layer because the workers need the same database, Redis and LLM as the service."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

DB_NAME = "meco.db"  # the embedded default's SQLite file in its data dir


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="MECO_", env_file=".env", extra="ignore")

    data_dir: Path = Field(default=Path("var"), description="where the embedded SQLite file lives")
    database_url: str = Field(default="", description="SQLAlchemy URL; empty: SQLite in data_dir/meco.db")
    redis_url: str = Field(default="", description="Redis for the hot cache table and the Celery broker; "
                           "empty: embedded")
    llm_base_url: str = Field(default="", description="OpenAI-compatible endpoint; empty: start the offline stand-in")
    llm_model: str = "deepseek-chat"
    llm_api_key: str = ""
    llm_timeout_s: float = 60.0
    llm_task_budget_s: float = Field(default=600.0, gt=0, description="LLM time one task may spend over all its calls")
    standin_seed: int = 0
    standin_latency: Literal["off", "model", "sleep"] = "off"  # the embedded stand-in's latency model
    planner: str = "central"
    local_workers: int = Field(default=2, ge=1, le=64, description="processes of the embedded pool")
    job_time_limit_s: int = Field(default=900, ge=10, description="hard limit of one job in a worker")
    job_lease_s: float = Field(default=30.0, gt=0, description="a running job whose worker stops renewing this is "
                               "re-queued")
    sweep_interval_s: float = Field(default=5.0, gt=0)
    wait_notify: bool = Field(default=True, description="?wait answers when the worker announces the job's end")
    wait_poll_s: float = Field(default=1.0, gt=0, le=60, description="?wait re-reads the job row this often regardless")
    broker_visibility_s: int = Field(default=3600, ge=10, description="Redis redelivers an unacknowledged job "
                                     "after this")
    cache_k: dict[str, int] = Field(default_factory=dict, description='k per family by its name, e.g. {"<family>": 10}')
    more_references: int = Field(default=2, ge=0, le=20, description="further similar references tried after an "
                                 "S-Planner failure, before the LLM is asked")
    global_search_s: float = Field(default=2.0, ge=0, description="time bound of the global-table search after a miss")
    lfu_aging_hits: int = Field(default=0, ge=0, description="LFU aging: every this many hits of a family halve its "
                                "frequencies; 0 is the paper's plain LFU")
    bootstrap_admin_key: bool = Field(default=True, description="create and print an admin key when no key exists")
    max_body_bytes: int = Field(default=4 << 20, ge=1024, description="a request body larger than this is refused "
                                "(413)")
    host: str = "127.0.0.1"
    port: int = 8000

    @field_validator("cache_k", mode="before")
    @classmethod
    def _parse_k(cls, v: object) -> object:
        return json.loads(v) if isinstance(v, str) and v.strip() else ({} if v == "" else v)

    def k(self, family: str, default: int) -> int:
        """The family's cache-table bound: the operator's MECO_CACHE_K if it names the family, else the
        family's own (the paper's) `default`."""
        return self.cache_k.get(family, default)

    @property
    def sql_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / DB_NAME).resolve()}"

    @property
    def database_label(self) -> str:
        """The database URL without user and password, for logs and reports."""
        return self.sql_url.split("@")[-1]

    @property
    def queue_label(self) -> str:
        return (f"celery on {self.redis_url.split('@')[-1]}" if self.redis_url
                else f"{self.local_workers} local worker processes")


@lru_cache
def get_settings() -> Settings:
    return Settings()
