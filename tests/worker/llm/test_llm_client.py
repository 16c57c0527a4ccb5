"""The chat-completions client over real HTTP: against the stand-in, against a server that fails once, a server
that drips or stalls (the call's deadline), empty replies, and the task's LLM time budget."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from sim.errors import MecoError
from worker.llm.client import BudgetedChat, ChatClient, ChatReply, LLMError
from worker.llm.loop import Usage
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.planner import Attempt
from worker.llm.prompts import central_prompt
from worker.standin.config import LATENCY_KEY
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


@pytest.mark.parametrize("mode", ["off", "model", "sleep"])
def test_the_standins_latency_model_is_reported_or_waited_never_both(mode: str, cell_of) -> None:
    """model: a DeepSeek-like latency (fixed part + completion tokens / 60) in usage, counted by the client as
    LLM time not waited; sleep: waited, not reported; off: neither."""
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(0))
    fixed, per_token = 0.05, 0.001  # small, so that sleep stays quick
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0, latency=mode, latency_fixed_s=fixed,
                                latency_per_token_s=per_token)
    try:
        with ChatClient(url, "deepseek-chat") as client:
            reply = client.chat([{"role": "system", "content": central_prompt(cell.family, cell.twin.state())}], 1024)
    finally:
        stop()
    modelled = fixed + per_token * reply.completion_tokens
    if mode == "model":
        assert reply.modelled_s == pytest.approx(modelled, abs=1e-3)
    else:
        assert reply.modelled_s == 0.0
    if mode == "sleep":
        assert reply.latency_s >= modelled
    usage = Usage()
    usage.add(Attempt("", [], calls=[reply]))
    assert usage.llm_time_s == pytest.approx(reply.latency_s + reply.modelled_s)
    assert usage.modelled_s == reply.modelled_s


def test_a_malformed_modelled_latency_counts_as_none() -> None:
    for value in ("1.0", -1, True, None, float("nan")):
        body = {**OK_BODY, "usage": {**OK_BODY["usage"], LATENCY_KEY: value}}
        url, _, server = _scripted_server([(200, body)])
        try:
            with ChatClient(url, "deepseek-chat", "key") as client:
                assert client.chat([{"role": "system", "content": "hi"}], 16).modelled_s == 0.0
        finally:
            server.shutdown()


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


def _slow_server(mode: str) -> tuple[str, list[float], ThreadingHTTPServer, threading.Event]:
    """A server answering every POST with OK_BODY too slowly: "body" sends the headers, then the body a byte a
    second; "headers" sends everything a byte a second; "stall" sends the headers, then nothing."""
    seen: list[float] = []
    stop = threading.Event()
    body = json.dumps(OK_BODY).encode()
    head = (b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n"
            + f"Content-Length: {len(body)}\r\n\r\n".encode())

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

        def do_POST(self) -> None:
            self.rfile.read(int(self.headers["Content-Length"]))
            seen.append(time.monotonic())
            data = head + body if mode == "headers" else body
            try:
                if mode != "headers":
                    self.wfile.write(head)
                if mode == "stall":
                    stop.wait(60)
                    return
                for i in range(len(data)):
                    self.wfile.write(data[i:i + 1])
                    if stop.wait(1.0):
                        return
                seen.append("sent all")  # the drip ran out before the client gave up: it waited it out
            except OSError:
                pass  # the client gave up, as it should

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_address[1]}/v1", seen, server, stop


@pytest.mark.parametrize("mode", ["body", "headers", "stall"])
def test_a_slow_server_is_cut_off_at_the_calls_deadline(mode: str) -> None:
    """A byte a second keeps every read of httpx's per-read timeout alive (the old client waited the whole
    ~200 s drip); a stall took a timeout per try. The deadline covers all of it, retries included."""
    url, seen, server, stop = _slow_server(mode)
    try:
        with ChatClient(url, "m", timeout_s=2, max_retries=3, backoff_s=0.01) as client:
            with pytest.raises(LLMError) as err:
                client.chat([{"role": "system", "content": "hi"}], 16)
            tries = len(seen)
    finally:
        stop.set()
        server.shutdown()
    # The deadline's own error (a per-read timeout or a finished drip would say otherwise), the drip cut short,
    # and no try begun once the deadline had passed: the deadline is not measured here, it is what ended the call.
    assert "exceeded its deadline of 2 s" in str(err.value), err.value
    assert "sent all" not in seen and 1 <= tries <= 4


def test_a_per_call_timeout_overrides_the_clients() -> None:
    url, _, server, stop = _slow_server("stall")
    try:
        with ChatClient(url, "m", timeout_s=60, backoff_s=0.01) as client:
            with pytest.raises(LLMError, match="deadline of 1 s"):  # the call's, not the client's 60 s
                client.chat([{"role": "system", "content": "hi"}], 16, timeout_s=1)
    finally:
        stop.set()
        server.shutdown()


def _reply_with(choice: dict | None, choices: bool = True) -> dict:
    body = {k: v for k, v in OK_BODY.items() if k != "choices"}
    if choices:
        body["choices"] = [] if choice is None else [choice]
    return body


@pytest.mark.parametrize(("body", "finish"), [
    (_reply_with({"index": 0, "message": {"role": "assistant", "content": ""}, "finish_reason": "stop"}), "stop"),
    (_reply_with({"index": 0, "message": {"role": "assistant", "content": None}, "finish_reason": "length"}),
     "length"),
    (_reply_with({"index": 0, "message": {"role": "assistant", "content": " \n\t "}}), None),
    (_reply_with({"index": 0, "message": {"role": "assistant"}, "finish_reason": "content_filter"}),
     "content_filter"),
    (_reply_with(None), None),
    (_reply_with(None, choices=False), None),
], ids=["empty", "null", "whitespace", "missing", "no-choices", "no-choices-key"])
def test_an_empty_reply_is_an_error_and_not_retried(body: dict, finish: str | None) -> None:
    url, seen, server = _scripted_server([(200, body), (200, OK_BODY)])
    try:
        with ChatClient(url, "m", backoff_s=0.01) as client, pytest.raises(LLMError) as err:
            client.chat([{"role": "system", "content": "hi"}], 16)
    finally:
        server.shutdown()
    assert "the LLM answered nothing" in str(err.value), err.value
    assert finish is None or f"finish_reason '{finish}'" in str(err.value), err.value
    assert len(seen) == 1


class _SlowDouble:
    """A scripted LLM that takes `delay_s` per call and knows nothing of deadlines (no timeout_s)."""

    def __init__(self, delay_s: float) -> None:
        self.delay_s = delay_s
        self.calls = 0

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        self.calls += 1
        time.sleep(self.delay_s)
        return ChatReply("ok", 1, 1, self.delay_s)


def test_the_task_budget_refuses_calls_once_spent() -> None:
    double = _SlowDouble(0.3)
    budget = BudgetedChat(double, 0.5)
    assert budget.chat([{"role": "system", "content": "hi"}], 16).text == "ok"
    assert budget.chat([{"role": "system", "content": "hi"}], 16).text == "ok"  # 0.2 s were left: it may start
    with pytest.raises(LLMError, match=r"the task's LLM time budget of 0\.5 s is used up"):
        budget.chat([{"role": "system", "content": "hi"}], 16)
    assert double.calls == 2 and budget.left_s < 0


def test_the_task_budget_is_the_clients_deadline() -> None:
    """What is left of the budget cuts a ChatClient's call short, even when its own timeout is far longer."""
    url, seen, server, stop = _slow_server("stall")
    try:
        with ChatClient(url, "m", timeout_s=60, backoff_s=0.01) as client:
            budget = BudgetedChat(client, 1.5)
            with pytest.raises(LLMError, match=r"budget of 1\.5 s is used up") as err:
                budget.chat([{"role": "system", "content": "hi"}], 16)
            assert "deadline of 1.5 s" in str(err.value)  # the budget's remainder, not the client's 60 s
            with pytest.raises(LLMError, match="used up"):
                budget.chat([{"role": "system", "content": "hi"}], 16)
    finally:
        stop.set()
        server.shutdown()
    assert len(seen) == 1
