"""A synchronous client for the OpenAI chat-completions protocol (DeepSeek by default), with retries, so
planners see either a reply with its token usage or one clear error."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import httpx

from sim.errors import MecoError

DEFAULT_BASE_URL = "https://api.deepseek.com"
DEFAULT_MODEL = "deepseek-chat"


class LLMError(MecoError):
    """The LLM endpoint refused a request or could not be reached after all retries."""

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class ChatReply:
    text: str
    prompt_tokens: int
    completion_tokens: int
    latency_s: float  # wall time of the call, retries and back-off included [s]


def _server_message(response: httpx.Response) -> str:
    """The error text an OpenAI-style server puts in {"error": {"message": ...}}, else the raw body."""
    try:
        body = response.json()
    except ValueError:
        return response.text.strip()[:500] or response.reason_phrase
    err = body.get("error") if isinstance(body, dict) else None
    if isinstance(err, dict) and err.get("message"):
        return str(err["message"])
    if isinstance(err, str):
        return err
    return response.text.strip()[:500]


def _retryable(status: int) -> bool:
    return status == 429 or status >= 500


class ChatClient:
    """One model behind one OpenAI-compatible endpoint; `base_url` is what the paths hang off (e.g.
    https://api.deepseek.com or http://127.0.0.1:8800/v1), requests go to `{base_url}/chat/completions`."""

    def __init__(self, base_url: str = DEFAULT_BASE_URL, model: str = DEFAULT_MODEL, api_key: str = "",
                 timeout_s: float = 60, max_retries: int = 3, backoff_s: float = 1.0) -> None:
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        headers = {"Content-Type": "application/json"}
        if api_key:
            headers["Authorization"] = f"Bearer {api_key}"
        self._http = httpx.Client(timeout=timeout_s, headers=headers)

    @classmethod
    def from_env(cls, **kwargs: Any) -> ChatClient:
        """MECO_LLM_BASE_URL, MECO_LLM_MODEL, MECO_LLM_API_KEY (defaults: DeepSeek's endpoint and model, no key)."""
        from worker.settings import Settings

        s = Settings()
        return cls(s.llm_base_url or DEFAULT_BASE_URL, s.llm_model or DEFAULT_MODEL, s.llm_api_key,
                   **{"timeout_s": s.llm_timeout_s, **kwargs})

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

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        """One chat completion; retries 429, 5xx, connection errors and timeouts, raises LLMError otherwise."""
        url = f"{self.base_url}/chat/completions"
        payload = {"model": self.model, "messages": messages, "max_tokens": max_tokens,
                   "temperature": temperature, "stream": False}
        t0 = time.perf_counter()
        failure = ""
        status: int | None = None
        for attempt in range(self.max_retries + 1):
            response = None
            try:
                response = self._http.post(url, json=payload)
            except httpx.TransportError as exc:
                failure, status = f"{type(exc).__name__}: {exc}", None
            else:
                if response.status_code == 200:
                    return self._reply(response, time.perf_counter() - t0)
                status = response.status_code
                failure = f"HTTP {status} from {url}: {_server_message(response)}"
                if not _retryable(status):
                    raise LLMError(failure, status)
            if attempt < self.max_retries:
                time.sleep(self._delay(attempt, response))
        raise LLMError(f"LLM request failed after {self.max_retries + 1} tries: {failure}", status)

    def _reply(self, response: httpx.Response, latency_s: float) -> ChatReply:
        try:
            body = response.json()
            text = body["choices"][0]["message"]["content"] or ""
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            raise LLMError(f"malformed chat-completions response ({exc!r}): {response.text[:300]}",
                           response.status_code) from None
        usage = body.get("usage") or {}
        return ChatReply(str(text), int(usage.get("prompt_tokens") or 0), int(usage.get("completion_tokens") or 0),
                         latency_s)
