"""Which LLM a run talks to: the endpoint in MECO_LLM_BASE_URL if one is configured, else the offline
stand-in started on a free local port. Every report names the backend it ran against."""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

from worker.llm.client import ChatClient


@dataclass
class Backend:
    client: ChatClient
    name: str
    close: Callable[[], None]


def open_backend(seed: int = 0) -> Backend:
    from worker.settings import Settings

    if Settings().llm_base_url:
        client = ChatClient.from_env()
        return Backend(client, f"{client.model} at {client.base_url}", client.close)
    from worker.standin.server import start_in_thread

    url, stop = start_in_thread(seed=seed, quiet=True)
    client = ChatClient(url, "meco-standin")
    print(f"no LLM endpoint configured (MECO_LLM_BASE_URL): started the offline stand-in at {url}", file=sys.stderr)

    def close() -> None:
        client.close()
        stop()

    return Backend(client, f"offline stand-in (seed {seed}, default error model, DeepSeek tokenizer)", close)
