"""A synchronous client for the OpenAI chat-completions protocol (DeepSeek by default), with retries and a deadline
per call, so planners see either a reply with its token usage or one clear error within the time they gave."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

import httpcore
import httpx

from sim.errors import MecoError
from worker.wire import LATENCY_KEY

DEFAULT_BASE_URL = "https://api.deepseek.com"
DEFAULT_MODEL = "deepseek-chat"
MAX_REPLY_BYTES = 16 << 20  # far above any chat completion; an endless body must not fill the worker's memory

_deadline: ContextVar[float | None] = ContextVar("meco_llm_deadline", default=None)


class LLMError(MecoError):
    """The LLM endpoint refused a request, answered nothing, could not be reached after all retries, or not within
    the call's deadline."""

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class ChatReply:
    text: str
    prompt_tokens: int
    completion_tokens: int
    latency_s: float  # wall time of the call, retries and back-off included [s]
    modelled_s: float = 0.0  # what the backend says the call would have taken, beyond its wall time [s]


def _clamp(timeout: float | None, late: type[httpcore.TimeoutException]) -> float | None:
    """A socket operation's timeout cut to the time left before the current call's deadline (none: unchanged)."""
    deadline = _deadline.get()
    if deadline is None:
        return timeout
    left = deadline - time.monotonic()
    if left <= 0:
        raise late("the LLM call's deadline has passed")
    return left if timeout is None else min(timeout, left)


class _DeadlineStream(httpcore.NetworkStream):
    """A connection whose every read and write ends by the deadline of the call using it; httpx's own timeouts
    apply per read, which a server sending a byte now and then would never trip."""

    def __init__(self, inner: httpcore.NetworkStream) -> None:
        self.inner = inner

    def read(self, max_bytes: int, timeout: float | None = None) -> bytes:
        return self.inner.read(max_bytes, _clamp(timeout, httpcore.ReadTimeout))

    def write(self, buffer: bytes, timeout: float | None = None) -> None:
        self.inner.write(buffer, _clamp(timeout, httpcore.WriteTimeout))

    def close(self) -> None:
        self.inner.close()

    def start_tls(self, ssl_context: Any, server_hostname: str | None = None,
                  timeout: float | None = None) -> httpcore.NetworkStream:
        return _DeadlineStream(self.inner.start_tls(ssl_context, server_hostname,
                                                    _clamp(timeout, httpcore.ConnectTimeout)))

    def get_extra_info(self, info: str) -> Any:
        return self.inner.get_extra_info(info)


class _DeadlineBackend(httpcore.NetworkBackend):
    """httpcore's own sockets, wrapped in _DeadlineStream."""

    def __init__(self) -> None:
        self.inner = httpcore.SyncBackend()

    def connect_tcp(self, host: str, port: int, timeout: float | None = None, local_address: str | None = None,
                    socket_options: Any = None) -> httpcore.NetworkStream:
        return _DeadlineStream(self.inner.connect_tcp(host, port, _clamp(timeout, httpcore.ConnectTimeout),
                                                      local_address, socket_options))

    def connect_unix_socket(self, path: str, timeout: float | None = None,
                            socket_options: Any = None) -> httpcore.NetworkStream:
        return _DeadlineStream(self.inner.connect_unix_socket(path, _clamp(timeout, httpcore.ConnectTimeout),
                                                              socket_options))

    def sleep(self, seconds: float) -> None:
        self.inner.sleep(seconds)


_ERRORS: tuple[tuple[type[Exception], type[httpx.TransportError]], ...] = (
    (httpcore.ConnectTimeout, httpx.ConnectTimeout), (httpcore.ReadTimeout, httpx.ReadTimeout),
    (httpcore.WriteTimeout, httpx.WriteTimeout), (httpcore.PoolTimeout, httpx.PoolTimeout),
    (httpcore.TimeoutException, httpx.TimeoutException), (httpcore.ConnectError, httpx.ConnectError),
    (httpcore.ReadError, httpx.ReadError), (httpcore.WriteError, httpx.WriteError),
    (httpcore.NetworkError, httpx.NetworkError), (httpcore.RemoteProtocolError, httpx.RemoteProtocolError),
    (httpcore.ProtocolError, httpx.ProtocolError))


@contextmanager
def _as_httpx() -> Iterator[None]:
    """httpcore's errors as the httpx ones the client retries on."""
    try:
        yield
    except Exception as exc:
        for core, ours in _ERRORS:
            if isinstance(exc, core):
                raise ours(str(exc)) from exc
        raise


class _Body(httpx.SyncByteStream):
    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def __iter__(self) -> Iterator[bytes]:
        with _as_httpx():
            yield from self.stream

    def close(self) -> None:
        self.stream.close()


class _DeadlineTransport(httpx.BaseTransport):
    """httpx over an httpcore pool on the deadline-aware backend (httpx's own transport takes no backend)."""

    def __init__(self) -> None:
        self.pool = httpcore.ConnectionPool(ssl_context=httpx.create_ssl_context(), max_connections=10,
                                            max_keepalive_connections=10, keepalive_expiry=5.0,
                                            network_backend=_DeadlineBackend())

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        url = httpcore.URL(scheme=request.url.raw_scheme, host=request.url.raw_host, port=request.url.port,
                           target=request.url.raw_path)
        with _as_httpx():
            resp = self.pool.handle_request(httpcore.Request(request.method, url, headers=request.headers.raw,
                                                             content=request.stream, extensions=request.extensions))
        return httpx.Response(resp.status, headers=resp.headers, stream=_Body(resp.stream),
                              extensions=resp.extensions)

    def close(self) -> None:
        self.pool.close()


def _server_message(body: bytes, reason: str) -> str:
    """The error text an OpenAI-style server puts in {"error": {"message": ...}}, else the raw body."""
    text = body.decode("utf-8", "replace").strip()
    try:
        data = json.loads(body)
    except ValueError:
        return text[:500] or reason
    err = data.get("error") if isinstance(data, dict) else None
    if isinstance(err, dict) and err.get("message"):
        return str(err["message"])
    if isinstance(err, str):
        return err
    return text[:500] or reason


def _retryable(status: int) -> bool:
    return status == 429 or status >= 500


def _seconds(usage: dict, key: str) -> float:
    """A non-negative number of seconds from a usage field a backend may add (0 if absent or malformed)."""
    v = usage.get(key)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and 0 <= v < 1e6 else 0.0


def _count(usage: dict, key: str) -> int:
    try:
        return int(usage.get(key) or 0)
    except (TypeError, ValueError):
        return 0


class ChatClient:
    """One model behind one OpenAI-compatible endpoint; `base_url` is what the paths hang off (e.g.
    https://api.deepseek.com or http://127.0.0.1:8800/v1), requests go to `{base_url}/chat/completions`.
    `timeout_s` is the deadline of one call: connecting, sending, waiting, reading, retries and back-off."""

    def __init__(self, base_url: str = DEFAULT_BASE_URL, model: str = DEFAULT_MODEL, api_key: str = "",
                 timeout_s: float = 60, max_retries: int = 3, backoff_s: float = 1.0) -> None:
        if not timeout_s > 0:
            raise ValueError(f"timeout_s (MECO_LLM_TIMEOUT_S) must be positive, got {timeout_s!r}")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.timeout_s = float(timeout_s)
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        headers = {"Content-Type": "application/json"}
        if api_key:
            headers["Authorization"] = f"Bearer {api_key}"
        self._http = httpx.Client(timeout=timeout_s, headers=headers, transport=_DeadlineTransport())

    def __enter__(self) -> ChatClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def _delay(self, attempt: int, response: httpx.Response | None) -> float:
        """Exponential back-off, or the server's Retry-After when it names one (capped at 30 s)."""
        if response is not None:
            try:
                return min(30.0, max(0.0, float(response.headers.get("retry-after", ""))))
            except ValueError:
                pass
        return self.backoff_s * 2 ** attempt

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0,
             timeout_s: float | None = None, seed: int | None = None) -> ChatReply:
        """One chat completion within `timeout_s` of wall time (default: the client's), retries and back-off
        included; retries 429, 5xx, connection errors and timeouts while time is left, raises LLMError otherwise.
        `seed`: the OpenAI-compatible sampling seed (DeepSeek and OpenAI take it; the stand-in draws from it)."""
        limit = self.timeout_s if timeout_s is None else timeout_s
        url = f"{self.base_url}/chat/completions"
        payload = {"model": self.model, "messages": messages, "max_tokens": max_tokens,
                   "temperature": temperature, "stream": False, **({} if seed is None else {"seed": seed})}
        t0 = time.monotonic()
        deadline = t0 + limit
        failure, status = "none", None
        token = _deadline.set(deadline)
        try:
            for attempt in range(self.max_retries + 1):
                response = None
                try:
                    response, body = self._post(url, payload, deadline)
                except httpx.TransportError as exc:
                    failure, status = f"{type(exc).__name__}: {exc}", None
                else:
                    if response.status_code == 200:
                        return self._reply(body, time.monotonic() - t0)
                    status = response.status_code
                    failure = f"HTTP {status} from {url}: {_server_message(body, response.reason_phrase)}"
                    if not _retryable(status):
                        raise LLMError(failure, status)
                tries = f"{attempt + 1} {'try' if attempt == 0 else 'tries'}"
                if time.monotonic() >= deadline:
                    raise LLMError(f"LLM call exceeded its deadline of {limit:g} s after {tries}; "
                                   f"last failure: {failure}", status)
                if attempt < self.max_retries:
                    delay = self._delay(attempt, response)
                    if time.monotonic() + delay >= deadline:
                        raise LLMError(f"LLM call exceeded its deadline of {limit:g} s after {tries} (no time "
                                       f"left for a {delay:g} s back-off); last failure: {failure}", status)
                    time.sleep(delay)
        finally:
            _deadline.reset(token)
        raise LLMError(f"LLM request failed after {self.max_retries + 1} tries: {failure}", status)

    def _post(self, url: str, payload: dict[str, Any], deadline: float) -> tuple[httpx.Response, bytes]:
        """One try, its reply read chunk by chunk so that a slow one is cut off at the deadline."""
        with self._http.stream("POST", url, json=payload, timeout=max(deadline - time.monotonic(), 1e-3)) as response:
            chunks: list[bytes] = []
            size = 0
            for chunk in response.iter_bytes():
                if time.monotonic() >= deadline:
                    raise httpx.ReadTimeout("the LLM call's deadline passed while its reply was arriving")
                size += len(chunk)
                if size > MAX_REPLY_BYTES:
                    raise LLMError(f"the LLM's reply is larger than {MAX_REPLY_BYTES} bytes", response.status_code)
                chunks.append(chunk)
        return response, b"".join(chunks)

    def _reply(self, body: bytes, latency_s: float) -> ChatReply:
        """The text and usage of a 200; an empty answer is an error, not retried: asking again rarely helps, and a
        planner given "" would go on until its step limit."""
        try:
            data = json.loads(body)
            choices = data.get("choices")
            choice = choices[0] if choices else None
            text = choice.get("message", {}).get("content") if choice is not None else None
            if text is not None and not isinstance(text, str):
                raise TypeError(f"content is a {type(text).__name__}")
        except (ValueError, AttributeError, TypeError, KeyError, IndexError) as exc:
            raise LLMError(f"malformed chat-completions response ({exc!r}): "
                           f"{body[:300].decode('utf-8', 'replace')}", 200) from None
        if choice is None:
            raise LLMError("the LLM answered nothing: its reply has no choices", 200)
        if not text or not text.strip():
            finish = choice.get("finish_reason")
            raise LLMError(f"the LLM answered nothing: its reply has {'no content' if text is None else repr(text)}"
                           + (f" (finish_reason {finish!r})" if finish else ""), 200)
        usage = data.get("usage")
        usage = usage if isinstance(usage, dict) else {}
        return ChatReply(text, _count(usage, "prompt_tokens"), _count(usage, "completion_tokens"), latency_s,
                         _seconds(usage, LATENCY_KEY))


class BudgetedChat:
    """A task's LLM time budget across all its calls: each call may take what is left of it (a ChatClient gets
    that as its deadline), and once it is spent no call is made. Test doubles without `timeout_s` are checked
    before each call only. `seed`: the task's sampling seed, sent with each of its calls, so that two tasks
    whose prompts read the same are two draws of the model, not one."""

    def __init__(self, inner: Any, budget_s: float, seed: int | None = None) -> None:
        self.inner = inner
        self.budget_s = budget_s
        self.seed = seed
        self.spent_s = 0.0

    @property
    def left_s(self) -> float:
        return self.budget_s - self.spent_s

    def _used_up(self, detail: str = "") -> LLMError:
        return LLMError(f"the task's LLM time budget of {self.budget_s:g} s is used up "
                        f"(MECO_LLM_TASK_BUDGET_S){detail}")

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        """The inner client's reply, within what is left of the budget; the time it took is spent either way."""
        if self.left_s <= 0:
            raise self._used_up()
        t0 = time.monotonic()
        try:
            if isinstance(self.inner, ChatClient):
                reply = self.inner.chat(messages, max_tokens, temperature,
                                        timeout_s=min(self.left_s, self.inner.timeout_s), seed=self.seed)
            else:
                reply = self.inner.chat(messages, max_tokens, temperature)
        except LLMError as e:
            self.spent_s += time.monotonic() - t0
            if self.left_s <= 0:
                raise self._used_up(f": {e}") from e
            raise
        self.spent_s += time.monotonic() - t0
        return reply
