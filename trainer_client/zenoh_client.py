"""The Zenoh `Teacher`: queries on the teacher's key expressions (see `schemas.zenoh`)."""

import json
from typing import TypeVar

import zenoh
from pydantic import BaseModel

from schemas import (
    Assignment,
    CurriculumSpec,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    RunPublic,
)
from schemas.zenoh import DEFAULT_PREFIX, run_key, session_config
from trainer_client.retry import RetryPolicy, with_retries
from trainer_client.teacher import TeacherError

M = TypeVar("M", bound=BaseModel)


class NoReply(Exception):
    """No queryable answered (teacher down or link lost): transient."""


class ZenohTeacher:
    """A client session connected to the teacher's (or a router's) endpoints."""

    def __init__(
        self,
        connect: list[str] | str = "tcp/127.0.0.1:7447",
        token: str | None = None,
        prefix: str = DEFAULT_PREFIX,
        retry: RetryPolicy | None = None,
        timeout: float = 10.0,
        mode: str = "client",
    ) -> None:
        endpoints = [connect] if isinstance(connect, str) else list(connect)
        self._session = zenoh.open(session_config(mode, connect=endpoints))
        self._token = token.encode() if token else None
        self._prefix = prefix
        self._retry = retry or RetryPolicy()
        self._timeout = timeout

    def _query(self, run_id: str, op: str, model: type[M], body: BaseModel | None = None) -> M:
        key = run_key(run_id, op, self._prefix)
        payload = body.model_dump_json() if body is not None else None

        def attempt() -> zenoh.Reply:
            replies = self._session.get(
                key,
                payload=payload,
                attachment=self._token if body is not None else None,
                timeout=self._timeout,
            )
            for reply in replies:
                return reply
            raise NoReply(f"no reply on {key}")

        reply = with_retries(attempt, (NoReply,), self._retry, f"zenoh {key}")
        if reply.ok is None:
            raise _error(reply.err.payload.to_bytes())
        return model.model_validate_json(reply.ok.payload.to_bytes())

    def run(self, run_id: str) -> RunPublic:
        return self._query(run_id, "info", RunPublic)

    def curriculum(self, run_id: str) -> CurriculumSpec:
        return self._query(run_id, "curriculum", CurriculumSpec)

    def assignment(self, run_id: str) -> Assignment:
        return self._query(run_id, "assignment", Assignment)

    def report(self, summary: EpochSummary) -> Assignment:
        return self._query(summary.run_id, "report", Assignment, summary)

    def evaluate(self, summary: EvaluationSummary) -> EvaluationAck:
        return self._query(summary.run_id, "evaluation", EvaluationAck, summary)

    def __enter__(self) -> "ZenohTeacher":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._session.close()


def _error(payload: bytes) -> TeacherError:
    try:
        body = json.loads(payload)
        return TeacherError(body["status"], body["code"], body["detail"])
    except (ValueError, KeyError, TypeError):
        return TeacherError(500, "zenoh_error", payload[:500].decode(errors="replace"))
