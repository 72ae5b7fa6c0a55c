"""Reasoner over any OpenAI-compatible chat endpoint (vLLM, llama.cpp server, hosted APIs).

Configuration (environment, or an :class:`OpenAIConfig`):

- ``RELAFFORD_OPENAI_BASE_URL`` — e.g. ``http://127.0.0.1:8000/v1`` (required);
- ``RELAFFORD_OPENAI_MODEL`` — model name (default ``gpt-4o-mini``);
- ``RELAFFORD_OPENAI_API_KEY_ENV`` — *name* of the variable holding the key (default
  ``OPENAI_API_KEY``; a missing key sends no Authorization header, fine for local servers);
- ``RELAFFORD_OPENAI_TIMEOUT`` (s, default 10) and ``RELAFFORD_OPENAI_RETRIES`` (default 2).

The model sees the same prompt as the embedded reasoner (top-k retrieved relations) and must
answer JSON matching :data:`~relafford_drake.knowledge.llm_common.ANSWER_SCHEMA`; the reply is
parsed with ``json.loads`` and validated, never evaluated. On any failure (no endpoint, timeout,
HTTP error, invalid JSON) after the retries it falls back to the offline default reasoner,
logs a warning, and marks each topology's ``source`` as ``"rules (openai fallback: …)"``.
"""

from __future__ import annotations

import json
import logging
import os
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field, replace

import jsonschema

from relafford_drake.errors import InstructionError, ReasonerError
from relafford_drake.graph import Direction, Topology
from relafford_drake.knowledge.llm_common import (
    ANSWER_SCHEMA,
    SYSTEM_PROMPT,
    step_queries,
    user_prompt,
)
from relafford_drake.knowledge.targets import make_topology

log = logging.getLogger(__name__)


@dataclass
class OpenAIConfig:
    # Base URL of the OpenAI-compatible API, up to and including /v1.
    base_url: str | None = field(
        default_factory=lambda: os.environ.get("RELAFFORD_OPENAI_BASE_URL")
    )
    # Model name sent with each request.
    model: str = field(
        default_factory=lambda: os.environ.get("RELAFFORD_OPENAI_MODEL", "gpt-4o-mini")
    )
    # Name of the environment variable that holds the API key.
    api_key_env: str = field(
        default_factory=lambda: os.environ.get("RELAFFORD_OPENAI_API_KEY_ENV", "OPENAI_API_KEY")
    )
    # Seconds per HTTP request.
    timeout_s: float = field(
        default_factory=lambda: float(os.environ.get("RELAFFORD_OPENAI_TIMEOUT", "10"))
    )
    # Extra attempts after a failed request.
    retries: int = field(
        default_factory=lambda: int(os.environ.get("RELAFFORD_OPENAI_RETRIES", "2"))
    )
    # Fall back to the offline reasoner on failure (False: raise ReasonerError).
    fallback: bool = True


def parse_answer(content: str, n_candidates: int) -> dict:
    """The model's reply as validated data (tolerates a ```json fence around it)."""
    text = content.strip()
    if text.startswith("```"):
        text = text.strip("`")
        text = text[4:] if text.lower().startswith("json") else text
    try:
        answer = json.loads(text)
    except json.JSONDecodeError as e:
        raise ReasonerError(f"the endpoint returned no JSON object: {content[:80]!r}") from e
    try:
        jsonschema.validate(answer, ANSWER_SCHEMA)
    except jsonschema.ValidationError as e:
        raise ReasonerError(f"the endpoint's answer fails the schema: {e.message}") from e
    if answer["candidate"] > n_candidates:
        raise ReasonerError(f"candidate {answer['candidate']} of {n_candidates}")
    return answer


class OpenAIReasoner:
    """``--reasoner openai``."""

    name = "openai"

    def __init__(self, config: OpenAIConfig | None = None, fallback_reasoner=None):
        self.config = config or OpenAIConfig()
        self._fallback = fallback_reasoner
        self._retriever = None
        self.last_fallback: str | None = None

    @property
    def retriever(self):
        if self._retriever is None:
            from relafford_drake.knowledge.retrieval import get_retriever

            self._retriever = get_retriever()
        return self._retriever

    def _post(self, payload: dict) -> dict:
        c = self.config
        url = c.base_url.rstrip("/") + "/chat/completions"
        headers = {"Content-Type": "application/json"}
        key = os.environ.get(c.api_key_env)
        if key:
            headers["Authorization"] = f"Bearer {key}"
        data = json.dumps(payload).encode()
        last: Exception | None = None
        for attempt in range(c.retries + 1):
            if attempt:
                time.sleep(min(2.0, 0.2 * 2**attempt))
            try:
                req = urllib.request.Request(url, data=data, headers=headers, method="POST")
                with urllib.request.urlopen(req, timeout=c.timeout_s) as resp:
                    body = json.loads(resp.read().decode())
                return body
            except urllib.error.HTTPError as e:
                last = e
                if e.code < 500 and e.code != 429:
                    break  # a client error does not improve with retries
            except (urllib.error.URLError, TimeoutError, OSError, ValueError) as e:
                last = e
        raise ReasonerError(f"endpoint {url} failed after {c.retries + 1} attempts: {last}")

    def _ask(self, q) -> dict:
        payload = {
            "model": self.config.model,
            "messages": [
                {"role": "system", "content": SYSTEM_PROMPT},
                {"role": "user", "content": user_prompt(q)},
            ],
            "temperature": 0,
            "max_tokens": 64,
            "response_format": {
                "type": "json_schema",
                "json_schema": {"name": "topology_choice", "schema": ANSWER_SCHEMA},
            },
        }
        body = self._post(payload)
        try:
            content = body["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError) as e:
            raise ReasonerError("the endpoint's reply has no choices[0].message.content") from e
        if not isinstance(content, str):
            raise ReasonerError("the endpoint's message content is not text")
        return parse_answer(content, len(q.candidates))

    def resolve(self, instruction: str, category: str | None = None) -> list[Topology]:
        self.last_fallback = None
        try:
            if not self.config.base_url:
                raise ReasonerError("RELAFFORD_OPENAI_BASE_URL is not set")
            out = []
            for q in step_queries(instruction, self.retriever):
                a = self._ask(q)
                i = a["candidate"] - 1
                out.append(
                    make_topology(q.candidates[i], q.step, self.name, q.scores[i],
                                  Direction(a["direction"]))
                )  # fmt: skip
            return out
        except InstructionError:
            raise
        except ReasonerError as e:
            if not self.config.fallback:
                raise
            self.last_fallback = str(e)
            log.warning("openai reasoner failed (%s); falling back to the rules reasoner", e)
            fb = self._fallback
            if fb is None:
                from relafford_drake.knowledge.rules import RulesReasoner

                fb = self._fallback = RulesReasoner()
            topologies = fb.resolve(instruction, category=category)
            tag = f"{fb.name} (openai fallback: {str(e)[:120]})"
            return [replace(t, source=tag) for t in topologies]
