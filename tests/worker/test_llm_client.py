"""The chat-completions client over real HTTP: against the stand-in, against a server that fails once, and
its errors."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from sim.errors import MecoError
from worker.llm.client import ChatClient, LLMError
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.prompts import central_prompt
from worker.standin.server import start_in_thread

OK_BODY = {"id": "x", "object": "chat.completion", "created": 0, "model": "m",
           "choices": [{"index": 0, "message": {"role": "assistant", "content": "hello"}, "finish_reason": "stop"}],
           "usage": {"prompt_tokens": 7, "completion_tokens": 2, "total_tokens": 9}}


def _scripted_server(script: list[tuple[int, dict]]) -> tuple[str, list[dict], ThreadingHTTPServer]:
    """A local server answering POSTs with the scripted (status, body) pairs in turn, the last one forever."""
    seen: list[dict] = []

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

        def do_POST(self) -> None:
            seen.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
            status, body = script[min(len(seen), len(script)) - 1]
            data = json.dumps(body).encode()
            self.send_response(status)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_address[1]}/v1", seen, server


@pytest.fixture
def standin() -> Iterator[str]:
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0)
    yield url
    stop()


def test_client_gets_a_parseable_plan_and_usage_from_the_standin(standin: str, cell_of) -> None:
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(0))
    with ChatClient(standin, "deepseek-chat") as client:
        reply = client.chat([{"role": "system", "content": central_prompt(cell.family, cell.twin.state())}], 1024)
    assert reply.prompt_tokens > 300 and reply.completion_tokens > 10 and reply.latency_s > 0
    step = parse_reply(cell.family, reply.text)
    assert not isinstance(step, ParseFailure), step
    assert step.actions == cell.family.expert_step(cell.twin.state()).actions


def test_client_retries_a_503_then_succeeds() -> None:
    url, seen, server = _scripted_server([(503, {"error": {"message": "overloaded"}}), (200, OK_BODY)])
    try:
        with ChatClient(url, "deepseek-chat", "key", backoff_s=0.01) as client:
            reply = client.chat([{"role": "system", "content": "hi"}], 16)
    finally:
        server.shutdown()
    assert (reply.text, reply.prompt_tokens, reply.completion_tokens) == ("hello", 7, 2)
    assert len(seen) == 2
    assert seen[0] == {"model": "deepseek-chat", "messages": [{"role": "system", "content": "hi"}],
                       "max_tokens": 16, "temperature": 0.0, "stream": False}


def test_client_raises_a_clear_error_on_a_400_without_retrying() -> None:
    url, seen, server = _scripted_server([(400, {"error": {"message": "Model Not Exist", "type": "invalid"}})])
    try:
        with ChatClient(url, "deepseek-nope", backoff_s=0.01) as client, pytest.raises(LLMError) as err:
            client.chat([{"role": "system", "content": "hi"}], 16)
    finally:
        server.shutdown()
    assert isinstance(err.value, MecoError) and err.value.status == 400
    assert "400" in str(err.value) and "Model Not Exist" in str(err.value)
    assert len(seen) == 1


def test_client_gives_up_after_its_retries() -> None:
    url, seen, server = _scripted_server([(500, {"error": {"message": "boom"}})])
    try:
        with ChatClient(url, "m", max_retries=2, backoff_s=0.01) as client, pytest.raises(LLMError) as err:
            client.chat([{"role": "system", "content": "hi"}], 16)
    finally:
        server.shutdown()
    assert len(seen) == 3 and err.value.status == 500 and "boom" in str(err.value)


def test_client_retries_connection_errors() -> None:
    url, _, server = _scripted_server([(200, OK_BODY)])
    server.shutdown()
    server.server_close()
    with ChatClient(url, "m", max_retries=1, backoff_s=0.01, timeout_s=2) as client, pytest.raises(LLMError) as err:
        client.chat([{"role": "system", "content": "hi"}], 16)
    assert "after 2 tries" in str(err.value) and err.value.status is None


def test_from_env_reads_the_three_settings(monkeypatch) -> None:
    monkeypatch.setenv("MECO_LLM_BASE_URL", "http://127.0.0.1:9/v1/")
    monkeypatch.setenv("MECO_LLM_MODEL", "some-model")
    monkeypatch.setenv("MECO_LLM_API_KEY", "sk-test")
    with ChatClient.from_env() as client:
        assert (client.base_url, client.model) == ("http://127.0.0.1:9/v1", "some-model")
        assert client._http.headers["Authorization"] == "Bearer sk-test"
    monkeypatch.delenv("MECO_LLM_BASE_URL")
    monkeypatch.delenv("MECO_LLM_MODEL")
    with ChatClient.from_env() as client:
        assert (client.base_url, client.model) == ("https://api.deepseek.com", "deepseek-chat")
