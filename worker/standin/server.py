"""The stand-in's HTTP face: OpenAI's POST /v1/chat/completions and GET /v1/models on the standard
library's threading server, token usage counted with DeepSeek's tokenizer, one log line per request."""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from worker.standin.config import LATENCY_KEY, MODEL, StandinConfig
from worker.standin.responder import respond
from worker.standin.tokens import count_tokens, truncate


def completion(body: dict[str, Any], config: StandinConfig) -> tuple[dict[str, Any], str]:
    """The chat-completions response to a request body, and a log summary; ValueError on a bad request."""
    messages = body.get("messages")
    if not isinstance(messages, list) or not messages:
        raise ValueError("'messages' must be a non-empty list")
    prompt = "\n".join(str(m.get("content") or "") for m in messages if isinstance(m, dict))
    seed = body.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
        raise ValueError("'seed' must be an integer")
    answer = respond(prompt, config, seed)
    text, finish, completion_tokens = answer.text, "stop", count_tokens(answer.text)
    max_tokens = body.get("max_tokens")
    if isinstance(max_tokens, int) and max_tokens > 0 and completion_tokens > max_tokens:
        (text, completion_tokens), finish = truncate(text, max_tokens), "length"
    prompt_tokens = count_tokens(prompt)
    delay = config.latency_s(completion_tokens)
    if config.latency == "sleep":
        time.sleep(delay)
    usage: dict[str, float] = {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                               "total_tokens": prompt_tokens + completion_tokens}
    if config.latency == "model":
        usage[LATENCY_KEY] = round(delay, 4)
    out = {
        "id": f"chatcmpl-{uuid.uuid4().hex[:24]}",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": str(body.get("model") or MODEL),
        "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": finish}],
        "usage": usage,
    }
    who = answer.speaker or "central"
    note = f"{answer.family} {who} {'plan' if answer.plan else 'talk'} mistake={answer.mistake or '-'} " \
           f"tokens={prompt_tokens}+{completion_tokens}"
    return out, note


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"
    # The headers and the body go out in two writes: with Nagle's algorithm the body waited for the client's
    # delayed ACK, about 40 ms a call (most of a call's time once the tokenizer was fast, 2026-12-22).
    disable_nagle_algorithm = True

    def log_message(self, format: str, *args: Any) -> None:
        """Silenced: one line per request is written by _log instead."""

    def _log(self, status: int, note: str) -> None:
        if not self.server.quiet:
            print(f"standin {self.command} {self.path} {status} {note}", file=sys.stderr, flush=True)

    def _send(self, status: int, payload: dict[str, Any], note: str = "") -> None:
        data = json.dumps(payload).encode()
        self._log(status, note)  # before the reply: a client that has it may stop the server at once
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def _error(self, status: int, message: str, kind: str = "invalid_request_error") -> None:
        self._send(status, {"error": {"message": message, "type": kind}}, message)

    def do_GET(self) -> None:
        if self.path.rstrip("/") in ("/v1/models", "/models"):
            self._send(200, {"object": "list", "data": [{"id": MODEL, "object": "model", "created": 0,
                                                         "owned_by": "meco"}]})
        else:
            self._error(404, f"no route {self.path}", "not_found")

    def do_POST(self) -> None:
        length = int(self.headers.get("Content-Length") or 0)
        raw = self.rfile.read(length) if length else b""
        if self.path.rstrip("/") not in ("/v1/chat/completions", "/chat/completions"):
            self._error(404, f"no route {self.path}", "not_found")
            return
        try:
            body = json.loads(raw or b"null")
            if not isinstance(body, dict):
                raise ValueError("the request body must be a JSON object")
            payload, note = completion(body, self.server.config)
        except ValueError as exc:
            self._error(400, f"stand-in cannot answer: {exc}")
            return
        except Exception as exc:  # a bug of ours must reach the client as a server error, not a dropped socket
            self._error(500, f"stand-in failed: {type(exc).__name__}: {exc}", "server_error")
            return
        self._send(200, payload, note)


class _Server(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, address: tuple[str, int], config: StandinConfig, quiet: bool = False) -> None:
        super().__init__(address, _Handler)
        self.config = config
        self.quiet = quiet


def make_server(host: str = "127.0.0.1", port: int = 0, config: StandinConfig | None = None,
                quiet: bool = False) -> _Server:
    return _Server((host, port), config or StandinConfig(), quiet)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def serve(host: str, port: int, config: StandinConfig, quiet: bool = False) -> None:
    """Serve until interrupted (Ctrl-C or SIGTERM)."""
    signal.signal(signal.SIGTERM, _interrupt)
    server = make_server(host, port, config, quiet)
    print(f"standin listening on http://{host}:{server.server_address[1]}/v1", file=sys.stderr, flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()


def start_in_thread(port: int = 0, seed: int = 0, quiet: bool = False,
                    **settings: Any) -> tuple[str, Callable[[], None]]:
    """A stand-in on 127.0.0.1 in a daemon thread (tests, the in-process bench): its base URL and a stop.
    `settings` are StandinConfig's fields; `quiet` drops the per-request log lines."""
    server = make_server("127.0.0.1", port, StandinConfig(seed=seed, **settings), quiet)
    thread = threading.Thread(target=server.serve_forever, name="meco-standin", daemon=True)
    thread.start()

    def stop() -> None:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)

    return f"http://127.0.0.1:{server.server_address[1]}/v1", stop
